"""The `flexlink campbell` command: the Campbell diagram of a model file (registered on
`flexlink.cli.app`, imported at the end of cli.py)."""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .cli import _console, app


def parse_speeds(text: str) -> list[float]:
    """Speeds from the command line: 'START:STOP:COUNT' (COUNT evenly spaced values, both ends
    included) or a comma-separated list 'A,B,C'. Raises ValueError with the accepted forms."""
    import numpy as np

    try:
        if ":" in text:
            start, stop, count = text.split(":")
            n = int(count)
            if n < 2:
                raise ValueError
            return list(np.linspace(float(start), float(stop), n))
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--speeds {text!r}: give START:STOP:COUNT (COUNT ≥ 2), e.g. "
                         "0:300:31, or a list, e.g. 0,100,200") from None


def run_campbell_command(console, model_file: Path, *, speeds: str | None = None,
                         rpm: bool | None = None, drive: str | None = None,
                         n_modes: int | None = None, orders: str | None = None,
                         output: Path | None = None, plot: Path | None = None) -> int:
    """What `flexlink campbell` does: the file's first [[analysis]] type = "campbell" gives the
    defaults, the options override them; prints the curves and crossings, writes the results
    file `output` and the picture `plot`. Returns the exit code (0 done, 2 bad input, 3
    failed)."""
    from .analyses.campbell import DEFAULT_ORDERS, campbell, campbell_problems
    from .errors import FlexlinkError, ModelError
    from .io.campbell_command import print_campbell
    from .io.runner import EXIT_FAILED, EXIT_INPUT, EXIT_OK, load_checked

    loaded = load_checked(console, model_file)
    if loaded is None:
        return EXIT_INPUT
    mech, analyses, _ = loaded
    a = next((x for x in analyses.values() if x.type == "campbell"), None)

    def bad(msg):
        console.print(f"error: {msg}", style="red", markup=False)
        return EXIT_INPUT

    if speeds is not None:
        try:
            values = parse_speeds(speeds)
        except ValueError as exc:
            return bad(str(exc))
        unit_rpm = bool(rpm)
    elif a is not None:
        values, unit_rpm = a.speeds_rad_s(), False
        if rpm:
            return bad("--rpm gives the unit of --speeds; the file's speeds have their own "
                       "speed_unit")
    else:
        return bad(f"{model_file}: no [[analysis]] type = \"campbell\" and no --speeds: give "
                   "--speeds START:STOP:COUNT [rad/s] (or add the analysis)")
    if unit_rpm:
        import math
        values = [v * 2 * math.pi / 60.0 for v in values]
    try:
        order_list = ([float(x) for x in orders.split(",") if x.strip()] if orders
                      else (a.engine_orders if a else list(DEFAULT_ORDERS)))
    except ValueError:
        return bad(f"--orders {orders!r}: give numbers separated by commas, e.g. 1,2,3")
    form = a.formulation if a else "coupled"
    try:
        model = mech.compile(formulation=form)
        kw = dict(drive=drive or (a.drive if a else None),
                  n_modes=n_modes if n_modes is not None else (a.n_modes if a else 6), engine_orders=order_list)
        probs = campbell_problems(model, kw["drive"], values, kw["n_modes"], order_list)
        if probs:
            raise ModelError(probs)
        res = campbell(model, values, gyroscopic=a.gyroscopic if a else True, **kw)
    except ModelError as exc:
        for p in exc.problems:
            console.print(f"error: {p}", style="red", markup=False)
        return EXIT_INPUT
    except FlexlinkError as exc:
        console.print(f"error: {exc}", style="red", markup=False)
        return EXIT_FAILED
    print_campbell(console, res)
    if output is not None:
        from .io.netcdf import write_results
        p = write_results(res.to_dataset(model_file=str(model_file)), output)
        console.print(f"  results: {p}", markup=False)
    if plot is not None:
        try:
            from .viz.campbell_plot import plot_campbell
            plot_campbell(res, plot)
        except ValueError as exc:
            return bad(str(exc))
        console.print(f"  picture: {plot}", markup=False)
    return EXIT_OK


@app.command("campbell")
def campbell_cmd(model_file: Path = typer.Argument(..., metavar="MODEL_FILE",
                                                   help="model file (TOML)"),
                 speeds: Optional[str] = typer.Option(None, "--speeds", metavar="SPEEDS",
                                                      help="START:STOP:COUNT or A,B,C "
                                                      "[rad/s; rpm with --rpm] (default: the "
                                                      "file's campbell analysis)"),
                 rpm: bool = typer.Option(False, "--rpm", help="--speeds are in rpm"),
                 drive: Optional[str] = typer.Option(None, "--drive", metavar="JOINT",
                                                     help="the joint whose constant-speed "
                                                     "drive is varied (default: the file's, "
                                                     "else the only one)"),
                 n_modes: Optional[int] = typer.Option(None, "-n", "--n-modes", metavar="N",
                                                       help="number of curves (default: the "
                                                       "file's, else 6)"),
                 orders: Optional[str] = typer.Option(None, "--orders", metavar="K,K,...",
                                                      help="engine orders (default: the "
                                                      "file's, else 1-6)"),
                 output: Optional[Path] = typer.Option(None, "-o", "--output",
                                                       help="results file (NetCDF)"),
                 plot: Optional[Path] = typer.Option(None, "--plot", help="draw the diagram "
                                                     "(.png, .svg or .pdf)")):
    """Campbell diagram: natural frequencies [Hz] and damping of the modes about the steady
    state at each speed of a constant-speed drive, paired across speeds by MAC and labelled
    (flapwise, chordwise, axial, torsional), with the engine-order crossings (critical
    speeds)."""
    raise typer.Exit(run_campbell_command(_console(), model_file, speeds=speeds, rpm=rpm,
                                          drive=drive, n_modes=n_modes, orders=orders,
                                          output=output, plot=plot))
