"""`flexlink linearize`: the linearized state-space model of a model file (A, B, C, D with
named inputs and outputs, `flexlink.linearize`), written as NetCDF, with a Bode plot on
request. Registered on `flexlink.cli.app` (imported at the end of cli.py)."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from .cli import _console, app


@app.command()
def linearize(model_file: Path = typer.Argument(..., metavar="MODEL_FILE",
                                                help="model file (TOML)"),
              input: List[str] = typer.Option([], "--input", "-i", help="an input (repeat "
                                              "for more): a free joint's name (a torque on "
                                              "it), 'tip_load.y' (a point load's component), "
                                              "'beam@tip.y' (a force at a place), an "
                                              "actuator, 'controller.joint' (a reference)"),
              output: List[str] = typer.Option([], "--output", help="an output (repeat for "
                                               "more): a results-file variable "
                                               "('beam_tip_transverse', 'hub_drive_force', "
                                               "'beam_transverse[4]'), 'tool0.x', "
                                               "'beam@tip.y'"),
              t: Optional[float] = typer.Option(None, "--t", help="time [s] of the state "
                                                "(default: the analysis' t, else 0)"),
              out: Optional[Path] = typer.Option(None, "-o", "--out", help="the linear "
                                                 "model file (NetCDF; default "
                                                 "<model>_linear.nc)"),
              bode: Optional[Path] = typer.Option(None, "--bode", help="write a Bode plot "
                                                  "(png, pdf, svg) of every input-output "
                                                  "pair"),
              analysis: Optional[str] = typer.Option(None, "--analysis", help="the "
                                                     "[[analysis]] type = \"linearize\" to "
                                                     "take (default the first)")):
    """Linearize a mechanism about its equilibrium (the state of `flexlink modes`): A, B, C,
    D of ẋ = A x + B u, y = C x + D u over the independent coordinates, with the named inputs
    and outputs (the file's [[analysis]] type = "linearize", or --input/--output), printed in
    summary and written as NetCDF. Exit code 0: done; 2: bad input (every problem listed);
    3: no state to linearize about."""
    from .io.linearize_command import run_linearize_command

    raise typer.Exit(run_linearize_command(_console(), model_file, inputs=input,
                                           outputs=output, t=t, output=out, bode=bode,
                                           analysis=analysis))
