"""The `flexlink sweep` command: its items (`--param NAME=START:STOP:COUNT`,
`--values NAME=v1,v2,...`), the run with a progress bar and the summary; the sweep itself is
`flexlink.distributed.sweep_file`."""
from __future__ import annotations

import json
import math
import re
import time
import warnings
from pathlib import Path
from typing import Sequence

import numpy as np

from ..distributed import auto_workers, check_workers, plan_sweep, sweep_file
from ..errors import FlexlinkValidityWarning, ModelError, Problem
from ..analyses.periods import with_periods
from ..integrators.codes import describe
from .netcdf import write_results
from .runner import EXIT_FAILED, EXIT_INPUT, EXIT_OK, print_problems

_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


# --- parsing of the command-line items -----------------------------------------------------
def parse_param(spec: str) -> tuple[str, np.ndarray]:
    """Parse a `--param NAME=START:STOP:COUNT` item: COUNT values evenly spaced from START to
    STOP, both included (COUNT = 1: START alone).

    Args:
        spec: the text, e.g. "beam.EI=1e4:2e4:5" (values in the parameter's SI unit).
    Returns:
        (name, (COUNT,) float array). Raises `ModelError` naming the item and the fix.
    """
    fix = "write --param NAME=START:STOP:COUNT, e.g. --param beam.EI=1e4:2e4:5"
    if "=" not in spec:
        raise ModelError([Problem(f"--param {spec!r}", "expected NAME=START:STOP:COUNT", fix)])
    name, rng = (s.strip() for s in spec.split("=", 1))
    item = f"--param {spec!r}"
    if not name:
        raise ModelError([Problem(item, "the parameter NAME is empty", fix)])
    parts = [p.strip() for p in rng.split(":")]
    if len(parts) != 3:
        raise ModelError([Problem(item, f"the range {rng!r} must have three parts "
                                  "START:STOP:COUNT", fix + " (or --values NAME=v1,v2,...)")])
    try:
        a, b = float(parts[0]), float(parts[1])
    except ValueError:
        raise ModelError([Problem(item, f"START and STOP must be numbers, got {parts[0]!r} and "
                                  f"{parts[1]!r}", fix)]) from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ModelError([Problem(item, "START and STOP must be finite numbers", fix)])
    if not re.fullmatch(r"[-+]?\d+", parts[2]):
        raise ModelError([Problem(item, f"COUNT must be a whole number ≥ 1, got {parts[2]!r}",
                                  fix)])
    n = int(parts[2])
    if n < 1:
        raise ModelError([Problem(item, f"COUNT must be ≥ 1, got {n}", fix)])
    if n > 1_000_000:
        raise ModelError([Problem(item, f"COUNT {n} is more than 1e6 variants",
                                  "sweep fewer values")])
    return name, np.linspace(a, b, n) if n > 1 else np.asarray([a])


def parse_values(spec: str) -> tuple[str, np.ndarray]:
    """Parse a `--values NAME=v1,v2,...` item (values in the parameter's SI unit).

    Returns (name, (n,) float array); raises `ModelError` naming the item and the fix."""
    fix = "write --values NAME=v1,v2,..., e.g. --values rod.diameter=5e-3,6e-3,7e-3"
    item = f"--values {spec!r}"
    if "=" not in spec:
        raise ModelError([Problem(item, "expected NAME=v1,v2,...", fix)])
    name, txt = (s.strip() for s in spec.split("=", 1))
    if not name:
        raise ModelError([Problem(item, "the parameter NAME is empty", fix)])
    vals = []
    for v in txt.split(","):
        v = v.strip()
        try:
            x = float(v)
        except ValueError:
            raise ModelError([Problem(item, f"{v!r} is not a number", fix)]) from None
        if not math.isfinite(x):
            raise ModelError([Problem(item, f"{v!r} is not a finite number", fix)])
        vals.append(x)
    return name, np.asarray(vals)


def parse_sweep_items(params: Sequence[str] = (), values: Sequence[str] = ()) -> dict:
    """{name: values} from `--param` and `--values` items (every problem listed in one
    `ModelError`; a name given twice is a problem too)."""
    out, problems = {}, []
    for spec, fn in [(s, parse_param) for s in params] + [(s, parse_values) for s in values]:
        try:
            name, v = fn(spec)
        except ModelError as e:
            problems.extend(e.problems)
            continue
        if name in out:
            problems.append(Problem(name, "is swept twice", "give each parameter once"))
        out[name] = v
    if problems:
        raise ModelError(problems)
    if not out:
        raise ModelError([Problem("sweep", "no parameter to sweep",
                                  "give at least one --param NAME=START:STOP:COUNT or "
                                  "--values NAME=v1,v2,...")])
    return out


# --- the command line (`flexlink sweep`) ------------------------------------------------------
def _workers(value) -> int | str | None:
    """--workers as given: None, "auto" or a positive integer (ModelError otherwise)."""
    if value is None or isinstance(value, int):
        check_workers(value)
        return value
    text = str(value).strip().lower()
    if text == "auto":
        return "auto"
    try:
        n = int(text)
    except ValueError:
        n = text
    check_workers(n)
    return n


def run_sweep_command(console, model_file, params: Sequence[str] = (),
                      values: Sequence[str] = (), *, grid: str = "product", output=None,
                      batch_size: int = 64, t_end: float | None = None,
                      scheduler: str | None = None, workers: int | str | None = "auto",
                      quiet: bool = False, strict: bool = False,
                      periods: int | None = None) -> int:
    """What `flexlink sweep` does: parse the items, run `sweep_file` with a rich progress bar
    counting finished variants, write the Dataset atomically (`write_results`) and print a
    summary (variants, completed / failed with their codes, wall time, variant-steps/s, the
    headline figures over the variants: `headline_summary`). `periods`: run every variant
    that many periods of its drives (`flexlink.analyses.periods.with_periods`).

    Returns the exit code: 0 every variant completed; 2 bad input (every problem listed with
    its fix, nothing run); 3 some variants failed, or (strict) a validity monitor warned on a
    variant (the results are still written)."""

    path = Path(model_file)
    out = Path(output) if output is not None else Path(f"{path.stem}_sweep.nc")
    try:
        sweep_params = parse_sweep_items(params, values)
        if grid not in ("product", "zip"):
            raise ModelError([Problem("--grid", f"must be 'product' or 'zip', got {grid!r}",
                                      "choose one of those")])
    except ModelError as exc:
        print_problems(console, path, exc.problems)
        return EXIT_INPUT
    try:
        workers = _workers(workers)
        plan = plan_sweep(path, sweep_params, grid=grid, t_end=t_end, batch_size=batch_size)
        if periods is not None:
            with_periods(plan, periods, t_end_given=t_end is not None)
        if workers not in (None, "auto") and scheduler is not None:
            raise ModelError([Problem("--scheduler/--workers", "give only one of them",
                                      "connect to a scheduler OR start local workers")])
    except ModelError as exc:
        print_problems(console, path, exc.problems)
        return EXIT_INPUT
    n_var = plan.n_variants
    auto = workers == "auto"
    if scheduler is not None:
        workers = None
    elif auto:
        workers = auto_workers(plan)
    where = (f"scheduler {scheduler}" if scheduler else
             f"{workers} local worker processes" if workers else "in-process")
    if auto and scheduler is None:
        where += " (--workers auto)"
    console.print(f"[bold]sweep[/bold] of {path}: {n_var} variants of "
                  f"{', '.join(sweep_params)} ({grid}), chunks of {batch_size}, {where}"
                  + (f"; {periods} drive periods each (one dt, t_end {plan.settings['t_end']:.4g}"
                     " s: the longest; each variant kept to its own periods)" if periods else ""))
    stats: dict = {}
    prog = None
    try:
        if quiet:
            with warnings.catch_warnings():     # the summary prints them
                warnings.simplefilter("ignore", FlexlinkValidityWarning)
                ds = sweep_file(path, plan=plan, scheduler=scheduler, workers=workers,
                                stats=stats)
        else:
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                       TimeElapsedColumn)

            t0 = time.perf_counter()
            prog = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                            MofNCompleteColumn(), TextColumn("variants {task.fields[rate]}"),
                            TimeElapsedColumn(), console=console, transient=False)
            with prog:
                task = prog.add_task("compiling + simulating", total=n_var, rate="")

                def cb(done, total):
                    el = time.perf_counter() - t0
                    prog.update(task, completed=done, total=total, description="simulating",
                                rate=f"{done / max(el, 1e-9):.3g}/s")

                with warnings.catch_warnings():     # the summary prints them
                    warnings.simplefilter("ignore", FlexlinkValidityWarning)
                    ds = sweep_file(path, plan=plan, scheduler=scheduler, workers=workers,
                                    progress=cb, stats=stats)
    except ModelError as exc:
        print_problems(console, path, exc.problems)
        return EXIT_INPUT
    except RuntimeError as exc:
        console.print(f"error: {exc}", style="bold red", markup=False)
        return EXIT_FAILED
    p = write_results(ds, out)
    code = ds["code"].values
    n_ok = int(np.sum(code == 0))
    console.print(f"  variants: {code.size}   completed: {n_ok}   failed: {code.size - n_ok}",
                  markup=False)
    for c in sorted(set(code.tolist()) - {0}):
        ks = np.nonzero(code == c)[0]
        shown = ", ".join(str(k) for k in ks[:20]) + (", ..." if ks.size > 20 else "")
        console.print(f"    code {c} ({describe(c)}): variants {shown}", markup=False)
    console.print(f"  steps per variant: {stats['n_steps']}   chunks: {stats['n_chunks']}   "
                  f"wall time: {stats['wall_s']:.2f} s   "
                  f"({stats['variant_steps_per_s']:,.0f} variant-steps/s incl. compile)",
                  markup=False)
    for line in headline_summary(ds):
        console.print("  " + line, markup=False)
    console.print(f"  results: {p}", markup=False)
    found = json.loads(ds.attrs.get("warnings", "[]"))
    if found:
        ks = sorted({w["variant"] for w in found})
        shown = ", ".join(str(k) for k in ks[:20]) + (", ..." if len(ks) > 20 else "")
        console.print(f"  validity warnings: {len(found)} on {len(ks)} variant(s): {shown}",
                      style="yellow", markup=False)
        for w in found[:5]:
            console.print(f"    variant {w['variant']}: {w['message']}", style="yellow",
                          markup=False)
        if len(found) > 5:
            console.print(f"    ... {len(found) - 5} more in the results file's attribute "
                          "'warnings'", markup=False)
        if strict:
            console.print("  FAILED (--strict): validity warnings; the results are written",
                          style="bold red", markup=False)
            return EXIT_FAILED
    return EXIT_OK if n_ok == code.size else EXIT_FAILED


def headline_summary(ds) -> list[str]:
    """Lines of the sweep summary: per headline scalar of the sweep file ``ds``
    (`flexlink.results.headline`: a link's peak fibre stress and deflection, per variant) its
    range over the completed variants and the variant of the largest, with where and when."""
    ok = np.asarray(ds["code"].values) == 0 if "code" in ds else np.ones(ds.sizes["variant"], bool)
    lines = []
    for n in ds.data_vars:
        n = str(n)
        if not n.endswith(("_peak_fibre_stress", "_peak_deflection")) or \
                ds[n].dims != ("variant",):
            continue
        v = np.where(ok, np.asarray(ds[n].values, dtype=float), np.nan)
        if not np.any(np.isfinite(v)):
            continue
        k, u = int(np.nanargmax(v)), ds[n].attrs.get("units", "")
        at = ", ".join(f"{w} = {float(ds[f'{n}_{w}'].values[k]):.4g} {unit}"
                       for w, unit in (("x", "m"), ("time", "s")) if f"{n}_{w}" in ds)
        pars = ", ".join(f"{c} = {float(ds[c].values[k]):.4g}" for c in ds.coords
                         if ds[c].dims == ("variant",) and c != "variant")
        lines.append(f"{n}: {np.nanmin(v):.4g} to {np.nanmax(v):.4g} {u}; largest in variant "
                     f"{k} ({pars}) at {at}")
    return lines
