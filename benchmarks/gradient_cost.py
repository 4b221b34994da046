"""Cost of one reverse-mode gradient of a peak response vs one forward run (issue 5 target ≤ 3×).

    python3 benchmarks/gradient_cost.py [--quick]

Flexible slider-crank (8 elements), peak |mid-span deflection| over the run, gradient with
respect to the rod diameter, Young's modulus and the crank speed. Both timings are medians of 3
after a warm-up call (compile excluded, reported separately); the reverse gradient with both
derivative solvers ('iterative', the default, and 'direct'). Writes
benchmarks/results/gradient_cost.json.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

import flexlink as fl
from flexlink.library import slider_crank, spin_up_beam

OUT = Path(__file__).resolve().parent / "results" / "gradient_cost.json"


def timed(fn, n=3):
    t = time.perf_counter()
    fn()
    first = time.perf_counter() - t
    runs = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t)
    return first, statistics.median(runs)


def case(name, mech, params, response, t_end, dt):
    model = mech.compile()
    fwd_first, fwd = timed(lambda: fl.simulate(model, t_end, dt))
    def grad(mode, solver):
        return lambda: fl.sensitivity(mech, params, response, t_end=t_end, dt=dt, mode=mode,
                                      derivative_solver=solver)

    rev_first, rev = timed(grad("reverse", "iterative"))
    dir_first, direct = timed(grad("reverse", "direct"))
    jvp_first, jvp = timed(grad("forward", None), n=1)         # its default: direct
    a, b = grad("reverse", "iterative")(), grad("reverse", "direct")()
    agree = max(abs(a.gradient[p] - b.gradient[p]) / abs(b.gradient[p]) for p in params)
    n_steps = int(round(t_end / dt))
    return {"case": name, "steps": n_steps, "parameters": params,
            "forward_run_s": fwd, "reverse_gradient_s": rev, "forward_mode_gradient_s": jvp,
            "reverse_gradient_direct_s": direct,
            "ratio_reverse_to_run": rev / fwd, "ratio_forward_mode_to_run": jvp / fwd,
            "ratio_reverse_direct_to_run": direct / fwd,
            "iterative_vs_direct_max_relative_difference": agree,
            "first_call_s": {"run": fwd_first, "reverse": rev_first,
                             "reverse_direct": dir_first, "forward_mode": jvp_first},
            "target_ratio": 3.0}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    turns = 0.25 if a.quick else 1.0
    rows = [
        case("slider_crank_flexible", slider_crank(elements=8),
             ["rod.diameter", "rod.E", "crank_joint.drive.speed"],
             lambda s: s.peak(s.node_displacement("rod", "mid")[:, 1]),
             turns * 2 * np.pi / 150.0, 1e-5 if not a.quick else 5e-5),
        case("spin_up_beam", spin_up_beam(elements=8),
             ["beam.EI", "beam.mass_per_length", "hub.drive.final_speed"],
             lambda s: s.peak(s.node_displacement("beam", "tip")[:, 1]),
             2.0 if a.quick else 20.0, 1e-3),
    ]
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text(json.dumps(rows, indent=2))
    for r in rows:
        print(f"{r['case']}: run {r['forward_run_s']:.3f} s, reverse gradient "
              f"{r['reverse_gradient_s']:.3f} s (ratio {r['ratio_reverse_to_run']:.2f}; direct "
              f"{r['ratio_reverse_direct_to_run']:.2f}), forward-mode gradient ratio "
              f"{r['ratio_forward_mode_to_run']:.2f}, iterative vs direct "
              f"{r['iterative_vs_direct_max_relative_difference']:.1e}")


if __name__ == "__main__":
    main()
