"""Size the slider-crank's elastic rod: minimum mass with the peak bending stress under a limit.

    python3 examples/rod_sizing.py [--limit 40e6] [--turns 1]

The design variable is the diameter d of the rod's solid circular section. The mass ρ π d² L / 4
falls with d, the peak bending stress max |M c / I| in the steady periodic motion at 150 rad/s
rises as d shrinks (the inertia load goes as d², the section modulus as d³). SciPy's SLSQP
finds the smallest d that keeps the stress under the limit, with exact gradients of the peak
stress from `flexlink.sensitivity` (reverse mode, one backward pass per design).

The rod starts straight with the rigid-body velocities, so its free vibration adds to the forced
response in the first turn and the peak over that turn jumps between competing local maxima as
d changes (a non-smooth function, whose exact gradients flip sign). The rod is therefore given
10 % stiffness-proportional damping in its first bending mode (β = 2ζ/ω₁, ω₁ ≈ 830 rad/s), the
first turn is run in, and the peak is taken over the second turn.

What it should reproduce: the stress constraint is active at the optimum (peak stress = limit
to 0.1 %, checked against an independent `flexlink.simulate` run and the stress
post-processor), and the optimizer converges in a handful of gradient evaluations. Measured
with the defaults (200 MPa, 8 elements, dt = 5e-5 s): d = 7.0396 mm, rod mass 91.89 g,
6 SLSQP iterations and 6 stress evaluations, 3 min 48 s on 2 cores (compiles included).
"""
from __future__ import annotations

import argparse
import math

import numpy as np
from scipy.optimize import minimize

import flexlink as fl
from flexlink.library import slider_crank
from flexlink.parameters import with_parameters
from flexlink.results.stresses import link_stresses

SPEED = 150.0          # crank speed [rad/s]
DT = 5e-5              # time step [s]


ZETA = 0.10           # damping ratio of the first bending mode
BETA = 2 * ZETA / 830.0


def peak_bending(mech, t_end, t_from):
    """Peak bending stress [Pa] after t_from and its derivative with respect to the rod
    diameter [Pa/m]."""
    k0 = int(round(t_from / DT))
    s = fl.sensitivity(mech, ["rod.diameter"],
                       lambda sol: sol.peak(sol.bending_stress("rod")[k0:]),
                       t_end=t_end, dt=DT, mode="reverse")
    return s.value, s.gradient["rod.diameter"]


def main(limit: float = 200e6, turns: float = 1.0, d0: float = 10e-3, elements: int = 8):
    base = slider_crank(crank_speed=SPEED, elements=elements, rayleigh_beta=BETA)
    rod = base.item("rod")
    t_from = 2 * math.pi / SPEED                     # one turn run in
    t_end = t_from + turns * 2 * math.pi / SPEED
    cache: dict[float, tuple[float, float]] = {}
    calls = []

    def stress(d):
        d = float(d[0])
        if d not in cache:
            cache[d] = peak_bending(with_parameters(base, {"rod.diameter": d}), t_end, t_from)
            calls.append((d, cache[d][0]))
            print(f"  d = {d * 1e3:8.4f} mm   peak bending stress = {cache[d][0] / 1e6:9.4f} MPa"
                  f"   dσ/dd = {cache[d][1] / 1e9:9.4f} MPa/mm")
        return cache[d]

    mass = lambda d: rod.density * math.pi * d[0] ** 2 / 4 * rod.length          # noqa: E731
    dmass = lambda d: np.array([rod.density * math.pi * d[0] / 2 * rod.length])  # noqa: E731
    cons = {"type": "ineq",
            "fun": lambda d: np.array([1.0 - stress(d)[0] / limit]),
            "jac": lambda d: np.array([[-stress(d)[1] / limit]])}
    # scale the variable to mm so SLSQP's steps are O(1)
    res = minimize(lambda x: mass(x * 1e-3) * 1e3, [d0 * 1e3],
                   jac=lambda x: dmass(x * 1e-3),
                   constraints=[{"type": "ineq", "fun": lambda x: cons["fun"](x * 1e-3),
                                 "jac": lambda x: cons["jac"](x * 1e-3) * 1e-3}],
                   bounds=[(3.0, 20.0)], method="SLSQP", options={"ftol": 1e-7})
    d_opt = float(res.x[0]) * 1e-3
    # independent check: a plain run and the stress post-processor at the optimum
    mech = with_parameters(base, {"rod.diameter": d_opt})
    model = mech.compile()
    sol = fl.simulate(model, t_end, DT)
    ls = link_stresses(model, sol.q, mech)["rod"]
    k0 = int(round(t_from / DT))
    check = float(np.max(np.abs(ls.M[k0:] * ls.section["c"] / ls.section["I"])))
    print(f"optimum d = {d_opt * 1e3:.4f} mm, rod mass = {mass([d_opt]) * 1e3:.3f} g "
          f"({res.nit} SLSQP iterations, {len(calls)} stress evaluations, success={res.success})")
    print(f"peak bending stress at the optimum: {check / 1e6:.4f} MPa (limit {limit / 1e6:g} MPa)")
    return d_opt, check, res


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--limit", type=float, default=200e6, help="stress limit [Pa]")
    ap.add_argument("--turns", type=float, default=1.0,
                    help="crank turns over which the peak is taken (after one turn run in)")
    ap.add_argument("--elements", type=int, default=8, help="beam elements of the rod")
    a = ap.parse_args()
    main(a.limit, a.turns, elements=a.elements)
