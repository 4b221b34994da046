"""Generalized-α time integration (Chung & Hulbert 1993, in the form of Arnold & Brüls 2007)
of Kane's equations with index-3 loop constraints (scaled by 1/β'):

    (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) q̈_{n+1} + α_f q̈_n
    q_{n+1} = q_n + h q̇_n + h² (½ − β) a_n + h² β a_{n+1}
    q̇_{n+1} = q̇_n + h (1 − γ) a_n + h γ a_{n+1}
    r(q_{n+1}, q̇_{n+1}, q̈_{n+1}, t_{n+1}) + Γᵀ λ = 0,   g(q_{n+1}) = 0

An integrator is a settings object with `step_equations(model, state, h)`: the nonlinear system
of one step in its unknowns, which the stepping core (`flexlink.integrators.step`) solves with
the one Newton, retries and loops over.
"""
from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..kane.equations import constrained_residual, expand, prescribed_motion
from ..model.model import Model
from .linear_solvers import SOLVERS, factor_matrix, solver_layout
from .newton import Group, Tolerance
from .state import State


class StepEquations(NamedTuple):
    """The Newton system of one step in the unknowns x = [q̈_free, λ].

    residual(x) → F (n_x,); factor(x, lay) → the factorized iteration matrix at x (linear
    solver layout `lay`); finish(x) → the new `State`; full(x) → (q, q̇, q̈) at the end of the
    step; x0: the start guess; test: Newton's convergence test (increments of the positions
    q = q_pred + c_K q̈, constraint rows in [m, rad]); t1: the time at the end of the step."""

    residual: object
    factor: object
    finish: object
    full: object
    x0: jax.Array
    test: Tolerance
    t1: jax.Array


class GeneralizedAlpha(eqx.Module):
    """Settings of the generalized-α integrator.

    rho_inf: spectral radius at infinite frequency (0 ≤ ρ∞ ≤ 1; 1 = no numerical damping).
    atol [m or rad], rtol [-]: Newton stops when the error bound θ/(1 − θ)·|Δ| of its last
    iterate (`flexlink.integrators.newton`) is within atol + rtol |q_i| on every position,
    atol_velocity [m/s or rad/s] + rtol |q̇_i| on every velocity, atol_acceleration [m/s² or
    rad/s²] + rtol_acceleration |q̈_i| on every acceleration (each floor raised to the
    round-off of the positions over the step, ε max|q|/c_K; rtol_acceleration 1e-7: at 1e-8
    the elastic accelerations of stiff links stagnate at their round-off and force sub-steps)
    and atol_force + rtol_force (|λ_i| + max|λ|)
    on every multiplier [N or N m], and every constraint |g_j| ≤ atol. The multipliers get
    their own, looser relative tolerance (default 1e-5): they are reaction forces, and in
    index-3 form they converge more slowly than the positions they hardly affect. max_iter: Newton iterations per
    attempt; modified: reuse the iteration matrix (refreshed when the contraction rate θ is
    above `contraction`);
    max_halvings: sub-step retries (h/2, h/4, ...) before the run stops with an error.
    solver: linear solver of the Newton systems: "dense", "banded" or "auto"
    (`flexlink.integrators.linear_solvers`).
    """

    rho_inf: float = eqx.field(static=True, default=0.9)
    atol: float = eqx.field(static=True, default=1e-10)
    rtol: float = eqx.field(static=True, default=1e-8)
    atol_velocity: float = eqx.field(static=True, default=1e-8)
    atol_acceleration: float = eqx.field(static=True, default=1e-8)
    rtol_acceleration: float = eqx.field(static=True, default=1e-7)
    rtol_force: float = eqx.field(static=True, default=1e-5)
    atol_force: float = eqx.field(static=True, default=1e-10)
    max_iter: int = eqx.field(static=True, default=25)
    modified: bool = eqx.field(static=True, default=True)
    contraction: float = eqx.field(static=True, default=0.1)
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

    def layout(self, model: Model):
        """The linear solver layout for `model` (None: dense), `linear_solvers.solver_layout`."""
        return solver_layout(model, self.solver)

    def step_equations(self, model: Model, st: State, h) -> StepEquations:
        """The update formulas of a step of size h from `st` (module doc) as a `StepEquations`."""
        am, af, beta, gamma = self.coefficients()
        free = np.asarray(model.top.free, dtype=np.int32)
        nf = free.size
        t1 = st.t + h
        qf, qdf, qddf = st.q[free], st.qd[free], st.qdd[free]
        base_a = (af * qddf - am * st.a) / (1 - am)
        q_pred = qf + h * qdf + h**2 * (0.5 - beta) * st.a + h**2 * beta * base_a
        qd_pred = qdf + h * (1 - gamma) * st.a + h * gamma * base_a
        cK = h**2 * beta * (1 - af) / (1 - am)
        cC = h * gamma * (1 - af) / (1 - am)

        # the drives at the end of the step, once per step (not per Newton iteration)
        th, thd, thdd = prescribed_motion(model, t1)

        def full(x):
            qdd1 = x[:nf]
            return (expand(model, q_pred + cK * qdd1, th), expand(model, qd_pred + cC * qdd1, thd),
                    expand(model, qdd1, thdd))

        def residual(x):
            q1, qd1, qdd1 = full(x)
            return constrained_residual(model, q1, qd1, qdd1, x[nf:], t1, cK)

        def factor(x, lay):
            q1, qd1, qdd1 = full(x)
            return factor_matrix(model, lay, q1, qd1, qdd1, x[nf:], t1, cK, cC, 1.0)

        x_n = jnp.concatenate([qddf, st.lam])

        def finish(x):
            q1, qd1, qdd1 = full(x)
            rate = None if st.rate is None else (x - x_n) / h
            return State(t1, q1, qd1, qdd1, base_a + (1 - af) / (1 - am) * x[:nf], x[nf:],
                         rate)

        # positions q = q_pred + c_K q̈, velocities q̇ = q̇_pred + c_C q̈, accelerations q̈ and
        # multipliers, each relative to its own magnitude (Newton's module doc). Newton errors
        # of a step are carried by the following steps and add up: an error δq̈ left in every
        # step gives position errors ~ T² δq̈ at time T whatever h is, while a fixed bound on
        # δq (or δq̇) alone would grow as 1/h³ (1/h) in q̈ — the stall of Andrews' squeezer.
        nc = model.top.n_constraints
        # velocities and accelerations are resolved no better than the round-off of the
        # positions over the step (the constraint rows are g/c_K)
        noise = jnp.finfo(float).eps / cK * jnp.max(jnp.abs(q_pred), initial=0.0)
        lam_floor = self.rtol_force * jnp.max(jnp.abs(st.lam), initial=0.0) + self.atol_force
        groups = (Group(0, nf, cC, qd_pred, self.atol_velocity + cC * noise),
                  Group(0, nf, 1.0, 0.0, self.atol_acceleration + noise,
                        self.rtol_acceleration),
                  Group(nf, nf + nc, 1.0, 0.0, lam_floor, self.rtol_force))
        test = Tolerance(self.atol, self.rtol, nf, cK, q_pred, nf, cK, groups)
        # Newton starts from the unknowns extrapolated linearly over the step (the last step's
        # rate of change): one iteration fewer than from x_n on smooth runs
        x0 = x_n if st.rate is None else x_n + h * jax.lax.stop_gradient(st.rate)
        return StepEquations(residual, factor, finish, full, x0, test, t1)
