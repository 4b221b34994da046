"""Static (or steady, relative) equilibrium: r(q, 0, 0, t) + Γᵀλ = 0, g(q) = 0.

Prescribed joints take their position *and speed* at t, so a beam spinning at constant speed
gives its steady centrifugally stretched state in the rotating frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..errors import SimulationError
from ..integrators.generalized_alpha import system, with_prescribed
from ..model.model import Model
from ..runtime import release_programs_if_needed


@dataclass
class StaticSolution:
    """q (n_full,), multipliers lam (n_c,), iterations, residual norm, time t [s]."""

    model: Model
    q: np.ndarray
    qd: np.ndarray
    lam: np.ndarray
    iterations: int
    residual: float
    t: float

    def node_displacement(self, link: str, at: str = "tip"):
        """Link-frame (u_x, u_y, θ) of a node [m, m, rad]."""
        from ..results.solution import Solution
        s = Solution(self.model, np.asarray([self.t]), self.q[None], self.qd[None],
                     np.zeros_like(self.q)[None], self.lam[None], np.zeros(0), 0, 0.0)
        return s.node_displacement(link, at)[0]


@eqx.filter_jit
def _newton(model: Model, q0, lam0, t, max_iter: int, tol, linear: bool):
    free = np.asarray(model.top.free, dtype=np.int32)
    nf = free.size
    zero = jnp.zeros_like(q0)
    qs, qds, _ = with_prescribed(model, t, q0, zero, zero)

    def ev(x):
        q = qs.at[free].set(x[:nf])
        return system(model, q, qds, zero, x[nf:], t, 1.0, 0.0, 0.0, True)

    def body(c):
        x, it, _, _ = c
        res, s = ev(x)
        dx = -jnp.linalg.solve(s, res)
        step = dx
        n0 = jnp.linalg.norm(res)
        xn = x + step
        err = jnp.max(jnp.abs(step[:nf]) / (tol + 1e-10 * jnp.abs(xn[:nf])), initial=0.0)
        return xn, it + 1, (err <= 1.0) | linear, n0.astype(float)

    def cond(c):
        return (~c[2]) & (c[1] < max_iter) & jnp.all(jnp.isfinite(c[0]))

    x0 = jnp.concatenate([qs[free], lam0])
    x, it, conv, rn = jax.lax.while_loop(
        cond, body, (x0, jnp.asarray(0), jnp.asarray(False), jnp.asarray(jnp.inf)))
    q = qs.at[free].set(x[:nf])
    return q, qds, x[nf:], it, conv & jnp.all(jnp.isfinite(x)), jnp.linalg.norm(ev(x)[0])


def solve_static(model: Model, t: float = 0.0, *, q_guess=None, linear: bool = False,
                 max_iter: int = 50, tol: float = 1e-12) -> StaticSolution:
    """Equilibrium of the model at time t (drives at their position and speed at t).

    Args:
        model: compiled model; t: time [s] at which drives and time-dependent loads are taken.
        q_guess: starting coordinates (n_full,) (default: the model's initial ones).
        linear: a linear static analysis: one Newton step from q_guess with the tangent there
            (K u = f about the undeformed state).
        max_iter, tol: Newton limits; converged when every |Δq_i| ≤ tol + 1e-10 |q_i|.
    Raises:
        SimulationError if Newton does not converge (names residual and iterations).
    """
    release_programs_if_needed()
    q0 = model.p.q0 if q_guess is None else jnp.asarray(q_guess, dtype=float)
    lam0 = jnp.zeros(model.top.n_constraints)
    q, qd, lam, it, conv, rn = _newton(model, q0, lam0, jnp.asarray(t, dtype=float),
                                       1 if linear else max_iter, tol, linear)
    if not bool(conv):
        raise SimulationError("static equilibrium not found", time=t, residual=float(rn),
                              iterations=int(it), remedy="give a better q_guess, lower the "
                              "loads, or check for a mechanism that is not statically "
                              "determinate (a free joint with nothing to hold it)")
    return StaticSolution(model, np.asarray(q), np.asarray(qd), np.asarray(lam), int(it),
                          float(rn), t)
