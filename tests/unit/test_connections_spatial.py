"""Connections over a node set of a solid meshed link in space (`flexlink.model.connections`,
d = 3): the tip face of a hex8 bar connected rigidly (RBE2-like, three rotations θ_P) or by
averaging (RBE3-like) and reduced by Craig–Bampton is statically exact against the constrained
full mesh solved independently (Lagrange multipliers, KKT), for forces and, rigid, a moment at
the face's centroid P; and a spatial model loads and runs with a joint at the connected set."""
import warnings

import numpy as np
import pytest

import flexlink as fl
from flexlink.elements.family import FAMILIES
from flexlink.meshing.box_mesh import box_mesh
from flexlink.model.reduced_links import base_family, full_layout, full_node
from flexlink.model.reduced_plan import full_matrices, reduce_link
from flexlink.reduction.settings import Reduction

L, E, NU, RHO = 0.5, 7e10, 0.33, 2700.0
MESH = box_mesh(L, 0.04, 0.03, 8, 2, 2, "hex8")          # the tip face x = L: 9 nodes


def bar(kind, red=Reduction(modes=3, derivatives=0)):
    return fl.MeshedLink(name="bar", mesh=MESH, E=E, nu=NU, density=RHO, reduction=red,
                         connections={"tip": kind})


def _hat(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def kkt_tip_response(kind, load):
    """(u_P (3,), θ (3,)) of the full mesh (root clamped) under load = (force (3,) [N],
    moment (3,) [N m]) at the tip face's centroid P: minimize ½ uᵀKu − f·u_P − m·θ under the
    connection's constraints (rigid: u_i = u_P + θ × (x_i − x_P) at every face node;
    averaging: u_P = the face nodes' mean, θ unused and held), one KKT solve."""
    link = bar(kind)
    x, conn, fixed = full_layout(link, 3)
    fam = FAMILIES[base_family(link, 3)]
    K, _ = full_matrices(fam, fam.element_data(link, x, conn), conn, len(x))
    n = K.shape[0]
    P = len(x) - 1
    tip = [1 + int(k) for k in MESH.node_sets["tip"]]
    xp = x[tip].mean(0)
    n_all = n + 3
    rows = []
    if kind == "rigid":
        for i in tip:
            lever = -_hat(x[i] - xp)                       # θ × a = −â θ
            for c in range(3):
                r = np.zeros(n_all)
                r[3 * i + c], r[3 * P + c] = 1.0, -1.0
                r[n:] = -lever[c]
                rows.append(r)
    else:
        for c in range(3):
            r = np.zeros(n_all)
            r[[3 * i + c for i in tip]] = 1.0 / len(tip)
            r[3 * P + c] = -1.0
            rows.append(r)
        for c in range(3):
            r = np.zeros(n_all)
            r[n + c] = 1.0
            rows.append(r)
    for k in sorted(fixed):
        r = np.zeros(n_all)
        r[k] = 1.0
        rows.append(r)
    C = np.array(rows) * abs(K).max()
    Kall = np.zeros((n_all, n_all))
    Kall[:n, :n] = K.toarray()
    A = np.block([[Kall, C.T], [C, np.zeros((len(C), len(C)))]])
    f = np.zeros(len(A))
    f[3 * P:3 * P + 3], f[n:n + 3] = load[0], load[1]
    sol = np.linalg.solve(A, f)
    return sol[3 * P:3 * P + 3], sol[n:n + 3]


@pytest.mark.parametrize("kind", ["rigid", "averaging"])
def test_connected_tip_face_is_statically_exact(kind):
    link = bar(kind)
    x, conn, fixed = full_layout(link, 3)
    problems = []
    P = full_node(link, "tip", 3, problems, "ball", "parent")
    assert not problems and P == len(x) - 1
    np.testing.assert_allclose(x[P], (L, 0.0, 0.0), atol=1e-12)
    assert full_node(link, (L, 0.0, 0.0), 3, problems, "ball", "parent") == P
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        red = reduce_link(link, base_family(link, 3), x, conn, fixed, [P], link.reduction)
    Kr = np.asarray(red.K)[0]
    n_rot = 3 if kind == "rigid" else 0              # θ_P: the first shapes after u_P
    loads = [((0.0, 0.0, 10.0), (0, 0, 0)), ((1e3, -20.0, 0.0), (0, 0, 0))]
    if kind == "rigid":
        loads.append(((0.0, 0.0, 0.0), (2.0, 0.5, -1.0)))    # a moment: torsion and bending
    for force, moment in loads:
        f = np.zeros(len(Kr))
        f[:3] = force
        f[3:3 + n_rot] = moment[:n_rot]
        q = np.linalg.solve(Kr, f)
        u_ref, th_ref = kkt_tip_response(kind, (np.asarray(force), np.asarray(moment)))
        np.testing.assert_allclose(q[:3], u_ref, rtol=1e-8, atol=1e-9 * np.abs(u_ref).max())
        if kind == "rigid":
            np.testing.assert_allclose(q[3:6], th_ref, rtol=1e-8,
                                       atol=1e-9 * np.abs(th_ref).max())


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["averaging", "rigid"])
def test_a_ball_joint_at_a_connected_face_runs(kind):
    """A hex8 bar welded to ground carries a pendulum hung from its tip face by a ball
    joint at the face's connection (averaging, or rigid with its rotation exact under the
    Green–Lagrange strain): it compiles, its frequencies are upper bounds within 1 % of the
    connected full mesh's (check_reduction), and it runs."""
    from flexlink.analyses.reduction_guide import check_reduction
    m = fl.Mechanism("bar_pendulum", gravity=(0.0, 0.0, -9.81))
    m.add(bar(kind, Reduction(modes=4, derivatives=2)),
          fl.WeldJoint(name="root", parent="ground", child="bar"),
          fl.RigidBody(name="bob", mass=2.0, inertia=((0.01, 0, 0), (0, 0.01, 0),
                                                      (0, 0, 0.01)), com=(0.0, 0.0, -0.2)),
          fl.SphericalJoint(name="ball", parent="bar", parent_at="tip", child="bob",
                            angular_velocity=(1.0, 0.0, 0.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chk = check_reduction(m, "bar", n_check=3)
        sol = fl.simulate(m.compile(), 0.05, 1e-3)
    assert np.all(chk["rel_error"] > -1e-9) and np.all(chk["rel_error"] < 0.01), chk
    assert sol.failure is None and np.isfinite(sol.q).all()
