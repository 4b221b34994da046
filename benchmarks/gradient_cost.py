"""Cost of one reverse-mode gradient of a peak response against one forward run (target ≤ 3×).

    python3 benchmarks/gradient_cost.py [--quick] [--old DIR] [--all]

Cases: the flexible slider-crank (8 elements, one crank turn at dt 1e-5 s), peak |mid-span
deflection| of the rod, with respect to the rod diameter, Young's modulus and the crank speed;
the spin-up beam (8 elements, 20 s at dt 1e-3 s), peak |tip deflection|, with respect to EI,
the mass per length and the final hub speed. Each case runs in its own process, for this
checkout and (``--old``) an older one in the same invocation: the forward run and the reverse
gradient are medians of 3 after a first (compiling) call, and the ratio is taken within the
process. The gradient is checked against central differences (relative step 1e-4) of runs at
tight Newton tolerance (atol 1e-14, rtol 1e-13). ``--all`` adds the reverse gradient with the
direct derivative solver and the forward-mode gradient. ``--quick``: a quarter of each run.
Writes benchmarks/results/gradient_cost.json.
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
OUT = HERE / "results" / "gradient_cost.json"
CASES = ("slider_crank_flexible", "spin_up_beam")


def _timed(fn, n=3):
    t = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t
    runs = []
    for _ in range(n):
        t = time.perf_counter()
        out = fn()
        runs.append(time.perf_counter() - t)
    return first, statistics.median(runs), out


def _setup(name: str, quick: bool):
    import numpy as np

    from flexlink.library import slider_crank, spin_up_beam

    frac = 0.25 if quick else 1.0
    if name == "slider_crank_flexible":
        return (slider_crank(elements=8), ["rod.diameter", "rod.E", "crank_joint.drive.speed"],
                lambda s: s.peak(s.node_displacement("rod", "mid")[:, 1]),
                lambda sol: np.max(np.abs(sol.node_displacement("rod", "mid")[:, 1])),
                frac * 2 * np.pi / 150.0, 1e-5)
    return (spin_up_beam(elements=8), ["beam.EI", "beam.mass_per_length",
                                       "hub.drive.final_speed"],
            lambda s: s.peak(s.node_displacement("beam", "tip")[:, 1]),
            lambda sol: np.max(np.abs(sol.node_displacement("beam", "tip")[:, 1])),
            frac * 20.0, 1e-3)


def _child(name: str, quick: bool, full: bool, check: bool) -> dict:
    import flexlink as fl
    from flexlink.parameters import with_parameters

    mech, params, response, peak, t_end, dt = _setup(name, quick)
    model = mech.compile()
    fwd_first, fwd, _ = _timed(lambda: fl.simulate(model, t_end, dt))

    def grad(mode, solver):
        return lambda: fl.sensitivity(mech, params, response, t_end=t_end, dt=dt, mode=mode,
                                      derivative_solver=solver)

    rev_first, rev, g = _timed(grad("reverse", "iterative"))
    rec = {"case": name, "steps": int(round(t_end / dt)), "parameters": params,
           "forward_run_s": fwd, "reverse_gradient_s": rev, "ratio_reverse_to_run": rev / fwd,
           "gradient": g.gradient, "first_call_s": {"run": fwd_first, "reverse": rev_first}}
    if full:
        dir_first, direct, b = _timed(grad("reverse", "direct"))
        jvp_first, jvp, _ = _timed(grad("forward", None), n=1)        # its default: direct
        rec.update({"reverse_gradient_direct_s": direct, "forward_mode_gradient_s": jvp,
                    "ratio_reverse_direct_to_run": direct / fwd,
                    "ratio_forward_mode_to_run": jvp / fwd,
                    "iterative_vs_direct_max_relative_difference": max(
                        abs(g.gradient[p] - b.gradient[p]) / abs(b.gradient[p])
                        for p in params)})
        rec["first_call_s"].update({"reverse_direct": dir_first, "forward_mode": jvp_first})
    if check:
        tight = fl.GeneralizedAlpha(atol=1e-14, rtol=1e-13)

        def value(m):
            return float(peak(fl.simulate(m.compile(), t_end, dt, integrator=tight)))

        fd = {}
        for p in params:
            x = g.parameters[p]
            h = abs(x) * 1e-4
            fd[p] = (value(with_parameters(mech, {p: x + h}))
                     - value(with_parameters(mech, {p: x - h}))) / (2 * h)
        rec["central_differences_tight"] = fd
        rec["reverse_vs_central_max_relative_difference"] = max(
            abs(g.gradient[p] - fd[p]) / abs(fd[p]) for p in params)
    return rec


def _spawn(checkout: Path, args: list[str]) -> dict:
    env = dict(os.environ, PYTHONPATH=str(checkout / "src"))
    r = subprocess.run([sys.executable, __file__, "--child", *args], capture_output=True,
                       text=True, env=env, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"child {args} failed:\n{r.stderr[-3000:]}")
    return json.loads([ln for ln in r.stdout.splitlines() if ln.startswith("{")][-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--child", nargs=4)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--all", action="store_true",
                    help="also the direct derivative solver and forward mode")
    ap.add_argument("--old", type=Path, help="an older flexlink checkout to measure beside")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    if a.child:
        name, quick, full, check = a.child
        print(json.dumps(_child(name, quick == "1", full == "1", check == "1")), flush=True)
        return 0
    codes = {"new": ROOT, **({"old": a.old.resolve()} if a.old else {})}
    out = {"machine": {"cpus": os.cpu_count(), "load_avg_start": os.getloadavg()},
           "old_checkout": str(codes.get("old", "")), "quick": a.quick, "target_ratio": 3.0,
           "cases": {}}
    for name in CASES:
        rec = {}
        for code, path in codes.items():
            print(f"+ {name} {code}", file=sys.stderr, flush=True)
            rec[code] = _spawn(path, [name, "1" if a.quick else "0", "1" if a.all else "0",
                                      "1" if code == "new" else "0"])
            print(f"  gradient/run {rec[code]['ratio_reverse_to_run']:.2f} "
                  f"(run {rec[code]['forward_run_s']:.3f} s, gradient "
                  f"{rec[code]['reverse_gradient_s']:.3f} s)", file=sys.stderr, flush=True)
        if "old" in rec:
            rec["gradient_speedup_new_vs_old"] = (rec["old"]["reverse_gradient_s"]
                                                  / rec["new"]["reverse_gradient_s"])
        out["cases"][name] = rec
    out["machine"]["load_avg_end"] = os.getloadavg()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    from flexlink.runtime import write_atomic

    write_atomic(a.out, (json.dumps(out, indent=2) + "\n").encode())
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
