"""The structured (block-tridiagonal + Schur border) Newton solver against the dense one."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.analyses.simulate import simulate, trajectory
from flexlink.kane.equations import system
from flexlink.io.model_file import load_model
from flexlink.library import (cantilever, double_pendulum, four_bar, slider_crank,
                              spin_up_beam, spinning_beam)
from flexlink.linalg import blocktri, structured
from flexlink.spec import ElasticLink, Mechanism, RevoluteJoint

MODELS = {
    "spin_up_tangent": lambda: spin_up_beam(elements=6).compile(),
    "spin_up_simplified": lambda: spin_up_beam(elements=5).compile(formulation="simplified"),
    "spinning_chord": lambda: spinning_beam(elements=5).compile(),
    "cantilever_tip_load": lambda: cantilever(elements=5, tip_force=(0.0, -1.0)).compile(),
    "slider_crank_chord": lambda: slider_crank(elements=6).compile(),
    "slider_crank_tangent": lambda: slider_crank(elements=6, reference="tangent").compile(),
    "four_bar_all_elastic": lambda: four_bar(elastic_coupler=True, elastic_crank=True,
                                             elastic_rocker=True, elements=3).compile(),
    "double_pendulum_elastic": lambda: double_pendulum(elastic=True, elements=5).compile(),
    "pd_arm": lambda: load_model("examples/pd_arm.toml")[0].compile(),
}


def _state(model, seed=0):
    rng = np.random.default_rng(seed)
    n, nc = model.top.n_full, model.top.n_constraints
    q = jnp.asarray(np.asarray(model.p.q0) + 1e-2 * rng.standard_normal(n))
    return (q, jnp.asarray(rng.standard_normal(n)), jnp.asarray(rng.standard_normal(n)),
            jnp.asarray(rng.standard_normal(nc)))


# every model in the slow run; in the default run the structured solver is checked against the
# dense one by tests/unit/test_element_families.py (two-DOF bar) and the block LU test below
DEFAULT_RUN: set[str] = set()


@pytest.mark.parametrize("name", [n if n in DEFAULT_RUN else pytest.param(n, marks=pytest.mark.slow)
                                  for n in sorted(MODELS)])
def test_structured_matrix_equals_dense_and_solves_alike(name):
    model = MODELS[name]()
    lay = structured.layout(model)
    assert lay is not None
    args = (*_state(model), 0.3, 1e-4, 3e-2, 1.0)
    dense = np.asarray(system(model, *args, True)[1])
    sm = structured.structured_matrix(model, lay, *args)
    a = np.asarray(structured.to_dense(lay, sm))
    np.testing.assert_allclose(a, dense, rtol=0, atol=1e-12 * np.abs(dense).max())
    b = jnp.asarray(np.random.default_rng(1).standard_normal(dense.shape[0]))
    x = np.asarray(structured.solve(lay, structured.factor(sm), b))
    xd = np.linalg.solve(dense, np.asarray(b))
    assert np.max(np.abs(x - xd)) <= 1e-10 * np.max(np.abs(xd))
    # the border stays small: joint coordinates, joint nodes, multipliers
    assert lay.m <= 3 * len(model.top.joints) + model.top.n_constraints + 3


def test_border_is_independent_of_the_mesh():
    small = structured.layout(slider_crank(elements=4).compile())
    big = structured.layout(slider_crank(elements=64).compile())
    assert small.m == big.m


def test_rigid_models_fall_back_to_dense():
    model = double_pendulum().compile()
    assert structured.layout(model) is None
    assert fl.GeneralizedAlpha(solver="banded").layout(model) is None


def test_auto_threshold():
    short = spin_up_beam(elements=8).compile()
    long = spin_up_beam(elements=64).compile()
    assert fl.GeneralizedAlpha().layout(short) is None
    assert fl.GeneralizedAlpha().layout(long) is not None
    assert fl.GeneralizedAlpha(solver="dense").layout(long) is None
    with pytest.raises(ValueError):
        fl.GeneralizedAlpha(solver="sparse")


def test_block_tridiagonal_lu_and_its_derivatives():
    rng = np.random.default_rng(2)
    n, b = 7, 3
    D = jnp.asarray(rng.standard_normal((n, b, b)) + 6 * np.eye(b))
    L = jnp.asarray(rng.standard_normal((n, b, b)))
    U = jnp.asarray(rng.standard_normal((n, b, b)))
    rhs = jnp.asarray(rng.standard_normal((n, b)))

    def x_of(s):
        return blocktri.solve(blocktri.factor(D + s * L, L, U), rhs)

    t = blocktri.to_dense(D, L, U)
    np.testing.assert_allclose(np.asarray(x_of(0.0)).ravel(),
                               np.linalg.solve(np.asarray(t), np.asarray(rhs).ravel()),
                               rtol=1e-12, atol=1e-12)
    d_fwd = jax.jvp(x_of, (0.0,), (1.0,))[1]
    eps = 1e-6
    d_fd = (x_of(eps) - x_of(-eps)) / (2 * eps)
    np.testing.assert_allclose(np.asarray(d_fwd), np.asarray(d_fd), rtol=1e-6, atol=1e-8)
    # vmap over right-hand sides
    many = jax.vmap(lambda r: blocktri.solve(blocktri.factor(D, L, U), r))(jnp.stack([rhs, 2 * rhs]))
    np.testing.assert_allclose(np.asarray(many[1]), 2 * np.asarray(many[0]), rtol=1e-12)


def _two_link_arm(elements=6):
    """Open chain: link "outer" pinned at the tip node of elastic link "inner"."""
    m = Mechanism("two_link_arm", gravity=(0.0, -9.81))
    m.add(ElasticLink(name="inner", length=1.0, elements=elements, EA=1e7, EI=5e2,
                      mass_per_length=1.0))
    m.add(ElasticLink(name="outer", length=0.8, elements=elements, EA=1e7, EI=3e2,
                      mass_per_length=0.8, reference="chord"))
    m.add(RevoluteJoint(name="shoulder", parent="ground", child="inner", angle=-0.2))
    m.add(RevoluteJoint(name="elbow", parent="inner", child="outer", parent_at="tip",
                        angle=0.5))
    return m.compile()


TIGHT = dict(atol=1e-14, rtol=1e-12)


@pytest.mark.parametrize("case", [pytest.param("spin_up", marks=pytest.mark.slow),
                                  pytest.param("slider_crank", marks=pytest.mark.slow),
                                  pytest.param("two_link_arm", marks=pytest.mark.slow)])
def test_banded_and_dense_simulations_agree(case):
    model, t_end, dt = {
        "spin_up": (spin_up_beam(elements=20, spin_up_time_Ts=1.0).compile(), 0.2, 1e-3),
        "slider_crank": (slider_crank(elements=20).compile(), 2e-3, 1e-5),
        "two_link_arm": (_two_link_arm(), 0.1, 1e-3),
    }[case]
    sols = {s: simulate(model, t_end, dt, integrator=fl.GeneralizedAlpha(solver=s, **TIGHT))
            for s in ("dense", "banded")}
    qd, qb = sols["dense"].q, sols["banded"].q
    scale = np.max(np.abs(qd), axis=0) + 1e-12
    assert np.max(np.abs(qb - qd) / scale) < 1e-9
    if model.top.n_constraints:
        # multipliers to 1e-8 of their scale: the two solvers round differently, and the
        # multipliers of the stiff slider-crank rod (h = 1e-5 s) move by ~1.4e-8 of their scale
        # when one initial elastic coordinate moves by 1e-18 m (tests/batch/test_sweep.py)
        ld, lb = sols["dense"].lam, sols["banded"].lam
        assert np.max(np.abs(lb - ld)) < 1e-8 * np.max(np.abs(ld))
    assert np.max(np.abs(qd)) > 0   # the run moved


@pytest.mark.slow
def test_banded_trajectory_is_differentiable_in_forward_mode():
    import equinox as eqx

    n_el = 4
    model = spin_up_beam(elements=n_el).compile()
    dof = model.top.node_dof(0, n_el, 1)

    def tip(ei, solver):
        m = eqx.tree_at(lambda x: x.p.elements[0].EI, model, jnp.full(n_el, ei))
        _, q, _ = trajectory(m, 0.01, 20, integrator=fl.GeneralizedAlpha(solver=solver, **TIGHT))
        return q[-1, dof]

    _, d_band = jax.jvp(jax.jit(lambda e: tip(e, "banded")), (1.4e4,), (1.0,))
    _, d_dense = jax.jvp(jax.jit(lambda e: tip(e, "dense")), (1.4e4,), (1.0,))
    assert float(d_band) == pytest.approx(float(d_dense), rel=1e-8)
    assert float(d_band) != 0.0
