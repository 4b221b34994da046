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


def slider_crank_stability(speeds=None, betas=None, *, elements: int = 3, steps: int = 200,
                           path: Path | None = None, log=print):
    """The stability chart of examples/slider_crank_periodic.toml over the crank speed ω
    [rad/s] (default 100 … 900 in steps of 5) and the rod's rayleigh_beta [s] (default 2e-6
    and the file's 2e-5 s), the rod meshed with `elements`, `steps` per crank period, drawn
    to docs/figures/slider_crank_stability.png (docs/floquet.md). `fl.stability_chart` with
    continuation (each point's shooting starts from the neighbouring speed's orbit); one
    compile for every point (dt is an argument of the period map, not a constant of it).
    Call it as ``python3 -c "import docs.make_figures as m; m.slider_crank_stability()"``.
    Returns the `StabilityChart`."""
    import numpy as np

    import flexlink as fl
    from flexlink.io.model_file import load_model
    from flexlink.parameters import with_parameters
    from flexlink.viz.stability_plot import plot_stability_chart

    speeds = np.arange(100.0, 901.0, 5.0) if speeds is None else np.asarray(speeds, float)
    betas = [2e-6, 2e-5] if betas is None else list(betas)
    mech, analyses = load_model(ROOT / "examples" / "slider_crank_periodic.toml")
    a = next(a for a in analyses.values() if a.type == "periodic")
    mech = with_parameters(mech, {"rod.elements": elements})

    def progress(k, total, point, res):
        log(f"{k + 1}/{total} {point}: " + ("no orbit" if res is None else
                                             f"max |mu| = {res.largest:.6f} ({res.verdict})"))

    chart = fl.stability_chart(mech, {"crank_joint.drive.speed": speeds,
                                      "rod.rayleigh_beta": betas},
                               steps_per_period=steps, integrator=a.integrator(), tol=1e-9,
                               floquet_tol=a.floquet_tol, progress=progress)
    out = FIGURES / "slider_crank_stability.png" if path is None else Path(path)
    fig = plot_stability_chart(chart, out, title=f"flexible slider-crank: rod {elements} "
                               f"elements, d = 6 mm, rho_inf = {a.rho_inf:g}, {steps} steps "
                               "per period")
    import matplotlib.pyplot as plt
    plt.close(fig)
    shrink(out)
    for j, b in enumerate(betas):
        log(f"rayleigh_beta = {b:g} s: unstable {chart.unstable_ranges((j,))}, "
            f"{int(np.sum(np.isnan(chart.largest[:, j])))} speeds without an orbit")
    log(f"wrote {out} ({chart.wall:.0f} s)")
    return chart


if __name__ == "__main__":
    raise SystemExit(main())
