"""Make the pictures in docs/figures/: frames of the animation and a screenshot of the HTML page
for the slider-crank and four-bar examples (short runs of examples/*.toml).

    python3 docs/make_figures.py [--work DIR] [--reuse]

Each example is run with `flexlink run --t-end T` (slider-crank: one crank turn, 0.042 s;
four-bar: half a turn, 0.16 s; a few minutes in all), its results are drawn at three times with
the automatic deformation scale (`<example>_frames.png`), and its HTML page (`flexlink html`) is
photographed by headless Chromium (`<example>_html.png`; skipped with a message when no Chromium
is found). The PNGs are reduced to a 256-colour palette (Pillow) to stay small. `--work DIR`
keeps the results files and pages there; `--reuse` draws existing results files in DIR again
instead of re-running.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"
sys.path.insert(0, str(ROOT / "src"))

# example, t_end [s], times of the frames drawn [s]
EXAMPLES = (("slider_crank", 0.042, (0.0054, 0.0175, 0.0315)),
            ("four_bar", 0.16, (0.003, 0.06, 0.12)))


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src")] + [p for p in
                                        env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


def flexlink(*args):
    """Run the flexlink command line of this checkout."""
    subprocess.run([sys.executable, "-m", "flexlink.cli", *map(str, args)], check=True,
                   env=_env(), cwd=ROOT)


def shrink(path: Path) -> None:
    """Rewrite a PNG with a 256-colour adaptive palette (Pillow)."""
    from PIL import Image

    im = Image.open(path).convert("RGB")
    im.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)


def frames_figure(ds, times, path: Path) -> None:
    """Three frames of the animation side by side, one automatic scale and view for all."""
    import numpy as np

    from flexlink.viz.geometry import extent, scene
    from flexlink.viz.plots import _plt, draw_scene, frame_title

    t = np.asarray(ds["time"].values)
    idx = [int(np.argmin(np.abs(t - x))) for x in times]
    sc = scene(ds, idx)
    lims = extent(sc)
    plt = _plt()
    fig, axes = plt.subplots(1, len(idx), figsize=(4.3 * len(idx), 3.4), dpi=90,
                             layout="constrained")
    for k, (ax, i) in enumerate(zip(axes, idx)):
        draw_scene(ax, sc, k, title=frame_title(ds, sc, i), lims=lims)
    fig.savefig(path)
    plt.close(fig)
    shrink(path)


def chromium() -> str | None:
    """The headless browser to photograph the page with, or None."""
    for exe in ("/usr/bin/chromium", "chromium", "chromium-browser", "google-chrome"):
        found = exe if os.path.exists(exe) else shutil.which(exe)
        if found:
            return found
    return None


def screenshot(exe: str, page: Path, frame: int, path: Path, profile: Path) -> None:
    """Photograph `page` at `frame` with headless Chromium."""
    subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                    "--disable-dev-shm-usage", f"--user-data-dir={profile}",
                    "--hide-scrollbars", "--window-size=760,760", f"--screenshot={path}",
                    f"{page.as_uri()}#frame={frame}"], check=True, capture_output=True,
                   timeout=180)
    shrink(path)


def campbell_figure(work: Path) -> Path:
    """The Campbell diagram of examples/rotating_blade.toml (`flexlink campbell`, the file's
    speeds 0-1500 rpm, 5 curves, orders 1-4; half a minute), as docs/figures/
    campbell_rotating_blade.png; its results file stays in `work`. Returns the figure's path."""
    path = FIGURES / "campbell_rotating_blade.png"
    # the CLI's app called directly: `python -m flexlink.cli` imports flexlink.cli twice
    subprocess.run([sys.executable, "-c", "from flexlink.cli import app; app()", "campbell",
                    str(ROOT / "examples" / "rotating_blade.toml"), "-o",
                    str(work / "rotating_blade_campbell.nc"), "--plot", str(path)],
                   check=True, env=_env(), cwd=ROOT)
    shrink(path)
    return path


def main(argv=None) -> int:
    """Make the figures (module doc)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=None, help="folder for results and pages")
    ap.add_argument("--reuse", action="store_true", help="draw existing results in --work")
    args = ap.parse_args(argv)
    if args.work is None:
        with tempfile.TemporaryDirectory(prefix="flexlink-figures-") as tmp:
            return make(Path(tmp), reuse=False)
    args.work.mkdir(parents=True, exist_ok=True)
    return make(args.work, reuse=args.reuse)


def make(work: Path, reuse: bool) -> int:
    """Run the examples into `work` (or draw the results there again with `reuse`) and write
    the figures."""
    import numpy as np

    from flexlink.io.netcdf import load_results
    from flexlink.viz.html import write_html

    FIGURES.mkdir(parents=True, exist_ok=True)
    exe = chromium()
    for name, t_end, times in EXAMPLES:
        nc = work / f"{name}.nc"
        if not (reuse and nc.exists()):
            flexlink("run", ROOT / "examples" / f"{name}.toml", "--t-end", t_end, "--quiet",
                     "-o", nc)
        ds = load_results(nc)
        frames_figure(ds, times, FIGURES / f"{name}_frames.png")
        print(f"wrote {FIGURES / f'{name}_frames.png'}")
        page = write_html(ds, work / f"{name}.html")
        if exe is None:
            print("no Chromium found: the HTML screenshots are not made")
            continue
        k = int(np.argmin(np.abs(np.asarray(ds["time"].values) - times[0])))
        screenshot(exe, page, k, FIGURES / f"{name}_html.png", work / "profile")
        print(f"wrote {FIGURES / f'{name}_html.png'}")
    print(f"wrote {campbell_figure(work)}")
    return 0


def slider_crank_stability(speeds=None, second=None, *, elements: int = 3, steps: int = 200,
                           path: Path | None = None, log=print):
    """The stability chart of examples/slider_crank_periodic.toml over the crank speed ω
    [rad/s] (default 100 … 850 in steps of 5) and a second parameter `second` = (path,
    values) of the rod, "rod.rayleigh_beta" [s] or "rod.diameter" [m] (default
    rayleigh_beta 0, 2e-6 and the file's 2e-5 s), drawn to
    docs/figures/slider_crank_stability.png (docs/floquet.md). Returns the `StabilityChart`.

    Each point is computed at the file's speed ω0 = 150 rad/s and step dt = T0/`steps` with
    the rod's E scaled by (ω0/ω)² and its rayleigh_beta by ω/ω0: with no gravity the equations
    in the time τ = (ω/ω0) t are those of the mechanism at ω (every stiffness ∝ E, the
    damping βK), so the multipliers of the discrete orbit (N = `steps` per period) are the
    same (docs/floquet.md: checked against the direct run). All points then share one step
    program: a sweep of the drive speed itself changes dt, which the shooting compiles
    anew for each point. `elements`: the rod's mesh. Call it as
    ``python3 -c "import docs.make_figures as m; m.slider_crank_stability()"``."""
    import itertools
    import math
    import time

    import numpy as np

    import flexlink as fl
    from flexlink.analyses.stability_chart import StabilityChart
    from flexlink.io.model_file import load_model
    from flexlink.parameters import _resolve, with_parameters
    from flexlink.viz.stability_plot import plot_stability_chart

    speeds = np.arange(100.0, 851.0, 5.0) if speeds is None else np.asarray(speeds, float)
    path2, ds = ("rod.rayleigh_beta", [0.0, 2e-6, 2e-5]) if second is None else second
    ds = np.atleast_1d(np.asarray(ds, float))
    mech, analyses = load_model(ROOT / "examples" / "slider_crank_periodic.toml")
    a = next(a for a in analyses.values() if a.type == "periodic")
    w0, E0, beta0, d0 = (float(_resolve(mech, p)[1]) for p in
                         ("crank_joint.drive.speed", "rod.E", "rod.rayleigh_beta",
                          "rod.diameter"))
    T0 = 2 * math.pi / w0
    integ = a.integrator()
    shape = (speeds.size, ds.size)
    largest, physical = np.full(shape, np.nan), np.full(shape, np.nan)
    verdict = np.full(shape, "failed", dtype=object)
    iters = np.zeros(shape, dtype=int)
    failures, results = {}, {}
    started = time.perf_counter()
    for i, j in itertools.product(range(shape[0]), range(shape[1])):
        w, s = speeds[i], speeds[i] / w0
        values = {"rod.elements": elements, "rod.E": E0 / s ** 2,
                  "rod.rayleigh_beta": beta0 * s}
        values[path2] = ds[j] * s if path2 == "rod.rayleigh_beta" else ds[j]
        m = with_parameters(mech, values).compile(a.formulation)
        try:
            orb = fl.periodic_orbit(m, dt=T0 / steps, integrator=integ, tol=1e-9)
            res = fl.floquet(orb, tol=a.floquet_tol)
        except fl.SimulationError as exc:
            failures[(i, j)] = str(exc)
            log(f"{w:7.1f} rad/s, {path2} = {ds[j]:g}: no orbit ({str(exc)[:60]})")
            continue
        largest[i, j], physical[i, j] = res.largest, res.physical_modulus[0]
        verdict[i, j], iters[i, j], results[(i, j)] = res.verdict, orb.iterations, res
        log(f"{w:7.1f} rad/s, {path2} = {ds[j]:g}: max |mu| = {res.largest:.6f} "
            f"({res.verdict}), {orb.iterations} Newton [{time.perf_counter() - started:.0f} s]")
    names, values, units = ("crank_joint.drive.speed", path2), (speeds, ds), \
        ("rad/s", "s" if path2 == "rod.rayleigh_beta" else "m")
    if ds.size > 1:
        sq = slice(None)
    else:
        names, values, units, sq = names[:1], values[:1], units[:1], 0
        largest, physical, verdict, iters = (x[:, 0] for x in (largest, physical, verdict,
                                                                 iters))
        failures = {k[:1]: v for k, v in failures.items()}
        results = {k[:1]: v for k, v in results.items()}
    period = np.broadcast_to((2 * math.pi / speeds)[:, None], shape)[:, sq]
    chart = StabilityChart(names, values, units, largest, physical, verdict.astype(str), iters,
                           np.array(period), np.full(np.shape(largest), steps),
                           float(integ.rho_inf), failures, results,
                           time.perf_counter() - started)
    out = FIGURES / "slider_crank_stability.png" if path is None else Path(path)
    fig = plot_stability_chart(chart, out, title=f"flexible slider-crank: rod {elements} "
                               f"elements, d = {d0 * 1e3:g} mm, rho_inf = {integ.rho_inf:g}, "
                               f"{steps} steps per "
                               "period")
    import matplotlib.pyplot as plt
    plt.close(fig)
    shrink(out)
    rows = [()] if len(names) == 1 else [(j,) for j in range(ds.size)]
    for r in rows:
        log(f"unstable {r}: {chart.unstable_ranges(r)}")
    log(f"wrote {out} ({chart.wall:.0f} s, {len(failures)} points without an orbit)")
    return chart


if __name__ == "__main__":
    raise SystemExit(main())
