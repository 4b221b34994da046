"""The `flexlink` command line (typer). A thin layer over the Python API."""
from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Optional

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="flexlink: dynamics of mechanisms with elastic links (FE + Kane, JAX).")


@app.callback()
def _root():
    """flexlink: dynamics of mechanisms with elastic links (finite elements + Kane, JAX)."""


def _parse_sets(sets: list[str]) -> dict[str, float]:
    out = {}
    for s in sets:
        if "=" not in s:
            raise typer.BadParameter(f"--set {s!r}: expected KEY=VALUE, e.g. final_speed_ws=4")
        k, v = s.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            raise typer.BadParameter(f"--set {s!r}: VALUE must be a number") from None
    return out


def _finite(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


@app.command()
def bench(case: str = typer.Argument(..., help="benchmark name: spin_up_beam, "
                                     "rotating_cantilever_frequencies, slider_crank_flexible"),
          as_json: bool = typer.Option(False, "--json", help="print one JSON object per line "
                                       "on stdout (logs go to stderr)"),
          csv_path: Optional[Path] = typer.Option(None, "--csv", help="write the time series "
                                                  "of the measured outputs to this CSV file"),
          elements: Optional[int] = typer.Option(None, "--elements", help="elements per elastic "
                                                 "link (default: the case's)"),
          dt: Optional[float] = typer.Option(None, "--dt", help="time step [s]"),
          sets: list[str] = typer.Option([], "--set", help="override a [parameters] or [drive] "
                                         "key of the case file: KEY=VALUE (repeatable)"),
          formulation: str = typer.Option("coupled", "--formulation", help="coupled | "
                                          "simplified | linear | rigid"),
          peer: Optional[str] = typer.Option(None, "--peer", help="also run the case in a peer "
                                             "code (exudyn) in its own process and print ratios")):
    """Run a bundled public benchmark and report accuracy against its reference and cost."""
    from .benchmarks import CASES, run_case
    from .errors import FlexlinkError

    if case not in CASES:
        typer.echo(f"error: unknown case {case!r}; known: {', '.join(CASES)}", err=True)
        raise typer.Exit(2)
    try:
        overrides = _parse_sets(sets)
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
            typer.echo(json.dumps({k: _finite(v) for k, v in line.items()}))
        else:
            for k, v in line.items():
                typer.echo(f"{k:>42}: {v}")
            typer.echo("")


def _run_peer(peer: str, case: str, elements, dt, sets) -> dict:
    if peer != "exudyn":
        typer.echo(f"error: unknown peer {peer!r}; known: exudyn", err=True)
        raise typer.Exit(2)
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "peers" / "exudyn_peer.py"
    if not script.exists():
        typer.echo("error: the Exudyn peer models live in the repository's benchmarks/peers/; "
                   "run from a clone of flexlink", err=True)
        raise typer.Exit(2)
    cmd = [sys.executable, str(script), case]
    if elements:
        cmd += ["--elements", str(elements)]
    if dt:
        cmd += ["--dt", str(dt)]
    for s in sets:
        cmd += ["--set", s]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        typer.echo(out.stderr, err=True)
        typer.echo("error: the peer run failed (is exudyn installed? pip install "
                   "'flexlink[bench]')", err=True)
        raise typer.Exit(2)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
