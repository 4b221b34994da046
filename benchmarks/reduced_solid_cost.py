"""Cost per step of a reduced solid (hex8) link in a spatial model against the full mesh, in
one process.

    python3 benchmarks/reduced_solid_cost.py [--nx 24] [--steps 100] [--repeat 3] [--out PATH]

Case: examples/solid_turret.toml's mechanism (a hub spun up about the vertical carrying a
1 m aluminium bar, 40 × 40 mm, under gravity and a 20 N tip load) with the bar meshed as
nx × 2 × 2 hex8 elements (incompatible modes; nx = 24: 225 nodes, 669 coordinates full), and
the same bar reduced as the example does (Craig–Bampton with the tip node, 4 fixed-interface
modes, the default modal derivatives and inertia-load shapes). Each model is compiled and run
once (the first call: compile included), then `repeat` warm runs of `steps` steps of
dt = 2e-3 s are timed; the medians give the cost per step. Writes
benchmarks/results/reduced_solid_cost.json.
"""
from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

from reduced_rod_cost import timed          # the same timing (first call, warm median)

HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "reduced_solid_cost.json"
DT = 2e-3


def solid_model(nx: int, reduction):
    """The spun-up hub with the hex8 bar (reduced when `reduction` is given), compiled."""
    import flexlink as fl
    from flexlink.meshing.box_mesh import box_mesh
    mesh = box_mesh(1.0, 0.04, 0.04, nx, 2, 2, "hex8")
    m = fl.Mechanism("solid_turret", gravity=(0.0, 0.0, -9.81))
    m.add(fl.RigidBody(name="hub", mass=5.0, inertia=((0.05, 0, 0), (0, 0.05, 0),
                                                      (0, 0, 0.08))),
          fl.SpatialRevoluteJoint(name="bearing", parent="ground", child="hub", axis=(0, 0, 1),
                                  drive=fl.SpinUp(final_speed=6.0, spin_up_time=0.4)),
          fl.MeshedLink(name="bar", mesh=mesh, E=7e10, nu=0.33, density=2700.0,
                        reduction=reduction),
          fl.WeldJoint(name="root", parent="hub", child="bar"),
          fl.PointLoad(name="tip", body="bar", at=(1.0, 0.0, 0.0), force=(0.0, 0.0, -20.0)))
    return m.compile(), mesh.n_nodes


def main():
    """Run the comparison and write the JSON file."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nx", type=int, default=24)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--out", type=Path, default=OUT)
    args = p.parse_args()
    from flexlink.reduction.settings import Reduction
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full, n_nodes = solid_model(args.nx, None)
        t0 = time.perf_counter()
        red, _ = solid_model(args.nx, Reduction(modes=4))
        reduce_s = time.perf_counter() - t0
        f_first, f_warm = timed(full, args.steps, args.repeat, DT)
        r_first, r_warm = timed(red, args.steps, args.repeat, DT)
    res = {"case": "spun-up hub with a hex8 bar, dt = 2e-3 s", "mesh_nodes": n_nodes,
           "steps": args.steps, "repeat": args.repeat,
           "full": {"coordinates": full.top.n_full, "first_call_s": f_first,
                    "warm_median_s": f_warm, "per_step_ms": 1e3 * f_warm / args.steps},
           "reduced": {"coordinates": red.top.n_full, "compile_with_reduction_s": reduce_s,
                       "first_call_s": r_first, "warm_median_s": r_warm,
                       "per_step_ms": 1e3 * r_warm / args.steps},
           "speedup_per_step": f_warm / r_warm}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2))
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
