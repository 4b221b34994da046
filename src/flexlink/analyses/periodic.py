"""The periodic steady state of a periodically driven mechanism, by shooting.

    orbit = flexlink.periodic_orbit(model, dt=T / 4000)      # T: the drives' period
    orbit.solution            # one period as a Solution (every output of a transient)
    orbit.monodromy           # ∂x(t0 + T)/∂x(t0), x = (q_I, q̇_I)

The unknowns are x = (q_I, q̇_I), the independent positions and speeds after the constraint
reduction (`periodic_map`); the period map P(x) = x(t0 + T) is one run of N = T/dt steps of
the integrator, and Newton solves P(x) − x = 0,

    (Φ − I) Δx = −(P(x) − x),     Φ = ∂P/∂x, the monodromy matrix,

with Φ from the run's own forward sensitivities (`jax.jacfwd` through the run, exact to the
step's Newton tolerance; not finite differences). Converged when ‖P(x) − x‖ is within `tol`
of the orbit's size: max |Δq_I| / max_t |q_I| and max |Δq̇_I| / max(max_t |q̇_I|,
max_t |q_I| / T) both ≤ tol (the floor: an orbit at rest is not measured by round-off speeds).

The orbit is that of the discrete solution, the same as the last period of a long transient
run with the same integrator and dt: the start state carries the integrator's own offsets from
the consistent state (`periodic_map.Offsets`: the index-3 drift of the dependent speeds, the
accelerations, and the generalized-α pseudo-acceleration a, which for ρ∞ < 1 lags q̈ by O(h)),
taken from the end of the previous period run (a Newton–Picard iteration: Newton on x, the
fixed point on the offsets). For ρ∞ < 1 the offsets' multipliers are the integrator's
spurious roots to the power N (|μ| ≤ about ρ∞^N: nil), so they settle in one period. At ρ∞ = 1
a consistent start keeps a = q̈ exactly and the spurious roots have |μ| = 1 (undamped): the
offsets keep what the first period gave them (a transient started consistently has the same).

First guess: the quasi-static running state at t0 (`running_state.quasi_static`), or the end
of a transient of `guess_periods` periods started from it (guess="transient"), which helps
where the periodic response is far from the quasi-static one (near a resonance).

Cost: each Newton iteration is one period run carrying 2 n_I tangents; a transient needs about
ln(tol / e0) / ln(ρ) periods to come as close, with e0 the guess's distance from the orbit and
ρ the largest |multiplier| (`PeriodicOrbit.transient_periods`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import jax.numpy as jnp
import numpy as np

from ..errors import ModelError, Problem, Remedy, SimulationError
from ..integrators.codes import OK, Code
from ..integrators.generalized_alpha import GeneralizedAlpha
from ..integrators.loop import WHOLE_RTOL
from ..model.model import Model
from ..results.solution import Solution
from ..runtime import release_programs_if_needed
from .initial_state import dependent_coordinates, elastic_coordinates
from .periodic_map import (Offsets, Reduction, discrete_monodromy_at, map_and_monodromy,
                           zero_offsets)
from .periods import drive_period

__all__ = ["PeriodicOrbit", "periodic_orbit", "discrete_monodromy", "GUESSES"]

#: the first guesses of the shooting
GUESSES = ("quasi_static", "transient", "given")


@dataclass(frozen=True)
class PeriodicOrbit:
    """The periodic steady state (module doc).

    solution: one period t0 … t0 + T as a `Solution` (initial = "periodic"; every output of a
        transient run, `to_dataset` writes it like one).
    monodromy: Φ = ∂x(t0 + T)/∂x(t0) (2n_I, 2n_I), order [q_I, q̇_I]: its eigenvalues are the
        Floquet multipliers of the discrete solution.
    coordinates: the independent coordinates I (indices into q_full); dependent: the loops'
        dependent joint coordinates D (reconstructed from g(q) = 0, Γ q̇ = 0).
    x: the periodic state (q_I, q̇_I) at t0 [m, rad, m/s, rad/s].
    period [s], dt [s], steps_per_period N, rho_inf, t0 [s], integrator: the settings.
    iterations: Newton corrections made; residuals: the relative ‖P(x) − x‖ of each period run
        (the first at the guess); converged: the last ≤ tol; tol.
    wall_time_s: wall time of the shooting [s] (first guess, compiles, period runs).
    period_runs: period runs made (each with its monodromy).
    spectral_radius: max |μ| of the monodromy (< 1: the orbit attracts).
    guess_distance: the first guess's relative distance from the orbit (the measure of tol).
    offsets: the integrator's offsets at the start (`periodic_map.Offsets`, numpy);
        offset_change: max |Δ offset| over the last period run (≈ 0: the full discrete state is
        periodic); template: the configuration that fixes the loops' assembly branch.
    model: the model run (redundant loop rows dropped, as `simulate` does).
    """

    solution: Solution
    monodromy: np.ndarray
    coordinates: tuple
    dependent: tuple
    x: np.ndarray
    period: float
    dt: float
    steps_per_period: int
    rho_inf: float
    t0: float
    integrator: Any
    iterations: int
    residuals: tuple
    converged: bool
    tol: float
    wall_time_s: float
    period_runs: int
    spectral_radius: float
    guess_distance: float
    offsets: Offsets
    offset_change: float
    template: np.ndarray
    model: Model

    def transient_periods(self, accuracy: float | None = None,
                          start_distance: float | None = None) -> float:
        """The periods a transient run needs to come within `accuracy` (default: tol) of the
        orbit from `start_distance` (default: the first guess's, `guess_distance`), estimated
        from the slowest decaying multiplier: ln(accuracy / e0) / ln(ρ), rounded up; inf where
        ρ ≥ 1 (the orbit does not attract), 0 where e0 ≤ accuracy."""
        acc = self.tol if accuracy is None else accuracy
        e0 = self.guess_distance if start_distance is None else start_distance
        if e0 <= acc:
            return 0.0
        if not self.spectral_radius < 1.0:
            return math.inf
        return float(math.ceil(math.log(acc / e0) / math.log(max(self.spectral_radius,
                                                                    1e-300))))

    @property
    def cost(self) -> dict:
        """The shooting against simulating to steady state: period runs of the shooting (each
        with 2 n_I tangents), the transient periods estimated to reach tol from the same
        guess, the wall time [s] and the Newton iterations."""
        return {"shooting_period_runs": self.period_runs,
                "shooting_wall_time_s": self.wall_time_s,
                "newton_iterations": self.iterations,
                "transient_periods_estimate": self.transient_periods(),
                "spectral_radius": self.spectral_radius}


def _problem(item, message, fix):
    return ModelError([Problem(item, message, fix)])


def steps_per_period(period: float, dt: float) -> int:
    """N = period / dt as a whole number; `ModelError` naming dt with the nearest dt that
    fits otherwise."""
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise _problem("dt", f"dt must be a finite number > 0, got {dt!r}",
                       "give the time step in s")
    n = period / dt
    k = max(1, round(n))
    if abs(n - k) > WHOLE_RTOL * max(1.0, n):
        near = sorted({max(1, math.floor(n)), math.ceil(n)})
        fits = " or ".join(f"{period / m:.10g} s ({m} steps)" for m in near)
        raise _problem("dt", f"the period T = {period:.10g} s is not a whole number of steps "
                       f"of dt = {dt:g} s (T/dt = {n:.6g}): a periodic orbit of the discrete "
                       "solution needs N = T/dt steps exactly", f"give dt = {fits}")
    return int(k)


def _period_of(model: Model, period) -> float:
    if period is None:
        try:
            period = drive_period(model, "period")
        except ModelError as exc:
            msg = exc.problems[0].message if getattr(exc, "problems", None) else str(exc)
            raise _problem("period", f"a periodic orbit {msg}",
                           "drive a joint at constant speed or harmonically, or give the "
                           "period of the forcing: period = … s") from None
    elif not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        raise _problem("period", f"period must be a finite number > 0, got {period!r}",
                       "give the period in s")
    _check_drives(model, float(period))
    return float(period)


def _check_drives(model: Model, T: float) -> None:
    """`ModelError` naming each drive that does not repeat over T [s]: constant_speed on a
    revolute joint repeats after 2π/|speed|, harmonic after 2π/frequency; every other law
    (spin_up, smooth_step, constant_speed on a prismatic joint, trajectories) does not."""
    from ..drives import ConstantSpeed, Harmonic

    problems = []
    for c, d in zip(model.top.prescribed, model.p.drives):
        n = {k: float(v) for k, v in d.numbers.items()}
        joint = next((jt for jt in model.top.joints if c in jt.coords), None)
        name = f"{getattr(joint, 'name', '?')}.drive"
        if d.law is ConstantSpeed and joint is not None and joint.type == "revolute":
            turns = T * abs(n["speed"]) / (2 * math.pi)
        elif d.law is Harmonic:
            turns = T * n["frequency"] / (2 * math.pi)
        else:
            problems.append(Problem(name, f"is a {d.law.__name__} drive, not periodic: the "
                                    "mechanism has no periodic steady state",
                                    "drive it at constant speed (revolute joint) or "
                                    "harmonically, or run a transient (flexlink.simulate)"))
            continue
        if abs(turns - round(turns)) > 1e-9 * max(1.0, turns):
            problems.append(Problem(name, f"does not repeat over the period T = {T:.9g} s "
                                    f"({turns:.6g} of its own periods)", "give a period that "
                                    "is a whole number of every drive's period"))
    if problems:
        raise ModelError(problems)


def _reduction(model: Model, q) -> Reduction:
    dep, indep = dependent_coordinates(model, q)
    ind = tuple(sorted(set(elastic_coordinates(model)) | set(indep)))
    if not ind:
        cuts = ", ".join(repr(model.top.joints[j].name) for j in model.top.cut_joints)
        raise _problem("periodic", "the mechanism has no independent coordinate left after "
                       f"the constraint reduction (loops closed by {cuts or 'no joint'} fix "
                       "every joint coordinate and no link is elastic): its motion is the "
                       "drives' kinematics, periodic by itself, with nothing to solve for",
                       "make a link elastic, or use flexlink.analyses.closure / "
                       "solve_kinematics for the rigid mechanism's motion")
    return Reduction(ind, tuple(dep))


def _first_guess(model, integ, guess, guess_periods, t0, period, dt, q0, qd0):
    """(q, q̇) (n_full,) of the first guess at t0 (module doc)."""
    from .running_state import quasi_static

    if guess == "given":                       # q_guess, q̇_guess themselves (continuation)
        return np.asarray(q0), np.asarray(qd0)
    st = quasi_static(model, t0, q0, qd0)
    if guess == "quasi_static":
        return np.asarray(st.q), np.asarray(st.qd)
    from .simulate import simulate

    sol = simulate(model, t0 + guess_periods * period, dt, integrator=integ, t0=t0,
                   q0=st.q, qd0=st.qd, save_every=steps_per_period(period, dt),
                   monitors=None, initial="quasi_static")
    return np.asarray(sol.q[-1]), np.asarray(sol.qd[-1])


def _relative(r, x_scale, n):
    return max(float(np.max(np.abs(r[:n]), initial=0.0)) / x_scale[0],
               float(np.max(np.abs(r[n:]), initial=0.0)) / x_scale[1])


def _not_converged(what, residuals, integ, dt, guess, max_iter, tol):
    rem = [Remedy("add damping to the elastic links (rayleigh_beta: a few % of critical on "
                  "the first mode) or numerical damping (lower rho_inf, now "
                  f"{integ.rho_inf:g})", "analysis.rho_inf"),
           Remedy('start from guess = "transient" with guess_periods = 5 or more',
                  "analysis.guess")]
    if guess == "transient":
        rem[-1] = Remedy("run more transient periods first (raise guess_periods)",
                         "analysis.guess_periods")
    rem += [Remedy(f"reduce dt (now {dt:g} s)", "analysis.dt"),
            Remedy(f"allow more Newton iterations (orbit_iterations in the model file, "
                   f"max_iter in Python; now {max_iter})", "analysis.orbit_iterations"),
            Remedy("check for a resonance: a drive harmonic near an elastic frequency, or "
                   "a parametric resonance (an unstable orbit, |multiplier| > 1, is found but "
                   "harder to reach), or change the drive speed")]
    if len(residuals) > 3 and max(residuals[-3:]) < 1e-6:     # stalled: the steps' noise
        rem.insert(0, Remedy(f"the residual stalls, at the time steps' own Newton tolerance "
                             f"or the period map's round-off (about 1e-10 of the speeds): "
                             f"loosen tol (now {tol:g}) or tighten the integrator (atol = "
                             f"{integ.atol:g}, rtol = {integ.rtol:g}; modified = false)",
                             "analysis.tol"))
    hist = ", ".join(f"{r:.2e}" for r in residuals)
    return SimulationError(f"{what} (relative ‖P(x) − x‖ per iteration: {hist})",
                           remedies=rem)


def periodic_orbit(model: Model, *, period: float | None = None, dt: float,
                   integrator: GeneralizedAlpha | None = None, t0: float = 0.0,
                   guess: str = "quasi_static", guess_periods: int = 0, tol: float = 1e-9,
                   max_iter: int = 20, q_guess=None, qd_guess=None,
                   save_every: int = 1, progress=None) -> PeriodicOrbit:
    """The periodic steady state of a periodically driven model by shooting (module doc).

    Args:
        model: a compiled `Model` with a periodic drive (or give `period`).
        period: the period T [s] (default: `periods.drive_period`, the drives' period).
        dt: time step [s]; T/dt must be a whole number N (the steps per period).
        integrator: `GeneralizedAlpha` settings (default as `simulate`: ρ∞ = 0.9).
        t0: the phase [s] where the orbit starts (its state x is that at t0).
        guess: "quasi_static" (the running state at t0), "transient" (the end of
            `guess_periods` periods of a run started quasi-static) or "given" (q_guess,
            qd_guess themselves, assembled: e.g. a neighbouring orbit's start, continuation).
        tol: the convergence test on ‖P(x) − x‖ relative to the orbit's size (module doc).
        max_iter: Newton iterations at most.
        q_guess, qd_guess: (n_full,) start of the loops' assembly and of the quasi-static
            state (default the model's initial state).
        save_every: keep every k-th step in the solution (N a multiple of it).
        progress: called after each period run with (Newton iteration, relative residual).
    Returns:
        A `PeriodicOrbit`.
    Raises:
        ModelError: no periodic drive and no period, dt that does not divide T, bad guess,
            no independent coordinate left after the loops' reduction.
        SimulationError: a step of a period run failed, or Newton did not converge (with the
            remedies: damping, a transient guess, a smaller dt, resonance).
    """
    release_programs_if_needed()
    started = time.perf_counter()
    from .simulate import start_model

    integ = integrator or GeneralizedAlpha()
    T = _period_of(model, period)
    n_steps = steps_per_period(T, dt)
    if guess not in GUESSES:
        raise _problem("guess", f"guess must be one of {GUESSES}, got {guess!r}",
                       'write guess = "quasi_static" or "transient" ("given" from Python)')
    if guess == "transient" and not (isinstance(guess_periods, int) and guess_periods >= 1):
        raise _problem("guess_periods", f'guess = "transient" needs guess_periods ≥ 1, got '
                       f"{guess_periods!r}", "give the transient periods run before the "
                       "shooting, e.g. guess_periods = 5")
    if not (isinstance(save_every, int) and save_every >= 1 and n_steps % save_every == 0):
        raise _problem("save_every", f"save_every must divide the {n_steps} steps per period, "
                       f"got {save_every!r}", "give a divisor of N, e.g. save_every = 1")
    if not (isinstance(max_iter, int) and max_iter >= 1) or not tol > 0:
        raise _problem("max_iter/tol", f"need max_iter ≥ 1 and tol > 0, got {max_iter!r}, "
                       f"{tol!r}", "e.g. max_iter = 20, tol = 1e-9")
    q0 = model.p.q0 if q_guess is None else jnp.asarray(q_guess, dtype=float)
    qd0 = model.p.qd0 if qd_guess is None else jnp.asarray(qd_guess, dtype=float)
    model, q0, qd0 = start_model(model, t0, q0, qd0, assemble=True, allow_redundant=False)
    red = _reduction(model, np.asarray(q0))
    q_g, qd_g = _first_guess(model, integ, guess, guess_periods, t0, T, dt, q0, qd0)
    ind = np.asarray(red.independent)
    n = ind.size
    x = np.concatenate([q_g[ind], qd_g[ind]])
    x_guess = x.copy()
    template = jnp.asarray(q_g)
    offsets = zero_offsets(model)
    residuals, iterations, runs = [], 0, 0
    while True:
        x_end, jac, off_end, out, code, gap = map_and_monodromy(
            model, integ, jnp.asarray(x), template, offsets, jnp.asarray(float(t0)),
            jnp.asarray(float(dt)), n_steps,
            save_every, red)
        runs += 1
        if int(code) != OK:
            raise SimulationError(f"a time step of the period run did not converge "
                                  f"({Code(int(code)).message}) at Newton iteration "
                                  f"{iterations} of the shooting",
                                  remedies=[Remedy(f"reduce dt (now {dt:g} s)", "analysis.dt"),
                                            Remedy("start from a closer guess "
                                                   '(guess = "transient")', "analysis.guess")])
        x_end, jac = np.asarray(x_end), np.asarray(jac)
        t, q, qd, qdd, lam = (np.asarray(v) for v in out)
        if not (np.all(np.isfinite(jac)) and np.all(np.isfinite(x_end))):
            raise SimulationError("the period map or its monodromy is not finite (NaN or inf)",
                                  remedies=[Remedy(f"reduce dt (now {dt:g} s)", "analysis.dt")])
        if float(gap) > 1e-8:
            raise SimulationError(f"the loops do not close at the shooting state (max |g| = "
                                  f"{float(gap):.2e})", iterations=iterations,
                                  remedies=[Remedy('start from guess = "transient"',
                                                   "analysis.guess")])
        q_scale = max(float(np.max(np.abs(q[:, ind]))), 1e-300)
        # speeds at least the orbit's size per period: an orbit at rest (a pendulum hanging
        # on a moving pivot) is not measured by its round-off speeds
        scale = (q_scale, max(float(np.max(np.abs(qd[:, ind]))), q_scale / T))
        r = x_end - x
        residuals.append(_relative(r, scale, n))
        change = float(max(np.max(np.abs(np.asarray(a) - np.asarray(b)), initial=0.0)
                           for a, b in zip(off_end, offsets)))
        if progress is not None:
            progress(iterations, residuals[-1])
        if residuals[-1] <= tol:
            break
        if iterations >= max_iter or not math.isfinite(residuals[-1]):
            raise _not_converged(f"the periodic orbit did not converge in {iterations} Newton "
                                 f"iterations", residuals, integ, dt, guess, max_iter, tol=tol)
        dx = np.linalg.solve(jac - np.eye(jac.shape[0]), -r)
        x = x + dx
        offsets = off_end
        iterations += 1
    sol = Solution(model=model, t=t, q=q, qd=qd, qdd=qdd, lam=lam.reshape(t.size, -1),
                   newton_iterations=np.zeros(t.size - 1, dtype=np.int64), steps=n_steps,
                   dt=float(dt), code=OK, integrator=integ, initial="periodic")
    rho = float(np.max(np.abs(np.linalg.eigvals(jac)), initial=0.0))
    return PeriodicOrbit(
        solution=sol, monodromy=jac, coordinates=red.independent, dependent=red.dependent,
        x=x, period=T, dt=float(dt), steps_per_period=n_steps, rho_inf=float(integ.rho_inf),
        t0=float(t0), integrator=integ, iterations=iterations, residuals=tuple(residuals),
        converged=True, tol=float(tol), wall_time_s=time.perf_counter() - started,
        period_runs=runs, spectral_radius=rho,
        guess_distance=_relative(x_guess - x, scale, n),
        offsets=Offsets(*(np.asarray(v) for v in offsets)), offset_change=change,
        template=np.asarray(template), model=model)


def discrete_monodromy(orbit: PeriodicOrbit):
    """The monodromy of the integrator's whole discrete state at the orbit's start:
    (Φ_z (4 n_free, 4 n_free), blocks) with z = (q_free, q̇_free, q̈_free, a) and blocks
    {"q", "qd", "qdd", "a": slice of rows/columns}; the "a" rows are the generalized-α
    pseudo-acceleration. Its eigenvalues are the physical multipliers (those of
    `orbit.monodromy`), zeros of the constraints and of q̈ (a function of the state), and the
    integrator's algorithmic multipliers (≈ the spurious root^N: nil for ρ∞ < 1, |μ| = 1 at
    ρ∞ = 1). One more compile and a run with 4 n_free tangents."""
    jac, code = discrete_monodromy_at(
        orbit.model, orbit.integrator, jnp.asarray(orbit.x), jnp.asarray(orbit.template),
        Offsets(*(jnp.asarray(v) for v in orbit.offsets)), jnp.asarray(float(orbit.t0)),
        jnp.asarray(float(orbit.dt)),
        orbit.steps_per_period, Reduction(orbit.coordinates, orbit.dependent))
    if int(code) != OK:
        raise SimulationError("a time step of the period run did not converge",
                              remedies=[Remedy("reduce dt", "analysis.dt")])
    nf = len(orbit.model.top.free)
    blocks = {k: slice(i * nf, (i + 1) * nf) for i, k in enumerate(("q", "qd", "qdd", "a"))}
    return np.asarray(jac), blocks
