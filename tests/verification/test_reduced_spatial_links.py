"""Reduced links in space against their full links (docs/reduction.md, "Reduced links in
space"): a hex8 solid bar on a hub spun up about the vertical under gravity and a tip load,
and the flexible turret's tube arm (16 spatial beam elements, a payload welded at its tip) at
the mode count `suggest_reduction` picks; each recovered tip displacement within 1 % of its
peak over the run."""
import warnings
from pathlib import Path

import numpy as np
import pytest

import flexlink as fl
from flexlink.analyses.reduction_guide import check_reduction, suggest_reduction
from flexlink.io.model_file import load_model
from flexlink.meshing.box_mesh import box_mesh
from flexlink.reduction.settings import Reduction
from flexlink.results.reduced_outputs import recovered_displacements

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
L = 1.0


def _with(mech, name, **update):
    out = fl.Mechanism(mech.name, gravity=mech.gravity)
    for it in mech.items:
        out.add(it.model_copy(update=update) if it.name == name else it)
    return out


def _solid_turret(mesh, reduction=None):
    m = fl.Mechanism("solid_turret", gravity=(0.0, 0.0, -9.81))
    m.add(fl.RigidBody(name="hub", mass=5.0, inertia=((0.05, 0, 0), (0, 0.05, 0),
                                                      (0, 0, 0.08))),
          fl.SpatialRevoluteJoint(name="bearing", parent="ground", child="hub", axis=(0, 0, 1),
                                  drive=fl.SpinUp(final_speed=6.0, spin_up_time=0.4)),
          fl.MeshedLink(name="bar", mesh=mesh, E=7e10, nu=0.33, density=2700.0,
                        reduction=reduction),
          fl.WeldJoint(name="root", parent="hub", child="bar"),
          fl.PointLoad(name="tip", body="bar", at=(L, 0.0, 0.0), force=(0.0, 0.0, -20.0)))
    return m


@pytest.mark.slow
def test_reduced_solid_bar_on_a_spun_up_hub_follows_the_full_mesh():
    """12 × 2 × 2 hex8 (325 coordinates full): at the guidance's mode count (4: two per
    bending plane, with the default modal derivatives and inertia-load shapes) the tip's
    in-plane (y) and sagging (z) displacements within 1 % of their peaks (measured 0.003 %,
    0.47 %); without the
    inertia-load shapes and derivatives the basis misses the gravity sag (measured 69 %)."""
    mesh = box_mesh(L, 0.04, 0.04, 12, 2, 2, "hex8")
    full = _solid_turret(mesh)
    adv = suggest_reduction(full, "bar", 6.0 / (2 * np.pi))
    assert adv.modes == 4                                  # two per bending plane
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sf = fl.simulate(full.compile(), 0.8, 2e-3)
        mr = _solid_turret(mesh, adv.reduction).compile()
        sr = fl.simulate(mr, 0.8, 2e-3)
        bare = _solid_turret(mesh, Reduction(modes=2, derivatives=0, static_loads=())).compile()
        sb = fl.simulate(bare, 0.8, 2e-3)
    assert mr.top.n_full < 40 and sf.model.top.n_full == 325
    k = int(np.argmin(np.linalg.norm(mesh.points - [L, 0.0, 0.0], axis=1))) + 1
    uf = sf.node_displacement("bar", (L, 0.0, 0.0))[:, 1:]
    peak = np.abs(uf).max(0)
    assert peak[1] > 1e-3                                  # the sag, and the in-plane bend
    err = np.abs(recovered_displacements(mr, sr.q, "bar")[:, k, 1:] - uf).max(0) / peak
    assert np.all(err < 0.01), err
    err_bare = np.abs(recovered_displacements(bare, sb.q, "bar")[:, k, 1:] - uf).max(0) / peak
    assert err_bare[1] > 0.3


@pytest.mark.slow
def test_reduced_turret_arm_follows_the_full_spatial_beam():
    """The flexible turret's arm, 16 spatial beam elements (96 coordinates full) with the tip
    payload's weld as interface: the guidance keeps 4 modes (two per bending plane); the
    reduced frequencies of the
    link equal the full ones to 1e-6 and its tip displacements in and out of the plane of
    rotation stay within 1 % of their peaks over the 1 s spin-up."""
    mech = load_model(EXAMPLES / "flexible_turret.toml")
    mech = _with(mech[0] if isinstance(mech, tuple) else mech, "arm", elements=16)
    adv = suggest_reduction(mech, "arm", 3.0 / (2 * np.pi))
    assert adv.modes == 4                                  # two per bending plane
    red = _with(mech, "arm", reduction=adv.reduction)
    chk = check_reduction(red, "arm", n_check=4)
    assert np.all(np.abs(chk["rel_error"]) < 1e-6)
    sf = fl.simulate(mech.compile(), 1.0, 2e-3)
    mr = red.compile()
    sr = fl.simulate(mr, 1.0, 2e-3)
    uf = sf.node_displacement("arm", "tip")[:, 1:3]
    ur = recovered_displacements(mr, sr.q, "arm")[:, -1, 1:3]
    err = np.abs(ur - uf).max(0) / np.abs(uf).max(0)
    assert np.all(err < 0.01), err


@pytest.mark.slow
def test_reduced_spatial_spin_up_beam_follows_the_full_beam_and_diverges_unstiffened():
    """The spin-up beam built in space (16 spatial beam elements; `planar_as_spatial`): the
    guidance keeps 4 modes (two per bending plane); the reduced beam's tip follows the full
    one within 1 % of each peak (measured 8e-5, as in the plane 9e-5), and without stiffening
    (the linear strain model) it diverges past the critical speed's time 8.51 s (measured
    9.16 s, as in the plane)."""
    from flexlink.library import spin_up_beam
    from flexlink.library.spatial import planar_as_spatial
    full = planar_as_spatial(spin_up_beam(elements=16))
    adv = suggest_reduction(full, "beam", 1 / 15.0)
    assert adv.modes == 4
    red = _with(full, "beam", reduction=adv.reduction)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sf = fl.simulate(full.compile(), 20.0, 2e-3)
        mr = red.compile()
        sr = fl.simulate(mr, 20.0, 2e-3)
        lin = fl.simulate(red.compile(formulation="linear"), 11.0, 2e-3,
                          raise_on_failure=False)
    uf = sf.node_displacement("beam", "tip")[:, :2]
    ur = recovered_displacements(mr, sr.q, "beam")[:, -1, :2]
    err = np.abs(ur - uf).max(0) / np.abs(uf).max(0)
    assert np.all(err < 0.01), err
    v_lin = recovered_displacements(lin.model, lin.q, "beam")[:, -1, 1]
    t_div = lin.t[np.nonzero(np.abs(v_lin) > 10.0)[0][0]]
    assert 8.51 < t_div < 10.0
