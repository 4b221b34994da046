"""Sweeps of a model file, in-process or spread over Dask workers (what `flexlink sweep` does).

    from flexlink.distributed import sweep_file, parse_param
    ds = sweep_file("examples/spin_up_beam.toml", {"beam.EI": [1e4, 1.4e4, 2e4]}, t_end=2.0)
    ds = sweep_file(path, params, workers=2)                      # embedded LocalCluster
    ds = sweep_file(path, params, scheduler="tcp://10.0.0.5:8786")  # an existing cluster

The variants (every combination of the value lists, or the i-th values together with
grid='zip') are numbered 0..n−1 and cut into chunks of `batch_size` variants (on workers,
a sweep with fewer chunks than workers into one chunk per worker). Each chunk is one
task: it reads the model (the file's text travels with the task, so remote workers need no
shared disk), builds its variants with `flexlink.parameters.with_parameters` and runs them with
`flexlink.sweep` (one vmapped batch), and returns numpy arrays tagged with the variant indices.
The driver puts every variant at its index — each index must arrive exactly once, else an
error is raised before anything is written — and builds ONE xarray Dataset (variant × time),
laid out as `SweepResult.to_dataset()` (parameter values as coordinates along `variant`).

Robustness: when a worker dies mid-sweep, the Dask scheduler re-runs its task on another worker
(up to `distributed.scheduler.allowed-failures` times, default 3); the result is keyed by the
chunk's variant indices, so nothing is lost or counted twice. A chunk whose task fails
permanently (an exception in the task, or `KilledWorker` after repeated worker deaths) does not
spoil the sweep: its variants get result code TASK_FAILED (6) with NaN states and the message
of the failure (dataset variable `message`), and every other variant is still returned.

Every chunk is padded to the same batch shape, so each process compiles one program per model
structure (the persistent compilation cache, FLEXLINK_CACHE_DIR, is shared by the workers).
"""
from __future__ import annotations

import logging
import math
import os
import time
import warnings
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .analyses.sweep import (SweepResult, batch_shape, build_variants, gather_variants, sweep,
                             variant_warnings, variants)
from .results.sweep_dataset import sweep_dataset, variant_datasets
from .errors import FlexlinkValidityWarning, ModelError, Problem
from .integrators.codes import TASK_FAILED, Code
from .integrators.generalized_alpha import GeneralizedAlpha
from .integrators.loop import step_count
from .io.model_file import load_model, load_monitors
from .io.schema import INTEGRATOR_KEYS
from .parameters import check_parameters



# --- the sweep plan ---------------------------------------------------------------------------
def _read(path) -> tuple[str, str]:
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8"), str(p)
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError([Problem(p.name, f"cannot read the model file: {exc}",
                                  "give the path of an existing TOML model file")]) from None


def _transient(analyses: Mapping[str, Any], name: str | None):
    if name is not None:
        if name not in analyses or analyses[name].type != "transient":
            known = [k for k, a in analyses.items() if a.type == "transient"]
            raise ModelError([Problem(f"analysis {name!r}", "is not a transient analysis of "
                                      "the file", f"name one of: {', '.join(known) or 'none'}")])
        return name, analyses[name]
    for k, a in analyses.items():
        if a.type == "transient":
            return k, a
    raise ModelError([Problem("model file", "has no [[analysis]] with type = \"transient\"",
                              "add one with t_end and dt, e.g. [[analysis]] type = "
                              "\"transient\", t_end = 1.0, dt = 1e-3")])


def _settings(a, t_end: float | None) -> dict:
    te = a.t_end if t_end is None else t_end
    if not (isinstance(te, (int, float)) and math.isfinite(te) and te > 0):
        raise ModelError([Problem("--t-end", f"must be a number > 0 [s], got {te}",
                                  "give a positive end time")])
    if te < a.dt:
        raise ModelError([Problem("--t-end", f"t_end = {te} s is shorter than dt = {a.dt} s",
                                  "give a longer end time")])
    return {"t_end": float(te), "dt": float(a.dt), "save_every": int(a.save_every),
            "rho_inf": float(a.rho_inf), "formulation": a.formulation, "initial": a.initial,
            "allow_redundant": bool(a.allow_redundant),
            "integrator": {k: getattr(a, k) for k in INTEGRATOR_KEYS}}


def _integrator(settings: Mapping[str, Any]) -> GeneralizedAlpha:
    """The integrator of a sweep's settings (all [[analysis]] solver keys; rho_inf alone in
    settings written by older versions)."""
    return GeneralizedAlpha(**settings.get("integrator", {"rho_inf": settings["rho_inf"]}))


def run_chunk(text: str, label: str, indices: Sequence[int], values: Mapping[str, Sequence],
              settings: Mapping[str, Any], pad_to: int) -> dict:
    """Run one chunk of a sweep (the body of a Dask task; also used in-process).

    Args:
        text, label: the model file's content and its name.
        indices: (n,) the variants' global indices; values: {path: (n,) values} of them.
        settings: t_end, dt [s], save_every, rho_inf, formulation, initial of the transient
            analysis; periods (drive periods per variant, `flexlink.analyses.periods`).
        pad_to: run this many variants in the batch (copies of the last one fill it).
    Returns:
        {"indices", "t", "q", "qd", "qdd", "lam", "code", "fail_t", "its", "message", "pid"}
        with numpy arrays whose first axis follows `indices` (a part for
        `flexlink.analyses.sweep.gather_variants`).
    """
    mech, _ = load_model(label, text=text)
    monitors = load_monitors(label, text=text) if settings.get("monitors", True) else None
    n = len(indices)
    extra = max(pad_to - n, 0)
    vals = {k: list(np.asarray(v, dtype=float)) + [float(np.asarray(v)[-1])] * extra
            for k, v in values.items()}
    res = sweep(mech, vals, t_end=settings["t_end"], dt=settings["dt"],
                save_every=settings["save_every"], formulation=settings["formulation"],
                integrator=_integrator(settings), grid="zip",
                initial=settings.get("initial", "undeformed"), periods=settings.get("periods"),
                allow_redundant=bool(settings.get("allow_redundant", False)),
                batch_size=max(pad_to, n), monitors=None)
    res.warnings = variant_warnings(res, monitors, only=range(n), emit=False)
    datasets = (variant_datasets(res, range(n)) if settings.get("outputs", False)
                else [None] * n)
    return {"indices": np.asarray(indices, dtype=np.int64), "t": res.t, "q": res.q[:n],
            "qd": res.qd[:n], "qdd": res.qdd[:n], "lam": res.lam[:n], "code": res.code[:n],
            "fail_t": res.failure_time[:n], "its": res.newton_iterations[:n],
            "message": list(res.message[:n]), "warnings": res.warnings[:n],
            "period": res.period[:n], "end_time": res.end_time[:n],
            "datasets": datasets, "pid": os.getpid()}


def _worker_env() -> dict:
    """Environment for spawned workers: flexlink's src folder on PYTHONPATH (this copy of the
    package, not another install)."""
    src = str(Path(__file__).resolve().parents[1])
    pp = os.environ.get("PYTHONPATH", "")
    parts = [p for p in pp.split(os.pathsep) if p]
    if src not in parts:
        parts.insert(0, src)
    return {"PYTHONPATH": os.pathsep.join(parts)}


def start_local_cluster(workers: int, **kwargs):
    """A `distributed.LocalCluster` of `workers` processes with one thread each on loopback
    (127.0.0.1, no dashboard), whose workers import this copy of flexlink. Returns the cluster
    (close it, or use it as a context manager)."""
    from distributed import LocalCluster

    env = _worker_env()
    os.environ.update(env)   # spawned processes inherit it (also the Nanny's own imports)
    opts = dict(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                dashboard_address=None, env=env,
                silence_logs=logging.ERROR)
    opts.update(kwargs)
    return LocalCluster(**opts)


class SweepPlan:
    """A checked sweep of a model file, ready to run (see `plan_sweep`): the file's text and
    label, the analysis key and settings, the variants {path: value} and their compiled models,
    and the chunks of variant indices."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    @property
    def n_variants(self) -> int:
        """The number of variants of the sweep."""
        return len(self.variants)


def plan_sweep(path, params: Mapping[str, Sequence[float]], *, grid: str = "product",
               t_end: float | None = None, analysis: str | None = None,
               batch_size: int = 64) -> SweepPlan:
    """Read the model file and check the whole sweep before anything runs: the transient
    analysis, the settings, every parameter path and every variant's values (each variant's
    model is built). Arguments as for `sweep_file`. Returns a `SweepPlan`; raises `ModelError`
    listing every problem with its fix."""
    if not isinstance(batch_size, int) or isinstance(batch_size, bool) or batch_size < 1:
        raise ModelError([Problem("--batch-size", f"must be an integer ≥ 1, got {batch_size!r}",
                                  "give a positive number of variants per chunk")])
    text, label = _read(path)
    mech, analyses = load_model(label, text=text)
    akey, a = _transient(analyses, analysis)
    settings = _settings(a, t_end)
    params = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in params.items()}
    check_parameters(mech, list(params))
    vs = variants(params, grid)
    if not vs:
        raise ModelError([Problem("sweep", "no variants (an empty value list)",
                                  "give every parameter at least one value")])
    # every variant's values checked and its model built here, before anything runs
    models = build_variants(mech, vs, settings["formulation"])[1]
    return SweepPlan(text=text, label=label, analysis=akey, settings=settings, grid=grid,
                     names=list(params), variants=vs, models=models,
                     **_chunking(vs, list(params), batch_size))


def _chunking(vs: list, names: list, batch_size: int) -> dict:
    n_var = len(vs)
    chunks = [list(range(i, min(i + batch_size, n_var))) for i in range(0, n_var, batch_size)]
    return {"batch_size": batch_size, "pad": batch_shape(n_var, batch_size), "chunks": chunks,
            "chunk_values": [{n: [vs[k][n] for k in idx] for n in names} for idx in chunks]}


def spread_over(plan: SweepPlan, n_workers: int) -> SweepPlan:
    """`plan` cut into one chunk per worker when it has fewer chunks than `n_workers` workers
    (a sweep of fewer than n_workers × batch_size variants would leave workers idle): chunks
    of ceil(n_variants / n_workers) variants. Otherwise `plan` itself. Returns a `SweepPlan`."""
    n_var = plan.n_variants
    if n_workers <= 1 or n_var < 2 or len(plan.chunks) >= n_workers:
        return plan
    size = -(-n_var // min(n_workers, n_var))
    return SweepPlan(**{**plan.__dict__, **_chunking(plan.variants, plan.names, size)})


# `workers="auto"`: a sweep of fewer variant-steps runs in-process. Starting a local cluster
# and its workers' imports cost 3-5 s on 2 cores; the break-even of in-process against 2
# workers was ~6e4 variant-steps for the flexible slider-crank (7.1k against 11.7k
# variant-steps/s) and ~5e5 for the spin-up beam (46k against 71k), README "Benchmarks"
AUTO_MIN_VARIANT_STEPS = 200_000


def auto_workers(plan: SweepPlan, cpus: int | None = None) -> int | None:
    """The number of local worker processes `workers="auto"` starts for a sweep plan: None
    (in-process) on a machine with one core, for a single variant, or for fewer than
    AUTO_MIN_VARIANT_STEPS variant-steps; otherwise one per core, at most one per variant."""
    cpus = (os.cpu_count() or 1) if cpus is None else cpus
    st = plan.settings
    n_steps = step_count(0.0, st["t_end"], st["dt"], st["save_every"])
    if cpus < 2 or plan.n_variants < 2 or plan.n_variants * n_steps < AUTO_MIN_VARIANT_STEPS:
        return None
    return min(cpus, plan.n_variants)


def check_workers(workers) -> None:
    """Raise ModelError unless workers is None, "auto" or an integer ≥ 1."""
    if workers is None or workers == "auto":
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ModelError([Problem("--workers", f"must be an integer ≥ 1 or 'auto', got "
                                  f"{workers!r}", "give a positive number of worker "
                                  "processes, or auto")])


def sweep_file(path, params: Mapping[str, Sequence[float]] | None = None, *,
               grid: str = "product", t_end: float | None = None, analysis: str | None = None,
               scheduler: str | None = None, workers: int | str | None = None, client=None,
               batch_size: int = 64, outputs: bool = True,
               progress: Callable[[int, int], None] | None = None,
               stats: dict | None = None, plan: SweepPlan | None = None):
    """Run the transient analysis of a model file for every variant of a parameter sweep.

    Args:
        path: the TOML model file (its first [[analysis]] type = "transient", or `analysis`).
        params: {parameter path: values} (see `flexlink.parameters`; SI units).
        grid: 'product' (every combination, the first path varies slowest) or 'zip'.
        t_end: override the analysis' end time [s].
        scheduler: address of a Dask scheduler ("tcp://HOST:PORT") to run the chunks on;
        workers: or the number of worker processes of an embedded LocalCluster on loopback,
            or "auto": in-process for a small sweep, else one worker per core
            (`auto_workers`);
        client: or an existing `distributed.Client`. None of them: in-process, chunk by chunk.
        batch_size: variants per chunk (one task, one vmapped batch); on workers, a sweep
            with fewer chunks than workers is cut into one chunk per worker.
        outputs: write every named output of a run file per variant (the schema of
            `flexlink run`'s files plus the `variant` dimension, `flexlink.results.
            sweep_dataset`; made on the workers); False: the states q, q̇, λ only.
        progress: called as progress(finished variants, total) after each chunk.
        stats: a dict to fill with the run's figures: n_variants, n_chunks, n_steps (per
            variant), wall_s, variant_steps_per_s, chunk_pids {chunk: pid of the process that
            returned it}, failed_chunks {chunk: message}.
        plan: a `SweepPlan` from `plan_sweep` (then path, params, grid, t_end, analysis and
            batch_size are not used).
    Returns:
        An xarray Dataset (variant × time) laid out as `SweepResult.to_dataset()`, plus
        `message` (variant) with the failure text of failed variants. Raises `ModelError` for
        bad input (model file, parameter paths, values, settings) before anything runs, and
        `RuntimeError` if the gathered chunks do not cover every variant exactly once.
    """
    t_start = time.perf_counter()
    check_workers(workers)
    if workers == "auto" and (scheduler is not None or client is not None):
        workers = None
    if sum(x is not None for x in (scheduler, workers, client)) > 1:
        raise ModelError([Problem("--scheduler/--workers", "give only one of them",
                                  "connect to a scheduler OR start local workers")])
    if plan is None:
        plan = plan_sweep(path, params or {}, grid=grid, t_end=t_end, analysis=analysis,
                          batch_size=batch_size)
    if workers == "auto":
        workers = auto_workers(plan)
    if stats is not None:
        stats["workers"] = workers
    text, label, settings, vs, models = (plan.text, plan.label, plan.settings, plan.variants,
                                         plan.models)
    settings = dict(settings, outputs=bool(outputs))
    names, n_var = plan.names, len(vs)
    results: list[dict] = []
    failed: dict[int, str] = {}
    pids: dict[int, int] = {}
    done = 0
    if scheduler is None and workers is None and client is None:
        chunks, chunk_vals, pad = plan.chunks, plan.chunk_values, plan.pad
        for c, idx in enumerate(chunks):
            r = run_chunk(text, label, idx, chunk_vals[c], settings, pad)
            results.append(r)
            pids[c] = r["pid"]
            done += len(idx)
            if progress is not None:
                progress(done, n_var)
    else:
        from distributed import Client, as_completed

        cluster = own_client = None
        try:
            if client is None:
                if workers is not None:
                    cluster = start_local_cluster(workers)
                    own_client = Client(cluster)
                else:
                    try:
                        own_client = Client(scheduler, timeout="10s")
                    except (OSError, TimeoutError, ValueError) as exc:
                        raise ModelError([Problem("--scheduler", f"cannot connect to "
                                                  f"{scheduler!r}: {exc}",
                                                  "give the address of a running Dask "
                                                  "scheduler, e.g. tcp://127.0.0.1:8786")]) \
                            from None
                cl = own_client
            else:
                cl = client
            plan = spread_over(plan, workers if workers is not None
                               else len(cl.scheduler_info().get("workers", {})))
            chunks, chunk_vals, pad = plan.chunks, plan.chunk_values, plan.pad
            tag = f"{os.getpid()}-{time.monotonic_ns()}"
            futs, flist = {}, []
            for c, idx in enumerate(chunks):
                f = cl.submit(run_chunk, text, label, idx, chunk_vals[c], settings, pad,
                              key=f"flexlink-sweep-{tag}-chunk-{c}", pure=False, retries=0)
                futs[f.key] = c
                flist.append(f)
            del f
            for f in as_completed(flist):
                c = futs[f.key]
                try:
                    r = f.result()
                except Exception as exc:  # noqa: BLE001 - the chunk's variants get a code
                    failed[c] = f"{type(exc).__name__}: {exc}"
                else:
                    results.append(r)
                    pids[c] = r["pid"]
                done += len(chunks[c])
                if progress is not None:
                    progress(done, n_var)
                f.release()
            flist.clear()
        finally:
            if own_client is not None:
                own_client.close()
            if cluster is not None:
                cluster.close()

    # gather by variant index: every index exactly once
    seen = np.zeros(n_var, dtype=np.int64)
    for r in results:
        np.add.at(seen, r["indices"], 1)
    for c, msg in failed.items():
        seen[chunks[c]] += 1
    if np.any(seen != 1):
        bad = np.nonzero(seen != 1)[0]
        raise RuntimeError(f"sweep results do not cover every variant exactly once: variants "
                           f"{bad[:10].tolist()} arrived {seen[bad[:10]].tolist()} times")
    n_steps = step_count(0.0, settings["t_end"], settings["dt"], settings["save_every"])
    t = (results[0]["t"] if results else
         settings["dt"] * settings["save_every"] * np.arange(n_steps // settings["save_every"]
                                                              + 1))
    failed_parts = [{"indices": chunks[c], "code": np.full(len(chunks[c]), int(TASK_FAILED)),
                     "fail_t": np.zeros(len(chunks[c])),
                     "message": [f"{Code.TASK_FAILED.message}: {msg}"] * len(chunks[c])}
                    for c, msg in failed.items()]
    arrays = gather_variants(list(results) + failed_parts, n_var, t, settings["dt"],
                             max(m.top.n_full for m in models),
                             max(m.top.n_constraints for m in models))
    res = SweepResult(parameters={n: np.asarray([v[n] for v in vs]) for n in names},
                      models=models, dt=settings["dt"],
                      integrator=_integrator(settings), **arrays)
    for k, ws in enumerate(res.warnings):     # found on the workers: emitted here
        for w in ws:
            warnings.warn(f"variant {k}: {w['message']}", FlexlinkValidityWarning,
                          stacklevel=2)
    message = arrays["message"]
    if outputs:      # the run file's schema, each variant's part made on its worker
        per = [None] * n_var
        for r in results:
            for k, d in zip(r["indices"], r.get("datasets") or [None] * len(r["indices"])):
                per[int(k)] = d
        ds = (sweep_dataset(res, parts=per) if any(d is not None for d in per)
              else res.to_dataset())
    else:
        ds = res.to_dataset()           # states only
    ds["message"] = ("variant", np.asarray(message, dtype=object),
                     {"long_name": "failure message (empty: completed)"})
    wall = time.perf_counter() - t_start
    ds.attrs.update({"model_file": str(label), "analysis": plan.analysis,
                     "t_end": settings["t_end"], "grid": plan.grid, "batch_size": plan.batch_size,
                     "n_chunks": len(chunks),
                     "formulation": settings["formulation"],
                     "initial": settings.get("initial", "undeformed")})
    if stats is not None:
        stats.update({"n_variants": n_var, "n_chunks": len(chunks), "n_steps": n_steps,
                      "wall_s": wall, "variant_steps_per_s": n_var * n_steps / max(wall, 1e-9),
                      "chunk_pids": pids, "failed_chunks": failed})
    return ds
