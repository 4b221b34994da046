"""The running state of a driven mechanism: its quasi-static motion (``initial = "quasi_static"``).

At a time t the joint coordinates follow the drives through the loops' kinematics, and the
elastic coordinates are in equilibrium with the inertia loads of that motion (Kane's eq 25 with
the elastic speeds and accelerations left out of F*). The unknowns are x = (the elastic
coordinates u, the loops' dependent joint coordinates q_d, the multipliers λ); the equations

    F(x, t) = [ rows (u, q_d) of r(q, q̇ʳ, q̈ʳ, t) + Γ(q)ᵀλ ;  g(q) ] = 0        (eq 25, g = 0)

where q̇ʳ, q̈ʳ are the rigid motion at the (deformed) configuration q: prescribed coordinates at
their drives' position, speed and acceleration at t; the free joint coordinates that are not
dependent (degrees of freedom nobody drives) held at their initial values moving at their
initial speeds, q_i(t) = q_i0 + (t − t0) q̇_i0, with zero acceleration (held, as by a force);
elastic speeds and accelerations zero; the dependent joint speeds and accelerations from
Γ q̇ʳ = 0 and Γ q̈ʳ + Γ̇ q̇ʳ = 0. The dependent joint coordinates are the first rank(Γ_J)
columns a column-pivoted QR picks from the joint block Γ_J (`initial_state.dependent_coordinates`).

Along the quasi-static path x(t) the implicit function theorem gives its rates, ẋ = −F_x⁻¹ F_t,
and its accelerations, ẍ = −F_x⁻¹ (d²/ds² F(x + s ẋ, t + s) at s = 0): the elastic rates u̇,
ü of the quasi-static motion, and joint speeds and accelerations that satisfy Γ q̇ = 0 and
g̈ = 0 exactly at the deformed configuration. The `RunningState` holds (q, q̇, q̈, λ) of that path.

Where it is and is not the periodic response: the quasi-static motion leaves out the links'
elastic inertia, so it is the mechanism's periodic steady response only where every harmonic of
the drive frequency that the motion contains lies well below the first elastic frequency; a
harmonic at k·Ω is amplified in the periodic response by about 1/|1 − (kΩ/ω₁)²| (a few per cent
for the crank-rocker of `flexlink.library.crank_rocker` at 120 rad/s against its 1.3e3 rad/s
coupler mode, growing without bound near kΩ = ω₁). It is no periodic response at all where a
degree of freedom is not driven (it is held here), and it is not a stability statement: started
from it, a transient run rings only by what the neglected elastic inertia leaves, and the
periodic analyses start their search from it.

Used by `simulate(..., initial="quasi_static")` (`initial_state.equilibrium_start`) and by
`modes`, which linearizes a driven mechanism about this state (`running_state`).
"""
from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import Remedy, SimulationError
from ..integrators.codes import OK
from ..integrators.newton import Tolerance, lstsq_solve, lu_factor, lu_solve, newton
from ..kane.constraints import constraints
from ..kane.equations import constrained_residual, iteration_matrix, with_prescribed
from ..model.model import Model
from ..programs import stored
from ..runtime import release_programs_if_needed

__all__ = ["RunningState", "quasi_static", "quasi_static_path", "rigid_motion"]


@dataclass(frozen=True)
class RunningState:
    """The quasi-static state at time t [s] (module doc): q, qd, qdd (n_full,) the coordinates,
    speeds and accelerations of the quasi-static path (elastic rates included), lam (n_c,) the
    multipliers, iterations / residual: Newton's count and the norm of the solved rows,
    dependent / held: the dependent and the held (undriven) joint coordinates (indices into
    q_full)."""

    t: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    lam: np.ndarray
    iterations: int
    residual: float
    dependent: tuple[int, ...]
    held: tuple[int, ...]


def _joint_columns(model: Model, q, cols, qd):
    """(Γ[:, cols], Γ q̇) at q: the constraint Jacobian's columns `cols` by forward mode over
    those columns only, and its product with q̇ by one directional derivative."""
    g_cols = jax.jacfwd(lambda d: constraints(model, q.at[cols].add(d)))(jnp.zeros(cols.size))
    return g_cols, jax.jvp(lambda y: constraints(model, y), (q,), (qd,))[1]


def rigid_motion(model: Model, q, t, qd_held, dependent):
    """(q, q̇ʳ, q̈ʳ) (n_full,) of the rigid motion at configuration q and time t (module doc):
    drives at t; `qd_held` (n_full,) the speeds of the held joint coordinates (zero elsewhere);
    the `dependent` joint speeds and accelerations (minimum-norm least squares) from Γ q̇ = 0
    and Γ q̈ + Γ̇ q̇ = 0."""
    zero = jnp.zeros_like(q)
    q, qd, qdd = with_prescribed(model, t, q, qd_held, zero)
    dep = np.asarray(dependent, dtype=np.int32)
    if dep.size == 0:
        return q, qd, qdd
    qd = qd.at[dep].set(0.0)
    g_dep, g_qd = _joint_columns(model, q, dep, qd)
    qd = qd.at[dep].set(lstsq_solve(g_dep, -g_qd))

    def g_dot(y, yd):
        return jax.jvp(lambda z: constraints(model, z), (y,), (yd,))[1]

    acc = jax.jvp(g_dot, (q, qd), (qd, qdd))[1]        # Γ q̈ + Γ̇ q̇ with q̈_d = 0
    return q, qd, qdd.at[dep].set(lstsq_solve(g_dep, -acc))


def _system(model: Model, q0, qd0, t0, unknowns, dependent, held):
    """(F(x, t), the full q of x at t): the quasi-static equations (module doc)."""
    top = model.top
    sel = np.asarray(unknowns, dtype=np.int32)
    hold = np.asarray(held, dtype=np.int32)
    pos = {c: i for i, c in enumerate(top.free)}
    rows = np.asarray([pos[c] for c in unknowns]
                      + list(range(top.n_free, top.n_free + top.n_constraints)), dtype=np.int32)
    qd_held = jnp.zeros_like(q0).at[hold].set(qd0[hold])
    n = sel.size

    def full(x, t):
        q = q0.at[sel].set(x[:n])
        return q.at[hold].set(q0[hold] + (t - t0) * qd0[hold])

    def F(x, t):
        q, qd, qdd = rigid_motion(model, full(x, t), t, qd_held, dependent)
        return constrained_residual(model, q, qd, qdd, x[n:], t, 1.0)[rows]

    return F, full


def path_accelerations(model: Model, q, qd, t, dependent):
    """q̈ (n_full,) at (q, q̇) of the path: the drives' accelerations at t, zero elastic and
    held accelerations, the dependent joint accelerations from Γ q̈ + Γ̇ q̇ = 0 (minimum-norm
    least squares)."""
    _, _, qdd = with_prescribed(model, t, q, qd, jnp.zeros_like(q))
    dep = np.asarray(dependent, dtype=np.int32)
    if dep.size == 0:
        return qdd
    qdd = qdd.at[dep].set(0.0)
    g_dep, _ = _joint_columns(model, q, dep, qd)

    def g_dot(y, yd):
        return jax.jvp(lambda z: constraints(model, z), (y,), (yd,))[1]

    return qdd.at[dep].set(lstsq_solve(g_dep, -jax.jvp(g_dot, (q, qd), (qd, qdd))[1]))


def _approximate_jacobian(model: Model, full, x, t, unknowns, dependent, held, qd0):
    """The iteration matrix of eq 25 at the state of x (the rigid motion held fixed): F_x less
    the motion's own dependence on q, the matrix of Newton and of the rates' refinement."""
    top = model.top
    pos = {c: i for i, c in enumerate(top.free)}
    rows = np.asarray([pos[c] for c in unknowns]
                      + list(range(top.n_free, top.n_free + top.n_constraints)), dtype=np.int32)
    hold = np.asarray(held, dtype=np.int32)
    n = len(unknowns)
    q, qd, qdd = rigid_motion(model, full(x, t), t, jnp.zeros_like(qd0).at[hold].set(qd0[hold]),
                              dependent)
    a = iteration_matrix(model, q, qd, qdd, x[n:], t, 1.0, 0.0, 0.0)
    return a[rows][:, rows]


_REFINE = 30       # refinement sweeps of the path's rates (each contracts by ‖A⁻¹F_x − I‖)


@stored("quasi_static")
def _solve(model: Model, q0, qd0, lam0, t, unknowns: tuple, dependent: tuple, held: tuple,
           max_iter: int, tol):
    """Newton on F(x, t) = 0 with the iteration matrix (the motion's dependence on q left out
    of the matrix, not of F: a quasi-Newton that converges to F's own root), then the path's
    rates ẋ by refinement with that matrix, F_x ẋ + F_t → 0 (F's derivative along (ẋ, 1) by
    one forward-mode pass), and the accelerations `path_accelerations` (module doc). Returns
    (q, q̇, q̈, λ, iterations, code, |F|, the rates' last correction max |Δẋ| over
    1e-9 max |ẋ| + 1e-12 (≤ 1: converged))."""
    n = len(unknowns)
    q0 = with_prescribed(model, t, q0, qd0, jnp.zeros_like(q0))[0]
    F, full = _system(model, q0, qd0, t, unknowns, dependent, held)
    sel = np.asarray(unknowns, dtype=np.int32)

    def factor(x):
        return lu_factor(_approximate_jacobian(model, full, x, t, unknowns, dependent, held,
                                               qd0))

    res = newton(lambda x: F(x, t), factor, lu_solve, jnp.concatenate([q0[sel], lam0]),
                 test=Tolerance(tol, 1e-10, n, first_residual_row=n), max_iter=max_iter)
    x = res.x
    lu = factor(x)

    def rate_residual(xd):             # F_x ẋ + F_t: F's derivative along (ẋ, 1)
        return jax.jvp(F, (x, t), (xd, jnp.ones_like(t)))[1]

    def sweep(_, xd):
        return xd - lu_solve(lu, rate_residual(xd))

    xd = jax.lax.fori_loop(0, _REFINE, sweep, jnp.zeros_like(x))
    q = full(x, t)
    hold = np.asarray(held, dtype=np.int32)
    qd_held = jnp.zeros_like(q0).at[hold].set(qd0[hold])
    _, qd, _ = with_prescribed(model, t, q, qd_held, jnp.zeros_like(q))
    qd = qd.at[sel].set(xd[:n])
    qdd = path_accelerations(model, q, qd, t, dependent)
    return (q, qd, qdd, x[n:], res.iterations, res.code, jnp.linalg.norm(F(x, t)),
            jnp.max(jnp.abs(sweep(0, xd) - xd), initial=0.0)
            / (1e-9 * jnp.max(jnp.abs(xd), initial=0.0) + 1e-12))


def quasi_static(model: Model, t: float = 0.0, q_guess=None, qd_guess=None, *,
                 max_iter: int = 50, tol: float = 1e-12) -> RunningState:
    """The quasi-static running state at time t [s] (module doc).

    Args:
        model: compiled model (its redundant constraint rows already dropped, as `simulate`
            does); t: time [s] of the drives' state.
        q_guess, qd_guess: (n_full,) the start of Newton and the held (undriven) joints'
            positions and speeds (default: the model's initial ones; an assembled q is best).
        max_iter, tol: Newton limits (as `solve_static`).
    Returns:
        A `RunningState`.
    Raises:
        SimulationError (remedies naming ``analysis.initial``) where Newton does not converge.
    """
    from .initial_state import dependent_coordinates, elastic_coordinates

    release_programs_if_needed()
    q0 = jnp.asarray(model.p.q0 if q_guess is None else q_guess, dtype=float)
    qd0 = jnp.asarray(model.p.qd0 if qd_guess is None else qd_guess, dtype=float)
    if model.top.n_constraints:        # the loops closed at t first (the joint coordinates)
        from .assembly import assemble

        q0, qd0 = (jnp.asarray(v) for v in assemble(model, t, q0, qd0))
    dep, held = dependent_coordinates(model, np.asarray(q0))
    elastic = elastic_coordinates(model)
    unknowns = tuple(sorted(elastic + dep))
    tt = jnp.asarray(t, dtype=float)
    q, qd, qdd, lam, it, code, rn, e1 = _solve(
        model, q0, qd0, jnp.zeros(model.top.n_constraints), tt, unknowns, tuple(dep),
        tuple(held), max_iter, tol)
    finite = all(bool(np.all(np.isfinite(np.asarray(v)))) for v in (q, qd, qdd))
    if not (finite and int(code) == OK and float(e1) <= 1.0):
        raise SimulationError(
            f"the quasi-static running state at t = {t:g} s was not found (the elastic links in "
            "equilibrium with the inertia loads of the driven motion)", time=t,
            residual=float(rn), iterations=int(it),
            remedies=[Remedy('start from initial = "static" or "undeformed"',
                             "analysis.initial"),
                      Remedy("lower the drive speeds or stiffen the links: links that buckle "
                             "or yield under the inertia loads have no nearby equilibrium"),
                      Remedy("check that the loops close at t (`flexlink check`)")])
    return RunningState(float(t), np.asarray(q), np.asarray(qd), np.asarray(qdd),
                        np.asarray(lam), int(it), float(rn), tuple(dep), tuple(held))


def quasi_static_path(model: Model, times, q_guess=None, qd_guess=None, *,
                      max_iter: int = 50, tol: float = 1e-12):
    """The quasi-static response at `times` [s] (ascending) as a `Solution` (every output of a
    transient run's Solution applies: `node_displacement`, `joint`, `drive_force`, …): each
    state solved from the last, the first from q_guess, qd_guess (default: the model's
    initial state, its loops assembled); module doc. It is what a run started
    quasi-static follows where the links' elastic inertia does not matter. Give the times
    finely enough to follow one assembly branch of the loops."""
    from ..results.solution import Solution
    from .assembly import assemble

    times = np.asarray(times, dtype=float)
    q, qd = assemble(model, float(times[0]) if times.size else 0.0, q_guess, qd_guess)
    q, qd = np.array(q), np.array(qd)
    states, last = [], None
    for t in times:
        if last is not None:           # the held joints move on at their speeds
            held = list(last.held)
            q[held] = last.q[held] + (t - last.t) * last.qd[held]
        last = quasi_static(model, float(t), q, qd, max_iter=max_iter, tol=tol)
        states.append(last)
        q, qd = last.q.copy(), last.qd.copy()

    def stack(name):
        return np.asarray([getattr(s, name) for s in states])

    return Solution(model=model, t=times, q=stack("q"), qd=stack("qd"), qdd=stack("qdd"),
                    lam=stack("lam").reshape(times.size, model.top.n_constraints),
                    newton_iterations=stack("iterations")[1:], steps=0,
                    dt=float(np.diff(times).mean()) if times.size > 1 else 0.0,
                    initial="quasi_static")


def differentiable_start(model: Model, t0, q_star, qd_star, unknowns: tuple):
    """The quasi-static start (q*, q̇*) (concrete, from `quasi_static`) made differentiable in
    the parameters of `model` (for `flexlink.sensitivity`): one Newton correction of
    F(x, t0) = 0 with its exact Jacobian J = F_x at x* held, x = x* − J⁻¹ F(x*), and one of the
    rate equation F_x ẋ + F_t = 0 (linear in ẋ), ẋ = ẋ* − J⁻¹ (F_x ẋ* + F_t) at the corrected
    x: the values are q*, q̇*, the first derivatives those of the implicit functions.

    Args: model (parameters may be tracers); t0 [s]; q_star, qd_star (n_full,) carrying the
    derivatives of the held coordinates and speeds; unknowns: the elastic and dependent joint
    coordinates (static tuple). Returns (q, q̇) (n_full,) each."""
    from .initial_state import elastic_coordinates

    sg = jax.lax.stop_gradient
    top = model.top
    t0 = jnp.asarray(t0, dtype=float)
    elastic = set(elastic_coordinates(model))
    dependent = tuple(c for c in unknowns if c not in elastic)
    held = tuple(c for jt in top.joints for c in jt.coords
                 if c not in top.prescribed and c not in dependent)
    sel = np.asarray(unknowns, dtype=np.int32)
    n = sel.size
    F, full = _system(model, q_star, qd_star, t0, unknowns, dependent, held)
    x_q = q_star[sel]
    # λ* of the running state: the unknowns' rows r_U + Γ_Uᵀ λ = 0 (least squares, concrete)
    q, qd, qdd = rigid_motion(model, sg(q_star), t0,
                              jnp.zeros_like(q_star).at[np.asarray(held, dtype=np.int32)]
                              .set(sg(qd_star)[np.asarray(held, dtype=np.int32)]), dependent)
    lam = jnp.zeros(top.n_constraints)
    if top.n_constraints:
        from ..kane.constraints import constraint_jacobian
        from ..kane.residual import residual

        r_u = residual(model, q, qd, qdd, t0)[sel]
        lam = sg(jnp.linalg.lstsq(constraint_jacobian(model, q)[:, sel].T, -r_u)[0])
    x_star = jnp.concatenate([x_q, lam])
    jac = sg(jax.jacfwd(F)(sg(x_star), t0))
    x = x_star - jnp.linalg.solve(jac, F(x_star, t0))
    xd_star = sg(jnp.linalg.solve(jac, -jax.jvp(lambda s: F(sg(x_star), s), (t0,),
                                                 (jnp.ones_like(t0),))[1]))
    xd = xd_star - jnp.linalg.solve(jac, jax.jvp(F, (x, t0), (xd_star, jnp.ones_like(t0)))[1])
    qd_out = qd_star.at[sel].set(xd[:n])
    return full(x, t0), qd_out
