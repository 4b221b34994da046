"""XLA's CPU settings measured on flexlink's programs: where to allow YNNPACK fusions.

Usage: python3 benchmarks/xla_flags.py [--rounds 3] [--settings flexlink,xla,off_everywhere]
Writes benchmarks/results/xla_flags.json.

jaxlib 0.9/0.10 can hand parts of a compiled program to YNNPACK (the XLA option
`xla_cpu_experimental_ynn_fusion_type`). flexlink compiles its vmapped batch programs with it
off and every other program with XLA's defaults (`flexlink.programs.batch_options`); this
benchmark is the measurement behind that choice. Each setting runs in its own child process,
one child per setting per round, the settings interleaved within each round; a child measures

* single runs: µs per step of the flexible slider-crank and the spin-up beam
  (`flexlink.benchmarks.runner.run_case`, median of 3 runs);
* batches: variant-steps/s of one in-process vmapped sweep of 16 slider-crank variants and of
  64 spin-up variants (the cases of `speed_vs_exudyn.py`, median of 3 warm sweeps);
* a reverse gradient: the spin-up beam's peak tip deflection over 4 s (dt 1e-3 s) with
  respect to EI, the mass per length and the final hub speed (median of 3 after the first).

Settings: flexlink = its default (YNNPACK fusions off in the batch programs only); xla =
XLA's defaults everywhere (FLEXLINK_XLA_FLAGS=xla); off_everywhere = YNNPACK fusions off in
every program (XLA_FLAGS). The first round warms the compilation cache and is not counted;
figures are medians over the counted rounds.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SETTINGS = {
    "flexlink": {},
    "xla": {"FLEXLINK_XLA_FLAGS": "xla"},
    "off_everywhere": {"XLA_FLAGS": "--xla_cpu_experimental_ynn_fusion_type="},
}


def _child() -> dict:
    sys.path.insert(0, str(HERE))
    import numpy as np

    import speed_vs_exudyn as S
    from flexlink.analyses.sweep import sweep
    from flexlink.benchmarks.runner import run_case
    from flexlink.io.model_file import load_model

    rec = {"XLA_FLAGS": os.environ.get("XLA_FLAGS", "")}
    for case in ("slider_crank_flexible", "spin_up_beam"):
        rec[f"single_{case}_us_per_step"] = statistics.median(
            run_case(case)["us_per_step"] for _ in range(3))
    for name, c in S.BATCH.items():
        mech, _ = load_model(ROOT / c["file"])
        vals = list(S._values(c))

        def run():
            return sweep(mech, {c["param"]: vals}, t_end=c["t_end"], dt=c["dt"],
                         batch_size=c["n"], monitors=None)
        run()
        walls = []
        for _ in range(3):
            t0 = time.perf_counter()
            r = run()
            walls.append(time.perf_counter() - t0)
        assert np.all(r.code == 0), r.message
        steps = c["n"] * round(c["t_end"] / c["dt"])
        rec[f"batch_{name}_variant_steps_per_s"] = steps / statistics.median(walls)
    import flexlink as fl
    from flexlink.library import spin_up_beam

    mech = spin_up_beam(elements=8)

    def peak_tip(s):      # one function object: a new one per call would retrace each time
        return s.peak(s.node_displacement("beam", "tip")[:, 1])

    def gradient():
        return fl.sensitivity(mech, ["beam.EI", "beam.mass_per_length",
                                     "hub.drive.final_speed"], peak_tip,
                              t_end=4.0, dt=1e-3, mode="reverse")
    gradient()
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        gradient()
        walls.append(time.perf_counter() - t0)
    rec["reverse_gradient_spin_up_4s_s"] = statistics.median(walls)
    return rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--child", action="store_true")
    ap.add_argument("--rounds", type=int, default=3, help="counted rounds (plus one warm-up)")
    ap.add_argument("--settings", default=",".join(SETTINGS))
    ap.add_argument("--out", type=Path, default=HERE / "results" / "xla_flags.json")
    a = ap.parse_args(argv)
    if a.child:
        print(json.dumps(_child()), flush=True)
        return 0
    sys.path.insert(0, str(HERE))
    import speed_vs_exudyn as S
    from flexlink.runtime import write_atomic

    names = a.settings.split(",")
    unknown = [n for n in names if n not in SETTINGS]
    if unknown:
        ap.error(f"unknown settings {unknown}: choose from {list(SETTINGS)}")
    st0, t_start = S._steal(), time.time()
    samples: dict[str, list[dict]] = {n: [] for n in names}
    for r in range(a.rounds + 1):
        for n in names:
            env = {k: v for k, v in os.environ.items()
                   if k not in ("XLA_FLAGS", "FLEXLINK_XLA_FLAGS")}
            env.update(SETTINGS[n])
            print(f"+ {n} round {r}", file=sys.stderr, flush=True)
            p = subprocess.run([sys.executable, __file__, "--child"], capture_output=True,
                               text=True, env=env, cwd=ROOT)
            if p.returncode != 0:
                raise RuntimeError(f"setting {n} failed:\n{p.stderr[-3000:]}")
            if r:
                samples[n].append(json.loads(p.stdout.strip().splitlines()[-1]))
    st1 = S._steal()
    out = {"machine": {"cpus": os.cpu_count(), "cpu": S._cpu_model(),
                       "load_avg_end": os.getloadavg(),
                       "steal_fraction": (st1[0] - st0[0]) / max(st1[1] - st0[1], 1.0),
                       "wall_s": time.time() - t_start},
           "rounds": a.rounds, "settings": {}}
    for n, recs in samples.items():
        keys = [k for k in recs[0] if k != "XLA_FLAGS"]
        out["settings"][n] = {"XLA_FLAGS": recs[0]["XLA_FLAGS"],
                              **{k: {"samples": [x[k] for x in recs],
                                     "median": statistics.median(x[k] for x in recs)}
                                 for k in keys}}
    if "xla" in samples:       # > 1: more variant-steps/s, or more time per step / gradient
        base = out["settings"]["xla"]
        out["ratio_to_xla_defaults"] = {
            n: {k: out["settings"][n][k]["median"] / base[k]["median"] for k in base
                if k != "XLA_FLAGS"} for n in samples if n != "xla"}
    write_atomic(a.out, (json.dumps(out, indent=2) + "\n").encode())
    print(json.dumps(out.get("ratio_to_xla_defaults", out["settings"]), indent=2))
    print(f"wrote {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
