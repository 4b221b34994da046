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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
