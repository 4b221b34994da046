"""Validity monitors of full meshed links (`flexlink.results.mesh_monitors`): a plane-stress
cantilever under a tip load ramped in gets a `stress` warning when its von Mises stress passes
its yield strength and a `strain` warning when σ_vm/E passes the family's 1 %, each naming the
link and the time; below both, none."""
import warnings

import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.meshing import rectangle_mesh

L, H, T, E = 0.2, 0.02, 0.01, 2.0e11


def _run(force, yield_strength=None):
    m = fl.Mechanism("plate", gravity=(0.0, 0.0))
    m.add(fl.MeshedLink(name="plate", mesh=rectangle_mesh(L, H, 6, 2, "quad4"), thickness=T,
                        E=E, nu=0.3, density=7800.0, yield_strength=yield_strength,
                        rayleigh_beta=1e-4),
          fl.ClampJoint(name="clamp", parent="ground", child="plate"),
          fl.PointLoad(name="tip", body="plate", at=(L, 0.0), fn=lambda t: jnp.stack(
              [0.0 * t, -force * jnp.minimum(t / 0.02, 1.0)])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fl.simulate(m.compile(), 0.03, 5e-4)


def _sigma(force):                       # the beam's root fibre stress [Pa]
    return force * L * (H / 2) / (T * H**3 / 12)


@pytest.mark.parametrize("force, yield_strength, expect", [
    (2e3, 1e9, set()),                    # σ ≈ 0.6 GPa: below yield, strain 0.3 %
    (2e3, 2e8, {"stress"}),               # the same run over a 200 MPa yield strength
    (1.2e4, None, {"strain"})])           # σ ≈ 3.6 GPa: σ/E ≈ 1.8 %
def test_meshed_link_stress_and_strain_monitors(force, yield_strength, expect):
    sol = _run(force, yield_strength)
    assert sol.failure is None
    found = {w.check: w for w in sol.warnings if w.item == "plate"}
    assert set(found) == expect, [w.message for w in sol.warnings]
    for w in found.values():
        assert w.value > w.limit and 0.0 < w.time <= 0.03 + 1e-9 and "plate" in w.message
    if "stress" in found:
        assert found["stress"].value == pytest.approx(_sigma(force), rel=0.3)
    if "strain" in found:
        assert found["strain"].limit == 0.01
        assert found["strain"].value == pytest.approx(_sigma(force) / E, rel=0.3)
    assert np.isfinite(sol.q).all()
