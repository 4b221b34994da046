"""Transient simulation: the stepping core (`flexlink.integrators.loop`) over [t0, t_end]."""
from __future__ import annotations

import math
import warnings
from typing import Callable

import jax.numpy as jnp
import numpy as np

from ..arrays import asarray
from ..errors import ModelError, Problem, Remedy, SimulationError
from ..integrators.adjoint import NoAdjoint
from ..integrators.codes import LOCKED, NON_FINITE, OK, Code
from ..integrators.generalized_alpha import GeneralizedAlpha
from ..integrators.loop import initial as initial_state_of
from ..integrators.loop import end_mismatch, run_steps, step_count
from ..integrators.loop import trajectory as _trajectory
from ..integrators.state import initial_state
from ..model.derived import with_derived
from ..model.model import Model
from ..results.monitors import Monitors, check_validity, emit
from ..results.solution import Solution
from ..runtime import release_programs_if_needed
from .assembly import assemble as _assemble
from .assembly import check_redundancy, dependent_joints
from .initial_state import check_initial, equilibrium_start
from .loop_gap import geometry_gap
from .redundancy import without_redundant_rows


def check_settings(t0, t_end, dt, save_every):
    """Raise one `ModelError` listing every bad run setting (dt, t_end, save_every); warn
    (UserWarning, `flexlink.integrators.loop.end_mismatch`) when t_end − t0 is not a whole
    number of saved blocks of save_every·dt, so that the run ends before t_end. A model file
    refuses that case (`flexlink check`)."""
    problems = []
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        problems.append(Problem("simulation", f"dt must be a finite number > 0, got {dt!r}",
                                "give the time step in s, e.g. dt=1e-3"))
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > t0):
        problems.append(Problem("simulation", f"t_end must be > t0 = {t0}, got {t_end!r}",
                                "give the end time in s"))
    if not (isinstance(save_every, int) and save_every >= 1):
        problems.append(Problem("simulation", f"save_every must be an integer ≥ 1, got "
                                f"{save_every!r}", "save every k-th step with k ≥ 1"))
    if problems:
        raise ModelError(problems)
    note = end_mismatch(t0, t_end, dt, save_every)
    if note:
        warnings.warn(f"simulation: {note}", UserWarning, stacklevel=3)


def start(model: Model, t0: float, q0, qd0, *, assemble: bool, allow_redundant: bool,
          initial: str = "undeformed"):
    """The start of a run: (q0, q̇0) with the loops closed (when `assemble`) and checked for
    redundancy (unless `allow_redundant`), then moved to the equilibrium `initial` ("undeformed":
    unchanged, "static", "steady": `flexlink.analyses.initial_state`); numpy or jax arrays
    (n_full,) each."""
    return start_model(model, t0, q0, qd0, assemble=assemble, allow_redundant=allow_redundant,
                       initial=initial)[1:]


def start_model(model: Model, t0: float, q0, qd0, *, assemble: bool, allow_redundant: bool,
                initial: str = "undeformed"):
    """(model, q0, q̇0): `start`, with the model a spatial loop runs on: its redundant
    constraint rows dropped at the assembled q0 (`redundancy.without_redundant_rows`; the
    model itself where none is redundant, and in the plane)."""
    check_initial(model, initial)
    if model.top.n_constraints:
        if assemble:
            q0, qd0 = (jnp.asarray(x) for x in _assemble(model, t0, q0, qd0))
        if not allow_redundant:
            check_redundancy(model, q0)
        if model.top.dim == 3 and model.top.cut_joints:
            model = without_redundant_rows(model, q0)
    if initial != "undeformed":
        q0, qd0 = (jnp.asarray(x) for x in equilibrium_start(model, t0, q0, qd0, initial))
    return model, q0, qd0


def failure_error(model: Model, code: int, q_last, *, time: float, residual: float,
                  iterations: int, dt: float, integ: GeneralizedAlpha,
                  allow_redundant: bool) -> SimulationError:
    """The `SimulationError` of a run that stopped with `code` at `time` (the message and
    remedy of the code, the joints involved where the mechanism locks)."""
    what = Code(code).message
    names = []
    if model.top.n_constraints and not allow_redundant:
        ratio, names = dependent_joints(model, q_last, threshold=0.05)
        if names:
            what = (f"the mechanism locks or reaches a singular configuration "
                    f"(σ_min/σ_max = {ratio:.1e} of the joint-coordinate constraint block); "
                    f"joints involved: {', '.join(names)}")
    open_loop = geometry_gap(model, time, q_last) if model.top.cut_joints else None
    geometry = []
    if open_loop is not None:      # the geometry first: no step size or retry helps then
        joint, gap, strain, t_open = open_loop
        what = (f"the loop closed by {joint!r} cannot close as a rigid mechanism (at t = "
                f"{t_open:.6g} s its attachment points stay {gap:.4g} m apart at best"
                + (f", a strain of about {strain:.2g} of its elastic links" if strain else "")
                + f"); {what}")
        geometry = [Remedy("change the lengths or joint places of the loop, or limit its "
                           "drive to the range where it closes (`flexlink check` names the "
                           "geometric reason: a four-bar that is not Grashof locks)")]
    if code == LOCKED:
        # allow_redundant only for a loop that is redundant, not for one the geometry locks
        rem = tuple(r for r in Code(code).remedies
                    if r.key != "analysis.allow_redundant" or (not geometry and names))
        return SimulationError(what, time=time, residual=residual, iterations=iterations,
                               remedies=geometry + list(rem))
    remedies = geometry + [Remedy(f"reduce dt (now {dt:g} s)", "analysis.dt"),
                Remedy(f"allow more sub-step retries (max_halvings, now {integ.max_halvings})",
                       "analysis.max_halvings")]
    if code != NON_FINITE:
        remedies.append(Remedy(f"raise max_iter (now {integ.max_iter})", "analysis.max_iter"))
    if integ.rho_inf > 0:
        remedies.append(Remedy(f"add numerical damping (lower rho_inf, now {integ.rho_inf:g})",
                               "analysis.rho_inf"))
    remedies.append(Remedy("check the model for a singular configuration or loads and drive "
                           "laws that grow without bound"))
    return SimulationError(what, time=time, residual=residual, iterations=iterations,
                           remedies=remedies)


def simulate(model: Model, t_end: float, dt: float, *, integrator: GeneralizedAlpha | None = None,
             t0: float = 0.0, q0=None, qd0=None, save_every: int = 1, chunks: int = 1,
             progress: Callable[[float, int], None] | None = None,
             raise_on_failure: bool = True, assemble: bool = True,
             allow_redundant: bool = False, monitors: Monitors | None = Monitors(),
             initial: str = "undeformed") -> Solution:
    """Integrate the equations of motion from t0 to t_end with step dt.

    Args:
        model: a compiled `Model`.
        t_end, dt: end time and time step [s].
        integrator: `GeneralizedAlpha` settings (default ρ∞ = 0.9, modified Newton).
        t0: start time [s]; q0, qd0: full initial coordinates/speeds (default: the model's).
        save_every: keep every k-th step in the results.
        chunks: run the scan in this many pieces (for progress reporting; results identical).
        progress: called after each chunk with (t, steps done).
        raise_on_failure: raise `SimulationError` if a step fails (else the Solution carries the
            failure and the states up to it).
        assemble: close the loops first (positions and velocities of the free joint
            coordinates, from q0/qd0 as a guess; `flexlink.analyses.assembly.assemble`).
        allow_redundant: skip the redundancy and locking checks on the joint-coordinate block
            of the constraint Jacobian (e.g. a beam clamped at both ends, whose loop is closed by
            the elastic coordinates only).
        monitors: thresholds of the validity monitors evaluated after the run
            (`flexlink.results.monitors.Monitors`; None: no checks). Their findings are
            ``sol.warnings`` and are also emitted as `FlexlinkValidityWarning`s.
        initial: where the run starts (`flexlink.analyses.initial_state`): "undeformed" (the
            default: the elastic coordinates as given in q0, zero for straight unstressed
            links), "static" (elastic coordinates and the loops' dependent joint coordinates in
            static equilibrium under gravity and the loads at t0, the independent joint
            coordinates held at their initial values) or "steady" (open chains: the elastic
            coordinates in relative equilibrium at the initial speeds, e.g. a beam spinning at
            constant speed in its centrifugally stretched state). Elastic speeds start at zero
            for "static" and "steady".
    Returns:
        A `Solution` with the saved states (the initial state first), its validity warnings
        and energy balance.
    """
    release_programs_if_needed()
    check_settings(t0, t_end, dt, save_every)
    integ = integrator or GeneralizedAlpha()
    n_steps = step_count(t0, t_end, dt, save_every)
    q0 = model.p.q0 if q0 is None else jnp.asarray(q0, dtype=float)
    qd0 = model.p.qd0 if qd0 is None else jnp.asarray(qd0, dtype=float)
    model, q0, qd0 = start_model(model, t0, q0, qd0, assemble=assemble,
                                 allow_redundant=allow_redundant, initial=initial)
    st = initial_state_of(model, integ, asarray(t0, dtype=float), q0, qd0)
    lock_check = (model.top.n_constraints > 0 and not allow_redundant
                  and model.top.joint_lock_check)
    run = run_steps(model, integ, st, dt=dt, n_steps=n_steps, save_every=save_every,
                    lock_check=lock_check, chunks=chunks, progress=progress)
    carry = run.carry
    sol = Solution(model=model, t=run.t, q=run.q, qd=run.qd, qdd=run.qdd, lam=run.lam,
                   newton_iterations=run.its, steps=run.steps, dt=dt, code=int(carry.code),
                   integrator=integ, retried=run.retried, initial=initial)
    if int(carry.code) != OK:
        n_ok = int(np.searchsorted(run.t, float(carry.fail_t) - 0.5 * dt))
        sol = sol.truncated(n_ok)
        sol.failure = failure_error(model, int(carry.code), sol.q[-1],
                                    time=float(carry.fail_t), residual=float(carry.fail_res),
                                    iterations=int(carry.fail_it), dt=dt, integ=integ,
                                    allow_redundant=allow_redundant)
        if raise_on_failure:
            raise sol.failure
    sol.warnings, sol.energy_balance = check_validity(sol, monitors)
    emit(sol.warnings)
    return sol


def trajectory(model: Model, dt, n_steps: int, *, integrator: GeneralizedAlpha | None = None,
               t0=0.0, q0=None, qd0=None, adjoint=NoAdjoint()):
    """Pure, differentiable transient run: (t (n_steps+1,), q (n_steps+1, n_full), code).

    Traceable by `jax.jvp`/`jax.jit`/`jax.vmap` (physical parameters inside `model` may carry
    tangents); with `adjoint=flexlink.integrators.adjoint.ImplicitAdjoint()` also by
    `jax.grad`. The loops are not assembled here: give an assembled q0, q̇0. `code` is 0 when
    every step converged.
    """
    integ = integrator or GeneralizedAlpha()
    model = with_derived(model)
    q0 = model.p.q0 if q0 is None else q0
    qd0 = model.p.qd0 if qd0 is None else qd0
    st = initial_state(model, jnp.asarray(t0, dtype=float), q0, qd0, integ.layout(model))
    carry, (t, q, _, _, _) = _trajectory(model, integ, st, dt, n_steps, adjoint=adjoint)
    return t, q, carry.code
