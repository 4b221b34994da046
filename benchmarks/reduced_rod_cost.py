"""Cost per step of a reduced plane-stress connecting rod against the full mesh, in one process.

    python3 benchmarks/reduced_rod_cost.py [--nx 166] [--steps 400] [--repeat 3] [--out PATH]

Case: the flexible slider-crank (`flexlink.library.slider_crank`, 150 rad/s, tangent frame) with
its rod as a quad4 plane-stress mesh of the benchmark rod's equivalent rectangle (height
h = √(12 I/A) = 5.196 mm, thickness A/h), nx × 2 elements: nx = 166 gives 501 nodes (1002
nodal coordinates, 996 after the root clamp). The same rod reduced by Craig–Bampton (the tip
pin as interface, 4 fixed-interface modes, modal derivatives of the constraint modes and of
the lowest 2 modes, the acceleration and spin load shapes). Each model is compiled and run once
(the first call: compile included), then `repeat` warm runs of `steps` steps of dt = 1e-5 s are
timed; the medians give the cost per step. Writes benchmarks/results/reduced_rod_cost.json.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "reduced_rod_cost.json"


def rod_model(nx: int, reduction):
    """The slider-crank with the meshed rod (reduced when `reduction` is given), compiled."""
    import flexlink as fl
    from flexlink.library import slider_crank
    from flexlink.meshing import rectangle_mesh
    a, i = np.pi * 0.006**2 / 4, np.pi * 0.006**4 / 64
    h, L = np.sqrt(12 * i / a), 0.3
    mesh = rectangle_mesh(L, h, nx, 2, "quad4")
    out = fl.Mechanism("slider_crank_meshed_rod", gravity=(0.0, 0.0))
    for it in slider_crank(reference="tangent").items:
        if it.name == "rod":
            it = fl.MeshedLink(name="rod", mesh=mesh, thickness=a / h, E=2e11, nu=0.3,
                               density=7870.0, reduction=reduction)
        if it.name == "slider_pin":
            it = it.model_copy(update={"parent_at": (L, 0.0)})
        out.add(it)
    return out.compile(), mesh.n_nodes


def timed(model, steps: int, repeat: int, dt: float = 1e-5):
    """(first call [s], median warm call [s]) of `steps` steps of dt [s]."""
    import flexlink as fl
    t0 = time.perf_counter()
    fl.simulate(model, steps * dt, dt, save_every=steps)
    first = time.perf_counter() - t0
    warm = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fl.simulate(model, steps * dt, dt, save_every=steps)
        warm.append(time.perf_counter() - t0)
    return first, statistics.median(warm)


def main():
    """Run the comparison and write the JSON file."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nx", type=int, default=166)
    p.add_argument("--steps", type=int, default=400)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--out", type=Path, default=OUT)
    args = p.parse_args()
    from flexlink.reduction.settings import Reduction
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full, n_nodes = rod_model(args.nx, None)
        red, _ = rod_model(args.nx, Reduction(modes=4, derivatives=2))
        f_first, f_warm = timed(full, args.steps, args.repeat)
        r_first, r_warm = timed(red, args.steps, args.repeat)
    res = {"case": "slider-crank, quad4 plane-stress rod, dt = 1e-5 s",
           "mesh_nodes": n_nodes, "steps": args.steps, "repeat": args.repeat,
           "full": {"coordinates": full.top.n_full, "first_call_s": f_first,
                    "warm_median_s": f_warm, "per_step_ms": 1e3 * f_warm / args.steps},
           "reduced": {"coordinates": red.top.n_full, "first_call_s": r_first,
                       "warm_median_s": r_warm, "per_step_ms": 1e3 * r_warm / args.steps},
           "speedup_per_step": f_warm / r_warm}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2))
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
