"""One time step and its sub-step retries: the one Newton on an integrator's step equations.

`step` solves the step equations of size h with `newton` (modified Newton: the factorized
matrix `Matrix` is carried from step to step and reused while it belongs to the same h);
`step_with_retry` retries a failed step as 2, 4, ... 2^max_halvings sub-steps (bounded, one
traced copy of the step). Single runs, vmapped batches and differentiable runs all step
through these two functions (`flexlink.integrators.loop`, `flexlink.integrators.adjoint`).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from ..model.model import Model
from .codes import NOT_CONVERGED, OK
from .linear_solvers import Matrix, solve_matrix
from .newton import newton
from .state import State


def unknowns(model: Model) -> int:
    """Size of the step unknowns x = [q̈_free, λ]."""
    return len(model.top.free) + model.top.n_constraints


def step(model: Model, integ, st: State, h, mat: Matrix, lay, axis_name: str | None = None):
    """One step of size h from `st`. Returns (new state, matrix, code, iterations, residual
    norm, x) with x the converged step unknowns."""
    eq = integ.step_equations(model, st, h)
    reuse = (mat.h == h) if integ.modified else jnp.asarray(False)
    res = newton(eq.residual, lambda x: eq.factor(x, lay), lambda f, b: solve_matrix(lay, f, b),
                 eq.x0, test=eq.test, max_iter=integ.max_iter, matrix=mat.fac, fresh=~reuse,
                 modified=integ.modified, contraction=integ.contraction, axis_name=axis_name,
                 rate=mat.rate)
    return (eq.finish(res.x), Matrix(res.matrix, jnp.asarray(h, dtype=mat.h.dtype),
                                     jnp.asarray(res.rate, dtype=mat.h.dtype)), res.code,
            res.iterations, res.residual_norm, res.x)


def _where(bad, a, b):
    return jax.tree_util.tree_map(lambda x, y: jnp.where(bad, x, y), a, b)


def step_with_retry(model: Model, integ, st: State, h, mat: Matrix,
                    axis_name: str | None = None, record: bool = False):
    """A step of h; if Newton fails, it is retried as 2, 4, ... 2^max_halvings sub-steps.

    Returns (state, matrix, code, iterations, residual norm, level, xs): level k = the attempt
    that completed (2^k sub-steps of h/2^k); xs (2^max_halvings, n_x) the converged unknowns of
    its sub-steps (when `record`; else an empty array). After sub-steps the matrix is marked
    invalid for the next full step (it belongs to h/2^k). A failed step returns `st`.

    One while loop takes one (sub-)step per iteration: a sub-step that fails restarts the
    step from `st` at the next level, so the common step is one iteration of one loop with
    one traced copy of the step."""
    lay = integ.layout(model)
    n_rec = 2 ** integ.max_halvings if record else 0
    xs0 = jnp.zeros((n_rec, unknowns(model)))

    def body(c):
        k, i, s, m, _, its, _, xs = c
        hs = h / 2 ** k
        s2, m2, cd2, it2, r2, x = step(model, integ, s, hs, m, lay, axis_name)
        ok = cd2 == OK
        if record:
            xs = xs.at[i].set(x)
        last = k >= integ.max_halvings
        # failed: the next level from the start (a fresh matrix: it belongs to another h),
        # or, at the last level, stop with the failure
        k_new = jnp.where(ok | last, k, k + 1)
        i_new = jnp.where(ok, i + 1, jnp.where(last, 2 ** k, 0))
        s_new = _where(ok, s2, st)
        m2 = m2._replace(h=jnp.where(ok, m2.h, 0.0))
        return (k_new, i_new, s_new, m2, cd2, its + it2, r2, xs)

    def cond(c):
        k, i = c[0], c[1]
        return i < 2 ** k

    init = (jnp.asarray(0), jnp.asarray(0), st, mat, jnp.asarray(OK), jnp.asarray(0),
            jnp.asarray(0.0), xs0)
    k, _, s, m, cd, its, r, xs = jax.lax.while_loop(cond, body, init)
    m = m._replace(h=jnp.where(k == 0, m.h, 0.0))
    return s, m, cd, its, r, k, xs
