"""Envelopes of results variables: one reduction over any of their dimensions.

    r = reduce_variable(ds, "coupler_fibre_stress", "peak")     # over time, nodes, fibres
    r.value                  # the peak |σ| [Pa] (per variant in a sweep file)
    r.where                  # {"time": when [s], "coupler_node": the node, "coupler_x0": x [m],
                             #  "fibre": "top (+c)" or "bottom (-c)"}
    reduce_variable(ds, "coupler_sigma_top", "max", over=["time"])   # per node: max over time

Reductions: ``peak`` (max |x|), ``max``, ``min``, ``mean``, ``final`` (the last finite value
over time; time only). peak, max and min also say where: the coordinate values at the extreme
along every reduced dimension (the index coordinate, or the position for a dimension without
one, and every other coordinate along that dimension alone, e.g. a link node's undeformed
position ``<link>_x0`` [m]). NaN values (a failed or finished variant) are skipped; a slice
without a finite value gives NaN.

Dimensions are named as in the file, or by the short names ``time``, ``node`` (a link's
``<link>_node`` or ``<link>_station``), ``element`` and ``fibre`` (or ``side``). By default
every dimension but ``variant`` is reduced.

A link's fibre stresses are also one variable ``<link>_fibre_stress`` (time, node, fibre): its
``sigma_top`` (+c side) and ``sigma_bottom`` (−c side) stacked along ``fibre``
(`link_variable`); the file stores the two sides as separate variables.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

HOW = ("peak", "max", "min", "mean", "final")
FIBRES = ("top (+c)", "bottom (-c)")
_SHORT = {"node": ("_node", "_station"), "element": ("_element",), "side": ("fibre",)}


@dataclass
class Reduction:
    """A reduced variable: `value` (an xarray DataArray over the dimensions kept, with the
    variable's units), `where` {coordinate name: DataArray of its values at the extreme} (empty
    for mean and final), `how` and the reduced dimensions `over`; `label` says what it is,
    e.g. 'peak of coupler_fibre_stress over time, coupler_node, fibre'."""

    value: object
    how: str
    over: tuple
    name: str
    where: dict = field(default_factory=dict)

    @property
    def units(self) -> str:
        """The variable's units ('' if it has none)."""
        return self.value.attrs.get("units", "")

    @property
    def label(self) -> str:
        """'<how> of <name> over <dims>'."""
        return f"{self.how} of {self.name} over {', '.join(self.over)}"


def parse_reduce(spec: str) -> tuple[str, list[str] | None]:
    """Parse a ``--reduce`` text: ``HOW`` (over every dimension but variant) or
    ``HOW:DIM1,DIM2`` (over those). Returns (how, dims or None); raises ValueError with the
    accepted forms."""
    how, sep, dims = str(spec).partition(":")
    how = how.strip()
    if how not in HOW:
        raise ValueError(f"--reduce {spec!r}: the reduction must be one of {', '.join(HOW)} "
                         "(optionally :DIM,DIM, e.g. peak:time,node)")
    over = [d.strip() for d in dims.split(",") if d.strip()] if dims else None
    if sep and not over:
        raise ValueError(f"--reduce {spec!r}: name the dimensions after ':', e.g. peak:time")
    return how, over


def link_variable(ds, name: str):
    """The variable `name` of the results Dataset `ds`; ``<link>_fibre_stress`` (not stored) is the
    link's two fibre stresses stacked along a ``fibre`` dimension (module doc). Raises
    KeyError naming the known variables."""
    import xarray as xr

    if name in ds.data_vars:
        return ds[name]
    base = name[:-len("_fibre_stress")] if name.endswith("_fibre_stress") else None
    if base and f"{base}_sigma_top" in ds and f"{base}_sigma_bottom" in ds:
        top, bot = ds[f"{base}_sigma_top"], ds[f"{base}_sigma_bottom"]
        v = xr.concat([top, bot], dim=xr.DataArray(list(FIBRES), dims="fibre", name="fibre"))
        v = v.transpose(*top.dims, "fibre")
        v.attrs = {"units": top.attrs.get("units", "Pa"),
                   "long_name": f"fibre stress of {base} (both sides, along fibre)"}
        return v.rename(name)
    derived = [f"{str(n)[:-len('_sigma_top')]}_fibre_stress" for n in ds.data_vars
               if str(n).endswith("_sigma_top")]
    known = [n for n in ds.data_vars if "time" in ds[n].dims] + derived
    raise KeyError(f"no variable {name!r} in the results; known: {', '.join(map(str, known))}")


def resolve_dims(v, over) -> tuple[str, ...]:
    """The dimensions of DataArray `v` named by `over` (file names or the short names time,
    node, element, fibre; None: all but variant), in `v`'s order. Raises ValueError."""
    if over is None:
        return tuple(d for d in v.dims if d != "variant")
    out = []
    for d in over:
        hits = [x for x in v.dims if x == d or any(str(x).endswith(s)
                                                   for s in _SHORT.get(d, ()))]
        if len(hits) != 1 or hits[0] == "variant":
            raise ValueError(f"{v.name} has no dimension {d!r} to reduce over; its dimensions: "
                             f"{', '.join(str(x) for x in v.dims if x != 'variant')}")
        out.append(hits[0])
    return tuple(x for x in v.dims if x in out)


def _final(a, t_axis: int):
    a = np.moveaxis(a, t_axis, -1)
    ok = np.isfinite(a)
    last = np.where(ok.any(-1), a.shape[-1] - 1 - np.argmax(ok[..., ::-1], -1), 0)
    out = np.take_along_axis(a, last[..., None], -1)[..., 0]
    return np.where(ok.any(-1), out, np.nan)


def reduce_variable(ds, name, how: str = "peak", over=None) -> Reduction:
    """Reduce the variable `name` of the results Dataset `ds` (or a DataArray `name`) by
    `how` over the dimensions `over` (module doc). Returns a `Reduction`; raises KeyError
    (no such variable) or ValueError (a bad reduction or dimension)."""
    import xarray as xr

    v = name if isinstance(name, xr.DataArray) else link_variable(ds, name)
    if how not in HOW:
        raise ValueError(f"the reduction must be one of {', '.join(HOW)}, got {how!r}")
    dims = resolve_dims(v, over)
    if not dims:
        raise ValueError(f"{v.name} has nothing to reduce over (no dimension but variant)")
    if how == "final" and dims != ("time",):
        raise ValueError(f"'final' takes the last value over time only (not over "
                         f"{', '.join(dims)}): use final:time, or peak/max/min/mean")
    keep = [d for d in v.dims if d not in dims]
    a = np.asarray(v.transpose(*keep, *dims).values, dtype=float)
    flat = a.reshape(a.shape[:len(keep)] + (-1,))
    attrs = {"units": v.attrs.get("units", ""),
             "long_name": f"{how} of {v.attrs.get('long_name', v.name)} over {', '.join(dims)}"}
    kc = {d: v[d] for d in keep if d in v.coords}
    wrap = lambda x, **at: xr.DataArray(x, dims=keep, coords=kc, attrs=at)  # noqa: E731
    if how in ("mean", "final"):
        with warnings.catch_warnings():       # an all-NaN slice gives NaN, quietly
            warnings.simplefilter("ignore", RuntimeWarning)
            out = np.nanmean(flat, -1) if how == "mean" else _final(a, a.ndim - 1)
        return Reduction(wrap(out, **attrs), how, dims, str(v.name))
    ok = np.isfinite(flat).any(-1)
    key = np.abs(flat) if how == "peak" else -flat if how == "min" else flat
    key = np.where(np.isfinite(key), key, -np.inf)
    arg = np.argmax(key, -1)
    val = np.take_along_axis(flat, arg[..., None], -1)[..., 0]
    val = np.where(ok, np.abs(val) if how == "peak" else val, np.nan)
    idx = np.unravel_index(arg, a.shape[len(keep):])
    where = {}
    for d, ix in zip(dims, idx):
        names = [d] + [c for c in v.coords if v[c].dims == (d,) and c != d]
        for c in names:
            vals = np.asarray(v[c].values) if c in v.coords else np.arange(v.sizes[d])
            w = vals[ix]
            if w.dtype.kind == "f":
                w = np.where(ok, w, np.nan)
            units = v[c].attrs.get("units", "") if c in v.coords else ""
            where[str(c)] = wrap(w, units=units)
    return Reduction(wrap(val, **attrs), how, dims, str(v.name), where)

