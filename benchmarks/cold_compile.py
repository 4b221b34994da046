"""Cold compile of a model structure: `flexlink run` with an empty cache minus the same run warm.

Usage: python3 benchmarks/cold_compile.py [--old DIR] [--rounds 3] [--cases spin_up9,...]
Writes benchmarks/results/cold_compile.json.

Each case is a model file written once (by this checkout) into a temporary folder with a run
of a few steps, so that the difference of the two wall times is the tracing, the XLA
compilation and the stored programs' writing of a structure that no cache holds:

* spin_up9: the spin-up beam with 9 elements (no shipped example has that structure), dt 1e-3 s;
* slider_crank7: the flexible slider-crank with a 7-element rod, dt 1e-5 s;
* crank_rocker: `flexlink.library.crank_rocker` (two elastic links, 8 and 6 elements);
* andrews_squeezer, ur5: the examples, their runs cut to a few steps.

Every `flexlink run` is its own process (PYTHONPATH=<checkout>/src, FLEXLINK_CACHE_DIR a fresh
folder for the cold run, the same folder again for the warm one). With --old, the older
checkout runs the same files in the same rounds, alternating with this one; ratios are of
medians within this invocation.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CASES = ("spin_up9", "slider_crank7", "crank_rocker", "andrews_squeezer", "ur5")
STEPS = 10


def _short(text: str, dt: float) -> str:
    """The model file text with its transient run cut to STEPS steps, every state saved."""
    text = re.sub(r"(?m)^t_end\s*=.*$", f"t_end = {STEPS * dt!r}", text)
    return re.sub(r"(?m)^save_every\s*=.*$", "save_every = 1", text)


def write_cases(folder: Path, cases) -> dict[str, Path]:
    """Write the model files of the cases into folder; returns case → file."""
    from flexlink.io.model_writer import dumps_model
    from flexlink.library import crank_rocker, slider_crank, spin_up_beam

    out = {}
    for case in cases:
        path = folder / f"{case}.toml"
        if case in ("spin_up9", "slider_crank7", "crank_rocker"):
            mech, dt = {"spin_up9": (lambda: spin_up_beam(elements=9), 1e-3),
                        "slider_crank7": (lambda: slider_crank(elements=7), 1e-5),
                        "crank_rocker": (crank_rocker, 5e-5)}[case]
            text = dumps_model(mech(), {"run": {"type": "transient", "t_end": STEPS * dt,
                                                "dt": dt}})
        else:
            src = ROOT / "examples" / f"{'ur5_point_to_point' if case == 'ur5' else case}.toml"
            text = src.read_text()
            dt = float(re.search(r"(?m)^dt\s*=\s*(\S+)", text).group(1))
            text = _short(text, dt)
            if case == "ur5":
                for extra in ("ur5_robot.urdf", "ur5_meshes"):
                    dst = folder / extra
                    if not dst.exists():
                        dst.symlink_to(ROOT / "examples" / extra)
        path.write_text(text)
        out[case] = path
    return out


def _run(checkout: Path, model: Path, cache: Path, out: Path) -> float:
    env = dict(os.environ, PYTHONPATH=str(checkout / "src"), FLEXLINK_CACHE_DIR=str(cache))
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", "from flexlink.cli import app; app()", "run",
                        str(model), "-o", str(out)], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 3):     # 3: validity warnings with --strict only
        raise RuntimeError(f"{checkout} {model.name}: exit {r.returncode}\n{r.stderr[-2000:]}")
    return wall


def _load() -> tuple[float, float]:
    a, b, _ = os.getloadavg()
    return a, b


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--old", type=Path, help="an older checkout to run alongside")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--out", type=Path, default=HERE / "results" / "cold_compile.json")
    a = ap.parse_args(argv)
    cases = [c for c in a.cases.split(",") if c]
    codes = {"new": ROOT} | ({"old": a.old.resolve()} if a.old else {})
    tmp = Path(tempfile.mkdtemp(prefix="flexlink-cold-"))
    res: dict = {c: {k: {"cold_s": [], "warm_s": [], "compile_s": []} for k in codes}
                 for c in cases}
    try:
        files = write_cases(tmp, cases)
        for r in range(a.rounds):
            for case in cases:
                order = list(codes) if r % 2 == 0 else list(codes)[::-1]
                for k in order:
                    cache = tmp / f"cache-{k}-{case}-{r}"
                    cold = _run(codes[k], files[case], cache, tmp / "out.nc")
                    warm = _run(codes[k], files[case], cache, tmp / "out.nc")
                    shutil.rmtree(cache, ignore_errors=True)
                    d = res[case][k]
                    d["cold_s"].append(cold), d["warm_s"].append(warm)
                    d["compile_s"].append(cold - warm)
                    print(f"round {r} {case:18s} {k}: cold {cold:6.2f} s, warm {warm:5.2f} s, "
                          f"compile {cold - warm:6.2f} s", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    summary = {}
    for case, by in res.items():
        summary[case] = {k: {f: statistics.median(v) for f, v in d.items()}
                         for k, d in by.items()}
        if "old" in by:
            summary[case]["compile_new_over_old"] = (summary[case]["new"]["compile_s"]
                                                     / summary[case]["old"]["compile_s"])
        print(case, json.dumps(summary[case]))
    doc = {"what": __doc__.split("\n")[0], "machine": platform.processor() or platform.machine(),
           "cpus": os.cpu_count(), "load_average_end": _load(), "rounds": a.rounds,
           "steps": STEPS, "old": str(a.old) if a.old else None, "median": summary,
           "samples": res}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
