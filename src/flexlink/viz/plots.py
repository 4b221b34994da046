"""Time-series plots and mechanism snapshots of a results Dataset (matplotlib, Agg backend)."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

FORMATS = (".png", ".svg", ".pdf")


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def select(ds, spec: str):
    """A 1-D (time) series from a variable spec: ``name`` (a time series), or
    ``name[K]`` (index K along its second dimension, e.g. node K; negative counts from the
    end). Returns (values, label, units). Raises KeyError with the known names."""
    m = re.fullmatch(r"\s*([^\[\]]+?)\s*(?:\[\s*(-?\d+)\s*\])?\s*", spec)
    if not m or m.group(1) not in ds.data_vars:
        known = ", ".join(n for n in ds.data_vars if "time" in ds[n].dims)
        raise KeyError(f"no variable {spec!r} in the results; known: {known}")
    name, idx = m.group(1), m.group(2)
    v = ds[name]
    if "time" not in v.dims:
        raise KeyError(f"variable {name!r} does not depend on time")
    label = name
    if v.ndim == 2:
        other = [d for d in v.dims if d != "time"][0]
        if idx is None:
            raise KeyError(f"variable {name!r} has a second dimension {other!r} "
                           f"(size {v.sizes[other]}): pick one, e.g. {name}[-1]")
        k = int(idx)
        if not -v.sizes[other] <= k < v.sizes[other]:
            raise KeyError(f"{spec!r}: index {k} out of range for {other!r} "
                           f"(size {v.sizes[other]})")
        v = v.isel({other: k})
        label = f"{name}[{k}]"
    elif v.ndim != 1:
        raise KeyError(f"variable {name!r} has {v.ndim} dimensions; cannot plot it over time")
    elif idx is not None:
        raise KeyError(f"variable {name!r} is a plain time series; drop the [{idx}]")
    return np.asarray(v.values), label, v.attrs.get("units", "")


def plot_series(ds, specs: list[str], path, *, title: str | None = None) -> Path:
    """Plot named outputs over time, one panel per variable (shared time axis); the format
    follows the suffix of `path` (.png, .svg or .pdf)."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"unsupported picture format {path.suffix!r}; use one of {FORMATS}")
    data = [select(ds, s) for s in specs]
    if not data:
        raise ValueError("give at least one variable to plot")
    plt = _plt()
    t = np.asarray(ds["time"].values)
    fig, axes = plt.subplots(len(data), 1, sharex=True, squeeze=False,
                             figsize=(7, 2.2 + 1.8 * len(data)))
    for ax, (y, label, units) in zip(axes[:, 0], data):
        ax.plot(t, y, lw=1.2)
        ax.set_ylabel(f"{label}\n[{units}]" if units else label, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title or ds.attrs.get("title", ""), fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def mechanism_lines(ds, i: int, scale: float = 1.0):
    """Polylines [(x (n,), y (n,), kind)] of the mechanism at time index i, with the elastic
    displacements magnified by `scale` (kind: 'link' | 'rigid')."""
    out = []
    for name in _links(ds):
        pose = ds[f"{name}_pose"].values[i]
        x0 = ds[f"{name}_x0"].values
        sx = x0 + scale * ds[f"{name}_axial"].values[i]
        sy = scale * ds[f"{name}_transverse"].values[i]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        out.append((pose[0] + c * sx - s * sy, pose[1] + s * sx + c * sy, "link"))
    for name in _rigid(ds):
        px = ds[f"{name}_points_x"].values[i]
        py = ds[f"{name}_points_y"].values[i]
        order = [0] + list(range(2, px.size)) + ([1] if px.size > 2 else [1])
        out.append((px[order], py[order], "rigid"))
    return out


def _links(ds):
    return [n for n in ds.attrs.get("links", "").split(", ") if n and f"{n}_pose" in ds]


def _rigid(ds):
    return [n for n in ds.attrs.get("rigid_bodies", "").split(", ")
            if n and f"{n}_points_x" in ds]


def extent(ds, scale: float = 1.0, indices=None):
    """(xmin, xmax, ymin, ymax) over the given time indices, with a margin."""
    idx = range(ds.sizes["time"]) if indices is None else indices
    xs, ys = [], []
    for i in idx:
        for x, y, _ in mechanism_lines(ds, i, scale):
            xs.append(x)
            ys.append(y)
    if "joint_x" in ds:
        xs.append(ds["joint_x"].values.ravel())
        ys.append(ds["joint_y"].values.ravel())
    if not xs:
        return (-1.0, 1.0, -1.0, 1.0)
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    span = max(np.ptp(x), np.ptp(y), 1e-9)
    m = 0.08 * span
    return (x.min() - m, x.max() + m, y.min() - m, y.max() + m)


def draw(ax, ds, i: int, scale: float = 1.0, lims=None):
    """Draw the mechanism at time index i on axes `ax`."""
    ax.clear()
    for x, y, kind in mechanism_lines(ds, i, scale):
        if kind == "link":
            ax.plot(x, y, "-", color="tab:blue", lw=2.5)
            ax.plot(x, y, ".", color="navy", ms=4)
        else:
            ax.plot(x, y, "-", color="tab:gray", lw=3, alpha=0.8)
            ax.plot(x[-1:], y[-1:], "o", color="k", ms=5)
    if "joint_x" in ds:
        ax.plot(ds["joint_x"].values[i], ds["joint_y"].values[i], "o", mfc="w", mec="k", ms=6)
    ax.plot([0], [0], "k^", ms=8)
    if lims is not None:
        ax.set_xlim(lims[0], lims[1])
        ax.set_ylim(lims[2], lims[3])
    ax.set_aspect("equal", adjustable="datalim" if lims is None else "box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    t = float(ds["time"].values[i])
    ax.set_title(f"{ds.attrs.get('model_name', '')}  t = {t:.4g} s   "
                 f"(deformation x{scale:g})", fontsize=9)
    ax.grid(True, alpha=0.3)


def snapshot(ds, path, *, time: float | None = None, scale: float = 1.0) -> Path:
    """Picture of the mechanism at the saved time nearest `time` (default: the last), elastic
    displacements magnified by `scale` (stated in the title)."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"unsupported picture format {path.suffix!r}; use one of {FORMATS}")
    t = np.asarray(ds["time"].values)
    i = t.size - 1 if time is None else int(np.argmin(np.abs(t - time)))
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    draw(ax, ds, i, scale)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
