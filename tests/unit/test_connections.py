"""Connections of a meshed link's interface over a node set (`flexlink.model.connections`): a
rigid (RBE2-like) or averaging (RBE3-like) connection of the tip edge, reduced by Craig–Bampton,
is statically exact against the constrained full mesh solved independently (Lagrange
multipliers, KKT), runs in the slider-crank, and bad connections are refused."""
import warnings

import numpy as np
import pytest

import flexlink as fl
from flexlink.errors import ModelError
from flexlink.library import slider_crank
from flexlink.meshing import rectangle_mesh
from flexlink.model.reduced_links import base_family, full_layout, full_node
from flexlink.model.reduced_plan import full_matrices, reduce_link
from flexlink.elements.family import FAMILIES
from flexlink.reduction.settings import Reduction

L, H, T, E, NU, RHO = 0.3, 0.02, 0.005, 2.0e11, 0.3, 7870.0
MESH = rectangle_mesh(L, H, 12, 2, "quad8")       # the tip edge x = L: 5 nodes


def rod(kind, red=Reduction(modes=2, derivatives=0)):
    return fl.MeshedLink(name="rod", mesh=MESH, thickness=T, E=E, nu=NU, density=RHO,
                         reduction=red, connections={"tip": kind})


def kkt_tip_response(kind, force):
    """u_P (2,) of the full mesh (root clamped) under `force` (2,) [N] at the tip edge's
    centroid P: minimize ½ uᵀKu − f·u_P under the connection's constraints (rigid: every tip
    node moves as u_P + θ J (x_i − x_P); averaging: u_P = mean of the tip nodes' u), by one
    KKT solve over (u, u_P, θ, λ)."""
    link = rod(kind)
    x, conn, fixed = full_layout(link, 2)
    fam = FAMILIES[base_family(link, 2)]
    K, _ = full_matrices(fam, fam.element_data(link, x, conn), conn, len(x))
    n = K.shape[0]                                   # includes P (virtual, no stiffness)
    P = len(x) - 1
    tip = [1 + int(k) for k in MESH.node_sets["tip"]]
    xp = x[tip].mean(0)
    n_all = n + 1                                    # + θ
    rows = []
    if kind == "rigid":
        for i in tip:
            arm = x[i] - xp
            for c, lever in ((0, -arm[1]), (1, arm[0])):
                r = np.zeros(n_all)
                r[2 * i + c], r[2 * P + c], r[n] = 1.0, -1.0, -lever
                rows.append(r)
    else:
        for c in range(2):
            r = np.zeros(n_all)
            for i in tip:
                r[2 * i + c] = 1.0 / len(tip)
            r[2 * P + c] = -1.0
            rows.append(r)
        r = np.zeros(n_all)
        r[n] = 1.0                                   # θ unused: hold it
        rows.append(r)
    for k in sorted(fixed):                          # the root (and origin) clamped
        r = np.zeros(n_all)
        r[k] = 1.0
        rows.append(r)
    C = np.array(rows) * abs(K).max()               # scaled like K (conditioning)
    Kall = np.zeros((n_all, n_all))
    Kall[:n, :n] = K.toarray()
    A = np.block([[Kall, C.T], [C, np.zeros((len(C), len(C)))]])
    f = np.zeros(len(A))
    f[2 * P:2 * P + 2] = force
    sol = np.linalg.solve(A, f)
    return sol[2 * P:2 * P + 2]


@pytest.mark.parametrize("kind", ["rigid", "averaging"])
def test_connected_tip_is_statically_exact(kind):
    """Craig–Bampton keeps P's displacement as its interface coordinate: a force at P gives
    the constrained full mesh's static displacement of P (KKT) to 1e-8."""
    link = rod(kind)
    x, conn, fixed = full_layout(link, 2)
    problems = []
    P = full_node(link, "tip", 2, problems, "pin", "parent")
    assert not problems and P == len(x) - 1
    np.testing.assert_allclose(x[P], (L, 0.0), atol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        red = reduce_link(link, base_family(link, 2), x, conn, fixed, [P], link.reduction)
    Kr = np.asarray(red.K)[0]
    for force in ((0.0, 10.0), (1e3, 0.0)):
        f = np.zeros(len(Kr))
        f[:2] = force
        u = np.linalg.solve(Kr, f)[:2]
        ref = kkt_tip_response(kind, np.asarray(force))
        np.testing.assert_allclose(u, ref, rtol=1e-8, atol=1e-9 * np.abs(ref).max())
    # the tip nodes under the rigid connection: u_i = u_P + θ J(x_i − x_P)
    phi = np.asarray(red.Phi)[0]
    tip = [1 + int(k) for k in MESH.node_sets["tip"]]
    uy = phi.reshape(len(x), 2, -1)[tip, 1, 1]                # unit u_P,y mode
    if kind == "rigid":
        np.testing.assert_allclose(uy, 1.0, atol=1e-12)
    else:
        np.testing.assert_allclose(uy.mean(), 1.0, atol=1e-12)
        assert np.ptp(uy) > 1e-6                              # the edge deforms


@pytest.mark.slow
def test_connected_tip_edge_runs_in_the_slider_crank_like_the_pinned_node():
    """The slider pinned to the rod's tip edge (3 nodes) through an averaging connection
    follows the rod pinned at the edge's middle node within 0.1 % of the peak midpoint
    deflection (Green–Lagrange strain); through a rigid connection within 1 % (a rigid end
    section against a pinned node), with the linear strain model (measured 0.4 %) and with the
    Green–Lagrange strain, the set's rotation exact (`flexlink.elements.reduced_rim`; measured
    0.18 %; the linearized rotation made the rod 30-50 % too stiff)."""
    from flexlink.results.reduced_outputs import recovered_displacements
    a, i = np.pi * 0.006**2 / 4, np.pi * 0.006**4 / 64
    h = np.sqrt(12 * i / a)
    mesh = rectangle_mesh(L, h, 12, 1, "quad8")
    mid = 1 + int(np.argmin(np.hypot(mesh.points[:, 0] - L / 2, mesh.points[:, 1])))
    tip = 1 + int(np.argmin(np.hypot(mesh.points[:, 0] - L, mesh.points[:, 1])))

    def case(kind):
        m = fl.Mechanism("sc", gravity=(0.0, 0.0))
        for it in slider_crank(reference="tangent").items:
            if it.name == "rod":
                it = fl.MeshedLink(name="rod", mesh=mesh, thickness=a / h, E=2e11, nu=0.3,
                                   density=7870.0, reduction=Reduction(modes=2),
                                   connections={"tip": kind} if kind else {})
            if it.name == "slider_pin":
                it = it.model_copy(update={"parent_at": "tip" if kind else (L, 0.0)})
            m.add(it)
        return m

    def deflection(kind, formulation):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = case(kind).compile(formulation=formulation)
            sol = fl.simulate(model, 0.03, 1e-5, save_every=20)
        U = recovered_displacements(model, sol.q, "rod")
        b, c = np.array([L, 0.0]) + U[:, tip], np.array([L / 2, 0.0]) + U[:, mid]
        return (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0]) / np.linalg.norm(b, axis=1) / L

    for kinds, formulation, tol in (((None, "averaging"), "coupled", 1e-3),
                                    ((None, "rigid"), "linear", 1e-2),
                                    ((None, "rigid"), "coupled", 1e-2)):
        w0, w1 = (deflection(k, formulation) for k in kinds)
        assert np.all(np.isfinite(w1)) and np.abs(w0).max() > 5e-3
        err = np.abs(w1 - w0).max() / np.abs(w0).max()
        assert err < tol, (kinds, formulation)


def test_bad_connections_are_refused():
    """A set the mesh lacks, one node, overlapping the root, a full (unreduced) link and a
    joint at a set of several nodes without a connection: errors naming the fix."""
    def problems_of(link, at="tip"):
        m = fl.Mechanism("m", gravity=(0.0, 0.0))
        m.add(link)
        m.add(fl.RevoluteJoint(name="pin", parent="ground", child="rod"))
        m.add(fl.RigidBody(name="b", mass=1.0))
        m.add(fl.RevoluteJoint(name="tip_pin", parent="rod", child="b", parent_at=at))
        with pytest.raises(ModelError) as err:
            m.compile()
        return str(err.value)

    base = dict(name="rod", mesh=MESH, thickness=T, E=E, nu=NU, density=RHO,
                reduction=Reduction(modes=2, derivatives=0))
    assert "no node set 'hole'" in problems_of(fl.MeshedLink(**base, connections={"hole":
                                                                               "rigid"}),
                                               at=(L, 0.0))
    assert "shares nodes with the root" in problems_of(fl.MeshedLink(
        **base, connections={"root": "rigid"}), at=(L, 0.0))
    full = dict(base, reduction=None)
    assert "reduced meshed links" in problems_of(fl.MeshedLink(
        **full, connections={"tip": "averaging"}))
    text = problems_of(fl.MeshedLink(**base))
    assert "connections" in text and "5 nodes" in text
    with pytest.raises(Exception, match="rigid|averaging"):
        fl.MeshedLink(**base, connections={"tip": "glued"})


@pytest.mark.parametrize("kind", ["rigid", "averaging"])
def test_guidance_and_a_posteriori_check_see_the_connection(kind):
    """suggest_reduction and check_reduction work on the connected link as the reduction sees
    it: the reduced link's lowest frequencies (the link held at its root only) are upper bounds
    within 1 % of the constrained full mesh's."""
    from flexlink.analyses.reduction_guide import check_reduction, suggest_reduction
    m = fl.Mechanism("m", gravity=(0.0, 0.0))
    m.add(rod(kind, Reduction(modes=4, derivatives=0)))
    m.add(fl.RevoluteJoint(name="pin", parent="ground", child="rod"))
    m.add(fl.RigidBody(name="b", mass=1.0))
    m.add(fl.RevoluteJoint(name="tip_pin", parent="rod", child="b", parent_at="tip"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        adv = suggest_reduction(m, "rod", 50.0)
        chk = check_reduction(m, "rod", n_check=2)
    assert adv.modes >= 2 and np.all(np.diff(adv.frequencies_hz) > 0)
    assert np.all(chk["rel_error"] > -1e-9) and np.all(chk["rel_error"] < 0.01), chk
