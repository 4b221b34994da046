"""Bode plots of a linearized model (`flexlink.LinearModel`): magnitude and phase of
G(iω) = C (iω I − A)⁻¹ B + D for every input-output pair (matplotlib, Agg backend)."""
from __future__ import annotations

import numpy as np

__all__ = ["bode_plot"]


def _default_omega(lm) -> np.ndarray:
    """Log-spaced ω [rad/s] spanning the model's eigenfrequencies (a decade either side)."""
    s = np.abs(lm.eigenvalues())
    s = s[s > 1e-9]
    lo, hi = (s.min() / 10, s.max() * 10) if s.size else (0.1, 1e3)
    hi = min(hi, lo * 1e6)
    return np.geomspace(lo, hi, 600)


def bode_plot(lm, omega=None, path=None, *, hertz: bool = False, title: str | None = None):
    """Draw |G| (log) and its phase [deg] against ω for each input (columns) and output
    (curves); omega [rad/s] (default: around the eigenfrequencies, up to six decades);
    hertz: label the axis in Hz (f = ω/2π). Writes `path` (png, pdf, svg) where given.
    Returns the matplotlib figure."""
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    w = _default_omega(lm) if omega is None else np.asarray(omega, dtype=float)
    g = lm.frequency_response(w)
    n_u = max(len(lm.input_names), 1)
    fig, axes = plt.subplots(2, n_u, figsize=(5.0 * n_u, 6.0), sharex=True, squeeze=False)
    x = w / (2 * np.pi) if hertz else w
    for j in range(len(lm.input_names)):
        mag, ph = axes[0, j], axes[1, j]
        for i, (name, unit) in enumerate(zip(lm.output_names, lm.output_units)):
            label = f"{name} [{unit}/{lm.input_units[j]}]"
            mag.loglog(x, np.abs(g[i, j]), label=label)
            ph.semilogx(x, np.degrees(np.unwrap(np.angle(g[i, j]))), label=name)
        mag.set_title(f"input {lm.input_names[j]} [{lm.input_units[j]}]")
        mag.set_ylabel("|G|")
        ph.set_ylabel("phase [deg]")
        ph.set_xlabel("f [Hz]" if hertz else "ω [rad/s]")
        mag.grid(True, which="both", alpha=0.3)
        ph.grid(True, which="both", alpha=0.3)
        mag.legend(fontsize="small")
    fig.suptitle(title or f"Bode plot, linearized about {lm.about[:80]}", fontsize="small")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
