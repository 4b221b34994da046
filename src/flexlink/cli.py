"""The `flexlink` command line (typer). A thin layer over the Python API."""
from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Literal, Optional

import typer

from ._version import __version__

# plain help (no Rich markup: help texts hold brackets such as [s] and [[analysis]])
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None)
Formulation = Literal["coupled", "simplified", "linear", "rigid"]


def _print_version(value: bool):
    if value:
        typer.echo(f"flexlink {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_print_version,
                                       is_eager=True, help="print the version and exit")):
    """flexlink: dynamics of mechanisms with elastic links (finite elements + Kane's method,
    JAX)."""


@app.command()
def bench(case: str = typer.Argument(..., metavar="CASE", help="benchmark name: spin_up_beam, "
                                     "rotating_cantilever_frequencies, slider_crank_flexible"),
          as_json: bool = typer.Option(False, "--json", help="print one JSON object per line "
                                       "on stdout (logs go to stderr)"),
          csv_path: Optional[Path] = typer.Option(None, "--csv", help="write the time series "
                                                  "of the measured outputs to this CSV file"),
          elements: Optional[int] = typer.Option(None, "--elements", help="elements per elastic "
                                                 "link (default: the case's)"),
          dt: Optional[float] = typer.Option(None, "--dt", help="time step [s]"),
          sets: list[str] = typer.Option([], "--set", metavar="KEY=VALUE", help="override a "
                                         "[parameters] or [drive] key of the case file "
                                         "(repeatable)"),
          formulation: Formulation = typer.Option("coupled", "--formulation",
                                                  help="the equations (see the model-file "
                                                  "reference, [[analysis]] formulation)"),
          peer: Optional[str] = typer.Option(None, "--peer", help="also run the case in a peer "
                                             "code (exudyn) in its own process and print ratios")):
    """Run a bundled public benchmark and report accuracy against its reference and cost."""
    from .benchmarks import CASES, run_case
    from .benchmarks.peer import finite, parse_sets
    from .errors import FlexlinkError

    if case not in CASES:
        typer.echo(f"error: unknown case {case!r}; known: {', '.join(CASES)}", err=True)
        raise typer.Exit(2)
    try:
        overrides = parse_sets(sets)
        rec = run_case(case, elements=elements, dt=dt, overrides=overrides,
                       formulation=formulation, series=csv_path is not None)
    except (KeyError, typer.BadParameter, FlexlinkError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)
    series = rec.pop("series", None)
    if csv_path is not None and series is not None:
        keys = list(series)
        with open(csv_path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(keys)
            for row in zip(*(series[k] for k in keys)):
                w.writerow(row)
    lines = [rec]
    if peer is not None:
        peer_rec = _run_peer(peer, case, elements, dt, sets)
        lines.append(peer_rec)
        if peer_rec.get("us_per_step") and rec.get("us_per_step"):
            lines.append({"case": case, "ratio": f"flexlink/{peer}",
                          "us_per_step_ratio": rec["us_per_step"] / peer_rec["us_per_step"],
                          "peak_rss_ratio": rec["peak_rss_mb"] / peer_rec["peak_rss_mb"]})
    for line in lines:
        if as_json:
            typer.echo(json.dumps({k: finite(v) for k, v in line.items()}))
        else:
            for k, v in line.items():
                typer.echo(f"{k:>42}: {v}")
            typer.echo("")


def _run_peer(peer: str, case: str, elements, dt, sets) -> dict:
    from .benchmarks.peer import run_peer

    try:
        return run_peer(peer, case, elements=elements, dt=dt, sets=sets)
    except RuntimeError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)


# --- model files, results and pictures ---------------------------------------------------------
def _console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def _open_results(path: Path):
    from .io.netcdf import load_results

    try:
        return load_results(path)
    except (OSError, ValueError, KeyError) as exc:
        typer.echo(f"error: cannot read results file {str(path)!r}: {exc} (give a .nc file "
                   "written by `flexlink run -o`)", err=True)
        raise typer.Exit(2)


def _one_variant(ds, variant: Optional[int]):
    """A sweep file's variant `variant`, or the run file itself (`one_variant`); exit 2 with
    the message where that is not possible."""
    from .io.results_command import one_variant

    try:
        return one_variant(ds, variant)
    except ValueError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)


_VARIANT_HELP = "sweep files: the variant to draw (0-based)"


@app.command()
def check(model_file: Optional[Path] = typer.Argument(None, metavar="MODEL_FILE",
                                                      help="model file (TOML, "
                                                      "schema_version = 1)"),
          explain: Optional[str] = typer.Option(None, "--explain", metavar="KEY",
                                                help="print the reference "
                                                "entry of a model-file key instead (e.g. EI, "
                                                "elastic_link.EI, joint.angle; see "
                                                "docs/model-file.md)")):
    """Check a model file and list every problem (syntax, types, missing or unknown keys,
    unknown names, non-physical values) with how to fix it, then whether its loops can close:
    at t = 0 and over one period of the drives (rigid kinematics; a loop of rigid bodies that
    cannot close is an error, one that elastic links would have to deform to close a warning).
    Values that are valid but look like a unit slip (a section larger than its link, E outside
    1 MPa to 1 TPa, a density outside 10 to 25000 kg/m³) are reported as hints. Exit code 0 if
    fine (warnings and hints allowed), 2 if not."""
    from .io.runner import analysis_label, check_loops, load_checked, print_hints

    con = _console()
    if explain is not None:
        from .io.reference import print_explain

        raise typer.Exit(print_explain(con, explain))
    if model_file is None:
        typer.echo("error: give the model file to check (or --explain KEY)", err=True)
        raise typer.Exit(2)
    loaded = load_checked(con, model_file)
    if loaded is None:
        raise typer.Exit(2)
    mech, analyses, _ = loaded
    hints = print_hints(con, model_file, mech)
    if check_loops(con, model_file, mech, analyses).errors:
        raise typer.Exit(2)
    con.print(f"{model_file}: OK — {len(mech.items)} items, analyses: "
              f"{', '.join(analysis_label(k, a) for k, a in analyses.items()) or 'none'}"
              + (f"; {len(hints)} hint(s) above" if hints else ""), markup=False)


@app.command()
def run(model_file: Path = typer.Argument(..., metavar="MODEL_FILE",
                                          help="model file (TOML) with [[analysis]] tables"),
        output: Optional[Path] = typer.Option(None, "-o", "--output", help="results file "
                                              "(NetCDF-4, default <model>.nc); further "
                                              "analyses go to <name>_<analysis>.nc"),
        t_end: Optional[float] = typer.Option(None, "--t-end", help="override the end time "
                                              "[s] of the transient analyses"),
        quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
        strict: bool = typer.Option(False, "--strict", help="fail (exit code 3) when a "
                                    "validity monitor warns (elastic rotation, strain, stress, "
                                    "energy balance); the results are still written")):
    """Run the analyses of a model file (transient, static, modes): progress bar with simulated
    time and steps/s, a summary with the validity monitors' findings, and the results written
    atomically as NetCDF-4.

    Exit code 0: done; 2: the model file has problems (all listed); 3: an analysis failed (or,
    with --strict, a validity monitor warned)."""
    from .io.runner import run_file

    raise typer.Exit(run_file(_console(), model_file, output, t_end, quiet=quiet,
                              strict=strict))


_SWEEP_HELP = (
    "Run the transient analysis of a model file for every variant of a parameter sweep, in "
    "vmapped batches: in-process or on local worker processes (--workers auto, the default: "
    "in-process for a small sweep, one worker per core for a large one), on N local worker "
    "processes (--workers N) or on a Dask cluster (--scheduler ADDR). One NetCDF file (variant × time) with the parameter "
    "values as coordinates along `variant`.\n\n"
    "Parameter paths start at an item's name: rod.E, rod.diameter, beam.EI, "
    "hub.drive.final_speed, tip_load.force[1], gravity[1] (see flexlink.parameters).\n\n"
    "Example: flexlink sweep examples/spin_up_beam.toml --param beam.EI=1e4:2e4:8 --t-end 2 "
    "-o sweep.nc\n\n"
    "Over crank speed, three turns each: flexlink sweep examples/crank_rocker.toml --param "
    "crank_joint.drive.speed=60:180:5 --periods 3 -o speeds.nc; then flexlink plot speeds.nc "
    "coupler_fibre_stress --against crank_joint.drive.speed -o peak.png\n\n"
    "Exit code 0: every variant completed; 2: bad input (every problem listed, nothing run); "
    "3: some variants failed (their result codes are in the file, the others are written "
    "too).")


@app.command(help=_SWEEP_HELP)
def sweep(model_file: Path = typer.Argument(..., metavar="MODEL_FILE",
                                            help="model file (TOML) with an analysis of "
                                            "type \"transient\""),
          param: list[str] = typer.Option([], "--param", metavar="NAME=START:STOP:COUNT",
                                          help="NAME=START:STOP:COUNT: COUNT "
                                          "values from START to STOP (both included, SI units) "
                                          "of a parameter path, e.g. beam.EI=1e4:2e4:5 or "
                                          "crank_joint.drive.speed=100:200:3 (repeatable)"),
          values: list[str] = typer.Option([], "--values", metavar="NAME=V1,V2,...",
                                           help="NAME=v1,v2,...: explicit "
                                           "values, e.g. rod.diameter=5e-3,6e-3 (repeatable)"),
          grid: str = typer.Option("product", "--grid", metavar="product|zip",
                                   help="product: every combination "
                                   "(the first parameter varies slowest); zip: the i-th "
                                   "values together (equal counts)"),
          output: Optional[Path] = typer.Option(None, "-o", "--output", help="results file "
                                                "(NetCDF-4, variant × time; default "
                                                "<model>_sweep.nc), written atomically"),
          batch_size: int = typer.Option(64, "--batch-size", help="variants per chunk: one "
                                         "vmapped batch, one Dask task (on workers, a "
                                         "smaller sweep is cut into one chunk per worker)"),
          t_end: Optional[float] = typer.Option(None, "--t-end", help="override the end time "
                                                "of the transient analysis (seconds)"),
          periods: Optional[int] = typer.Option(None, "--periods", metavar="N", help="run "
                                                "every variant N periods of its drives "
                                                "(2π/speed of a constant-speed crank): one dt "
                                                "(the file's) and step count for all (the "
                                                "longest variant's), each variant's states "
                                                "kept to its own N periods, NaN after (file: "
                                                "end_time, drive_period); not with --t-end"),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                                  help="run the chunks on "
                                                  "the Dask scheduler at tcp://HOST:PORT"),
          workers: str = typer.Option("auto", "--workers", metavar="auto|N",
                                      help="run the chunks on an embedded local Dask "
                                      "cluster of N worker processes (loopback only); auto: "
                                      "in-process below 200,000 variant-steps or on one "
                                      "core, else one worker per core"),
          quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
          strict: bool = typer.Option(False, "--strict", help="fail (exit code 3) when a "
                                      "validity monitor warned on any variant (the results "
                                      "are still written)")):
    """`flexlink sweep`: see _SWEEP_HELP; the work is `flexlink.io.sweep_command.run_sweep_command`."""
    from .io.sweep_command import run_sweep_command

    raise typer.Exit(run_sweep_command(_console(), model_file, param, values, grid=grid,
                                       output=output, batch_size=batch_size, t_end=t_end,
                                       scheduler=scheduler, workers=workers, quiet=quiet,
                                       strict=strict, periods=periods))


@app.command("modes")
def modes_cmd(model_file: Path = typer.Argument(..., metavar="MODEL_FILE",
                                                help="model file (TOML)"),
              n_modes: Optional[int] = typer.Option(None, "-n", "--n-modes", metavar="N",
                                                    help="show the "
                                                    "lowest N modes (default: the file's "
                                                    "[[analysis]] type='modes', else 10)"),
              time_: Optional[float] = typer.Option(None, "--t", help="time [s] of the drive "
                                                    "state to linearize about (default: the "
                                                    "file's, else 0)"),
              formulation: Optional[Formulation] = typer.Option(
                  None, "--formulation", help="the equations (default: the file's modes "
                  "analysis', else coupled)"),
              output: Optional[Path] = typer.Option(None, "-o", "--output", help="modes file "
                                                    "(NetCDF: frequencies, damping ratios, "
                                                    "mode shapes), written atomically"),
              mode: int = typer.Option(1, "--mode", help="the mode drawn by --picture and "
                                       "--animate (1 = lowest)"),
              picture: Optional[Path] = typer.Option(None, "--picture", help="draw the mode "
                                                     "shape at its largest displacement "
                                                     "(.png, .svg or .pdf)"),
              animate: Optional[Path] = typer.Option(None, "--animate", help="animate one "
                                                     "period of the mode (.gif or .mp4)")):
    """Natural frequencies [rad/s and Hz] and damping ratios linearized about the running state
    of a model file (static equilibrium, steady spinning, or the quasi-static motion of a
    driven loop: every link at the loop's speed); mode shapes and that state to a file, a
    picture or an animation."""
    from .io.modes_command import run_modes_command

    raise typer.Exit(run_modes_command(_console(), model_file, n_modes=n_modes, t=time_,
                                       formulation=formulation, output=output, mode=mode,
                                       picture=picture, animate=animate))


@app.command("sensitivity")
def sensitivity_cmd(model_file: Path = typer.Argument(..., metavar="MODEL_FILE",
                                                      help="model file (TOML) with a "
                                                      "transient or sensitivity analysis"),
                    param: list[str] = typer.Option([], "--param", metavar="PATH",
                                                    help="a parameter to differentiate by, "
                                                    "e.g. coupler.diameter, rocker.E, "
                                                    "crank_joint.drive.speed (repeatable)"),
                    of: Optional[str] = typer.Option(None, "--of", metavar="EXPRESSION",
                                                     help="the response: a reduction of "
                                                     "results-file variables, e.g. "
                                                     "peak(coupler_fibre_stress), "
                                                     "max(coupler_transverse[4]), "
                                                     "final(rocker_joint_angle)"),
                    mode: Optional[Literal["forward", "reverse"]] = typer.Option(
                        None, "--mode", help="reverse (default: one backward pass) or "
                        "forward (one pass per parameter)"),
                    json_path: Optional[Path] = typer.Option(None, "--json", help="write "
                                                             "value and gradient (JSON, "
                                                             "atomically)"),
                    analysis: Optional[str] = typer.Option(None, "--analysis", help="the "
                                                           "analysis whose run is "
                                                           "differentiated (default: the "
                                                           "first sensitivity, else "
                                                           "transient one)"),
                    initial: Optional[str] = typer.Option(None, "--initial", help="override "
                                                          "the run's initial state "
                                                          "(undeformed, static, steady)"),
                    t_end: Optional[float] = typer.Option(None, "--t-end", help="override "
                                                          "the end time [s]")):
    """Exact derivatives of one response of a model file's transient run (value, d value /
    d parameter with units, relative sensitivities). Exit code 0: done; 2: bad input; 3: the
    run failed."""
    from .io.sensitivity_command import run_sensitivity_command

    raise typer.Exit(run_sensitivity_command(_console(), model_file, param, of, mode=mode,
                                             json_path=json_path, analysis=analysis,
                                             initial=initial, t_end=t_end))


@app.command()
def plot(results: Path = typer.Argument(..., metavar="RESULTS",
                                       help="results file (.nc) from `flexlink run`"),
         variables: list[str] = typer.Argument(None, metavar="VARIABLE",
                                               help="variables over time, e.g. "
                                               "beam_tip_transverse hub_drive_force; pick a "
                                               "node or element with NAME[K] "
                                               "(beam_bending_moment[0]); none: list them"),
         output: Optional[Path] = typer.Option(None, "-o", "--output", help="picture file "
                                               "(.png, .svg, .pdf)"),
         snapshot: bool = typer.Option(False, "--snapshot", help="draw the mechanism instead "
                                       "(at --time, deformation magnified by --scale)"),
         at_time: Optional[float] = typer.Option(None, "--time", help="snapshot time [s] "
                                                 "(default: the last)"),
         scale: Optional[float] = typer.Option(None, "--scale", help="magnification of the "
                                               "elastic displacements in the snapshot "
                                               "(default: automatic, the largest drawn at "
                                               "4-10 % of the mechanism's size; 1: true "
                                               "scale)"),
         color: str = typer.Option("body", "--color", help="snapshot colours: body (one per "
                                   "body) or stress (links by |fibre stress|)"),
         variants: Optional[str] = typer.Option(None, "--variants", help="sweep files: the "
                                                "variants to overlay, all (default) or "
                                                "indices like 0,3,5"),
         against: Optional[str] = typer.Option(None, "--against", help="sweep files: plot "
                                               "one number per variant (see --reduce) "
                                               "against this parameter, e.g. rod.diameter; "
                                               "the VARIABLE may be a link variable "
                                               "(every node), or <link>_fibre_stress (both "
                                               "fibres)"),
         reduce: str = typer.Option("peak", "--reduce", metavar="HOW[:DIM,...]",
                                    help="with --against: peak (max of the magnitude), max, "
                                    "min, mean or final (time only) over every dimension but "
                                    "variant (time, nodes, fibres), or over the DIMs named: "
                                    "time, node, element, fibre or a file dimension, e.g. "
                                    "peak:time,node")):
    """Plot named outputs over time (one panel each; a sweep file overlays its variants), one
    output against a sweep parameter, or a snapshot of the mechanism."""
    from .io.results_command import run_plot_command

    raise typer.Exit(run_plot_command(_open_results(results), results, variables, output=output,
                                      snapshot=snapshot, at_time=at_time, scale=scale,
                                      color=color, variants=variants, against=against,
                                      reduce=reduce))


def main():  # pragma: no cover
    """Run the `flexlink` command line."""
    app()


__all__ = ["animate", "app", "export", "html", "main"]

if __name__ == "__main__":  # pragma: no cover
    # `python -m flexlink.cli` runs this file as __main__; the commands are registered on the
    # package's own flexlink.cli (its command modules import it), so run that module's app
    from flexlink.cli import main as _main
    _main()
else:
    # the picture and study commands, registered on `app` by their modules
    from .cli_pictures import animate, export, html  # noqa: E402,F401
    from . import cli_campbell  # noqa: E402,F401  (flexlink campbell)
    from . import cli_linearize  # noqa: E402,F401  (flexlink linearize)
    from . import cli_periodic  # noqa: E402,F401  (flexlink periodic, flexlink stability)
