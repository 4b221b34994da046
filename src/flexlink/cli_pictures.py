"""The `flexlink` commands that turn a results file into pictures and files: `animate`,
`export` (VTU), `html`. Registered on `flexlink.cli.app` (imported at the end of cli.py)."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from .cli import _VARIANT_HELP, _one_variant, _open_results, app


@app.command()
def animate(results: Path = typer.Argument(..., metavar="RESULTS",
                                       help="results file (.nc) from `flexlink run`"),
            output: Path = typer.Option(..., "-o", "--output", help="animation file: .gif or "
                                        ".mp4 (bundled ffmpeg, no system ffmpeg needed)"),
            fps: int = typer.Option(20, "--fps", help="frames per second"),
            frames: int = typer.Option(100, "--frames", help="at most this many frames, evenly "
                                       "spaced over the saved times"),
            scale: Optional[float] = typer.Option(None, "--scale", help="magnification of "
                                                  "the elastic displacements, stated on every "
                                                  "frame (default: automatic, the largest "
                                                  "drawn at 4-10 % of the mechanism's size; "
                                                  "1: true scale)"),
            color: str = typer.Option("body", "--color", help="body (one colour per body) or "
                                      "stress (links coloured by |fibre stress|)"),
            variant: Optional[int] = typer.Option(None, "--variant", help=_VARIANT_HELP)):
    """Animate the mechanism over the saved times (GIF or MP4)."""
    from .viz.animate import animate as anim

    ds = _one_variant(_open_results(results), variant)
    if frames < 1:
        typer.echo(f"error: --frames must be ≥ 1, got {frames}", err=True)
        raise typer.Exit(2)
    try:
        p, n = anim(ds, output, fps=fps, frames=frames, scale=scale, color=color)
    except ValueError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)
    typer.echo(f"wrote {p} ({n} frames)")


@app.command()
def export(results: Path = typer.Argument(..., metavar="RESULTS",
                                       help="results file (.nc) from `flexlink run`"),
           vtu: Path = typer.Option(..., "--vtu", help="folder for the VTU files and the PVD "
                                    "time series (open the .pvd in ParaView)"),
           every: int = typer.Option(1, "--every", help="export every N-th saved time"),
           scale: float = typer.Option(1.0, "--scale", help="magnification of the elastic "
                                       "displacements in the point positions (default 1: "
                                       "true positions; the pictures' magnification, "
                                       "children placed on their magnified parents)"),
           variant: Optional[int] = typer.Option(None, "--variant", help=_VARIANT_HELP)):
    """Export results as VTK: one .vtu per saved time (meshio) and a .pvd collection."""
    from .io.vtk import export_vtu

    ds = _one_variant(_open_results(results), variant)
    try:
        p = export_vtu(ds, vtu, every=every, scale=scale)
    except (ValueError, OSError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)
    typer.echo(f"wrote {p}")


@app.command()
def html(results: Path = typer.Argument(..., metavar="RESULTS",
                                       help="results file (.nc) from `flexlink run`"),
         output: Path = typer.Option(..., "-o", "--output", help="HTML page to write "
                                     "(standalone, works offline; open page.html#frame=K "
                                     "for frame K)"),
         title: Optional[str] = typer.Option(None, "--title", help="page title (default: the "
                                             "results' title)"),
         variable: Optional[List[str]] = typer.Option(
             None, "--variable", help="output plotted first, e.g. beam_tip_transverse or "
             "rod_transverse[4]; repeat it for several (one panel per unit); the page offers "
             "the file's other time variables too (default: the first transverse deflection "
             "that is not zero: a link's tip, else its node that moves most)"),
         scale: Optional[float] = typer.Option(None, "--scale", help="magnification of the "
                                               "elastic displacements (default: automatic, "
                                               "the largest drawn at 4-10 % of the "
                                               "mechanism's size; 1: true scale)"),
         variant: Optional[int] = typer.Option(None, "--variant", help="sweep files: show "
                                               "only this variant (default: all, picked in "
                                               "the page)")):
    """Write an interactive HTML page: the moving mechanism with a time slider and a plot of the
    outputs picked in the page (--variable: the first ones) with a marker at the current time
    (no server, no internet needed)."""
    from .viz.html import write_html

    ds = _open_results(results)
    ds = ds if variant is None and "variant" in ds.dims else _one_variant(ds, variant)
    try:
        p = write_html(ds, output, title=title, variable=variable or None, scale=scale)
    except (KeyError, ValueError, OSError) as exc:
        typer.echo(f"error: {exc.args[0] if exc.args else exc}", err=True)
        raise typer.Exit(2)
    typer.echo(f"wrote {p}")
