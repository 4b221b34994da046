"""The reduced link's energy tensors summed over the Gauss points
(`flexlink.reduction.projected_energy`) equal the derivatives of the full mesh's Green–Lagrange
strain energy at u = Φ q (`energy_tensors`, from Hessians of the family's own element energy),
and the quartic they define is the full mesh's energy at any q, for every plane-stress and
solid family (incompatible modes included) on a random basis."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.elements.family import FAMILIES
from flexlink.meshing import rectangle_mesh
from flexlink.meshing.box_mesh import box_mesh
from flexlink.model.meshed_plan import meshed_layout, meshed_positions
from flexlink.model.reduced_plan import _element_dofs, _energy, energy_tensors
from flexlink.reduction.projected_energy import projected_tensors

_SLOW = pytest.mark.slow             # the other families: the same code path, in the slow run
CASES = [("quad4", dict(remedy="incompatible")), pytest.param("quad4", dict(remedy="none"),
                                                              marks=_SLOW),
         ("quad8", {}), pytest.param("tri6", {}, marks=_SLOW), ("hex8", {}),
         pytest.param("tet10", {}, marks=_SLOW)]


def _link(kind, extra):
    if kind in ("hex8", "tet10"):
        mesh = box_mesh(0.2, 0.03, 0.02, 3, 1, 1, kind)
        return fl.MeshedLink(name="b", mesh=mesh, E=7e10, nu=0.33, density=2700.0, **extra)
    mesh = rectangle_mesh(0.2, 0.02, 4, 1, kind)
    return fl.MeshedLink(name="b", mesh=mesh, thickness=0.004, E=2e11, nu=0.3,
                         density=7870.0, **extra)


@pytest.mark.parametrize("kind, extra", CASES, ids=["quad4_qm6", "quad4_full", "quad8", "tri6",
                                                    "hex8", "tet10"])
def test_gauss_point_tensors_equal_the_hessian_tensors(kind, extra):
    link = _link(kind, extra)
    _, conn, _ = meshed_layout(link)
    x = np.asarray(meshed_positions(np, link))
    fam = FAMILIES[link.family_name()]
    data = fam.element_data(link, x, np.asarray(conn))
    d, m = fam.dofs_per_node, 5
    phi = np.random.default_rng(1).normal(size=(d * len(x), m)) * 1e-3
    energy = _energy(fam, data, conn)
    ref = energy_tensors(lambda q: energy(jnp.asarray(phi) @ q), m, np.ones(m))
    got = projected_tensors(fam.constants(data), fam.strain_measure,
                            phi[_element_dofs(conn, d)])
    for a, b in zip(got, ref):
        np.testing.assert_allclose(a, b, atol=1e-9 * np.abs(b).max())
    K, T3, T4 = got
    q = np.random.default_rng(2).normal(size=m) * 3.0           # strains of order 1e-2
    quartic = (0.5 * q @ K @ q + np.einsum("ijk,i,j,k->", T3, q, q, q) / 6.0
               + np.einsum("ijkl,i,j,k,l->", T4, q, q, q, q) / 24.0)
    full = float(energy(jnp.asarray(phi @ q)))
    assert abs(quartic / full - 1.0) < 1e-10
    assert abs(0.5 * q @ K @ q / full - 1.0) > 1e-4            # the stiffening terms matter
    assert jax.config.jax_enable_x64
