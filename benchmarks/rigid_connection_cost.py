"""Cost per step of a reduced link's rigid connection under the Green–Lagrange strain (its ring
of elements evaluated in the time loop, `flexlink.elements.reduced_rim`) against the same link
with an averaging connection and pinned at one node, in one process.

    python3 benchmarks/rigid_connection_cost.py [--steps 400] [--repeat 3] [--out PATH]

Case: the flexible slider-crank (Jonker & Meijaard parameters, `flexlink.library.slider_crank`)
with its rod a 32 × 2 quad8 plane-stress mesh (the benchmark rod's equivalent rectangle),
Craig–Bampton with 4 fixed-interface modes and the default modal derivatives; the slider is
pinned (a) at the tip edge's middle node, (b) at the tip edge through an averaging connection,
(c) through a rigid connection (the ring: the 2 elements at the tip edge). Each model is
compiled and run once (the first call: compile included), then `repeat` warm runs of `steps`
steps of dt = 1e-5 s are timed; the medians give the cost per step. Writes
benchmarks/results/rigid_connection_cost.json.
"""
from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import numpy as np

from reduced_rod_cost import timed          # the same timing (first call, warm median)

HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "rigid_connection_cost.json"
L = 0.3


def rod_model(kind):
    """The slider-crank with the meshed, reduced rod, its slider pinned at the tip's middle
    node (kind None) or through a connection of the tip edge of that kind; compiled."""
    import flexlink as fl
    from flexlink.library import slider_crank
    from flexlink.meshing import rectangle_mesh
    from flexlink.reduction.settings import Reduction
    a, i = np.pi * 0.006**2 / 4, np.pi * 0.006**4 / 64
    h = np.sqrt(12 * i / a)
    mesh = rectangle_mesh(L, h, 32, 2, "quad8")
    m = fl.Mechanism("slider_crank", gravity=(0.0, 0.0))
    for it in slider_crank(reference="tangent").items:
        if it.name == "rod":
            it = fl.MeshedLink(name="rod", mesh=mesh, thickness=a / h, E=2e11, nu=0.3,
                               density=7870.0, reduction=Reduction(modes=4),
                               connections={"tip": kind} if kind else {})
        if it.name == "slider_pin":
            it = it.model_copy(update={"parent_at": "tip" if kind else (L, 0.0)})
        m.add(it)
    return m.compile()


def main():
    """Run the comparison and write the JSON file."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=400)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--out", type=Path, default=OUT)
    args = p.parse_args()
    res = {"case": "slider-crank, reduced 32 x 2 quad8 rod, dt = 1e-5 s",
           "steps": args.steps, "repeat": args.repeat}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, kind in (("pinned_node", None), ("averaging", "averaging"),
                           ("rigid", "rigid")):
            model = rod_model(kind)
            first, warm = timed(model, args.steps, args.repeat)
            res[name] = {"coordinates": model.top.n_full, "first_call_s": first,
                         "warm_median_s": warm, "per_step_ms": 1e3 * warm / args.steps}
    res["rigid_over_averaging"] = res["rigid"]["warm_median_s"] / res["averaging"][
        "warm_median_s"]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2))
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
