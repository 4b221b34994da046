"""`flexlink periodic MODEL_FILE` (the file's periodic analysis: orbit, Floquet multipliers,
results file) and `flexlink stability MODEL_FILE --param PATH=start:stop:count` (a stability
chart over one or two parameters, as a sweep of that analysis, with its plot)."""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .cli import _console, app

__all__ = ["periodic", "stability", "run_periodic_command", "run_stability_command"]


def _periodic_analysis(console, path, analyses, name):
    """(key, settings) of the periodic analysis `name` (default the first), or None after
    printing why."""
    found = {k: a for k, a in analyses.items() if a.type == "periodic"}
    if name is not None and name in found:
        return name, found[name]
    if name is None and found:
        return next(iter(found.items()))
    console.print(f"{path}: error: " + (
        f"no periodic analysis called {name!r} (the file has: {', '.join(found) or 'none'})"
        if name is not None else "no [[analysis]] type = \"periodic\"; add one with dt "
        "(T/dt a whole number of steps per period), e.g.\n  [[analysis]]\n  type = "
        "\"periodic\"\n  dt = 2.0943951023931956e-4"), style="red", markup=False)
    return None


def _checked(console, path, analysis):
    """(mechanism, key, settings, model) of the file's periodic analysis, or an exit code."""
    from .errors import ModelError
    from .io.periodic_command import check
    from .io.runner import EXIT_INPUT, parse_checked, print_problems

    loaded = parse_checked(console, path)
    if loaded is None:
        return EXIT_INPUT
    found = _periodic_analysis(console, path, loaded.analyses, analysis)
    if found is None:
        return EXIT_INPUT
    key, a = found
    model = dict(loaded.models).get(a.formulation) or loaded.mechanism.compile(a.formulation)
    try:
        check(loaded.mechanism, model, a)
    except ModelError as exc:
        print_problems(console, path, [type(p)(f"analysis {key!r}: {p.item}", p.message, p.fix)
                                       for p in exc.problems])
        return EXIT_INPUT
    return loaded.mechanism, key, a, model


def run_periodic_command(console, model_file, analysis=None, output=None) -> int:
    """What `flexlink periodic` does: the file's periodic analysis (`analysis`, default the
    first) run and written to `output` (default <stem>_<name>.nc). Returns the exit code:
    0 done, 2 bad input, 3 the orbit failed."""
    from .io.periodic_command import run

    path = Path(model_file)
    got = _checked(console, path, analysis)
    if isinstance(got, int):
        return got
    mech, key, a, model = got
    console.print(f"{path}: periodic analysis {key!r}, formulation {a.formulation}",
                  markup=False)
    out = Path(output) if output is not None else Path(f"{path.stem}_{key}.nc")
    return run(console, path, mech, key, a, model, out)


def run_stability_command(console, model_file, params, *, analysis=None,
                          steps_per_period=None, plot=None, output=None) -> int:
    """What `flexlink stability` does: the chart of `params` ("PATH=start:stop:count", one or
    two) as a sweep of the file's periodic analysis (its integrator, guess, tolerances; each
    point's dt = its period / steps_per_period, default that of the file's T/dt), printed as
    the unstable ranges, written to `output` (default <stem>_stability.nc) and drawn to
    `plot`. Returns the exit code: 0 done, 2 bad input, 3 every point failed."""
    import math

    from .analyses.periods import drive_period
    from .analyses.stability_chart import parse_parameter_range, stability_chart
    from .errors import ModelError, Problem, SimulationError
    from .io.netcdf import write_results
    from .io.runner import EXIT_FAILED, EXIT_INPUT, EXIT_OK, print_problems

    path = Path(model_file)
    if not 1 <= len(params) <= 2:
        console.print("error: give one or two --param PATH=start:stop:count, e.g. --param "
                      "crank_joint.drive.speed=100:1500:29", style="red", markup=False)
        return EXIT_INPUT
    got = _checked(console, path, analysis)
    if isinstance(got, int):
        return got
    mech, key, a, model = got
    try:
        grid = dict(parse_parameter_range(p) for p in params)
        if len(grid) != len(params):
            raise ModelError([Problem("--param", "names the same parameter twice",
                                      "give two different parameters")])
        T0 = float(a.period) if a.period is not None else drive_period(model, "period")
        n = int(steps_per_period) if steps_per_period else int(round(T0 / a.dt))
        total = math.prod(v.size for v in grid.values())
        console.print(f"{path}: stability chart of {', '.join(grid)} ({total} points) as a "
                      f"sweep of analysis {key!r}: {n} steps per period, rho_inf = "
                      f"{a.rho_inf:g}", markup=False)

        def progress(k, total, point, res):
            vals = ", ".join(f"{p} = {v:.6g}" for p, v in point.items())
            text = "no orbit" if res is None else f"max |μ| = {res.largest:.9g} {res.verdict}"
            console.print(f"  [{k + 1}/{total}] {vals}: {text}", markup=False)

        chart = stability_chart(mech, grid, steps_per_period=n, period=a.period,
                                integrator=a.integrator(), formulation=a.formulation,
                                floquet_tol=a.floquet_tol, progress=progress,
                                guess=a.guess, guess_periods=a.guess_periods, tol=a.tol,
                                max_iter=a.orbit_iterations)
    except ModelError as exc:
        print_problems(console, path, exc.problems)
        return EXIT_INPUT
    except SimulationError as exc:
        console.print(f"  FAILED: {exc}", style="bold red", markup=False)
        return EXIT_FAILED
    rows = [()] if len(grid) == 1 else [(j,) for j in range(chart.values[1].size)]
    unit = f" {chart.units[0]}" if chart.units[0] else ""
    for r in rows:
        where = "" if not r else f" at {chart.parameters[1]} = {chart.values[1][r[0]]:.6g}"
        ranges = chart.unstable_ranges(r)
        text = ", ".join(f"{lo:.6g}…{hi:.6g}{unit}" for lo, hi in ranges) or "none"
        console.print(f"  unstable {chart.parameters[0]}{where}: {text}", markup=False)
    if chart.failures:
        console.print(f"  {len(chart.failures)} point(s) gave no orbit (NaN in the file)",
                      style="yellow", markup=False)
        for idx, msg in list(chart.failures.items())[:5]:
            vals = ", ".join(f"{p} = {v[i]:.6g}" for p, v, i in zip(chart.parameters,
                                                                   chart.values, idx))
            console.print(f"    {vals}: {msg.splitlines()[0][:160]}", markup=False)
    out = Path(output) if output is not None else Path(f"{path.stem}_stability.nc")
    ds = chart.to_dataset()
    ds.attrs["model_file"] = str(path)
    console.print(f"  chart: {write_results(ds, out)} ({chart.wall:.3g} s)", markup=False)
    if plot is not None:
        from .viz.stability_plot import plot_stability_chart

        plot_stability_chart(chart, plot)
        console.print(f"  plot: {plot}", markup=False)
    return EXIT_OK


@app.command()
def periodic(model_file: Path = typer.Argument(..., metavar="MODEL_FILE",
                                               help="model file (TOML) with an [[analysis]] "
                                               "type = \"periodic\""),
             analysis: Optional[str] = typer.Option(None, "--analysis", help="the periodic "
                                                    "analysis to run (default: the first)"),
             output: Optional[Path] = typer.Option(None, "-o", "--output", help="results "
                                                   "file (default <stem>_<name>.nc)")):
    """The periodic steady state of a model file's periodic analysis (shooting) and its
    Floquet stability: Newton iterations, largest |μ| and verdict, the integrator's own
    damping apart, the cost against a transient; writes the orbit (one period) as a results
    file with the multipliers. Exit code 0: done; 2: bad input; 3: the orbit failed."""
    raise typer.Exit(run_periodic_command(_console(), model_file, analysis, output))


@app.command()
def stability(model_file: Path = typer.Argument(..., metavar="MODEL_FILE",
                                                help="model file (TOML) with an [[analysis]] "
                                                "type = \"periodic\""),
              param: list[str] = typer.Option(..., "--param", metavar="PATH=START:STOP:COUNT",
                                              help="a parameter and its evenly spaced values, "
                                              "e.g. crank_joint.drive.speed=100:1500:29 "
                                              "(once or twice)"),
              analysis: Optional[str] = typer.Option(None, "--analysis", help="the periodic "
                                                     "analysis swept (default: the first)"),
              steps_per_period: Optional[int] = typer.Option(
                  None, "--steps-per-period", help="steps per period at every point "
                  "(default: the analysis' T/dt)"),
              plot: Optional[Path] = typer.Option(None, "--plot", help="draw the chart "
                                                  "(.png, .svg, .pdf)"),
              output: Optional[Path] = typer.Option(None, "-o", "--output", help="chart file "
                                                    "(default <stem>_stability.nc)")):
    """A stability chart: the largest Floquet multiplier of the periodic orbit over one or
    two parameters, the unstable ranges printed, the chart written (NetCDF) and drawn.
    Exit code 0: done; 2: bad input; 3: no point gave an orbit."""
    raise typer.Exit(run_stability_command(_console(), model_file, param, analysis=analysis,
                                           steps_per_period=steps_per_period, plot=plot,
                                           output=output))
