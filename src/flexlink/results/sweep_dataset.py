"""A sweep as one results Dataset with the schema of a run file, plus a ``variant`` dimension.

Every variant's `Solution` goes through the same `flexlink.results.dataset.to_dataset` as a
run (named joint outputs, loads, reactions, link nodes, stresses, drawing geometry: the same
names and units), and the variants are stacked along ``variant``; the parameter values are
coordinates along it, with the result code, failure time and message and the validity
monitors' findings. States after a variant's failure, and dimensions a variant lacks (a sweep
that changes the mesh), are NaN.
"""
from __future__ import annotations

import json

import numpy as np

from ..integrators.codes import OK, flag_meanings
from ..model.parameter_units import parameter_unit
from .dataset import to_dataset
from .period_outputs import period_variables

_PER_VARIANT_ATTRS = ("warnings", "energy_balance", "parameter_units")


def _units(res, first: dict) -> dict:
    """{path: unit} of the swept parameters: from the variants' mechanisms, else from the
    attribute ``parameter_units`` the workers' variant Datasets carry."""
    if res.mechanisms:
        return {n: parameter_unit(res.mechanisms[0], n) for n in res.parameters}
    return json.loads(first.get("parameter_units", "{}"))


def variant_datasets(res, only=None, *, stresses: bool = True) -> list:
    """Per variant of the `SweepResult` `res` (those in `only`, default all), its run-file
    Dataset (`to_dataset`, on the sweep's saved times, NaN after a failure; None for a variant
    without states). The part of `sweep_dataset` that Dask workers do for their chunk."""
    out = []
    for k in (range(res.n_variants) if only is None else only):
        sol = res.solution(k)
        if sol.t.size == 0:
            out.append(None)
            continue
        mech = res.mechanisms[k] if k < len(res.mechanisms) else None
        sol.energy_balance = res.energy_balances.get(k)
        d = to_dataset(sol, mech, stresses=stresses).reindex(time=res.t)
        if mech is not None:
            d.attrs["parameter_units"] = json.dumps({n: parameter_unit(mech, n)
                                                     for n in res.parameters})
        out.append(d)
    return out


def sweep_dataset(res, *, stresses: bool = True, parts: list | None = None):
    """The `SweepResult` `res` as an xarray Dataset over (variant, time, ...) with the
    variables of a run file (module doc); `parts`: the per-variant Datasets when already made
    (`variant_datasets`, e.g. on the workers). Returns the Dataset."""
    import xarray as xr

    parts = variant_datasets(res, stresses=stresses) if parts is None else list(parts)
    template = next((p for p in parts if p is not None), None)
    if template is None:
        raise ValueError("no variant of the sweep has states to write (every one failed "
                         "before its first step); see their messages")
    first = dict(template.attrs)
    parts = [p.drop_attrs(deep=False) if p is not None else None for p in parts]
    template = next(p for p in parts if p is not None)
    parts = [p if p is not None else xr.full_like(template, np.nan) for p in parts]
    out = xr.concat(parts, dim="variant", join="outer", data_vars="all", coords="different",
                    compat="equals", combine_attrs="override", fill_value=np.nan)
    out = out.assign_coords(variant=("variant", np.arange(res.n_variants),
                                     {"long_name": "variant of the sweep"}))
    units = _units(res, first)
    for n, v in res.parameters.items():
        out = out.assign_coords({n: ("variant", np.asarray(v, dtype=float),
                                     {"long_name": f"parameter {n}", "units": units.get(n, "")})})
    data, attrs = period_variables(res)     # a sweep over drive periods
    for n, v in data.items():
        out[n] = v
    out["code"] = ("variant", np.asarray(res.code, dtype=np.int32),
                   {"long_name": "result code (0 = completed)", "flag_meanings": flag_meanings()})
    out["failure_time"] = ("variant", np.asarray(res.failure_time, dtype=float),
                           {"long_name": "time of the failure (NaN: completed)", "units": "s"})
    out["message"] = ("variant", np.asarray([m or "" for m in res.message], dtype=object),
                      {"long_name": "failure message (empty: completed)"})
    if res.warnings:
        out["validity_warnings"] = ("variant", np.asarray([len(w) for w in res.warnings],
                                                          dtype=np.int32),
                                    {"long_name": "number of validity warnings of the variant "
                                                  "(the attribute warnings lists them)",
                                     "units": "1"})
        out.attrs["warnings"] = json.dumps([dict(w, variant=k) for k, ws in
                                            enumerate(res.warnings) for w in ws])
    out.attrs.update({k: v for k, v in first.items()
                      if k not in _PER_VARIANT_ATTRS and not k.startswith("initial_")})
    model = res.models[0]
    out.attrs.update({"title": f"flexlink sweep of {model.top.name}", "dt": float(res.dt),
                      "parameters": ", ".join(res.parameters),
                      "completed": int(np.sum(np.asarray(res.code) == OK)), **attrs})
    return out
