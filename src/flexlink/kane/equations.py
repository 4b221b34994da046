"""The constrained equations of motion every analysis solves (eq 25 with loop constraints):

    r(q, q̇, q̈, t) + Γ(q)ᵀ λ = 0   (rows of the free coordinates),   g(q) / c_K = 0,

with the prescribed coordinates set by their drives. c_K scales the constraint rows (1/β'h² for
a time step, so the rows have the units of the dynamic rows; 1 for statics), and the iteration
matrix of a Newton step in δ (q = q + c_K δ, q̇ = q̇ + c_C δ, q̈ = q̈ + c_M δ) is
[[S, Γᵀ], [Γ, 0]] with S = c_M M + c_C C + c_K (K + ∂(Γᵀλ)/∂q) on the free coordinates.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..model.model import Model
from .chain import chain_pass, chain_plan, constraint_function
from .constraints import constraints
from .residual import residual_and_constraints, tangent_columns


def prescribed_motion(model: Model, t):
    """(θ, θ̇, θ̈) of the prescribed coordinates at t, each (n_prescribed,)."""
    if not model.top.prescribed:
        z = jnp.zeros(0)
        return z, z, z
    vals = [d(t) for d in model.p.drives]
    return tuple(jnp.stack([v[k] for v in vals]) for k in range(3))


def with_prescribed(model: Model, t, q, qd, qdd):
    """Full vectors (n_full,) with the prescribed coordinates set to their drives' values at t."""
    pres = np.asarray(model.top.prescribed, dtype=np.int32)
    if pres.size == 0:
        return q, qd, qdd
    th, thd, thdd = prescribed_motion(model, t)
    return q.at[pres].set(th), qd.at[pres].set(thd), qdd.at[pres].set(thdd)


def expansion(model: Model) -> np.ndarray:
    """Per coordinate of q_full, its position in concat(free values, prescribed values): the
    static gather that builds a full vector from the free coordinates and the drives (a
    gather fuses with its neighbours where the scatter of `.at[free].set` does not)."""
    top = model.top
    if len(top.free) + len(top.prescribed) != top.n_full:
        raise ValueError("expansion: every coordinate must be free or prescribed")
    out = np.zeros(top.n_full, dtype=np.int32)
    out[np.asarray(top.free, dtype=np.int32)] = np.arange(len(top.free))
    out[np.asarray(top.prescribed, dtype=np.int32)] = len(top.free) + np.arange(
        len(top.prescribed))
    return out


def expand(model: Model, free_values, prescribed_values):
    """The full vector (n_full,) with the given free and prescribed values."""
    return jnp.concatenate([free_values, prescribed_values])[expansion(model)]


def _glam(model: Model, lam):
    """q ↦ Γ(q)ᵀ λ (n_full,), by one reverse pass of g."""
    def f(x):
        return jax.vjp(lambda y: constraints(model, y), x)[1](lam)[0]
    return f


def constrained_residual(model: Model, q, qd, qdd, lam, t, cK):
    """Residual (n_free + n_c,) of the constrained equations (module doc) at the state."""
    free = np.asarray(model.top.free, dtype=np.int32)
    r, g = residual_and_constraints(model, q, qd, qdd, lam, t)
    if not model.top.n_constraints:
        return r[free]
    return jnp.concatenate([r[free], g / cK])


def constraint_hessian(model: Model, q, lam):
    """(∂(Γᵀλ)/∂q_c (n_c, n_c), Γ (n_cons, n_c)) on the chain coordinates (Γᵀλ depends on
    them only), from the constraint function of the chain pass."""
    plan = chain_plan(model.top)
    cols = np.asarray(plan.cols, dtype=np.int32)
    g = constraint_function(model)

    def glam(x):
        G = jax.jacfwd(g)(x)
        return jnp.sum(G * lam[:, None], axis=0), G

    return jax.jacfwd(glam, has_aux=True)(q[cols])


def iteration_matrix(model: Model, q, qd, qdd, lam, t, cK, cC, cM):
    """The dense iteration matrix (n_free + n_c, n_free + n_c) of the constrained equations
    (module doc) at the state, from the element-level tangent."""
    free = np.asarray(model.top.free, dtype=np.int32)
    nc = model.top.n_constraints
    if not nc:
        return tangent_columns(model, q, qd, qdd, t, cK, cC, cM, free)[0][free]
    s = tangent_columns(model, q, qd, qdd, t, cK, cC, cM, free, lam=lam)[0][free]
    plan = chain_plan(model.top)
    G = chain_pass(model, q, qd, qdd, twists=False).G
    pos = {c: i for i, c in enumerate(free)}
    cols = np.asarray(plan.cols, dtype=np.int32)
    at = np.asarray([k for k, c in enumerate(cols) if c in pos], dtype=np.int32)
    fc = np.asarray([pos[c] for c in cols[at]], dtype=np.int32)
    gf = jnp.zeros((nc, free.size)).at[:, fc].set(G[:, at])
    return jnp.block([[s, gf.T], [gf, jnp.zeros((nc, nc))]])


def system(model: Model, q, qd, qdd, lam, t, cK, cC, cM, with_matrix: bool):
    """(residual, iteration matrix or None) of the constrained equations at the state
    (`constrained_residual`, `iteration_matrix`)."""
    res = constrained_residual(model, q, qd, qdd, lam, t, cK)
    if not with_matrix:
        return res, None
    return res, iteration_matrix(model, q, qd, qdd, lam, t, cK, cC, cM)
