"""The headline figures of a run as scalar variables of its results file.

Per elastic link (`flexlink.results.reduce` over time, nodes and, for stresses, both fibres):

- ``<link>_peak_fibre_stress`` [Pa]: the peak |fibre stress| (with fibre stresses), where
  ``<link>_peak_fibre_stress_x`` [m] (undeformed position along the link of the node or
  station) and when ``<link>_peak_fibre_stress_time`` [s]; attributes ``node`` (or
  ``station``) and ``side`` ("top (+c)" or "bottom (-c)");
- ``<link>_peak_deflection`` [m]: the peak transverse displacement in the link frame (the
  magnitude of the two transverse components of a spatial link), with ``_x`` and ``_time``.

In a sweep file they are per variant (dimension ``variant``).
"""
from __future__ import annotations

import numpy as np

from .reduce import reduce_variable


def _scalars(name, red, what, x_name, extra=None):
    """{name, name_x, name_time} DataArrays of a Reduction over a link's nodes and time."""
    import xarray as xr

    where = red.where
    t = float(where["time"].values) if "time" in where else float("nan")
    node = next((k for k in where if k.endswith(("_node", "_station"))), None)
    x = float(where[x_name].values) if x_name in where else float("nan")
    attrs = {"units": red.units, "long_name": what}
    if node is not None:
        attrs[node.rsplit("_", 1)[1]] = int(where[node].values)
    attrs.update(extra or {})
    return {name: xr.DataArray(float(red.value.values), attrs=attrs),
            f"{name}_x": xr.DataArray(x, attrs={"units": "m", "long_name":
                                                f"where: undeformed position along the link "
                                                f"of the {what}"}),
            f"{name}_time": xr.DataArray(t, attrs={"units": "s",
                                                   "long_name": f"when: the time of the {what}"})}


def _deflection(ds, link: str):
    """The link's transverse displacement (time, node) [m] (a spatial link's magnitude)."""
    if f"{link}_transverse" in ds:
        return ds[f"{link}_transverse"]
    if f"{link}_transverse_y" in ds and f"{link}_transverse_z" in ds:
        v = np.hypot(ds[f"{link}_transverse_y"], ds[f"{link}_transverse_z"])
        v.attrs = {"units": "m", "long_name": f"transverse displacement of {link} nodes"}
        return v.rename(f"{link}_transverse")
    return None


def headline_variables(ds, links=None) -> dict:
    """{name: scalar DataArray} of the headline figures (module doc) of the run-file Dataset
    `ds` for the elastic links `links` (default: those its attribute ``links`` names); {}
    without a time dimension."""
    out = {}
    if "time" not in ds.dims:
        return out
    if links is None:
        links = [s.strip() for s in str(ds.attrs.get("links", "")).split(",") if s.strip()]
    for link in links:
        x0 = f"{link}_x0"
        if f"{link}_sigma_top" in ds and f"{link}_sigma_bottom" in ds:
            red = reduce_variable(ds, f"{link}_fibre_stress", "peak")
            env = ds.get(f"{link}_sigma_envelope")
            extra = {"side": str(red.where["fibre"].values)}
            part = _scalars(f"{link}_peak_fibre_stress", red,
                            f"peak |fibre stress| of {link}", x0, extra)
            if x0 not in red.where and env is not None:        # stations, not nodes
                part[f"{link}_peak_fibre_stress_x"].values = np.float64(env.attrs["peak_x"])
            out.update(part)
        w = _deflection(ds, link)
        if w is not None:
            red = reduce_variable(ds, w, "peak")
            out.update(_scalars(f"{link}_peak_deflection", red,
                                f"peak transverse deflection of {link} (link frame)", x0))
    return out
