"""The time variables the HTML page (`flexlink.viz.html`) lets the reader pick and plot: the
catalog (name, unit, dimensions), the initial selection and the compact embedding of the data.

Every variable of a results file that depends on time and has at most two more dimensions is
offered, as the `flexlink plot` command names them (`flexlink.viz.plots.select`): a time series
by its name, a per-node or per-element variable with an index (``rod_transverse[4]``), one with
two more dimensions with two (``body_placement[1, 2]``: body 1's angle). The values go into the page as
little-endian float32, base64-encoded, one block per variable of shape (time, *others), which
the page decodes on demand: about 5.3 characters per number. At most `MAX_VALUES` numbers and
`MAX_SERIES` pickable series are embedded per page; the initial selection always is, then the
plain time series, then the indexed variables in file order; what does not fit is named in a
note on the page.
"""
from __future__ import annotations

import base64
import re

import numpy as np

from .plots import select

#: at most this many numbers embedded per page (about 5.3 MB of base64 text)
MAX_VALUES = 1_000_000
#: at most this many pickable series (options of the page's selector) per page
MAX_SERIES = 3000
#: a page plots at most this many series at once
MAX_PLOTTED = 10


def plottable(ds) -> list[str]:
    """The names of the variables of `ds` that the page can plot over time: numeric, with a
    'time' dimension and at most two more (a sweep file's 'variant' aside), in file order."""
    out = []
    for n in ds.data_vars:
        v = ds[n]
        others = [d for d in v.dims if d not in ("time", "variant")]
        if "time" in v.dims and len(others) <= 2 and v.dtype.kind in "fiub":
            out.append(str(n))
    return out


def _entry(ds, name: str) -> dict:
    """One catalog entry: name, units, long name, the other dimensions' names and sizes, and
    per-index units where the units list one per entry of the last dimension (``m, m, rad``
    over 'pose'), else None."""
    v = ds[name]
    others = [d for d in v.dims if d not in ("time", "variant")]
    units = str(v.attrs.get("units", ""))
    parts = [p.strip() for p in units.split(",")]
    each = parts if others and len(parts) > 1 and len(parts) == v.sizes[others[-1]] else None
    return {"name": name, "units": units, "long": str(v.attrs.get("long_name", "")),
            "dims": others, "shape": [int(v.sizes[d]) for d in others], "units_each": each}


def canonical(ds, spec: str) -> str:
    """The page's name of the series `spec` (a `flexlink.viz.plots.select` spec, validated by
    it: KeyError with the known names): ``name`` or ``name[K]`` / ``name[K, L]`` with the
    indices counted from 0 (a negative index from the end becomes its positive one)."""
    select(ds, spec)
    m = re.fullmatch(r"\s*([^\[\]]+?)\s*(?:\[(.*)\])?\s*", spec)
    name, idx = m.group(1), m.group(2)
    if idx is None:
        return name
    others = [d for d in ds[name].dims if d not in ("time", "variant")]
    ks = [int(k) % ds.sizes[d] for k, d in zip(idx.split(","), others)]
    return f"{name}[{', '.join(str(k) for k in ks)}]"


def series_units(entry: dict, index: tuple[int, ...] = ()) -> str:
    """The unit of one series of a catalog `entry` (its per-index unit where it has them)."""
    if entry["units_each"] and index:
        return entry["units_each"][index[-1]]
    return entry["units"]


def embedded(ds, selected: list[str], budget: int = MAX_VALUES,
             max_series: int = MAX_SERIES) -> tuple[list[dict], list[str]]:
    """(catalog entries of the embedded variables in file order, names left out): the
    variables of the `selected` series always, then the plain time series, then the indexed
    ones, while the numbers stay within `budget` and the series within `max_series`."""
    names = plottable(ds)
    first = [re.sub(r"\[.*$", "", s).strip() for s in selected]
    order = ([n for n in names if n in first] +
             [n for n in names if n not in first and _entry(ds, n)["dims"] == []] +
             [n for n in names if n not in first and _entry(ds, n)["dims"] != []])
    n_t = int(ds.sizes["time"])
    kept, used, count = set(), 0, 0
    for n in order:
        e = _entry(ds, n)
        k = int(np.prod(e["shape"])) if e["shape"] else 1
        if n in first or (used + k * n_t <= budget and count + k <= max_series):
            kept.add(n)
            used, count = used + k * n_t, count + k
    return [_entry(ds, n) for n in names if n in kept], [n for n in names if n not in kept]


def pack(ds, name: str) -> str:
    """The values of variable `name` over (time, *others) as base64 little-endian float32
    (C order; non-finite values stay NaN / ±inf: the page draws them as gaps)."""
    v = ds[name]
    others = [d for d in v.dims if d not in ("time", "variant")]
    a = np.asarray(v.transpose("time", *others).values, dtype="<f4")
    return base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii")


def unpack(text: str, shape) -> np.ndarray:
    """The inverse of `pack`: a float32 array of `shape` (time, *others) from its base64."""
    return np.frombuffer(base64.b64decode(text), dtype="<f4").reshape(shape)


def left_out_note(left: list[str], budget: int = MAX_VALUES) -> str:
    """The page's note about the variables not embedded ('' when none is)."""
    if not left:
        return ""
    shown = ", ".join(left[:12]) + (f" and {len(left) - 12} more" if len(left) > 12 else "")
    return (f"{len(left)} variable(s) not in this page (over its limit of {budget:,} numbers "
            f"or {MAX_SERIES} series): {shown}. Name one with `flexlink html --variable NAME` "
            f"to put it in, or plot it with `flexlink plot`.")


def variables_data(ds, selected: list[str], budget: int = MAX_VALUES) -> dict:
    """The page's variable data of the results `ds`: ``variables`` (catalog entries),
    ``packed`` ({name: base64 float32 values}), ``selected`` (the initial series, page names;
    the page plots the first `MAX_PLOTTED`), ``max_plotted`` and ``note`` (what was left out,
    or '')."""
    entries, left = embedded(ds, selected, budget)
    return {"variables": entries, "packed": {e["name"]: pack(ds, e["name"]) for e in entries},
            "selected": list(selected), "max_plotted": MAX_PLOTTED,
            "note": left_out_note(left, budget)}
