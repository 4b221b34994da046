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
    invalid for the next full step (it belongs to h/2^k). A failed step returns `st`."""
    lay = integ.layout(model)
    n_rec = 2 ** integ.max_halvings if record else 0
    xs0 = jnp.zeros((n_rec, unknowns(model)))

    def level(c):
        k, _, m, _, its, _, xs = c
        n = 2 ** k
        hs = h / n
        # a fresh iteration matrix for sub-steps (a different h invalidates it anyway)
        m = jax.lax.cond(k == 0, lambda: m, lambda: m._replace(h=jnp.zeros_like(m.h)))

        def sub(i, cc):
            s, mm, cd, it_sum, r, xb = cc
            s2, m2, cd2, it2, r2, x = step(model, integ, s, hs, mm, lay, axis_name)
            bad = (cd != OK) | (cd2 != OK)
            if record:
                xb = xb.at[i].set(x)
            return (_where(bad, s, s2), m2, jnp.maximum(cd, cd2), it_sum + it2, r2, xb)

        s, m, cd, it_k, r, xs = jax.lax.fori_loop(0, n, sub,
                                                  (st, m, jnp.asarray(OK), 0, 0.0, xs))
        return k + 1, s, m, cd, its + it_k, r, xs

    def lcond(c):
        return (c[0] == 0) | ((c[3] != OK) & (c[0] <= integ.max_halvings))

    init = (jnp.asarray(0), st, mat, jnp.asarray(NOT_CONVERGED), jnp.asarray(0),
            jnp.asarray(0.0), xs0)
    k, s, m, cd, its, r, xs = jax.lax.while_loop(lcond, level, init)
    m = m._replace(h=jnp.where(k == 1, m.h, 0.0))
    return s, m, cd, its, r, k - 1, xs

