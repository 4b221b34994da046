"""The result of a Campbell diagram (`flexlink.campbell`): curves against speed, the crossings
of the engine orders, and its results file (an xarray Dataset over `speed` × `curve`).

A crossing of engine order k with a curve is a root of g(Ω) = ω(Ω) − k Ω: bracketed by a sign
change of g between two speeds of the grid and found on the curve's cubic spline through all
its speeds (linear between two where the curve has fewer than four finite points). Its speed is
a critical speed: there the k-th harmonic of the rotation excites that mode at resonance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._version import __version__

# the directions of a mode's kinetic energy, the kinds of the curves' labels
KINDS = ("flapwise", "chordwise", "axial", "torsional", "bending", "rigid")


@dataclass(frozen=True)
class Crossing:
    """One engine-order crossing: order k, the curve (index and label), the speed Ω [rad/s]
    and the frequency ω = k Ω [rad/s] where ω(Ω) = k Ω."""

    order: float
    curve: int
    label: str
    speed: float
    frequency: float

    @property
    def speed_rpm(self) -> float:
        return self.speed * 60.0 / (2 * math.pi)

    @property
    def frequency_hz(self) -> float:
        return self.frequency / (2 * math.pi)


def engine_order_crossings(speeds, frequencies, orders, labels) -> list[Crossing]:
    """The crossings (module doc) of every order in `orders` with every curve: speeds (n_s,)
    [rad/s], frequencies (n_s, n_c) [rad/s] (NaN where a curve is unstable or ends), labels
    (n_c,). Sorted by speed."""
    import scipy.interpolate
    import scipy.optimize

    s = np.asarray(speeds, dtype=float)
    out = []
    for c in range(np.shape(frequencies)[1]):
        w = np.asarray(frequencies, dtype=float)[:, c]
        ok = np.isfinite(w)
        if ok.sum() < 2:
            continue
        ss, ww = s[ok], w[ok]
        curve = scipy.interpolate.CubicSpline(ss, ww) if ss.size >= 4 else \
            (lambda x, ss=ss, ww=ww: np.interp(x, ss, ww))
        for k in orders:
            g = ww - k * ss
            for i in range(ss.size - 1):
                if g[i] == 0.0 and i > 0:
                    continue                    # counted as the end of the previous interval
                if g[i] == 0.0 or g[i + 1] == 0.0 or np.sign(g[i]) != np.sign(g[i + 1]):
                    a, b = ss[i], ss[i + 1]
                    fa, fb = float(curve(a)) - k * a, float(curve(b)) - k * b
                    if fa == 0.0:
                        x = a
                    elif fb == 0.0:
                        x = b
                    elif np.sign(fa) != np.sign(fb):
                        x = scipy.optimize.brentq(lambda v: float(curve(v)) - k * v, a, b,
                                                  xtol=1e-12 * max(b, 1.0))
                    else:                       # the spline's wiggle: linear in the interval
                        x = a + (b - a) * g[i] / (g[i] - g[i + 1])
                    out.append(Crossing(float(k), c, labels[c], float(x), float(k * x)))
    return sorted(out, key=lambda x: (x.speed, x.order))


@dataclass
class CampbellResult:
    """Frequencies and damping of a rotating system against its speed, one curve per mode
    followed by MAC (`flexlink.analyses.campbell`).

    speeds: (n_s,) drive speeds Ω [rad/s]; frequencies: (n_s, n_c) natural frequencies ω = |s|
    [rad/s] (NaN: unstable there); damped_frequencies: (n_s, n_c) Im s [rad/s];
    damping_ratio: (n_s, n_c) ζ [-]; labels: (n_c,) e.g. 'flapwise 1'; kinds: (n_c,) the label
    without its number; energy_shares: (n_c, n_kinds) the mean kinetic-energy share of each
    kind (`KINDS`); mac: (n_s, n_c) the MAC of each curve's shape with its
    shape at the previous speed (1 at the first); engine_orders: (n_o,); crossings: the
    `Crossing`s (filled from the above when not given); drive: the joint varied; shapes:
    (n_s, n_full, n_c) the curves' (complex) shapes (not written to the file); mode_index:
    (n_s, n_c) the curve's row among the modes at each speed (0 = lowest); equilibrium: per
    speed, the state linearized about; warnings: uncertain pairings.

    The results file: `flexlink.write_results(res.to_dataset(), path)`, read back with
    `CampbellResult.from_dataset(flexlink.load_results(path))`; the picture:
    `flexlink.viz.campbell_plot.plot_campbell(res, path)`."""

    speeds: np.ndarray
    frequencies: np.ndarray
    damped_frequencies: np.ndarray
    damping_ratio: np.ndarray
    labels: list
    kinds: list
    energy_shares: np.ndarray
    mac: np.ndarray
    engine_orders: np.ndarray
    drive: str = ""
    gyroscopic: bool = True
    crossings: list = field(default=None)
    shapes: np.ndarray | None = None
    mode_index: np.ndarray | None = None
    equilibrium: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    model_name: str = ""

    def __post_init__(self):
        if self.crossings is None:
            self.crossings = engine_order_crossings(self.speeds, self.frequencies,
                                                    self.engine_orders, self.labels)

    @property
    def n_curves(self) -> int:
        return len(self.labels)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """(n_s, n_c) natural frequencies f = ω / 2π [Hz]."""
        return self.frequencies / (2 * math.pi)

    @property
    def speeds_rpm(self) -> np.ndarray:
        """(n_s,) the speeds [rev/min]."""
        return self.speeds * 60.0 / (2 * math.pi)

    @property
    def critical_speeds(self) -> np.ndarray:
        """The speeds [rad/s] of all engine-order crossings, ascending."""
        return np.array([c.speed for c in self.crossings])

    def curve(self, label: str) -> np.ndarray:
        """(n_s,) the frequencies [rad/s] of the curve labelled `label` (e.g. 'chordwise 1')."""
        if label not in self.labels:
            from ..errors import unknown_name
            msg, fix = unknown_name("curves", label, self.labels)
            raise KeyError(f"curve {label!r} {msg}; {fix}")
        return self.frequencies[:, self.labels.index(label)]

    def to_dataset(self, *, model_file: str | None = None):
        """The results file's Dataset: dims speed, curve, order, crossing; variables
        natural_frequency [rad/s], frequency [Hz], damped_frequency, damping_ratio, mac,
        mode_index, energy_share (curve, kind), speed_rpm, label / kind (curve) and the
        crossings (crossing_order, crossing_curve, crossing_label, crossing_speed [rad/s],
        crossing_speed_rpm, crossing_frequency [Hz])."""
        import xarray as xr

        def var(dims, v, long, units):
            return (dims, np.asarray(v), {"long_name": long, "units": units})

        sc = ("speed", "curve")
        cr = self.crossings
        data = {
            "natural_frequency": var(sc, self.frequencies, "natural frequency ω = |s| "
                                     "(NaN: unstable)", "rad/s"),
            "frequency": var(sc, self.frequencies_hz, "natural frequency f = ω / 2π", "Hz"),
            "damped_frequency": var(sc, self.damped_frequencies, "damped frequency Im s",
                                    "rad/s"),
            "damping_ratio": var(sc, self.damping_ratio, "damping ratio ζ", "1"),
            "mac": var(sc, self.mac, "MAC of the curve's shape with the previous speed's",
                       "1"),
            "speed_rpm": var(("speed",), self.speeds_rpm, "drive speed", "rpm"),
            "label": var(("curve",), np.asarray(self.labels, dtype=str), "curve label", ""),
            "kind": var(("curve",), np.asarray(self.kinds, dtype=str), "curve kind", ""),
            "energy_share": var(("curve", "kind_name"), self.energy_shares,
                                "mean kinetic-energy share per direction", "1"),
            "crossing_order": var(("crossing",), [c.order for c in cr], "engine order k", "1"),
            "crossing_curve": var(("crossing",), np.asarray([c.curve for c in cr], dtype=int),
                                  "curve index", "1"),
            "crossing_label": var(("crossing",), np.asarray([c.label for c in cr], dtype=str),
                                  "curve label", ""),
            "crossing_speed": var(("crossing",), [c.speed for c in cr], "critical speed Ω",
                                  "rad/s"),
            "crossing_speed_rpm": var(("crossing",), [c.speed_rpm for c in cr],
                                      "critical speed", "rpm"),
            "crossing_frequency": var(("crossing",), [c.frequency_hz for c in cr],
                                      "frequency k Ω / 2π at the crossing", "Hz"),
        }
        if self.mode_index is not None:
            data["mode_index"] = var(sc, self.mode_index, "row of the curve among the "
                                     "modes at that speed (0: lowest)", "1")
        coords = {"speed": ("speed", np.asarray(self.speeds, dtype=float),
                            {"long_name": "drive speed Ω", "units": "rad/s"}),
                  "curve": ("curve", np.arange(self.n_curves), {"long_name": "curve"}),
                  "order": ("order", np.asarray(self.engine_orders, dtype=float),
                            {"long_name": "engine order k", "units": "1"}),
                  "kind_name": ("kind_name", np.asarray(KINDS, dtype=str))}
        attrs = {"analysis": "campbell", "title": f"Campbell diagram of {self.model_name}",
                 "drive": self.drive, "gyroscopic": int(self.gyroscopic),
                 "flexlink_version": __version__, "warnings": "; ".join(self.warnings),
                 "equilibrium": self.equilibrium[-1] if self.equilibrium else ""}
        if model_file:
            attrs["model_file"] = str(model_file)
        return xr.Dataset(data, coords=coords, attrs=attrs)

    @classmethod
    def from_dataset(cls, ds) -> "CampbellResult":
        """The result back from its Dataset (`to_dataset`; shapes are not in the file)."""
        cr = [Crossing(float(k), int(c), str(lab), float(s), float(f) * 2 * math.pi)
              for k, c, lab, s, f in zip(ds["crossing_order"].values,
                                         ds["crossing_curve"].values,
                                         ds["crossing_label"].values,
                                         ds["crossing_speed"].values,
                                         ds["crossing_frequency"].values)]
        return cls(speeds=ds["speed"].values, frequencies=ds["natural_frequency"].values,
                   damped_frequencies=ds["damped_frequency"].values,
                   damping_ratio=ds["damping_ratio"].values,
                   labels=[str(x) for x in ds["label"].values],
                   kinds=[str(x) for x in ds["kind"].values],
                   energy_shares=ds["energy_share"].values, mac=ds["mac"].values,
                   engine_orders=ds["order"].values, drive=str(ds.attrs.get("drive", "")),
                   gyroscopic=bool(ds.attrs.get("gyroscopic", 1)), crossings=cr,
                   mode_index=ds["mode_index"].values if "mode_index" in ds else None,
                   warnings=[w for w in str(ds.attrs.get("warnings", "")).split("; ") if w],
                   model_name=str(ds.attrs.get("title", "")).removeprefix(
                       "Campbell diagram of "))
