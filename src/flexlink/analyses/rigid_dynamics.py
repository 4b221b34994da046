"""Mass matrix, inverse and forward dynamics of a (rigid, planar or spatial) model, from the
Kane residual kernels the integrator uses — no separate recursive algorithm.

With the inertia and gravity part of the residual (eq 25 without the applied forces of joint
loads, point loads and force elements),

    r₀(q, q̇, q̈) = Σ_b Jᵀ f_b(q, q̇, q̈)    (`kane.residual.inertia_residual`),

the equations of motion under generalized joint forces τ are

    r₀(q, q̇, q̈) + Γ(q)ᵀ λ = M(q) q̈ + h(q, q̇) + Γ(q)ᵀ λ = τ,     g̈(q, q̇, q̈) = 0,

where M = ∂r₀/∂q̈ is the forward-mode derivative of that residual with respect to the
accelerations (r₀ is linear in q̈, so this is exact; it equals the c_M part of the
integrator's element-level tangent, `kane.residual.tangent_columns`, and compiles about 5×
faster: 4.6 s against 26 s for the UR5), h = r₀(q, q̇, 0), and Γ, g are the constraint rows
(cut joints and the quaternions' unit norms). All functions take and return vectors over every
coordinate of the model (n_full): drives are not applied (their coordinates are given like the
others) and the model's joint loads are left out (τ replaces them).
"""
from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..kane.constraints import constraint_acceleration, constraint_jacobian
from ..kane.residual import inertia_residual
from ..model.model import Model


@eqx.filter_jit
def mass_matrix(model: Model, q):
    """The mass matrix M(q) = ∂r₀/∂q̈ (n_full, n_full) [kg, kg m, kg m²] at the coordinates q
    (n_full,) [m, rad, -] (module doc). For a model with quaternion coordinates M is singular
    along each quaternion (its norm carries no inertia); `forward_dynamics` adds the norm
    rows."""
    q = jnp.asarray(q, dtype=float)
    z = jnp.zeros_like(q)
    return jax.jacfwd(lambda a: inertia_residual(model, q, z, a))(z)


@eqx.filter_jit
def inverse_dynamics(model: Model, q, qd, qdd):
    """The generalized joint forces τ (n_full,) [N m for angles, N for positions] that give
    the accelerations q̈ at (q, q̇): the residual of Kane's equations without the applied
    loads, τ = r₀(q, q̇, q̈) = M q̈ + h (inertia and gravity). Constraint forces are not
    included: along Γ's rows (a quaternion's norm, closed loops) τ is defined up to Γᵀλ."""
    q, qd, qdd = (jnp.asarray(x, dtype=float) for x in (q, qd, qdd))
    return inertia_residual(model, q, qd, qdd)


@eqx.filter_jit
def forward_dynamics(model: Model, q, qd, tau):
    """The accelerations q̈ (n_full,) under the generalized forces τ (n_full,) at (q, q̇):
    the solution of [[M, Γᵀ], [Γ, 0]] [q̈; λ] = [τ − h; −g̈(q̈ = 0)] (the constraint rows keep
    g̈ = 0: unit quaternions stay unit, loops stay closed). Returns q̈."""
    q, qd, tau = (jnp.asarray(x, dtype=float) for x in (q, qd, tau))
    z = jnp.zeros_like(q)
    m = mass_matrix(model, q)
    h = inertia_residual(model, q, qd, z)
    nc = model.top.n_constraints
    if not nc:
        return jnp.linalg.solve(m, tau - h)
    gam = constraint_jacobian(model, q)
    c = constraint_acceleration(model, q, qd, z)
    a = jnp.block([[m, gam.T], [gam, jnp.zeros((nc, nc))]])
    x = jnp.linalg.solve(a, jnp.concatenate([tau - h, -c]))
    return x[:q.size]


def coordinate_index(model: Model, names) -> np.ndarray:
    """Indices in q_full of the coordinates named `names` (e.g. joint names of one-coordinate
    joints, 'joint.qw' for the parts of a quaternion); KeyError naming an unknown one."""
    where = {n: i for i, n in enumerate(model.top.coord_names)}
    missing = [n for n in names if n not in where]
    if missing:
        raise KeyError(f"no coordinates {missing}; the model has {list(where)}")
    return np.asarray([where[n] for n in names], dtype=np.int32)
