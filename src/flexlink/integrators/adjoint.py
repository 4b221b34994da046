"""How a run is differentiated: the `adjoint=` strategies of the stepping core.

Every strategy advances a step with the same `step_with_retry` (the same Newton, matrix reuse
and sub-step retries); they differ only in what carries derivatives:

* `NoAdjoint` (default): the values. Forward mode (`jax.jvp`) differentiates through the
  Newton iterations themselves ("unrolled"); reverse mode is not possible (while loops).
* `ImplicitAdjoint`: Newton runs on values without derivatives; each converged (sub-)step
  x* of F(x; x_n, p) = 0 then gets the derivative of the implicit function,
  dx = −S⁻¹ (∂F/∂p dp + ∂F/∂x_n dx_n) with S = ∂F/∂x at x* (the discrete adjoint, exact for
  the discrete solution to the Newton tolerance), through the sub-steps of the retry level
  that completed. Forward and reverse mode. S⁻¹ is applied by ``linear_solver``:
  'krylov' — matrix-free (products with S by `jax.linearize` of F), preconditioned with the
  factorization of the step's Newton matrix: Richardson iterations (one product and one
  back-substitution each; the matrix contracted the step's Newton iterations, and contracts
  these alike), GMRES from the last iterate where they stall; 'direct' — the exact S factored
  at x*.
  Reverse mode recomputes each step's linearization in the backward pass (`jax.checkpoint`),
  keeping only x*, the retry level and the Newton matrix per step.
"""
from __future__ import annotations

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
from jax.ad_checkpoint import checkpoint_name
from jax.scipy.sparse.linalg import gmres

from .codes import OK
from .linear_solvers import Matrix, solve_matrix, solve_transposed
from .step import step_with_retry

LINEAR_SOLVERS = ("krylov", "direct")
RICHARDSON_MAX = 12   # preconditioned Richardson iterations before GMRES takes over


class NoAdjoint(eqx.Module):
    """Values only (forward mode differentiates through the Newton iterations)."""

    def advance(self, model, integ, st, h, mat: Matrix, axis_name=None):
        """(state, matrix, code, iterations, residual norm, retry level) after one step with
        retries (`step_with_retry`)."""
        s, m, cd, its, r, level, _ = step_with_retry(model, integ, st, h, mat, axis_name)
        return s, m, cd, its, r, level


class ImplicitAdjoint(eqx.Module):
    """Implicit differentiation of every step (module doc). linear_solver: 'krylov' |
    'direct'; tol: GMRES tolerance; check: a Krylov solve whose preconditioned residual stays
    above check·|y| returns NaN (the gradient is then reported non-finite, never wrong)."""

    linear_solver: str = eqx.field(static=True, default="krylov")
    tol: float = eqx.field(static=True, default=1e-10)
    check: float = eqx.field(static=True, default=1e-6)

    def __check_init__(self):
        if self.linear_solver not in LINEAR_SOLVERS:
            raise ValueError(f"linear_solver must be one of {LINEAR_SOLVERS}, got "
                             f"{self.linear_solver!r}")

    def advance(self, model, integ, st, h, mat: Matrix, axis_name=None):
        """(state, matrix, code, iterations, residual norm, retry level) after one step with
        retries; the state carries the derivatives of the implicit functions of its
        sub-steps."""

        def run(model, st, mat):
            sg = jax.lax.stop_gradient
            s_v, m, cd, its, r, level, xs = step_with_retry(sg(model), integ, sg(st), h,
                                                            sg(mat), axis_name, record=True)
            xs = checkpoint_name(xs, "flexlink_x_star")
            level = checkpoint_name(level, "flexlink_level")
            cd = checkpoint_name(cd, "flexlink_code")
            m = jax.tree_util.tree_map(lambda a: checkpoint_name(a, "flexlink_matrix"), m)
            s = _chain(self, model, integ, st, h, level, xs, m, cd)
            return _with_value(s_v, s), m, cd, its, r, level

        policy = jax.checkpoint_policies.save_only_these_names(
            "flexlink_x_star", "flexlink_level", "flexlink_code", "flexlink_matrix")
        return jax.checkpoint(run, policy=policy)(model, st, mat)


def _chain(adj: ImplicitAdjoint, model, integ, st, h, level, xs, mat, code):
    """The sub-steps of the completed retry level as differentiable functions of (model, st):
    each is `finish` of the implicit solution at its recorded x*."""
    n = 2 ** level
    hs = h / n

    # rematerialized: a branch not taken (most sub-steps are) then holds only its inputs as
    # residuals, not the zeros of a whole linearization
    @jax.checkpoint
    def one(model, s, x_star):
        x = _implicit_solution(integ, adj, model, s, hs, x_star, mat)
        return integ.step_equations(model, s, hs).finish(x)

    def sub(i, s):   # one traced copy of the sub-step (compile time), skipped past level's n
        return jax.lax.cond(i < n, lambda s: one(model, s, xs[i]), lambda s: s, s)

    def retried(s):  # the sub-steps after the first, only when the step was retried
        return jax.lax.fori_loop(1, xs.shape[0], sub, s)

    # the first (sub-)step, then the others under one conditional: a step that was not retried
    # (nearly all) costs one sub-step and one branch in both passes, not 2^max_halvings
    ok = code == OK
    s = jax.lax.cond(ok, lambda s: one(model, s, xs[0]), lambda s: s, st)
    return jax.lax.cond(ok & (n > 1), retried, lambda s: s, s)


@functools.partial(jax.custom_jvp, nondiff_argnums=(0, 1))
def _implicit_solution(integ, adj, model, st, h, x_star, mat):
    """The converged step unknowns x* (values), with the derivative of the implicit function
    F(x; x_n, p) = 0 at x* (module doc)."""
    return x_star


@_implicit_solution.defjvp
def _implicit_solution_jvp(integ, adj, primals, tangents):
    model, st, h, x_star, mat = primals
    d_model, d_st, d_h, _, _ = tangents
    sg = jax.lax.stop_gradient
    x_star, mat = sg(x_star), sg(mat)

    def residual_at_x_star(m, s, hh):
        return integ.step_equations(m, s, hh).residual(x_star)

    _, db = jax.jvp(residual_at_x_star, (model, st, h), (d_model, d_st, d_h))
    eq = integ.step_equations(sg(model), sg(st), sg(h))
    lay = integ.layout(model)
    return x_star, -_solve(adj, eq, lay, x_star, mat, db)


def _solve(adj: ImplicitAdjoint, eq, lay, x_star, mat: Matrix, b):
    """y = S⁻¹ b with S = ∂F/∂x at x* exactly, as a `lax.custom_linear_solve` (linear in b,
    transposable for reverse mode)."""
    _, matvec = jax.linearize(eq.residual, x_star)
    if adj.linear_solver == "direct":
        fac = eq.factor(x_star, lay)
        return jax.lax.custom_linear_solve(
            matvec, b, lambda mv, r: solve_matrix(lay, fac, r),
            lambda mv, r: solve_transposed(lay, fac, r))
    n = x_star.size

    def krylov(trans):
        def solve(mv, rhs):
            def pre(r):
                return (solve_transposed if trans else solve_matrix)(lay, mat.fac, r)

            # preconditioned Richardson, y ← y + P⁻¹(b − S y): P is the Newton matrix the step
            # converged with, whose iterations contracted by θ ≤ `contraction`, the rate here
            # too, at one product and one back-substitution per iteration. It stops at the
            # first y whose preconditioned residual |P⁻¹(b − S y)| is ≤ tol |y| (measured, so
            # that y needs no check); else GMRES goes on from the last iterate, and its result
            # is checked
            def r_cond(c):
                return (c[2] > adj.tol) & (c[3] < RICHARDSON_MAX)

            def r_body(c):
                y, _, _, k = c
                d = pre(rhs - mv(y))
                return y + d, y, jnp.linalg.norm(d) / (jnp.linalg.norm(y) + 1e-300), k + 1

            y0 = pre(rhs)
            y, y_tested, e, _ = jax.lax.while_loop(r_cond, r_body,
                                                   (y0, y0, jnp.asarray(jnp.inf), 0))

            def by_gmres(y):
                y, _ = gmres(mv, rhs, x0=y, M=pre, tol=adj.tol, atol=0.0,
                             restart=min(n, 30), maxiter=max(2, -(-n // 30) + 1),
                             solve_method="incremental")
                err = jnp.linalg.norm(pre(rhs - mv(y)))
                return jnp.where(err <= adj.check * jnp.linalg.norm(y) + 1e-300, y, jnp.nan)

            return jax.lax.cond(e <= adj.tol, lambda _: y_tested, by_gmres, y)
        return solve

    return jax.lax.custom_linear_solve(matvec, b, krylov(False), krylov(True))


@jax.custom_jvp
def _with_value(value, carrier):
    """`value`, with the derivative of `carrier` (a pytree of the same structure): the values of
    a differentiable run are exactly those of the values-only Newton."""
    return value


@_with_value.defjvp
def _with_value_jvp(primals, tangents):
    return primals[0], tangents[1]
