"""Rigid pendulum and double pendulum: mass matrix and forcing equal SymPy's KanesMethod."""
import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me
import jax.numpy as jnp

from flexlink.kane.residual import mass_matrix, residual
from flexlink.library import double_pendulum, pendulum


def _sympy_double_pendulum(l1, l2, m1, m2, j1, j2, g):
    q1, q2 = me.dynamicsymbols("q1 q2")
    u1, u2 = me.dynamicsymbols("u1 u2")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q1, N.z))
    B = A.orientnew("B", "Axis", (q2, A.z))
    A.set_ang_vel(N, u1 * N.z)
    B.set_ang_vel(A, u2 * A.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    Ac = O.locatenew("Ac", l1 / 2 * A.x)
    P = O.locatenew("P", l1 * A.x)
    Bc = P.locatenew("Bc", l2 / 2 * B.x)
    for pt, base in ((Ac, O), (P, O)):
        pt.v2pt_theory(base, N, A)
    Bc.v2pt_theory(P, N, B)
    IA = me.inertia(A, 0, 0, j1)
    IB = me.inertia(B, 0, 0, j2)
    bA = me.RigidBody("bA", Ac, A, m1, (IA, Ac))
    bB = me.RigidBody("bB", Bc, B, m2, (IB, Bc))
    loads = [(Ac, -m1 * g * N.y), (Bc, -m2 * g * N.y)]
    km = me.KanesMethod(N, q_ind=[q1, q2], u_ind=[u1, u2], kd_eqs=[q1.diff() - u1, q2.diff() - u2])
    km.kanes_equations([bA, bB], loads)
    mm = sm.lambdify((q1, q2, u1, u2), km.mass_matrix)
    ff = sm.lambdify((q1, q2, u1, u2), km.forcing)
    return mm, ff


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_double_pendulum_matches_sympy_kane(seed):
    prm = dict(l1=1.1, l2=0.7, m1=1.3, m2=0.6, j1=0.07, j2=0.02, gravity=9.81)
    model = double_pendulum(**prm).compile(formulation="rigid")
    mm, ff = _sympy_double_pendulum(prm["l1"], prm["l2"], prm["m1"], prm["m2"], prm["j1"],
                                    prm["j2"], prm["gravity"])
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, 2)
    u = rng.normal(size=2) * 3
    m_ref = np.asarray(mm(*q, *u), dtype=float)
    f_ref = np.asarray(ff(*q, *u), dtype=float).ravel()
    m = np.asarray(mass_matrix(model, jnp.asarray(q), jnp.asarray(u)))
    # Kane: M q̈ = forcing  ⇔  r(q, q̇, 0) = −forcing
    f = -np.asarray(residual(model, jnp.asarray(q), jnp.asarray(u), jnp.zeros(2), 0.0))
    np.testing.assert_allclose(m, m_ref, rtol=1e-10, atol=1e-12 * np.abs(m_ref).max())
    np.testing.assert_allclose(f, f_ref, rtol=1e-10, atol=1e-10 * np.abs(f_ref).max())


def test_pendulum_matches_sympy_kane():
    L, mass, inertia, g = 0.9, 2.0, 0.1, 9.81
    model = pendulum(length=L, mass=mass, inertia=inertia, gravity=g).compile(formulation="rigid")
    q, u = me.dynamicsymbols("q u")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q, N.z))
    A.set_ang_vel(N, u * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    C = O.locatenew("C", L * A.x)
    C.v2pt_theory(O, N, A)
    body = me.RigidBody("b", C, A, mass, (me.inertia(A, 0, 0, inertia), C))
    km = me.KanesMethod(N, q_ind=[q], u_ind=[u], kd_eqs=[q.diff() - u])
    km.kanes_equations([body], [(C, -mass * g * N.y)])
    mm = sm.lambdify((q, u), km.mass_matrix)
    ff = sm.lambdify((q, u), km.forcing)
    for qq, uu in ((0.3, -1.2), (2.5, 4.0), (-1.0, 0.0)):
        m = np.asarray(mass_matrix(model, jnp.asarray([qq]), jnp.asarray([uu])))
        f = -np.asarray(residual(model, jnp.asarray([qq]), jnp.asarray([uu]), jnp.zeros(1), 0.0))
        np.testing.assert_allclose(m, np.asarray(mm(qq, uu), float), rtol=1e-12)
        np.testing.assert_allclose(f, np.asarray(ff(qq, uu), float).ravel(), rtol=1e-10)
