"""The picture of a Campbell diagram (matplotlib, Agg backend): frequency [Hz] against speed
(rpm below, rad/s above), one line per MAC-tracked curve with its label in the legend, the
engine-order lines f = k Ω / 2π dashed and labelled "k×", the crossings marked and, where any
curve is damped, the damping ratios in a second panel."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

FORMATS = (".png", ".svg", ".pdf")
_STYLE = {"flapwise": "-", "chordwise": "--", "axial": ":", "torsional": "-.",
          "bending": "-", "rigid": ":"}


def plot_campbell(res, path, *, title: str | None = None, max_frequency_hz: float | None = None):
    """Draw the `CampbellResult` `res` to `path` (.png, .svg or .pdf); max_frequency_hz: the
    top of the frequency axis (default: a little above the highest curve). Returns the path."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"cannot draw to {path.name!r}: use one of {', '.join(FORMATS)}")
    rpm = res.speeds_rpm
    f_hz = res.frequencies_hz
    damped = bool(np.nanmax(np.abs(res.damping_ratio), initial=0.0) > 0)
    fig, axes = plt.subplots(2 if damped else 1, 1, figsize=(8.0, 7.5 if damped else 5.5),
                             sharex=True, squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1]} if damped else None)
    ax = axes[0, 0]
    top = max_frequency_hz or 1.08 * float(np.nanmax(f_hz, initial=1.0))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for c in range(res.n_curves):
        ax.plot(rpm, f_hz[:, c], _STYLE.get(res.kinds[c], "-"), marker="o", markersize=3,
                color=colors[c % len(colors)], label=res.labels[c])
    ax.set_ylim(0.0, top)
    ax.set_xlim(float(rpm[0]), float(rpm[-1]))
    for k in res.engine_orders:
        line = k * res.speeds / (2 * math.pi)
        ax.plot(rpm, line, color="0.55", linewidth=0.8, linestyle=(0, (4, 3)), zorder=0)
        inside = np.nonzero(line <= 0.97 * top)[0]
        if inside.size:
            i = inside[-1]
            ax.annotate(f"{k:g}×", (rpm[i], line[i]), fontsize=8, color="0.4",
                        xytext=(2, 2), textcoords="offset points")
    if res.crossings:
        ax.plot([c.speed_rpm for c in res.crossings], [c.frequency_hz for c in res.crossings],
                "o", markersize=7, markerfacecolor="none", markeredgecolor="crimson",
                markeredgewidth=1.4, linestyle="none", label="engine-order crossing")
    ax.set_ylabel("frequency [Hz]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", ncol=2 if res.n_curves > 6 else 1)
    sec = ax.secondary_xaxis("top", functions=(lambda r: r * 2 * math.pi / 60.0,
                                               lambda w: w * 60.0 / (2 * math.pi)))
    sec.set_xlabel("speed Ω [rad/s]")
    ax.set_title(title or f"Campbell diagram, drive {res.drive!r}"
                 + ("" if res.gyroscopic else " (without gyroscopic terms)"), pad=28)
    if damped:
        ax2 = axes[1, 0]
        for c in range(res.n_curves):
            ax2.plot(rpm, res.damping_ratio[:, c], _STYLE.get(res.kinds[c], "-"),
                     color=colors[c % len(colors)])
        ax2.set_ylabel("damping ratio ζ")
        ax2.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("speed [rpm]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
