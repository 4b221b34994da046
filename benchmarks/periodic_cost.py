"""Cost of the periodic steady state by shooting against a transient run to the same accuracy.

    python3 benchmarks/periodic_cost.py [--tol 1e-8] [--repeat 3] [--out PATH]

Case: the flexible slider-crank of examples/slider_crank_periodic.toml (4 elements, Rayleigh
β = 2e-5 s, crank 150 rad/s, N = 400 steps per period, generalized-α ρ∞ = 0.9, full Newton at
tight step tolerances, `TIGHT`). Both from the same first guess, the quasi-static running
state at t = 0:

* shooting: `flexlink.periodic_orbit` to `tol` (relative ‖x(T) − x(0)‖, x the independent
  positions and speeds);
* transient: `flexlink.simulate` from the same start; its distance from the orbit at the end
  of each period k, e_k = max over the independent coordinates of |x(kT) − x*| relative to
  the orbit's peak |q_I| and |q̇_I| (the shooting's measure), and the first k with e_k ≤ tol
  (measured on a run of 6 periods more than ln(tol/e_0)/ln ρ estimates, ρ the orbit's
  largest |multiplier|); then a run of exactly k periods is timed.

Wall times: the first call of each (compiles included), then the median of `repeat` warm
calls, in one process. Writes benchmarks/results/periodic_cost.json.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
OUT = HERE / "results" / "periodic_cost.json"
EXAMPLE = ROOT / "examples" / "slider_crank_periodic.toml"
#: full Newton at tight step tolerances: at the defaults (modified Newton) the transient's
#: distance from the orbit jumps now and then by up to 1e-5 and does not settle below 1e-8
TIGHT = dict(rho_inf=0.9, atol=1e-14, rtol=1e-13, atol_velocity=1e-12,
             atol_acceleration=1e-10, modified=False)


def _timed(fn, repeat: int):
    t = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t
    runs = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        runs.append(time.perf_counter() - t)
    return first, statistics.median(runs), runs, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    import flexlink as fl
    from flexlink.io.model_file import load_model
    from flexlink.runtime import write_atomic

    load_start = os.getloadavg()
    mech, analyses = load_model(EXAMPLE)
    dt = analyses["periodic"].dt
    model = mech.compile()
    integ = fl.GeneralizedAlpha(**TIGHT)
    shoot_first, shoot, shoot_runs, orb = _timed(
        lambda: fl.periodic_orbit(model, dt=dt, integrator=integ, tol=a.tol), a.repeat)
    n, ind = orb.steps_per_period, np.asarray(orb.coordinates)
    scale = (float(np.max(np.abs(orb.solution.q[:, ind]))),
             float(np.max(np.abs(orb.solution.qd[:, ind]))))

    def distance(q, qd):
        return max(float(np.max(np.abs(q[ind] - orb.solution.q[0, ind]))) / scale[0],
                   float(np.max(np.abs(qd[ind] - orb.solution.qd[0, ind]))) / scale[1])

    estimate = orb.transient_periods(a.tol)
    long_periods = int(estimate) + 6   # longer: a step fails at t = 1.73 s (41 periods)
    sol = fl.simulate(model, long_periods * orb.period, dt, integrator=integ,
                      initial="quasi_static", monitors=None, save_every=n)
    q_k, qd_k = np.asarray(sol.q), np.asarray(sol.qd)         # row k: the state at kT
    e = [distance(q_k[k], qd_k[k]) for k in range(long_periods + 1)]
    reached = next((k for k, v in enumerate(e) if v <= a.tol), None)
    if reached is None:
        write_atomic(a.out, (json.dumps({"error": f"the transient did not reach {a.tol:g} "
                                          f"in {long_periods} periods", "distance": e},
                                         indent=2) + "\n").encode())
        raise SystemExit(f"the transient did not reach {a.tol:g} in {long_periods} periods")
    tr_first, tr, tr_runs, sol_k = _timed(
        lambda: fl.simulate(model, reached * orb.period, dt, integrator=integ,
                            initial="quasi_static", monitors=None), a.repeat)
    last = slice((reached - 1) * n, reached * n + 1)
    free = np.asarray(orb.model.top.free)
    diff = np.abs(np.asarray(sol_k.qd)[last][:, free] - orb.solution.qd[:, free])
    whole_period = float(np.max(diff / np.max(np.abs(orb.solution.qd[:, free]), axis=0)))
    rec = {
        "machine": {"cpus": os.cpu_count(), "load_avg_start": load_start},
        "case": "slider_crank_periodic (examples/slider_crank_periodic.toml)",
        "settings": {"dt_s": dt, "steps_per_period": orb.steps_per_period,
                     "period_s": orb.period, "rho_inf": 0.9, "tol": a.tol,
                     "integrator": TIGHT,
                     "independent_coordinates": int(ind.size), "repeat": a.repeat},
        "shooting": {"newton_iterations": orb.iterations, "period_runs": orb.period_runs,
                     "tangents_per_run": 2 * int(ind.size),
                     "residuals": list(orb.residuals), "first_call_s": shoot_first,
                     "warm_median_s": shoot, "warm_runs_s": shoot_runs,
                     "spectral_radius": orb.spectral_radius,
                     "guess_distance": orb.guess_distance},
        "transient": {"periods_to_tol": reached, "periods_estimated": estimate,
                      "steps": reached * orb.steps_per_period,
                      "distance_per_period": e,
                      "retried_steps_long_run": sol.retried_steps,
                      "first_call_s": tr_first, "warm_median_s": tr, "warm_runs_s": tr_runs,
                      "last_period_speed_difference_rel_peak": whole_period},
        "ratio_transient_to_shooting_warm": tr / shoot,
        "ratio_transient_to_shooting_first_call": tr_first / shoot_first,
    }
    rec["machine"]["load_avg_end"] = os.getloadavg()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(a.out, (json.dumps(rec, indent=2) + "\n").encode())
    print(f"shooting {shoot:.2f} s warm ({shoot_first:.1f} s first), {orb.period_runs} period "
          f"runs; transient {reached} periods to {a.tol:g}: {tr:.2f} s warm "
          f"({tr_first:.1f} s first); wrote {a.out}")
    return 0 if math.isfinite(tr) else 1


if __name__ == "__main__":
    raise SystemExit(main())
