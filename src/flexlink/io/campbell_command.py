"""[[analysis]] type = "campbell" of a model file: its schema, its check and its run (registered
in `flexlink.io.studies`), and the summary printed by `flexlink run` and `flexlink campbell`.

    [[analysis]]
    type = "campbell"
    drive = "hub"                                  # default: the only constant-speed drive
    speeds = {start = 0.0, stop = 300.0, count = 31}   # or a list, e.g. [0.0, 100.0, 200.0]
    speed_unit = "rpm"                             # the unit of speeds: "rad/s" (default) or "rpm"
    n_modes = 6
    engine_orders = [1, 2, 3, 4]
    plot = true                                    # <output>.png beside the results file

`flexlink run` writes the results file (`CampbellResult.to_dataset`) and the picture.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, TypeAdapter, WrapValidator

from ..keys import key
from .schema import _AnalysisS, _S

_RPM = 2.0 * math.pi / 60.0


class SpeedRangeS(_S):
    """Evenly spaced speeds: `count` values from `start` to `stop`, both included."""

    start: float = key(unit="rad/s or rpm", doc="the first speed (in speed_unit)")
    stop: float = key(unit="rad/s or rpm", doc="the last speed (in speed_unit)")
    count: Annotated[int, Field(ge=2, le=10000)] = key(unit="-", doc="the number of speeds")


_SPEED_LIST = TypeAdapter(list[float])


def _one_form(value, handler):
    """Validate speeds as the one form it is written in (a list, or a table {start, stop,
    count}), so a mistake gives one error about that form, not one per form."""
    if isinstance(value, SpeedRangeS):
        return value
    if isinstance(value, dict):
        return SpeedRangeS.model_validate(value)
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        return _SPEED_LIST.validate_python(list(value))
    raise ValueError(f"must be a list of speeds, e.g. [0.0, 100.0, 200.0], or a table "
                     f"{{start = 0.0, stop = 100.0, count = 21}}, got {value!r}")


class CampbellS(_AnalysisS):
    """Campbell diagram (`flexlink.campbell`): the modes about the steady state at each speed
    of one constant-speed drive, paired across speeds by MAC, with the crossings of the
    engine orders; the results file (frequencies, damping, labels, MAC, crossings) and a
    picture."""

    type: Literal["campbell"] = key(unit="", doc="the analysis type")
    drive: str | None = key(None, unit="", default_text="the only constant-speed drive",
                            doc="the joint whose constant-speed drive the diagram varies")
    speeds: Annotated[list[float] | SpeedRangeS, WrapValidator(_one_form)] = key(
        unit="rad/s or rpm", type_text="array of numbers, or table {start, stop, count}",
        default_text="required", doc="the drive speeds (≥ 0, strictly increasing, at least "
        "two): a list, or {start, stop, count} for count evenly spaced speeds")
    speed_unit: Literal["rad/s", "rpm"] = key("rad/s", unit="", doc="the unit of speeds "
                                              "(the results file holds both)")
    n_modes: Annotated[int, Field(ge=1)] = key(6, unit="-", doc="the number of curves: the "
                                               "lowest modes at the first speed, each "
                                               "followed by MAC")
    engine_orders: list[float] = key(unit="-", default_factory=lambda: [1.0, 2.0, 3.0, 4.0,
                                                                          5.0, 6.0],
                                     doc="the orders k of the excitation lines f = k Ω / 2π "
                                     "whose crossings with the curves are the critical speeds")
    gyroscopic: bool = key(True, unit="", doc="include the Coriolis (and damping) terms; "
                           "without them the frequencies are those of K x = ω² M x")
    plot: bool | str = key(True, unit="", type_text="boolean or file name",
                           doc="draw the diagram: true writes <output>.png beside the results "
                           "file, a file name (.png, .svg, .pdf; relative to the results "
                           "file's folder) writes that, false none")

    def speeds_rad_s(self) -> list[float]:
        """The speeds [rad/s]."""
        import numpy as np

        s = self.speeds
        v = (np.linspace(s.start, s.stop, s.count) if isinstance(s, SpeedRangeS)
             else np.asarray(s, dtype=float))
        return list(v * (_RPM if self.speed_unit == "rpm" else 1.0))


def check(mech, model, a: CampbellS) -> None:
    """Raise one `ModelError` with a `Problem` per bad key of the analysis (drive, speeds,
    n_modes, engine_orders, plot), before any run."""
    from ..analyses.campbell import campbell_problems
    from ..errors import ModelError, Problem

    probs = campbell_problems(model, a.drive, a.speeds_rad_s(), a.n_modes, a.engine_orders)
    if isinstance(a.plot, str) and Path(a.plot).suffix.lower() not in (".png", ".svg", ".pdf"):
        probs.append(Problem("plot", f"{a.plot!r} is not a picture file name",
                             "give a name ending in .png, .svg or .pdf, or plot = true"))
    if probs:
        raise ModelError(probs)


def plot_path(out_path: Path, plot) -> Path | None:
    """Where the picture goes for the key `plot` and the results file `out_path`."""
    if plot is False:
        return None
    if plot is True:
        return Path(out_path).with_suffix(".png")
    return Path(out_path).parent / plot


def print_campbell(console, res) -> None:
    """Print the curves (frequency at the first and last speed, lowest MAC) and the
    crossings of the engine orders (the critical speeds) as tables."""
    import numpy as np
    from rich.table import Table

    s0, s1 = res.speeds[0], res.speeds[-1]
    console.print(f"  {res.speeds.size} speeds {s0:g} … {s1:g} rad/s ({s0 * 60 / (2 * math.pi):.5g}"
                  f" … {s1 * 60 / (2 * math.pi):.5g} rpm), drive {res.drive!r}, "
                  f"{'with' if res.gyroscopic else 'without'} gyroscopic terms", markup=False)
    tab = Table("curve", "f at first speed [Hz]", "f at last speed [Hz]", "ζ max",
                "lowest MAC")
    f = res.frequencies_hz
    for c in range(res.n_curves):
        z = np.nanmax(res.damping_ratio[:, c]) if np.any(np.isfinite(res.damping_ratio[:, c])) \
            else math.nan
        tab.add_row(res.labels[c], f"{f[0, c]:.6g}", f"{f[-1, c]:.6g}", f"{z:.3g}",
                    f"{np.min(res.mac[1:, c]) if res.speeds.size > 1 else 1.0:.4f}")
    console.print(tab)
    if res.crossings:
        cr = Table("engine order", "curve", "critical speed [rad/s]", "[rpm]", "f [Hz]")
        for x in res.crossings:
            cr.add_row(f"{x.order:g}×", x.label, f"{x.speed:.6g}", f"{x.speed_rpm:.6g}",
                       f"{x.frequency_hz:.6g}")
        console.print(cr)
    else:
        console.print("  no engine-order crossing in the speed range", markup=False)
    for w in res.warnings:
        console.print(f"  warning: {w}", style="yellow", markup=False)


def run(console, path, mech, key_, a: CampbellS, model, out_path) -> int:
    """Run the analysis (module doc): print the summary, write the results file `out_path`
    and the picture; returns the exit code (0 done, 3 failed)."""
    from ..analyses.campbell import campbell
    from ..errors import FlexlinkError
    from .runner import EXIT_FAILED, EXIT_OK

    try:
        res = campbell(model, a.speeds_rad_s(), drive=a.drive, n_modes=a.n_modes,
                       gyroscopic=a.gyroscopic, engine_orders=a.engine_orders)
    except FlexlinkError as exc:
        console.print(f"  FAILED: {exc}", style="bold red", markup=False)
        return EXIT_FAILED
    print_campbell(console, res)
    ds = res.to_dataset(model_file=str(path))
    ds.attrs["analysis"] = key_
    from .netcdf import write_results

    p = write_results(ds, out_path)
    console.print(f"  results: {p}", markup=False)
    pic = plot_path(out_path, a.plot)
    if pic is not None:
        from ..viz.campbell_plot import plot_campbell
        plot_campbell(res, pic)
        console.print(f"  picture: {pic}", markup=False)
    return EXIT_OK
