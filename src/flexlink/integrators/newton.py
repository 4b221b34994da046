"""The one Newton iteration of flexlink: time steps, static equilibrium, assembly of loops.

    x_{k+1} = x_k − A⁻¹ F(x_k),     A = the iteration matrix (∂F/∂x, or an older one)

`newton` is jittable, vmappable and forward-differentiable; it is the only place where a
nonlinear system is iterated and where convergence is judged. Its parts are strategies:

* ``factor(x)`` → a factorization of the iteration matrix at x (any pytree), ``solve(fac, b)``
  → A⁻¹ b: dense LU, the banded solver of long links, least squares for under-determined
  assembly (`lstsq_factor`/`lstsq_solve`);
* full Newton (a fresh matrix every iteration) or modified Newton (``modified=True``: the
  matrix passed in is kept, across iterations and across calls, and refreshed only when an
  iteration contracts by less than ``contraction``);
* an optional backtracking line search on ‖F‖ (``line_search=True``), for static problems far
  from the solution.

**Convergence test** (`Tolerance`, `increment_measure`, Hairer & Wanner, *Solving ODEs II*,
Sect. IV.8): the unknowns are read as physical values y = offset + weight · x (positions,
velocities, multipliers: one `Group` each), and the scaled increment of iteration k is

    e_k = max_i |weight_i Δx_i| / (atol_i + rtol |y_i|).

With the contraction rate θ_k = e_k / e_{k−1}, the error left in the new iterate is bounded by
θ_k/(1 − θ_k) e_k (a geometric series), and the iteration stops when that bound is ≤ 1: so
modified Newton, whose rate may be slow, is never accepted on a small but unconverged
increment. At the first iteration (no θ yet) the rate of the previous solve is used, as
η = max(η_prev, 1) (`NewtonResult.rate` carried by the caller; 1 without one): unlike the
η_prev^0.8 of Hairer & Wanner, never below 1, because a fixed-step run has no error estimate
to catch a first increment waved through on a rate measured at round-off level. Constraint
rows from ``first_residual_row`` on (in their own units after ``residual_weight``) must also be
below atol. The time step tests positions q = q_pred + c_K q̈, velocities q̇ = q̇_pred + c_C q̈
(each relative to its own magnitude) and the multipliers; statics tests q; assembly tests only
the constraint residual.
"""
from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl

from .codes import NON_FINITE, NOT_CONVERGED, OK


class Group(NamedTuple):
    """One group of tested unknowns: x[start:stop] read as y = offset + weight · x, its
    increments tested as |weight Δx| ≤ atol + rtol |y| (weight, offset, atol: scalars or
    (stop − start,) arrays; rtol: None = the `Tolerance`'s)."""

    start: int
    stop: int
    weight: Any
    offset: Any
    atol: Any
    rtol: Any = None


class Tolerance(NamedTuple):
    """How the convergence test reads the unknowns and the residual (module doc).

    atol [units of y], rtol [-]; n_increment (static int): x[:n_increment] are tested by their
    increments; weight, offset: y = offset + weight · x on those entries (scalars or
    (n_increment,)); first_residual_row (static int): residual rows from here on are tested as
    |residual_weight · F_j| ≤ atol; groups: further `Group`s of increments tested with the
    same rtol (e.g. the velocities and multipliers of a time step)."""

    atol: Any
    rtol: Any
    n_increment: int
    weight: Any = 1.0
    offset: Any = 0.0
    first_residual_row: int | None = None
    residual_weight: Any = 1.0
    groups: tuple = ()


def increment_measure(x_new, dx, test: Tolerance):
    """e = the largest scaled increment max |weight Δx| / (atol + rtol |y|) over the tested
    groups (module doc); 0 when nothing is tested."""
    n = test.n_increment
    err = jnp.max(jnp.abs(test.weight * dx[:n])
                  / (test.atol + test.rtol * jnp.abs(test.offset + test.weight * x_new[:n])),
                  initial=0.0)
    for g in test.groups:
        a, b = g.start, g.stop
        rtol = test.rtol if g.rtol is None else g.rtol
        err = jnp.maximum(err, jnp.max(
            jnp.abs(g.weight * dx[a:b])
            / (g.atol + rtol * jnp.abs(g.offset + g.weight * x_new[a:b])), initial=0.0))
    return err


def residual_measure(res, test: Tolerance):
    """max |residual_weight F_j| / atol over the tested residual rows (0 if none)."""
    k = test.first_residual_row
    if k is None or res.shape[0] <= k:
        return jnp.asarray(0.0)
    return jnp.max(jnp.abs(test.residual_weight * res[k:])) / test.atol


def error_measure(x_new, dx, res, test: Tolerance):
    """max(increment measure, residual measure): ≤ 1 means the increment and the tested
    residual rows are within tolerance (without the contraction factor of `newton`)."""
    return jnp.maximum(increment_measure(x_new, dx, test), residual_measure(res, test))


class NewtonResult(NamedTuple):
    """x: the last iterate; matrix: the factorization last used (to reuse in the next call);
    code: `Code` OK, NOT_CONVERGED or NON_FINITE; iterations; residual_norm: ‖F‖ at the last
    iterate evaluated (before its update); rate: the last contraction estimate η = θ/(1 − θ)
    (pass it to the next solve as `rate`)."""

    x: jax.Array
    matrix: Any
    code: jax.Array
    iterations: jax.Array
    residual_norm: jax.Array
    rate: jax.Array = 1.0


def newton(residual: Callable, factor: Callable, solve: Callable, x0, *, test: Tolerance,
           max_iter: int, matrix=None, fresh=True, modified: bool = False,
           contraction: float = 0.3, line_search: bool = False,
           axis_name: str | None = None, rate=1.0) -> NewtonResult:
    """Solve F(x) = 0 by Newton's method from x0.

    Args:
        residual: x (n,) → F(x) (m,).
        factor: x → factorization of the iteration matrix at x; solve: (fac, b) → A⁻¹ b (n,).
        x0: start (n,). test: the convergence test. max_iter: iterations at most.
        matrix: a factorization to start with (modified Newton; its pytree structure must be
            that of factor's output); fresh: refresh it at the first iteration (bool or traced).
            Without `matrix`, the first iteration always factors.
        modified: keep the matrix while iterations contract by at least `contraction`
            (θ_k = e_k/e_{k−1} ≤ contraction); else refresh it every iteration.
        line_search: halve the step (up to 8 times) while it does not decrease ‖F‖.
        axis_name: the vmap axis of a batch: the matrix is then refreshed in one branch for the
            members that ask for it (a per-member select would factor at every iteration).
        rate: η of the previous solve (`NewtonResult.rate`), the contraction assumed at the
            first iteration (module doc).
    Returns:
        `NewtonResult`.
    """
    if matrix is None:
        matrix = jax.eval_shape(factor, x0)
        matrix = jax.tree_util.tree_map(lambda s: jnp.zeros(s.shape, s.dtype), matrix)
        fresh = True
    fresh = jnp.asarray(fresh)
    # first iteration: no rate yet; the previous solve's η, but never below 1: the first
    # increment alone is accepted only when it is within tolerance and the previous solve
    # contracted by θ ≤ ½ (a rate measured near round-off must not wave large increments through)
    eta0 = jnp.maximum(jnp.asarray(rate, dtype=float), 1.0)

    def refreshed(m, x, refresh):
        if axis_name is None:
            return jax.lax.cond(refresh, factor, lambda _: m, x)
        wanted = jax.lax.psum(refresh.astype(jnp.int32), axis_name) > 0
        return jax.lax.cond(wanted, lambda y: jax.tree_util.tree_map(
            lambda a, b: jnp.where(refresh, a, b), factor(y), m), lambda _: m, x)

    def body(c):
        x, m, it, _, e_prev, refresh, _, eta_prev = c
        res = residual(x)
        m = refreshed(m, x, refresh)
        dx = -solve(m, res)
        step = _line_search(residual, x, dx, res) if line_search else dx
        x_new = x + step
        e = increment_measure(x_new, dx, test)
        theta = e / e_prev                     # e_prev = inf at the first iteration
        have = jnp.isfinite(e_prev) & (e_prev > 0)
        eta = jnp.where(have, jnp.where(theta < 1.0, theta / (1.0 - theta), jnp.inf), eta0)
        finite = jnp.all(jnp.isfinite(x_new))
        conv = (((eta * e <= 1.0) | (e == 0.0)) & (residual_measure(res, test) <= 1.0)
                & finite)
        slow = have & (theta > contraction)
        refresh_next = (slow & ~conv) if modified else jnp.asarray(True)
        eta_out = jnp.where(have & (theta < 1.0), eta, eta_prev)
        return (x_new, m, it + 1, conv | ~finite, e, refresh_next, jnp.linalg.norm(res),
                eta_out)

    def cond(c):
        return (~c[3]) & (c[2] < max_iter)

    init = (x0, matrix, jnp.asarray(0), jnp.asarray(False), jnp.asarray(jnp.inf), fresh,
            jnp.asarray(jnp.inf), jnp.asarray(rate, dtype=float))
    x, m, it, done, _, _, rnorm, eta = jax.lax.while_loop(cond, body, init)
    finite = jnp.all(jnp.isfinite(x))
    code = jnp.where(~finite, NON_FINITE, jnp.where(done, OK, NOT_CONVERGED))
    return NewtonResult(x, m, code, it, rnorm, eta)


def _line_search(residual, x, dx, res, halvings: int = 8):
    """α dx with α = 1, ½, ¼, ... the first that decreases ‖F‖ (Armijo with c = 1e-4)."""
    n0 = jnp.linalg.norm(res)

    def cond(c):
        alpha, n_trial, k = c
        return (~(n_trial <= (1.0 - 1e-4 * alpha) * n0)) & (k < halvings)

    def body(c):
        alpha, _, k = c
        a = 0.5 * alpha
        return a, jnp.linalg.norm(residual(x + a * dx)), k + 1

    alpha, _, _ = jax.lax.while_loop(
        cond, body, (jnp.asarray(1.0), jnp.linalg.norm(residual(x + dx)), jnp.asarray(0)))
    return alpha * dx


class DenseFactor(NamedTuple):
    """LU factorization (lu, piv) of a dense square matrix (`jax.scipy.linalg.lu_factor`)."""

    lu: jax.Array
    piv: jax.Array


def lu_factor(a) -> DenseFactor:
    """`DenseFactor` of the square matrix a."""
    return DenseFactor(*jsl.lu_factor(a))


def lu_solve(fac: DenseFactor, b):
    """A⁻¹ b for a `DenseFactor`."""
    return jsl.lu_solve((fac.lu, fac.piv), b)


def lstsq_solve(a, b):
    """The minimum-norm least-squares solution of a x = b (a: any (m, n) matrix, the
    "factorization" of an under- or over-determined Newton step)."""
    return jnp.linalg.lstsq(a, b)[0]
