"""The plot of a stability chart (`flexlink.analyses.stability_chart.StabilityChart`).

One parameter: the largest Floquet |μ| against it (log scale), the line |μ| = 1, the
unstable ranges shaded and, dashed, the largest multiplier's |μ| over the integrator's own
amplification (what |μ| would be without numerical damping). Two parameters with at most
`LINES` values of the second: one such curve per value, its unstable ranges marked under it.
More: log10 of the largest |μ| as a colour map over the grid with the |μ| = 1 contour,
unstable points marked. Points without an orbit are crosses at |μ| = 1.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_stability_chart", "LINES"]

#: a second parameter with at most this many values is drawn as one curve per value
LINES = 5


def _label(path: str, unit: str) -> str:
    return f"{path} [{unit}]" if unit else path


def _curves(ax, chart, x):
    """One curve of the largest |μ| per value of the second parameter, its unstable ranges
    as a bar of its colour at the foot of the axes, its failed points as crosses."""
    step = np.diff(x).mean() if x.size > 1 else 0.0
    vals = np.asarray(chart.values[1])
    for j, v in enumerate(vals):
        c = f"C{j}"
        y = np.asarray(chart.largest, dtype=float)[:, j]
        ax.semilogy(x, y, "o-", ms=2.5, lw=1.1, color=c,
                    label=f"{chart.parameters[1]} = {v:g} {chart.units[1]}".rstrip())
        for lo, hi in chart.unstable_ranges((j,)):      # a bar at the foot of the axes
            ax.plot([lo - step / 2, hi + step / 2], [0.03 + 0.035 * j] * 2, color=c, lw=5,
                    solid_capstyle="butt", transform=ax.get_xaxis_transform())
        failed = ~np.isfinite(y)
        if failed.any():
            ax.plot(x[failed], np.ones(failed.sum()), "x", color=c, ms=5)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel(_label(chart.parameters[0], chart.units[0]))
    ax.set_ylabel("largest Floquet multiplier |μ|")
    ax.plot([], [], "kx", label="no orbit (shooting failed)")
    ax.plot([], [], color="0.4", lw=5, label="unstable ranges (bars at the foot)")
    ax.legend(loc="best", fontsize=8)


def plot_stability_chart(chart, path=None, *, title: str | None = None):
    """Draw `chart` (module doc); write it to `path` (.png, .pdf, .svg) when given.
    Returns the matplotlib Figure."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.5), constrained_layout=True)
    x = np.asarray(chart.values[0])
    note = (f"ρ∞ = {chart.rho_inf:g}, "
            f"{int(np.nanmax(chart.steps_per_period)) if chart.steps_per_period.size else 0}"
            " steps per period")
    if len(chart.values) == 1:
        y = np.asarray(chart.largest, dtype=float)
        ax.semilogy(x, y, "o-", ms=3, lw=1.2, color="C0", label="largest |μ|")
        ax.semilogy(x, np.asarray(chart.physical, dtype=float), "--", lw=1.0, color="C2",
                    label="|μ| / integrator amplification")
        ax.axhline(1.0, color="k", lw=0.8)
        step = np.diff(x).mean() if x.size > 1 else 0.0
        for k, (lo, hi) in enumerate(chart.unstable_ranges()):
            ax.axvspan(lo - step / 2, hi + step / 2, color="C3", alpha=0.2,
                       label="unstable" if k == 0 else None)
        failed = ~np.isfinite(y)
        if failed.any():
            ax.plot(x[failed], np.ones(failed.sum()), "kx", label="no orbit")
        ax.set_xlabel(_label(chart.parameters[0], chart.units[0]))
        ax.set_ylabel("largest Floquet multiplier |μ|")
        ax.legend(loc="best", fontsize=8)
    elif np.asarray(chart.values[1]).size <= LINES:
        _curves(ax, chart, x)
    else:
        yv = np.asarray(chart.values[1])
        z = np.log10(np.asarray(chart.largest, dtype=float)).T
        lim = max(float(np.nanmax(np.abs(z))) if np.isfinite(z).any() else 1.0, 1e-6)
        mesh = ax.pcolormesh(x, yv, z, shading="nearest", cmap="RdBu_r", vmin=-lim, vmax=lim)
        fig.colorbar(mesh, ax=ax, label="log10 largest |μ|")
        if np.isfinite(z).any() and np.nanmin(z) < 0 < np.nanmax(z) and min(z.shape) > 1:
            ax.contour(x, yv, z, levels=[0.0], colors="k", linewidths=1.0)
        uy, ux = np.nonzero(chart.unstable.T)
        ax.plot(x[ux], yv[uy], "k.", ms=3, label="unstable")
        ax.set_xlabel(_label(chart.parameters[0], chart.units[0]))
        ax.set_ylabel(_label(chart.parameters[1], chart.units[1]))
        if ux.size:
            ax.legend(loc="best", fontsize=8)
    ax.set_title(title or f"stability chart ({note})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=130)
    return fig
