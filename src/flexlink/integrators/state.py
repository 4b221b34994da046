"""The state a time integrator carries, and its consistent start."""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..kane.constraints import constraint_acceleration, constraint_jacobian
from ..kane.equations import with_prescribed
from ..kane.residual import residual
from ..model.model import Model
from .linear_solvers import factor_matrix, solve_matrix


class State(NamedTuple):
    """Integrator state: time t [s]; full coordinates q, q̇, q̈ (n_full,); the integrator's
    pseudo-acceleration a (n_free,) (generalized-α's a); multipliers λ (n_c,); rate (n_free +
    n_c,) the rate of change of the step unknowns (q̈_free, λ) over the last step, from which
    the next step's Newton iteration starts by linear extrapolation (None: no history, as
    at the start of a run)."""

    t: jax.Array
    q: jax.Array
    qd: jax.Array
    qdd: jax.Array
    a: jax.Array
    lam: jax.Array
    rate: jax.Array | None = None


def initial_state(model: Model, t0, q0, qd0, lay=None) -> State:
    """Consistent initial accelerations q̈0 and multipliers λ0 for given (q0, q̇0) (full vectors,
    loops already closed): [[M, Γᵀ], [Γ, 0]] [q̈; λ] = [−r(q0, q̇0, 0); −g̈(q̈ = 0)], solved with
    the linear solver of `lay` (None: dense). Returns a `State` with a = q̈0."""
    free = np.asarray(model.top.free, dtype=np.int32)
    nf, nc = free.size, model.top.n_constraints
    q0, qd0, qdd0 = with_prescribed(model, t0, q0, qd0, jnp.zeros_like(q0))
    r0 = residual(model, q0, qd0, qdd0, t0)
    c0 = constraint_acceleration(model, q0, qd0, qdd0) if nc else jnp.zeros(0)
    rhs = -jnp.concatenate([r0[free], c0])
    if lay is None:
        # [[M, Γᵀ], [Γ, 0]] with M = ∂r/∂q̈ by one forward pass of the residual (r is linear
        # in q̈): a program a fraction of the size of the full tangent, compiled once per run
        m = jax.jacfwd(lambda a: residual(model, q0, qd0, qdd0.at[free].set(a), t0)[free])(
            qdd0[free])
        if nc:
            gam = constraint_jacobian(model, q0)[:, free]
            m = jnp.block([[m, gam.T], [gam, jnp.zeros((nc, nc))]])
        x = jnp.linalg.solve(m, rhs)
    else:
        fac = factor_matrix(model, lay, q0, qd0, qdd0, jnp.zeros(nc), t0, 0.0, 0.0, 1.0)
        x = solve_matrix(lay, fac, rhs)
    qdd0 = qdd0.at[free].set(x[:nf])
    return State(jnp.asarray(t0, dtype=float), q0, qd0, qdd0, x[:nf], x[nf:],
                 jnp.zeros(nf + nc))
