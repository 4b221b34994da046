"""Reduced links (`flexlink.elements.reduced`): the reduced forces are the Galerkin projection of
the full link's (inertia by invariants, elasticity by the polynomial tensors), Craig–Bampton is
statically exact for interface loads, and bad reductions are refused with the fix."""
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.elements.family import FAMILIES
from flexlink.meshing import rectangle_mesh
from flexlink.model.reduced_links import base_family, full_layout
from flexlink.model.reduced_plan import _element_dofs, reduce_link
from flexlink.reduction.settings import Reduction

L, H, T, E, NU, RHO = 1.0, 0.05, 0.01, 2.0e11, 0.3, 7800.0


def plate(red=None, **kw):
    return fl.MeshedLink(name="plate", mesh=rectangle_mesh(L, H, 8, 2, "quad8"), thickness=T,
                         E=E, nu=NU, density=RHO, reduction=red, **kw)


def beam(red=None):
    return fl.ElasticLink(name="plate", length=L, elements=6, E=E, density=RHO, A=H * T,
                          I=T * H**3 / 12, reduction=red)


def _full_and_reduced(link, boundary_at):
    x, conn, fixed = full_layout(link, 2)
    fam = FAMILIES[base_family(link, 2)]
    k = int(np.argmin(np.hypot(x[:, 0] - boundary_at[0], x[:, 1] - boundary_at[1])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        red = reduce_link(link, fam.name, x, conn, fixed, [k], link.reduction)
    red = jax.tree_util.tree_map(lambda a: a[0], red)
    data = fam.element_data(link, x, conn)
    return fam, data, conn, red


@pytest.mark.parametrize("make", [plate, beam])
def test_reduced_forces_are_the_projection_of_the_full_link(make):
    """For random body motions and reduced states, the reduced family's −(F* + F) equals
    Φᵀ Σ_e (element forces at u = Φ q) and the summed twist forces, to round-off."""
    link = make(Reduction(modes=3, derivatives=1))
    fam, data, conn, red = _full_and_reduced(link, (L, 0.0))
    phi = red.Phi
    edofs = _element_dofs(conn, fam.dofs_per_node)
    rng = np.random.default_rng(3)
    m = phi.shape[1]
    R = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
    tw, twr = rng.normal(size=3), rng.normal(size=3) * 10
    q, qd, qdd = (rng.normal(size=m) * 3e-2 for _ in range(3))   # strains ~1e-3: T3, T4 count
    g = np.array([0.3, -9.81])
    from flexlink.elements.reduced import elastic_forces, inertia_forces

    def full(form):
        def one(el, ue, ude, udde):
            return fam.residual(el, R, tw, twr, ue, ude, udde, g, form)
        f_tw, f_u = jax.vmap(one)(data, (phi @ q)[edofs], (phi @ qd)[edofs], (phi @ qdd)[edofs])
        fu = np.zeros(phi.shape[0])
        np.add.at(fu, edofs, np.asarray(f_u))
        return np.asarray(f_tw).sum(0), phi.T @ fu

    tw_f, q_f = full("coupled")
    tw_r, q_in = inertia_forces(red, jnp.asarray(R), tw, twr, q, qd, qdd, g)
    q_r = q_in + elastic_forces(red, q, qd)
    assert np.allclose(tw_r, tw_f, rtol=1e-9, atol=1e-9 * np.abs(tw_f).max())
    assert np.allclose(q_r, q_f, rtol=1e-8, atol=1e-9 * np.abs(q_f).max())


def cantilever(link, load=50.0):
    m = fl.Mechanism("reduced_cantilever", gravity=(0.0, 0.0))
    m.add(link, fl.ClampJoint(name="clamp", parent="ground", child="plate"),
          fl.PointLoad(name="tip", body="plate", at=(L, 0.0) if isinstance(link, fl.MeshedLink)
                       else "tip", force=(0.0, -load)))
    return m


def test_craig_bampton_is_statically_exact_for_an_interface_load():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = fl.solve_static(cantilever(plate()).compile(formulation="linear"))
        red = fl.solve_static(cantilever(plate(Reduction(modes=0, derivatives=0,
                                                         static_loads=()))).compile(
            formulation="linear"))
    a = full.node_displacement("plate", (L, 0.0))
    b = red.node_displacement("plate", (L, 0.0))
    assert np.allclose(a, b, rtol=1e-9, atol=1e-12)
    model = cantilever(plate(Reduction(modes=0, derivatives=0, static_loads=()))).compile()
    assert model.top.coord_names == tuple(
        f"plate.node{model.top.links[0].nodes[1]}.{c}" for c in ("ux", "uy"))


def test_nonlinear_tip_deflection_of_the_reduced_plate_matches_the_full_one():
    """The geometrically nonlinear static deflection under a large tip load (v/L ≈ 8 %):
    the reduced plate (constraint modes, 4 modes, modal derivatives) within 0.5 % of the full
    mesh, and far better than without derivatives (spurious membrane stiffening)."""
    P = 5e3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = fl.solve_static(cantilever(plate(), P).compile())
        md = fl.solve_static(cantilever(plate(Reduction(modes=4, derivatives=2)), P).compile())
        no_md = fl.solve_static(cantilever(plate(Reduction(modes=4, derivatives=0)),
                                           P).compile())
    v = full.node_displacement("plate", (L, 0.0))[1]
    e_md = abs(md.node_displacement("plate", (L, 0.0))[1] / v - 1)
    e_no = abs(no_md.node_displacement("plate", (L, 0.0))[1] / v - 1)
    assert e_md < 5e-3 and e_no > 5 * e_md


def test_bad_reductions_are_refused_with_the_fix():
    m = cantilever(plate(Reduction(method="free_interface", modes=3)))
    with pytest.raises(fl.ModelError, match="craig_bampton"):
        m.compile()
    with pytest.raises(fl.ModelError, match="cannot be reduced"):
        cantilever(plate(Reduction(modes=10_000))).compile()
    from flexlink.parameters import parameter_function
    mech = cantilever(plate(Reduction(modes=2)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        f, _ = parameter_function(mech, ["plate.E"])
        with pytest.raises(fl.ModelError, match="plate.*E of a reduced link cannot be swept"):
            jax.jit(f)(jnp.asarray([E]))


def test_a_reduced_link_warns_when_its_basis_misses_an_inertia_load():
    with pytest.warns(UserWarning, match="misses"):
        cantilever(plate(Reduction(modes=1, derivatives=0, static_loads=()))).compile()


def test_the_shapes_vanish_at_the_interface_and_only_the_constraint_modes_move_it():
    """A boundary DOF's coordinate is its displacement: every shape after the constraint
    modes (normal modes, load shapes, modal derivatives) is zero there, and the constraint
    modes are unit there; otherwise joints would sit at the wrong place (a reduced pinned rod
    then came out softer than the full one)."""
    link = plate(Reduction(modes=3, derivatives=2, static_loads=("spin", "acceleration")))
    x, conn, fixed = full_layout(link, 2)
    k = int(np.argmin(np.hypot(x[:, 0] - L, x[:, 1])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        red = reduce_link(link, base_family(link, 2), x, conn, fixed, [k], link.reduction)
    phi = red.Phi[0]
    assert phi.shape[1] > 2 + 3 + 3
    assert np.array_equal(phi[[2 * k, 2 * k + 1]], np.eye(2, phi.shape[1]))
    assert not phi[sorted(fixed)].any()


def test_the_stiffening_force_and_its_custom_tangent_are_the_tensor_contractions():
    """`stiffening_force` (its tangent T₃·q + ½T₄:qq formed once per point) equals
    ½T₃:qq + ⅙T₄:qqq and its forward, reverse and second derivatives, and those in T₃, T₄,
    equal the plain contractions' (symmetric random tensors)."""
    import itertools
    import math

    import jax
    import jax.numpy as jnp

    from flexlink.elements.reduced import stiffening_force

    rng = np.random.default_rng(0)
    m = 6

    def sym(T):
        return sum(np.transpose(T, p) for p in itertools.permutations(range(T.ndim))) / \
            math.factorial(T.ndim)

    T3, T4 = sym(rng.normal(size=(m,) * 3)), sym(rng.normal(size=(m,) * 4))
    q = rng.normal(size=m)

    def plain(q, T3=T3, T4=T4):
        return (0.5 * jnp.einsum("ijk,j,k->i", T3, q, q)
                + jnp.einsum("ijkl,j,k,l->i", T4, q, q, q) / 6.0)

    def f(q):
        return stiffening_force(T3, T4, q)

    tol = dict(rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f(q), plain(q), **tol)
    np.testing.assert_allclose(jax.jit(jax.jacfwd(f))(q), jax.jacfwd(plain)(q), **tol)
    np.testing.assert_allclose(jax.jacrev(f)(q), jax.jacfwd(plain)(q), **tol)
    np.testing.assert_allclose(jax.hessian(lambda v: f(v)[0])(q),
                               jax.hessian(lambda v: plain(v)[0])(q), **tol)
    np.testing.assert_allclose(jax.jacfwd(lambda T: stiffening_force(T, T4, q))(T3),
                               jax.jacfwd(lambda T: plain(q, T3=T))(T3), **tol)
    np.testing.assert_allclose(jax.grad(lambda T: stiffening_force(T3, T, q).sum())(T4),
                               jax.grad(lambda T: plain(q, T4=T).sum())(T4), **tol)
