"""The start of a differentiated run made differentiable in the parameters.

The start state of a run is found by concrete solvers (`assembly.assemble` for the loops,
`initial_state.equilibrium_start` for an equilibrium start): values, not functions of the
parameters. Here each is turned into a function of the parameters that has that value and the
right first derivatives: one Newton correction of the equations it solves, with their matrix
held constant (`jax.lax.stop_gradient`). At the solution x* of F(x, p) = 0 the corrected
x = x* − J⁻¹ F(x*, p) has the value x* and the derivative −J⁻¹ ∂F/∂p (+ the held coordinates'
part), the implicit-function derivative, exact when J = ∂F/∂x at x*.

* `assembly_correction`: the loops closed, g(q) = 0 and Γ q̇ = 0, by a minimum-norm step in the
  free joint coordinates (as `assemble` solves them).
* `start_correction`: the equilibrium start of `equilibrium_start` ("static": the rows of
  r(q, 0, 0, t0) + Γᵀλ = 0 of the elastic and dependent joint coordinates and g(q) = 0, the
  independent joint coordinates held; "steady": the elastic rows of r(q, q̇, q̈, t0) = 0 at the
  initial speeds, every joint coordinate held; "quasi_static": the running state and its rates,
  `running_state.differentiable_start`). The unknowns are those `equilibrium_start` solves for
  (`start_unknowns`), λ computed at q* by least squares.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import ModelError, Problem
from ..kane.constraints import constraint_jacobian, constraints, joint_block
from ..kane.equations import constrained_residual, iteration_matrix, with_prescribed
from ..kane.residual import residual
from ..model.model import Model
from .initial_state import dependent_coordinates, elastic_coordinates
from .static import equilibrium_motion

__all__ = ["DIFFERENTIABLE_STARTS", "assembly_correction", "check_differentiable_start",
           "start_correction", "start_unknowns"]

#: the `initial` states whose start `start_correction` differentiates
DIFFERENTIABLE_STARTS = ("undeformed", "static", "steady", "quasi_static")


def check_differentiable_start(initial: str) -> None:
    """Raise `ModelError` if the start `initial` has no derivative here (not one of
    `DIFFERENTIABLE_STARTS`)."""
    if initial not in DIFFERENTIABLE_STARTS:
        raise ModelError([Problem("analysis.initial", f"initial = {initial!r} has no "
                                  "derivative in flexlink.sensitivity yet",
                                  "choose initial = " + ", ".join(
                                      repr(s) for s in DIFFERENTIABLE_STARTS))])


def assembly_correction(model: Model, t0, q_star, qd_star):
    """Closed loops: positions and speeds assembled at q*, q̇* (concrete, from
    `assembly.assemble`) made differentiable in the parameters by one least-squares Newton
    correction on the free joint coordinates with the constraint Jacobian held constant.
    Takes and returns (q, q̇) (n_full,) each (the drives' values at t0 set); unchanged
    without loops."""
    jb = joint_block(model)
    if model.top.n_constraints == 0 or jb.size == 0:
        return q_star, qd_star
    t0 = jnp.asarray(t0, dtype=float)
    q, qd, _ = with_prescribed(model, t0, q_star, qd_star, jnp.zeros_like(q_star))
    pinv = jnp.linalg.pinv(jax.lax.stop_gradient(constraint_jacobian(model, q)[:, jb]))
    q = q.at[jb].add(-pinv @ constraints(model, q))
    qd = qd.at[jb].add(-pinv @ (constraint_jacobian(model, q) @ qd))
    return q, qd


def start_unknowns(model: Model, initial: str, q_assembled) -> tuple[int, ...]:
    """The coordinates (indices into q_full) that `equilibrium_start` solves for from the
    assembled (undeformed) q (concrete): the elastic ones, and with loops the dependent joint
    coordinates of `initial_state.dependent_coordinates`; () for "undeformed"."""
    if initial == "undeformed":
        return ()
    dep = dependent_coordinates(model, np.asarray(q_assembled))[0] \
        if initial in ("static", "quasi_static") else []
    return tuple(sorted(set(elastic_coordinates(model)) | set(dep)))


def _corrected(model: Model, t0, q, qd, qdd, unknowns):
    """One Newton correction of the rows of `unknowns` of r + Γᵀλ = 0 and of g = 0 (the
    equations of `static.solve_static`), λ by least squares at q, the matrix held."""
    top = model.top
    sel = np.asarray(unknowns, dtype=np.int32)
    pos = {c: i for i, c in enumerate(top.free)}
    rows = np.asarray([pos[c] for c in unknowns]
                      + list(range(top.n_free, top.n_free + top.n_constraints)), dtype=np.int32)
    lam = jnp.zeros(top.n_constraints)
    sg = jax.lax.stop_gradient
    if top.n_constraints:       # λ* of the equilibrium at q*: Γ_Uᵀ λ = −r_U
        r_u = residual(model, sg(q), sg(qd), sg(qdd), t0)[sel]
        lam = jnp.linalg.lstsq(constraint_jacobian(model, sg(q))[:, sel].T, -r_u)[0]
        lam = sg(lam)
    f = constrained_residual(model, q, qd, qdd, lam, t0, 1.0)[rows]
    a = sg(iteration_matrix(model, q, qd, qdd, lam, t0, 1.0, 0.0, 0.0)[rows][:, rows])
    return q.at[sel].add(-jnp.linalg.solve(a, f)[:sel.size])


def start_correction(model: Model, initial: str, t0, q_star, qd_star, *, unknowns=None):
    """The start (q, q̇) of `equilibrium_start(model, t0, q0, q̇0, initial)` made
    differentiable in the parameters (module doc).

    Args:
        model: the model (its parameters may be jax tracers).
        initial: "undeformed" (returned as given), "static", "steady" or "quasi_static".
        t0: start time [s].
        q_star, qd_star: the concrete start of `equilibrium_start` (n_full,) each, carrying the
            derivatives of the held (independent) coordinates and of the speeds.
        unknowns: the coordinates solved for (`start_unknowns`, static under jit); default
            computed from q_star (eager calls only).
    Returns (q, q̇) (n_full,) each: q with the correction of the unknowns, q̇ = q̇* with zero
    elastic speeds (the loops' speeds are made consistent by `assembly_correction`).
    """
    if initial == "undeformed":
        return q_star, qd_star
    if unknowns is None:
        unknowns = start_unknowns(model, initial, q_star)
    if initial == "quasi_static":
        # the quasi-static start and its elastic rates (running_state.differentiable_start)
        from .running_state import differentiable_start

        return differentiable_start(model, t0, q_star, qd_star, tuple(unknowns))
    t0 = jnp.asarray(t0, dtype=float)
    elastic = np.asarray(elastic_coordinates(model), dtype=np.int32)
    qd = qd_star.at[elastic].set(0.0)
    if not unknowns:
        return q_star, qd
    if initial == "static":
        # every speed zero in the equilibrium equations, drives at rest at their position
        qd_eq, qdd_eq = equilibrium_motion(model, t0, "zero")
    elif initial == "steady":
        # the relative equilibrium at the initial speeds: drives at their speed and
        # acceleration at t0, free joints at their speeds with zero accelerations
        qd_eq, qdd_eq = equilibrium_motion(model, t0, qd)
    else:
        check_differentiable_start(initial)
    q, _, _ = with_prescribed(model, t0, q_star, qd_eq, qdd_eq)
    return _corrected(model, t0, q, qd_eq, qdd_eq, unknowns), qd
