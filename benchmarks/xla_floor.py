"""The floor of XLA on CPU for small programs: what one dispatched operation costs.

Usage: python3 benchmarks/xla_floor.py [--repeats 5]
Writes benchmarks/results/xla_floor.json.

A Newton iteration of a small model is a chain of a hundred or so tiny operations; XLA on CPU
runs each fusion (and each library call) of the compiled program as its own kernel call, so
below some size an iteration costs (number of fusions) × (cost of one kernel call), whatever the
arithmetic. This measures that cost in the setting of flexlink's time loop: a `fori_loop` whose
body is a chain of k dependent reductions of an (8, 4) array (each reduction materialized
behind an optimization barrier: its own fusion, counted in the optimized HLO), for k = 0, 8,
16, ..., 64: µs per iteration over the number of fusions is the cost of one fusion (it grows
with the count: about 0.05 µs at 8 fusions, 0.25 µs at 60); a least-squares slope is recorded
too. With the fusion counts
of the slider-crank's compiled step (`iteration_breakdown.py`) it gives the floor of one
iteration of the present kernels, to compare with Exudyn's µs per iteration.

Caution (2026-12-22): the figure per fusion overstates the cost of an operation. XLA drops
the optimization barriers of this chain and fuses it with recomputation: the j-th fusion
recomputes the j − 1 reductions before it, so the work grows as k², and µs per fusion grows
with k for that reason. The steps of flexlink's real programs cost 0.03–0.1 µs per dispatched
operation (`iteration_breakdown.py`: wall µs of the step residual over its dispatched
operations, and the profiler's count of executed operations per step); what is left per
operation is XLA's CPU thunk executor, which runs a program of more than 8 operations on its
thread pool.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("-n", type=int, default=20000, help="loop iterations per timing")
    ap.add_argument("--out", type=Path, default=HERE / "results" / "xla_floor.json")
    a = ap.parse_args(argv)

    import jax
    import jax.numpy as jnp
    import numpy as np

    import flexlink  # noqa: F401  (x64, as flexlink runs)
    from flexlink.runtime import write_atomic

    x0 = jnp.asarray(np.linspace(0.1, 0.9, 32).reshape(8, 4))
    rows = []
    for k in range(0, 72, 8):
        def body(i, x, k=k):
            for j in range(k):
                # a reduction feeding the next op, materialized (the barrier keeps XLA from
                # fusing the chain into its consumers and recomputing it): one fusion each
                x = jax.lax.optimization_barrier(
                    x + 1e-9 * jnp.sum(x * (1.0 + 0.01 * j), axis=1, keepdims=True))
            return x * (1.0 - 1e-12)

        @jax.jit
        def prog(x):
            return jax.lax.fori_loop(0, a.n, body, x)

        txt = prog.lower(x0).compile().as_text()
        loop_body = [b for b in re.split(r"\n(?=\S)", txt) if "fusion" in b]
        fusions = len(re.findall(r"= \S+ fusion\(", txt))
        prog(x0).block_until_ready()
        ts = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            prog(x0).block_until_ready()
            ts.append((time.perf_counter() - t0) / a.n * 1e6)
        med = statistics.median(ts)
        rows.append({"reductions": k, "fusions_in_program": fusions,
                     "us_per_iteration": med, "us_per_fusion": med / max(fusions, 1),
                     "us_all": ts})
        print(f"k = {k:3d}: {fusions:3d} fusions, {rows[-1]['us_per_iteration']:.3f} µs/iteration",
              flush=True)
        del loop_body
    ks = np.array([r["reductions"] for r in rows], float)
    us = np.array([r["us_per_iteration"] for r in rows])
    slope, intercept = np.polyfit(ks, us, 1)
    out = {"machine": {"cpus": os.cpu_count(), "load_avg": os.getloadavg(),
                       "jax": jax.__version__},
           "us_per_fusion_slope": float(slope), "us_per_loop_iteration_intercept": float(intercept),
           "us_per_fusion_at_most_fusions": rows[-1]["us_per_fusion"],
           "rows": rows}
    print(f"one fusion: {rows[-1]['us_per_fusion']:.3f} µs at {rows[-1]['fusions_in_program']} "
          f"fusions (slope {slope:.3f} µs)")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(a.out, (json.dumps(out, indent=2) + "\n").encode())
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
