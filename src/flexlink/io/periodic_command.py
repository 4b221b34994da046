"""[[analysis]] type = "periodic" of a model file: the periodic steady state by shooting
(`flexlink.analyses.periodic.periodic_orbit`) with its Floquet stability
(`flexlink.analyses.floquet`); its schema, check and run (registered in `flexlink.io.studies`),
used by `flexlink run` and `flexlink periodic`.

    [[analysis]]
    type = "periodic"
    dt = 2.0943951023931956e-4      # the period T = 2π/30 s over 200 steps (T/dt whole)
    rho_inf = 0.9
    floquet = true

The results file is that of a transient over one period (every output) plus the multipliers:
floquet_multiplier_real/_imag, floquet_modulus, floquet_algorithmic (the integrator's own
amplification at each multiplier's frequency), floquet_frequency [Hz],
floquet_damping_ratio, floquet_mode_real/_imag ([δq; δq̇] in full coordinates), and as
attributes the largest |μ|, the verdict, ρ∞, the steps per period and the shooting's cost.
"""
from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, create_model

from ..keys import key
from .schema import INTEGRATOR_KEYS, TransientS, _AnalysisS

__all__ = ["PeriodicS", "check", "run", "periodic_problems", "floquet_variables"]

Pos = Annotated[float, Field(gt=0)]


class _PeriodicBase(_AnalysisS):
    """Periodic steady state (`flexlink.periodic_orbit`): shooting with Newton on the
    independent positions and speeds over one period T, the monodromy from the run's own
    forward derivatives, and its Floquet multipliers (`flexlink.floquet`); the integrator's
    keys as in a transient analysis. The orbit is written like a transient over one period,
    with the multipliers."""

    type: Literal["periodic"] = key(unit="", doc="the analysis type")
    period: Pos | None = key(None, unit="s", default_text="the drives' period",
                             doc="the period T of the orbit: by default that of the periodic "
                             "drives (2π/|speed| of constant_speed on a revolute joint, "
                             "2π/frequency of harmonic; with several, the longest)")
    dt: Pos = key(unit="s", doc="the time step: T/dt must be a whole number N, the steps per "
                  "period (to a relative 1e-9)")
    save_every: Annotated[int, Field(ge=1)] = key(1, unit="-", doc="keep every N-th step of "
                                                   "the period in the results (a divisor of "
                                                   "the steps per period)")
    guess: Literal["quasi_static", "transient"] = key(
        "quasi_static", unit="", doc="the first guess of the shooting: the quasi-static "
        "running state at t = 0, or the end of guess_periods periods of a transient started "
        "from it (for orbits far from quasi-static, e.g. near a resonance)")
    guess_periods: Annotated[int, Field(ge=0, le=1000)] = key(
        0, unit="-", doc="periods of transient run for guess = \"transient\"")
    tol: Annotated[float, Field(gt=0, lt=1)] = key(1e-9, unit="-", doc="the shooting's "
                                                   "convergence test: ‖x(T) − x(0)‖ relative "
                                                   "to the orbit's size")
    orbit_iterations: Annotated[int, Field(ge=1, le=200)] = key(
        20, unit="-", doc="Newton iterations of the shooting at most")
    floquet: bool = key(True, unit="", doc="the Floquet multipliers of the orbit: largest "
                        "|μ| and a stability verdict, the integrator's own damping of each "
                        "reported apart")
    floquet_tol: Annotated[float, Field(gt=0, lt=1)] = key(
        1e-6, unit="-", doc="|μ| within 1 ± floquet_tol is called marginal (neither stable "
        "nor unstable)")

    def integrator(self):
        """The `GeneralizedAlpha` of these settings."""
        from ..integrators.generalized_alpha import GeneralizedAlpha

        return GeneralizedAlpha(**{k: getattr(self, k) for k in INTEGRATOR_KEYS})


#: the schema class: the keys above and the integrator's keys of a transient analysis
PeriodicS = create_model(
    "PeriodicS", __base__=_PeriodicBase, __module__=__name__,
    **{k: (TransientS.model_fields[k].annotation, TransientS.model_fields[k])
       for k in INTEGRATOR_KEYS})
PeriodicS.__doc__ = _PeriodicBase.__doc__


def _drive_problems(model, T: float) -> list:
    """One Problem per drive that is not periodic with period T."""
    from ..drives import ConstantSpeed, Harmonic
    from ..errors import Problem

    out = []
    for c, d in zip(model.top.prescribed, model.p.drives):
        n = {k: float(v) for k, v in d.numbers.items()}
        joint = next((jt for jt in model.top.joints if c in jt.coords), None)
        name = getattr(joint, "name", "?")
        revolute = joint is not None and joint.type == "revolute"
        if d.law is ConstantSpeed and revolute:
            turns = T * abs(n["speed"]) / (2 * math.pi)
        elif d.law is Harmonic:
            turns = T * n["frequency"] / (2 * math.pi)
        else:
            kind = "constant_speed on a prismatic joint" if d.law is ConstantSpeed else \
                d.law.__name__
            out.append(Problem(f"{name}.drive", f"is a {kind} drive: not periodic, so the "
                               "mechanism has no periodic steady state",
                               "drive it with constant_speed (revolute joint) or harmonic, or "
                               "run a transient analysis instead"))
            continue
        if turns == 0.0 or abs(turns - round(turns)) > 1e-9 * max(1.0, turns):
            out.append(Problem(f"{name}.drive", f"does not repeat over the period T = {T:.9g} "
                               f"s ({turns:.6g} of its own periods)", "give a period that "
                               "is a whole number of every drive's period, or drives of "
                               "commensurate speeds"))
    return out


def periodic_problems(model, a) -> list:
    """The problems of a periodic analysis `a` for compiled `model`: no periodic drive, a
    drive that does not repeat over the period, T/dt not whole, save_every not a divisor."""
    from ..analyses.periods import drive_period
    from ..errors import ModelError, Problem

    if a.period is None:
        try:
            T = drive_period(model, "period")
        except ModelError as exc:
            return [Problem("period", exc.problems[0].message, "give period = T [s] or a "
                            "periodic drive (constant_speed on a revolute joint, harmonic)")]
    else:
        T = float(a.period)
    out = _drive_problems(model, T)
    n = T / a.dt
    if abs(n - round(n)) > 1e-9 * n or round(n) < 1:
        lo, hi = max(1, math.floor(n)), math.ceil(n)
        out.append(Problem("dt", f"the period T = {T:.12g} s is not a whole number of steps "
                           f"(T/dt = {n:.9g})", f"dt = T/{hi} = {T / hi:.12g} s or T/{lo} = "
                           f"{T / lo:.12g} s"))
    elif round(n) % a.save_every:
        out.append(Problem("save_every", f"{a.save_every} does not divide the {round(n)} "
                           "steps per period", "take a divisor of the steps per period"))
    return out


def check(mech, model, a) -> None:
    """Raise one `ModelError` listing the problems of `periodic_problems`."""
    from ..errors import ModelError

    problems = periodic_problems(model, a)
    if problems:
        raise ModelError(problems)


def floquet_variables(res) -> dict:
    """The results-file variables and attributes of a `FloquetResult` (module doc)."""
    import numpy as np

    mu = np.asarray(res.multipliers)
    d = ("multiplier",)
    var = {"floquet_multiplier_real": (d, mu.real, {"units": "1"}),
           "floquet_multiplier_imag": (d, mu.imag, {"units": "1"}),
           "floquet_modulus": (d, np.abs(mu), {"units": "1", "long_name": "|μ|"}),
           "floquet_algorithmic": (d, res.algorithmic, {"units": "1", "long_name":
                                   "the integrator's amplification at the multiplier's "
                                   "frequency over one period"}),
           "floquet_frequency": (d, res.frequency_hz, {"units": "Hz"}),
           "floquet_damping_ratio": (d, res.damping_ratio, {"units": "1"}),
           "floquet_mode_real": (d + ("floquet_state",), res.modes.T.real, {}),
           "floquet_mode_imag": (d + ("floquet_state",), res.modes.T.imag, {})}
    attrs = {"floquet_largest_multiplier": float(res.largest),
             "floquet_verdict": res.verdict, "floquet_tol": res.tol,
             "floquet_rho_inf": res.rho_inf, "floquet_steps_per_period": res.steps_per_period,
             "floquet_spurious_max": float(np.max(np.abs(res.spurious), initial=0.0))}
    return {"variables": var, "attrs": attrs}


def print_floquet(console, res, n: int = 6) -> None:
    """The Floquet summary and the largest multipliers as a table."""
    from rich.table import Table

    console.print("  " + res.summary().replace("\n", "\n  "), markup=False)
    tab = Table("|μ|", "|μ| / integrator", "integrator", "f [Hz]", "ζ", "μ")
    for r in res.table()[:n]:
        tab.add_row(f"{r['modulus']:.9g}", f"{r['physical_modulus']:.9g}",
                    f"{r['algorithmic']:.9g}", f"{r['frequency_hz']:.6g}",
                    f"{r['damping_ratio']:+.3e}", f"{r['mu']:.6g}")
    console.print(tab)


def print_orbit(console, orb) -> None:
    """Newton iterations, the residual and the cost against a transient to steady state."""
    cost = orb.cost
    res = orb.residuals[-1] if orb.residuals else float("nan")
    console.print(f"  periodic orbit: T = {orb.period:.9g} s, {orb.steps_per_period} steps "
                  f"per period (dt = {orb.dt:.6g} s, rho_inf = {orb.rho_inf:g}), "
                  f"{len(orb.coordinates)} independent coordinates", markup=False)
    console.print(f"  Newton: {orb.iterations} iterations, ‖x(T) − x(0)‖ = {res:.3e} "
                  f"(relative, tol {orb.tol:g}), {orb.period_runs} period runs with "
                  f"{2 * len(orb.coordinates)} tangents each, {orb.wall_time_s:.3g} s",
                  markup=False)
    tp = cost["transient_periods_estimate"]
    tp_text = ("never (the orbit does not attract: max |μ| ≥ 1)" if math.isinf(tp) else
               f"about {tp:.0f} periods ({tp * orb.steps_per_period:.0f} steps)")
    console.print(f"  cost against a transient: a transient from the same guess reaches "
                  f"the same accuracy after {tp_text}; the shooting ran "
                  f"{orb.period_runs} periods", markup=False)


def run(console, path, mech, key_, a, model, out_path) -> int:
    """`flexlink run` of a periodic analysis (module doc): prints the orbit, the cost and the
    Floquet summary, writes the results file; returns the exit code (0 done, 3 failed). The
    caller has run `check`."""
    from ..analyses.floquet import floquet
    from ..analyses.periodic import periodic_orbit
    from ..errors import ModelError, SimulationError
    from ..results.dataset import to_dataset
    from .netcdf import write_results
    from .runner import EXIT_FAILED, EXIT_OK, _toml

    try:
        orb = periodic_orbit(model, period=a.period, dt=a.dt, integrator=a.integrator(),
                             guess=a.guess, guess_periods=a.guess_periods, tol=a.tol,
                             max_iter=a.orbit_iterations, save_every=a.save_every)
        print_orbit(console, orb)
        res = floquet(orb, tol=a.floquet_tol) if a.floquet else None
    except (SimulationError, ModelError) as exc:
        console.print(f"  FAILED: {exc}", style="bold red", markup=False)
        return EXIT_FAILED
    ds = to_dataset(orb.solution, mech, model_file=path, model_toml=_toml(mech),
                    analysis=key_)
    ds.attrs.update(period=orb.period, steps_per_period=orb.steps_per_period,
                    rho_inf=orb.rho_inf, newton_iterations=orb.iterations,
                    converged=int(orb.converged), shooting_period_runs=orb.period_runs,
                    shooting_wall_time_s=orb.wall_time_s,
                    transient_periods_estimate=float(orb.cost["transient_periods_estimate"]))
    if res is not None:
        print_floquet(console, res)
        extra = floquet_variables(res)
        for name, (dims, values, attrs) in extra["variables"].items():
            ds[name] = (dims, values, attrs)
        ds.attrs.update(extra["attrs"])
    p = write_results(ds, out_path)
    console.print(f"  results: {p}", markup=False)
    return EXIT_OK
