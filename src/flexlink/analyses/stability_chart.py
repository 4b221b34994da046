"""A stability chart: the periodic orbit and its Floquet multipliers over a grid of one or two
parameters (e.g. crank speed × rod diameter), as a sweep of the periodic analysis.

    chart = flexlink.stability_chart(
        mech, {"crank_joint.drive.speed": np.linspace(100, 1500, 57)},
        steps_per_period=200, integrator=flexlink.GeneralizedAlpha(rho_inf=0.9))
    chart.unstable_ranges()        # [(lo, hi), ...] of the parameter where max |μ| > 1

Each grid point is one `periodic_orbit` (`flexlink.analyses.periodic`) and one `floquet`
(`flexlink.analyses.floquet`) of the mechanism with the parameters set
(`flexlink.parameters.with_parameters`). The step of each point is its period over
`steps_per_period` (the drive period T changes with a speed; a fixed step count keeps one
step program for the whole chart), or a fixed `dt`. A point whose orbit does not converge is
kept as NaN with its message (`failures`); the chart fails only when every point fails.
"""
from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from ..errors import ModelError, Problem, SimulationError
from ..parameters import _resolve, check_parameters, with_parameters

__all__ = ["StabilityChart", "stability_chart", "parse_parameter_range"]

_RANGE = re.compile(r"^\s*([^=\s]+)\s*=\s*([^:]+):([^:]+):([^:]+)\s*$")


def parse_parameter_range(text: str, item: str = "--param") -> tuple[str, np.ndarray]:
    """(path, values) of "PATH=start:stop:count" (count ≥ 2 evenly spaced values, start and
    stop included). Raises `ModelError` naming `item` for malformed text."""
    m = _RANGE.match(text)
    fix = 'write PATH=start:stop:count, e.g. "crank_joint.drive.speed=100:1500:29"'
    if not m:
        raise ModelError([Problem(item, f"{text!r} is not PATH=start:stop:count", fix)])
    path, a, b, n = m.groups()
    try:
        start, stop, count = float(a), float(b), int(n)
    except ValueError:
        raise ModelError([Problem(item, f"{text!r}: start and stop must be numbers and "
                                  "count an integer", fix)]) from None
    if not (math.isfinite(start) and math.isfinite(stop)) or start == stop:
        raise ModelError([Problem(item, f"{text!r}: start and stop must be finite and "
                                  "different", fix)])
    if not 2 <= count <= 10000:
        raise ModelError([Problem(item, f"{text!r}: count must be 2 to 10000, got {count}",
                                  fix)])
    return path, np.linspace(start, stop, count)


@dataclass(frozen=True)
class StabilityChart:
    """The chart (module doc). parameters: the paths; values: one array per path; units;
    largest: max |μ| per grid point (grid shape, NaN where the orbit failed); physical: that
    multiplier's |μ| over the integrator's own amplification (`FloquetResult.
    physical_modulus`); verdict: 'stable' | 'unstable' | 'marginal' | 'failed'; iterations:
    Newton iterations of each orbit; period [s] of each point; steps_per_period, rho_inf;
    failures: {grid index: message}; results: the `FloquetResult` of each point (None where
    it failed); wall [s]: the time the chart took."""

    parameters: tuple
    values: tuple
    units: tuple
    largest: np.ndarray
    physical: np.ndarray
    verdict: np.ndarray
    iterations: np.ndarray
    period: np.ndarray
    steps_per_period: np.ndarray
    rho_inf: float
    failures: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict, repr=False)
    wall: float = 0.0

    @property
    def unstable(self) -> np.ndarray:
        """Boolean grid: the points whose verdict is 'unstable'."""
        return self.verdict == "unstable"

    def unstable_ranges(self, index: Sequence[int] = ()) -> list[tuple[float, float]]:
        """The ranges (first, last unstable grid value) of the first parameter where the
        orbit is unstable, along the row `index` of the other parameter (none for a 1D
        chart). Each range is resolved to one grid spacing."""
        row = self.unstable[(slice(None),) + tuple(index)]
        x = self.values[0]
        out, start = [], None
        for k, u in enumerate(list(row) + [False]):
            if u and start is None:
                start = k
            elif not u and start is not None:
                out.append((float(x[start]), float(x[k - 1])))
                start = None
        return out

    def to_dataset(self):
        """The chart as an `xarray.Dataset`: largest_multiplier, physical_multiplier,
        unstable, iterations, period on the parameter grid (coordinates named by path)."""
        import xarray as xr

        dims = tuple(p.replace(".", "_").replace("[", "_").replace("]", "")
                     for p in self.parameters)
        coords = {d: xr.Variable(d, v, {"parameter": p, "units": u})
                  for d, v, p, u in zip(dims, self.values, self.parameters, self.units)}
        ds = xr.Dataset({
            "largest_multiplier": (dims, self.largest, {"units": "1", "long_name":
                                                        "largest Floquet |μ|"}),
            "physical_multiplier": (dims, self.physical, {"units": "1", "long_name":
                                                          "|μ| / integrator amplification"}),
            "unstable": (dims, self.unstable.astype(np.int8)),
            "iterations": (dims, self.iterations),
            "period": (dims, self.period, {"units": "s"}),
            "steps_per_period": (dims, self.steps_per_period)}, coords=coords)
        ds.attrs.update(analysis="stability_chart", rho_inf=self.rho_inf,
                        parameters=", ".join(self.parameters), failed_points=len(self.failures))
        return ds


def _is_integer(mech, path: str) -> bool:
    v = _resolve(mech, path)[1]
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _grid(mech, parameters: Mapping[str, Sequence[float]]):
    if not isinstance(parameters, Mapping) or not 1 <= len(parameters) <= 2:
        raise ModelError([Problem("stability_chart", "give one or two parameters as {path: "
                                  "values}", "e.g. {'crank_joint.drive.speed': "
                                  "np.linspace(100, 1500, 29)}")])
    check_parameters(mech, list(parameters))
    values = []
    for p, v in parameters.items():
        arr = np.atleast_1d(np.asarray(v, dtype=float))
        if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
            raise ModelError([Problem(p, "its values must be a non-empty 1-D array of finite "
                                      "numbers", "give e.g. np.linspace(start, stop, count)")])
        if _is_integer(mech, p) and not np.all(arr == arr.round()):
            raise ModelError([Problem(p, "is an integer parameter: give whole numbers",
                                      "round the values")])
        values.append(arr)
    return values


def _neighbour_start(idx: tuple, orbits: dict):
    """The start (q, q̇) of the converged orbit next to grid point idx (the previous value of
    the first parameter, else of the last), or None."""
    for axis in (0, len(idx) - 1):
        if idx[axis] > 0:
            prev = idx[:axis] + (idx[axis] - 1,) + idx[axis + 1:]
            if prev in orbits:
                return orbits[prev]
    return None


def stability_chart(mechanism, parameters: Mapping[str, Sequence[float]], *,
                    steps_per_period: int | None = None, dt: float | None = None,
                    period: float | None = None, integrator=None,
                    formulation: str = "coupled", floquet_tol: float = 1e-6,
                    orbit: Callable | None = None, progress: Callable | None = None,
                    continuation: bool = True, **orbit_options) -> StabilityChart:
    """Periodic orbit + Floquet over a grid of one or two parameters (module doc).

    mechanism: a `Mechanism`; parameters: {path: values} (one or two); steps_per_period N
    (each point's dt = T/N) or dt [s] (one of the two); period [s]: default each point's
    drive period (`flexlink.analyses.periods.drive_period`); integrator: a
    `GeneralizedAlpha`; floquet_tol: the |μ| = 1 band of the verdict; orbit: the periodic-orbit
    function (default `flexlink.analyses.periodic.periodic_orbit`), called as
    orbit(model, period=T, dt=dt, integrator=..., **orbit_options) (e.g. tol,
    guess, guess_periods of `periodic_orbit`); progress(k, total,
    values, FloquetResult | None): called after each point. continuation: start each point's
    shooting from the orbit of its converged neighbour on the grid (the previous value of the
    first parameter, else of the last), and from the file's guess only where that fails:
    Newton then follows the orbit into unstable ranges (|μ| > 1) and through forced
    resonances a quasi-static guess does not reach (natural-parameter continuation; a fold,
    multiplier +1, still ends the branch). Returns a `StabilityChart`."""
    import time

    from ..integrators.generalized_alpha import GeneralizedAlpha
    from ..model.parameter_units import parameter_unit
    from .floquet import floquet
    from .periods import drive_period

    if (steps_per_period is None) == (dt is None):
        raise ModelError([Problem("stability_chart", "give either steps_per_period or dt",
                                  "steps_per_period=200 keeps one step program for the chart")])
    if steps_per_period is not None and int(steps_per_period) < 4:
        raise ModelError([Problem("steps_per_period", f"must be ≥ 4, got {steps_per_period}",
                                  "take 100 or more steps per period")])
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise ModelError([Problem("dt", f"must be a finite number > 0 [s], got {dt}",
                                  "give the time step in s")])
    values = _grid(mechanism, parameters)
    paths = tuple(parameters)
    integ = integrator or GeneralizedAlpha()
    if orbit is None:
        from .periodic import periodic_orbit as orbit
    shape = tuple(v.size for v in values)
    largest, physical = np.full(shape, np.nan), np.full(shape, np.nan)
    iterations, periods = np.zeros(shape, dtype=int), np.full(shape, np.nan)
    steps = np.zeros(shape, dtype=int)
    verdict = np.full(shape, "failed", dtype=object)
    failures, results, orbits = {}, {}, {}
    t_start = time.perf_counter()
    for k, idx in enumerate(itertools.product(*(range(n) for n in shape))):
        point = {p: values[j][i] for j, (p, i) in enumerate(zip(paths, idx))}
        point = {p: (int(round(v)) if _is_integer(mechanism, p) else float(v))
                 for p, v in point.items()}
        res = None
        try:
            model = with_parameters(mechanism, point).compile(formulation)
            T = float(period) if period is not None else drive_period(model, "stability_chart")
            h = T / int(steps_per_period) if dt is None else float(dt)
            orb = None
            start = _neighbour_start(idx, orbits) if continuation else None
            if start is not None:
                try:
                    orb = orbit(model, period=T, dt=h, integrator=integ,
                                **{**orbit_options, "guess": "given", "q_guess": start[0],
                                   "qd_guess": start[1]})
                except SimulationError:
                    orb = None
            if orb is None:
                orb = orbit(model, period=T, dt=h, integrator=integ, **orbit_options)
            sol = getattr(orb, "solution", None)
            if sol is not None:
                orbits[idx] = (np.asarray(sol.q[0]), np.asarray(sol.qd[0]))
            res = floquet(orb, tol=floquet_tol)
            largest[idx], verdict[idx] = res.largest, res.verdict
            physical[idx] = res.physical_modulus[0] if res.physical_modulus.size else np.nan
            iterations[idx] = int(getattr(orb, "iterations", 0))
            periods[idx], steps[idx] = T, res.steps_per_period
            results[idx] = res
        except SimulationError as exc:
            failures[idx] = str(exc)
        if progress is not None:
            progress(k, int(np.prod(shape)), point, res)
    if len(failures) == int(np.prod(shape)):
        first = next(iter(failures.values()))
        raise SimulationError(f"stability_chart: no grid point gave a periodic orbit (the "
                              f"first: {first})", remedy="check the periodic analysis at one "
                              "point first (flexlink periodic), then sweep")
    return StabilityChart(paths, tuple(values), tuple(parameter_unit(mechanism, p)
                                                       for p in paths),
                          largest, physical, verdict.astype(str), iterations, periods, steps,
                          float(integ.rho_inf), failures, results,
                          time.perf_counter() - t_start)
