"""Animations of a results Dataset: GIF (Pillow) or MP4 (imageio-ffmpeg's bundled ffmpeg)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .plots import _plt, draw, extent


def frame_indices(n_times: int, frames: int | None) -> np.ndarray:
    """Indices of the saved times shown: all, or `frames` evenly spaced (first and last kept)."""
    if frames is None or frames >= n_times:
        return np.arange(n_times)
    return np.unique(np.round(np.linspace(0, n_times - 1, max(frames, 1))).astype(int))


def animate(ds, path, *, fps: int = 20, frames: int | None = 100, scale: float = 1.0,
            dpi: int = 100) -> tuple[Path, int]:
    """Write an animation of the mechanism (.gif or .mp4, from the suffix).

    Args:
        frames: at most this many frames, evenly spaced over the saved times (None: all).
        scale: magnification of the elastic displacements (stated on every frame).
    Returns:
        (path, number of frames written).
    """
    import imageio.v2 as iio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"unsupported animation format {path.suffix!r}; use .gif or .mp4")
    if fps < 1:
        raise ValueError(f"fps must be ≥ 1, got {fps}")
    idx = frame_indices(ds.sizes["time"], frames)
    lims = extent(ds, scale, idx)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=dpi)
    if suffix == ".gif":
        writer = iio.get_writer(path, mode="I", duration=1000.0 / fps, loop=0)
    else:
        writer = iio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                pixelformat="yuv420p", macro_block_size=16)
    try:
        for i in idx:
            draw(ax, ds, int(i), scale, lims)
            fig.canvas.draw()
            img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
            writer.append_data(img)
    finally:
        writer.close()
        plt.close(fig)
    return path, int(idx.size)
