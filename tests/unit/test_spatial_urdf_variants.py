"""The UR5 URDF imported two more ways against Pinocchio: on a floating base (a `FreeJoint`
from the ground, against Pinocchio's free-flyer root joint) and with its fixed joints kept as
`WeldJoint`s (massless tool frames and the base welded on) instead of merged. Same coordinate
maps as tests/unit/spatial_pin.py; 5 seeded states each."""
import numpy as np
import pytest

from flexlink.analyses.rigid_dynamics import forward_dynamics, inverse_dynamics, mass_matrix
from flexlink.io.urdf import load_urdf
from tests.unit.spatial_pin import pinocchio_or_skip, random_state, ur5_urdf, velocity_map

TOL = 1e-9


def _rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


def _full(m):
    return np.triu(m) + np.triu(m, 1).T


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_floating_base_ur5_matches_pinocchio_free_flyer():
    pin = pinocchio_or_skip()
    path = ur5_urdf()
    model = load_urdf(path, floating_base=True).compile(formulation="rigid")
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    pd = pm.createData()
    names = [pm.names[i] for i in range(2, pm.njoints)]
    assert list(model.top.coord_names[7:]) == names        # same order after the free joint
    seq = ["free"] + ["revolute"] * 6
    rng = np.random.default_rng(11)
    for _ in range(5):
        qp, v, a, qf = random_state(seq, rng)
        e, qdf, qddf = velocity_map(seq, qf, v, a)
        assert _rel(e.T @ np.asarray(mass_matrix(model, qf)) @ e,
                    _full(pin.crba(pm, pd, qp))) < TOL
        assert _rel(e.T @ np.asarray(inverse_dynamics(model, qf, qdf, qddf)),
                    pin.rnea(pm, pd, qp, v, a)) < TOL
        tau = rng.normal(size=v.size)
        acc_f = np.asarray(forward_dynamics(model, qf, qdf, e @ np.linalg.solve(e.T @ e, tau)))
        _, _, acc_p = velocity_map(seq, qf, v, pin.aba(pm, pd, qp, v, tau))
        assert _rel(acc_f, acc_p) < TOL


def test_ur5_with_weld_joints_matches_the_merged_model():
    pin = pinocchio_or_skip()
    path = ur5_urdf()
    model = load_urdf(path, merge_fixed=False).compile(formulation="rigid")
    assert len(model.top.bodies) == 10 and model.top.n_full == 6    # 4 welded links
    pm = pin.buildModelFromUrdf(str(path))
    pd = pm.createData()
    idx = [model.top.coord_names.index(pm.names[i]) for i in range(1, pm.njoints)]
    rng = np.random.default_rng(5)
    for _ in range(5):
        qp, v, a = rng.uniform(-np.pi, np.pi, 6), rng.normal(size=6), rng.normal(size=6)
        q, qd, qdd = (np.zeros(6) for _ in range(3))
        q[idx], qd[idx], qdd[idx] = qp, v, a
        m = np.asarray(mass_matrix(model, q))[np.ix_(idx, idx)]
        assert _rel(m, _full(pin.crba(pm, pd, qp))) < TOL
        assert _rel(np.asarray(inverse_dynamics(model, q, qd, qdd))[idx],
                    pin.rnea(pm, pd, qp, v, a)) < TOL
