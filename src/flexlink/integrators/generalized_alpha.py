"""Generalized-α time integration (Chung & Hulbert 1993, in the form of Arnold & Brüls 2007)
of Kane's equations with index-3 loop constraints (scaled by 1/β'), Newton on the exact
element-level tangent, modified Newton (iteration matrix reused across iterations and steps
while it converges fast), bounded sub-step retries, one jitted `lax.scan` over the steps.

    (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) q̈_{n+1} + α_f q̈_n
    q_{n+1} = q_n + h q̇_n + h² (½ − β) a_n + h² β a_{n+1}
    q̇_{n+1} = q̇_n + h (1 − γ) a_n + h γ a_{n+1}
    r(q_{n+1}, q̇_{n+1}, q̈_{n+1}, t_{n+1}) + Γᵀ λ = 0,   g(q_{n+1}) = 0
"""
from __future__ import annotations

from typing import Any, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl
import numpy as np

from ..kane.constraints import constraint_jacobian, constraints
from ..kane.residual import residual, tangent
from ..linalg import structured
from ..model.model import Model

# failure codes
OK, NOT_CONVERGED, NON_FINITE = 0, 1, 2

SOLVERS = ("auto", "dense", "banded")
# "auto" picks the banded solver above this many elements on one link (measured on the spin-up
# beam, benchmarks/scaling.py: the two cost the same near 16 elements, banded wins above)
BANDED_MIN_ELEMENTS = 16


class GeneralizedAlpha(eqx.Module):
    """Settings of the generalized-α integrator.

    rho_inf: spectral radius at infinite frequency (0 ≤ ρ∞ ≤ 1; 1 = no numerical damping).
    atol [m or rad], rtol [-]: Newton stops when every |Δq_i| ≤ atol + rtol |q_i|.
    max_iter: Newton iterations per attempt; modified: reuse the iteration matrix
    (refreshed when the contraction is slower than `contraction`); max_halvings: sub-step
    retries (h/2, h/4, ...) before the run stops with an error.
    solver: linear solver of the Newton systems: "dense" (LU of the full matrix), "banded"
    (block-tridiagonal LU along the links + Schur complement of the joint coordinates and
    multipliers, `flexlink.linalg.structured`; cost linear in the number of elements) or
    "auto" (banded when a link has more than BANDED_MIN_ELEMENTS elements). Models without
    elastic coordinates always use the dense solver.
    """

    rho_inf: float = eqx.field(static=True, default=0.9)
    atol: float = eqx.field(static=True, default=1e-10)
    rtol: float = eqx.field(static=True, default=1e-8)
    max_iter: int = eqx.field(static=True, default=25)
    modified: bool = eqx.field(static=True, default=True)
    contraction: float = eqx.field(static=True, default=0.3)
    max_halvings: int = eqx.field(static=True, default=3)
    solver: str = eqx.field(static=True, default="auto")

    def __check_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {self.solver!r}")

    def coefficients(self):
        """(α_m, α_f, β, γ) from ρ∞."""
        r = self.rho_inf
        am = (2 * r - 1) / (r + 1)
        af = r / (r + 1)
        g = 0.5 + af - am
        return am, af, 0.25 * (g + 0.5) ** 2, g


class State(NamedTuple):
    """Integrator state: full coordinates q, q̇, q̈ (n_full,), pseudo-acceleration a (n_free,),
    multipliers λ (n_c,)."""

    t: jax.Array
    q: jax.Array
    qd: jax.Array
    qdd: jax.Array
    a: jax.Array
    lam: jax.Array


class DenseFactor(NamedTuple):
    """LU factorization (lu, piv) of the dense iteration matrix."""

    lu: jax.Array
    piv: jax.Array


class Matrix(NamedTuple):
    """Factorized iteration matrix kept in the scan carry: `fac` (a `DenseFactor` or a
    `structured.StructuredFactor`) and the step h it belongs to (0: invalid)."""

    fac: Any
    h: jax.Array


def solver_layout(model: Model, integ: "GeneralizedAlpha | None" = None):
    """The `structured.Layout` the banded solver uses for `model` with `integ`'s settings, or
    None for the dense solver."""
    choice = "auto" if integ is None else integ.solver
    if choice == "dense":
        return None
    lay = structured.layout(model)
    if lay is None or choice == "banded":
        return lay
    longest = max((lk.n_elem for lk in model.top.links), default=0)
    return lay if longest > BANDED_MIN_ELEMENTS else None


def empty_matrix(model: Model, integ: "GeneralizedAlpha | None" = None) -> Matrix:
    """An invalid (h = 0) `Matrix` of the right shapes, the initial scan carry."""
    lay = solver_layout(model, integ)
    if lay is not None:
        return Matrix(structured.empty_factor(lay), jnp.asarray(0.0))
    nx = len(model.top.free) + model.top.n_constraints
    return Matrix(DenseFactor(jnp.zeros((nx, nx)), jnp.zeros(nx, dtype=jnp.int32)),
                  jnp.asarray(0.0))


def factor_matrix(model: Model, lay, q, qd, qdd, lam, t, cK, cC, cM):
    """Factorized iteration matrix of `system` at the state (dense when lay is None, else
    structured without forming the dense matrix)."""
    if lay is None:
        s = system(model, q, qd, qdd, lam, t, cK, cC, cM, True)[1]
        return DenseFactor(*jsl.lu_factor(s))
    return structured.factor(structured.structured_matrix(model, lay, q, qd, qdd, lam, t,
                                                          cK, cC, cM))


def solve_matrix(lay, fac, b):
    """x with A x = b for a factor from `factor_matrix` (b, x in the order [q̈_free, λ])."""
    if lay is None:
        return jsl.lu_solve((fac.lu, fac.piv), b)
    return structured.solve(lay, fac, b)


def prescribed_motion(model: Model, t):
    """(θ, θ̇, θ̈) of the prescribed coordinates at t, each (n_prescribed,)."""
    if not model.top.prescribed:
        z = jnp.zeros(0)
        return z, z, z
    vals = [d(t) for d in model.p.drives]
    return tuple(jnp.stack([v[k] for v in vals]) for k in range(3))


def with_prescribed(model: Model, t, q, qd, qdd):
    """Insert the prescribed values at t into full vectors."""
    pres = np.asarray(model.top.prescribed, dtype=np.int32)
    if pres.size == 0:
        return q, qd, qdd
    th, thd, thdd = prescribed_motion(model, t)
    return q.at[pres].set(th), qd.at[pres].set(thd), qdd.at[pres].set(thdd)


def system(model: Model, q, qd, qdd, lam, t, cK, cC, cM, with_matrix: bool):
    """Residual (n_free + n_c,) and, if asked, the iteration matrix of the Newton system."""
    free = np.asarray(model.top.free, dtype=np.int32)
    r = residual(model, q, qd, qdd, t)
    nc = model.top.n_constraints
    if nc:
        def glam(x):   # Γ(x)ᵀ λ by one reverse pass
            return jax.vjp(lambda y: constraints(model, y), x)[1](lam)[0]

        r = r + glam(q)
        res = jnp.concatenate([r[free], constraints(model, q) / cK])
    else:
        res = r[free]
    if not with_matrix:
        return res, None
    s = tangent(model, q, qd, qdd, t, cK, cC, cM)[free]
    if nc:
        gam = constraint_jacobian(model, q)
        s = s + cK * jax.jacfwd(glam)(q)[free][:, free]
        gf = gam[:, free]
        s = jnp.block([[s, gf.T], [gf, jnp.zeros((nc, nc))]])
    return res, s


def _step(model: Model, integ: GeneralizedAlpha, st: State, h, mat: Matrix,
          axis_name: str | None = None):
    """One generalized-α step of size h. Returns (new state, matrix, code, iterations, res).

    axis_name: the vmap axis of a batch of variants (sweeps): the iteration matrix is then
    refreshed in one branch for the variants that ask for it (a per-variant select of the
    refresh would evaluate the tangent at every iteration)."""
    free = np.asarray(model.top.free, dtype=np.int32)
    nf, nc = free.size, model.top.n_constraints
    eq = step_equations(model, integ, st, h)
    q_pred, cK, evaluate, x0 = eq.q_pred, eq.cK, eq.evaluate, eq.x0
    reuse = (mat.h == h) if integ.modified else jnp.asarray(False)
    lay = solver_layout(model, integ)

    def factor(x):
        q1, qd1, qdd1 = eq.full(x)
        return Matrix(factor_matrix(model, lay, q1, qd1, qdd1, x[nf:], eq.t1, cK, eq.cC, 1.0), h)

    def body(c):
        x, m, it, _, dnorm_prev, refresh, _ = c
        res = evaluate(x, False)[0]
        if axis_name is None:
            m = jax.lax.cond(refresh, factor, lambda _: m, x)
        else:
            wanted = jax.lax.psum(refresh.astype(jnp.int32), axis_name) > 0
            m = jax.lax.cond(wanted, lambda y: jax.tree_util.tree_map(
                lambda a, b: jnp.where(refresh, a, b), factor(y), m), lambda _: m, x)
        dx = -solve_matrix(lay, m.fac, res)
        x = x + dx
        q_new = q_pred + cK * x[:nf]
        err = jnp.max(jnp.abs(cK * dx[:nf]) / (integ.atol + integ.rtol * jnp.abs(q_new)),
                      initial=0.0)
        if nc:
            err = jnp.maximum(err, jnp.max(jnp.abs(cK * res[nf:])) / integ.atol)
        dnorm = jnp.linalg.norm(dx)
        slow = dnorm > integ.contraction * dnorm_prev
        finite = jnp.all(jnp.isfinite(x))
        conv = (err <= 1.0) & finite
        refresh_next = (slow & ~conv) if integ.modified else jnp.asarray(True)
        return x, m, it + 1, conv | ~finite, dnorm, refresh_next, jnp.linalg.norm(res)

    def cond(c):
        return (~c[3]) & (c[2] < integ.max_iter)

    init = (x0, mat, jnp.asarray(0), jnp.asarray(False), jnp.asarray(jnp.inf), ~reuse,
            jnp.asarray(jnp.inf))
    x, mat, it, done, _, _, rnorm = jax.lax.while_loop(cond, body, init)
    finite = jnp.all(jnp.isfinite(x))
    code = jnp.where(~finite, NON_FINITE, jnp.where(done, OK, NOT_CONVERGED))
    return eq.finish(x), mat, code, it, rnorm


class StepEquations(NamedTuple):
    """The Newton system of one step in the unknowns x = [q̈_free, λ]: evaluate(x, need) →
    (residual, dense iteration matrix or None); finish(x) → the new State; full(x) → the full
    (q, q̇, q̈) at the end of the step; x0: the start guess;
    q_pred: predicted free coordinates (q = q_pred + cK q̈)."""

    evaluate: object
    finish: object
    full: object
    x0: jax.Array
    q_pred: jax.Array
    cK: jax.Array
    cC: jax.Array
    t1: jax.Array


def step_equations(model: Model, integ: GeneralizedAlpha, st: State, h) -> StepEquations:
    """Generalized-α update formulas of a step of size h from state `st` (module doc)."""
    am, af, beta, gamma = integ.coefficients()
    free = np.asarray(model.top.free, dtype=np.int32)
    nf = free.size
    t1 = st.t + h
    qf, qdf, qddf = st.q[free], st.qd[free], st.qdd[free]
    base_a = (af * qddf - am * st.a) / (1 - am)
    q_pred = qf + h * qdf + h**2 * (0.5 - beta) * st.a + h**2 * beta * base_a
    qd_pred = qdf + h * (1 - gamma) * st.a + h * gamma * base_a
    cK = h**2 * beta * (1 - af) / (1 - am)
    cC = h * gamma * (1 - af) / (1 - am)

    def full(x):
        qdd1 = x[:nf]
        q1 = st.q.at[free].set(q_pred + cK * qdd1)
        qd1 = st.qd.at[free].set(qd_pred + cC * qdd1)
        qdd_full = st.qdd.at[free].set(qdd1)
        return with_prescribed(model, t1, q1, qd1, qdd_full)

    def evaluate(x, need):
        q1, qd1, qdd1 = full(x)
        return system(model, q1, qd1, qdd1, x[nf:], t1, cK, cC, 1.0, need)

    def finish(x):
        q1, qd1, qdd1 = full(x)
        return State(t1, q1, qd1, qdd1, base_a + (1 - af) / (1 - am) * x[:nf], x[nf:])

    return StepEquations(evaluate, finish, full, jnp.concatenate([qddf, st.lam]), q_pred, cK,
                         cC, t1)


def step_with_retry(model: Model, integ: GeneralizedAlpha, st: State, h, mat: Matrix,
                    axis_name: str | None = None):
    """A step of h; if Newton fails, it is retried as 2, 4, ... 2^max_halvings sub-steps
    (bounded, so the loop stays differentiable in forward mode). One traced copy of the step."""

    def level(c):
        k, _, m, _, its, _ = c
        n = 2 ** k
        hs = h / n
        # a fresh iteration matrix for sub-steps (a different h invalidates it anyway)
        m = jax.lax.cond(k == 0, lambda: m, lambda: m._replace(h=jnp.zeros_like(m.h)))

        def sub(i, cc):
            s, mm, cd, it_sum, r = cc
            s2, m2, cd2, it2, r2 = _step(model, integ, s, hs, mm, axis_name)
            bad = (cd != OK) | (cd2 != OK)
            s2 = jax.tree_util.tree_map(lambda a, b: jnp.where(bad, a, b), s, s2)
            return (s2, m2, jnp.maximum(cd, cd2), it_sum + it2, r2)

        s, m, cd, it_k, r = jax.lax.fori_loop(0, n, sub, (st, m, jnp.asarray(OK), 0, 0.0))
        return k + 1, s, m, cd, its + it_k, r

    def lcond(c):
        return (c[0] == 0) | ((c[3] != OK) & (c[0] <= integ.max_halvings))

    init = (jnp.asarray(0), st, mat, jnp.asarray(NOT_CONVERGED), jnp.asarray(0),
            jnp.asarray(0.0))
    k, s, m, cd, its, r = jax.lax.while_loop(lcond, level, init)
    m = m._replace(h=jnp.where(k == 1, m.h, 0.0))
    return s, m, cd, its, r


def initial_state(model: Model, t0, q0, qd0, integ: GeneralizedAlpha | None = None):
    """Consistent initial accelerations q̈0 and multipliers λ0 for given (q0, q̇0) (full
    vectors); the linear system is solved with the solver `integ` selects. Returns a `State`."""
    from ..kane.constraints import constraint_acceleration

    free = np.asarray(model.top.free, dtype=np.int32)
    nf, nc = free.size, model.top.n_constraints
    q0, qd0, qdd0 = with_prescribed(model, t0, q0, qd0, jnp.zeros_like(q0))
    r0 = residual(model, q0, qd0, qdd0, t0)
    lay = solver_layout(model, integ)
    if lay is not None:
        c0 = constraint_acceleration(model, q0, qd0, qdd0) if nc else jnp.zeros(0)
        fac = factor_matrix(model, lay, q0, qd0, qdd0, jnp.zeros(nc), t0, 0.0, 0.0, 1.0)
        x = solve_matrix(lay, fac, -jnp.concatenate([r0[free], c0]))
        qdd0 = qdd0.at[free].set(x[:nf])
        return State(jnp.asarray(t0, dtype=float), q0, qd0, qdd0, x[:nf], x[nf:])
    m = tangent(model, q0, qd0, qdd0, t0, 0.0, 0.0, 1.0)[free]
    if nc:
        gam = constraint_jacobian(model, q0)[:, free]
        c0 = constraint_acceleration(model, q0, qd0, qdd0)
        a = jnp.block([[m, gam.T], [gam, jnp.zeros((nc, nc))]])
        x = jnp.linalg.solve(a, -jnp.concatenate([r0[free], c0]))
    else:
        x = jnp.linalg.solve(m, -r0[free])
    qdd0 = qdd0.at[free].set(x[:nf])
    return State(jnp.asarray(t0, dtype=float), q0, qd0, qdd0, x[:nf], x[nf:])
