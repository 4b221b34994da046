"""What a vmapped slider-crank batch costs per variant against a single run: each part of the
step timed alone at batch size 1 and 16.

Usage: python3 benchmarks/batch_breakdown.py [--batch 16] [--repeats 5]
Writes benchmarks/results/batch_breakdown.json.

The state is that of the flexible slider-crank (8 elements, dt 1e-5 s) after 200 steps, copied
B times (B = 1 and --batch). Each part is vmapped over the copies and evaluated N times in one
`fori_loop`, compiled with the XLA options of a sweep's batch programs
(`flexlink.programs.batch_options`: YNNPACK fusions off); µs per batched call = median over
the repeats / N, and per member = that / B. The parts: the step residual, the iteration matrix
(tangent + its inverse), the tangent alone (the iteration matrix of `kane.equations`), the LU
inverse alone, and one whole step with the matrix kept (`step_with_retry` under vmap, as a
sweep runs it: the matrix is refreshed for the batch when a member asks). A part whose cost
per member does not fall with B is bound by its arithmetic, not by XLA's per-operation
overhead, and batching cannot amortize it.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("-n", type=int, default=200, help="evaluations per timing")
    ap.add_argument("--out", type=Path, default=HERE / "results" / "batch_breakdown.json")
    a = ap.parse_args(argv)

    import jax
    import jax.numpy as jnp
    import numpy as np

    import flexlink as fl
    from flexlink.programs import batch_options
    from flexlink.integrators.generalized_alpha import GeneralizedAlpha
    from flexlink.integrators.linear_solvers import dense_inverse, empty_matrix
    from flexlink.integrators.state import State
    from flexlink.integrators.step import step_with_retry
    from flexlink.kane.equations import iteration_matrix
    from flexlink.library import slider_crank
    from flexlink.runtime import write_atomic

    model, dt = slider_crank(elements=8).compile(), 1e-5
    sol = fl.simulate(model, 200 * dt, dt, save_every=200)
    free = np.asarray(model.top.free)
    st = State(jnp.asarray(sol.t[-1]), jnp.asarray(sol.q[-1]), jnp.asarray(sol.qd[-1]),
               jnp.asarray(sol.qdd[-1]), jnp.asarray(sol.qdd[-1][free]),
               jnp.asarray(sol.lam[-1]))
    integ = GeneralizedAlpha()
    lay = integ.layout(model)
    eq = integ.step_equations(model, st, dt)
    s2, m2, *_ = step_with_retry(model, integ, st, dt, empty_matrix(model, lay))
    nf = free.size

    def tangent(x):
        q1, qd1, qdd1 = eq.full(x)
        return iteration_matrix(model, q1, qd1, qdd1, x[nf:], eq.t1, 1e-10, 1e-5, 1.0)

    def whole_step(c):
        s, m = c
        s3, m3, *_ = step_with_retry(model, integ, s, dt, m, axis_name="b")
        return s3, m3

    def timed(f, x, batched_step=False):
        fb = jax.vmap(f, axis_name="b") if batched_step else jax.vmap(f)

        def loop(x):
            def body(i, c):
                y = fb(c)
                if batched_step:
                    return y
                return c + 1e-300 * sum(jnp.sum(v) for v in jax.tree_util.tree_leaves(y))
            return jax.lax.fori_loop(0, a.n, body, x)

        # compiled as a sweep's batch programs are (YNNPACK fusions off)
        g = jax.jit(loop).lower(x).compile(compiler_options=batch_options())
        jax.block_until_ready(g(x))
        ts = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            jax.block_until_ready(g(x))
            ts.append((time.perf_counter() - t0) / a.n * 1e6)
        return statistics.median(ts)

    rows = {}
    for b in (1, a.batch):
        def tile(v, b=b):
            return jnp.stack([v] * b)

        xb = tile(eq.x0) * (1 + 1e-9 * jnp.arange(b)[:, None])
        ab = jax.vmap(tangent)(xb)
        parts = {
            "step residual": (eq.residual, xb, False),
            "iteration matrix (tangent + inverse)": (lambda x: eq.factor(x, lay), xb, False),
            "tangent alone": (tangent, xb, False),
            "LU inverse alone": (lambda m: dense_inverse(m).inv, ab, False),
            "one whole step, matrix kept": (whole_step, (jax.tree_util.tree_map(tile, s2),
                                                         jax.tree_util.tree_map(tile, m2)),
                                            True),
        }
        for name, (f, x, step) in parts.items():
            us = timed(f, x, step)
            rows.setdefault(name, {})[f"B={b}"] = {"us_per_batched_call": us,
                                                   "us_per_member": us / b}
            print(f"B = {b:3d}  {name:40s} {us:9.1f} µs per call, {us / b:8.2f} per member",
                  flush=True)
    out = {"case": "slider_crank", "dt": dt, "unknowns": int(eq.x0.size),
           "machine": {"cpus": os.cpu_count(), "load_avg": os.getloadavg(),
                       "jax": jax.__version__},
           "parts": rows}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(a.out, (json.dumps(out, indent=2) + "\n").encode())
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
