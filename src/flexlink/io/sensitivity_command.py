"""`flexlink sensitivity` and the [[analysis]] type = "sensitivity" of `flexlink run`: exact
derivatives of one response of a model file's transient run with respect to named parameters.

The run is the model file's transient analysis (t_end, dt, save_every, initial, the
integrator's keys, formulation); the response a reduction of results-file variables
(`flexlink.results.expressions`, e.g. ``peak(coupler_fibre_stress)``); the parameters paths
such as ``coupler.diameter`` (`flexlink.parameters`). The record printed and written (JSON):
the value with its unit, and per parameter its value and unit, d value / d parameter with its
unit and the relative sensitivity (p / v) dv/dp (the % change of the value per % change of the
parameter; null where the value is zero).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from .runner import EXIT_FAILED, EXIT_INPUT, EXIT_OK, load_checked, print_problems

__all__ = ["gradient_unit", "parameter_unit", "print_sensitivity", "run_sensitivity_analysis",
           "run_sensitivity_command", "sensitivity_record", "settings_of",
           "write_sensitivity_json"]


def parameter_unit(mech, path: str) -> str:
    """The SI unit of parameter `path` of `mech`: the `key(unit=...)` of the field it names
    (the field holding the component, for ``force[1]``), with "rad/s or m/s"-style units of a
    joint's keys resolved by the joint's coordinate; "m/s²" for gravity; "" where unknown."""
    from ..parameters import _child, _tokens

    toks = _tokens(path)
    if toks[0] == "gravity":
        return "m/s²"
    try:
        obj = mech.item(toks[0])
    except KeyError:
        return ""
    item, unit = obj, ""
    for tok in toks[1:]:
        if isinstance(tok, str):
            field = getattr(type(obj), "model_fields", {}).get(tok)
            extra = getattr(field, "json_schema_extra", None) or {}
            unit = extra.get("unit", unit) if isinstance(extra, dict) else unit
        try:
            obj = _child(obj, tok)
        except (KeyError, TypeError):
            return unit
    coords = getattr(type(item), "coordinates", None)
    if " or " in unit and coords and len(coords) == 1:
        base = coords[0][1]                      # "rad" or "m"
        unit = next((u for u in unit.split(" or ") if u.split("/")[0] == base), unit)
    return "" if unit == "-" else unit


def gradient_unit(value_unit: str, param_unit: str) -> str:
    """The unit of d value / d parameter, e.g. "Pa/m", "m/(N m)", "Pa" (a dimensionless
    parameter), "1/Pa" (a dimensionless value)."""
    if not param_unit:
        return value_unit
    if param_unit == value_unit:
        return "1"
    p = f"({param_unit})" if " " in param_unit or "/" in param_unit else param_unit
    v = value_unit if value_unit and value_unit != "-" else "1"
    return f"{v}/{p}"


def settings_of(analyses: dict, name: str | None):
    """(key, settings) of the analysis whose run is differentiated: `name` if given, else the
    first [[analysis]] type = "sensitivity", else the first type = "transient"; None if
    there is none (or `name` is not a transient or sensitivity analysis)."""
    runs = {k: a for k, a in analyses.items() if a.type in ("transient", "sensitivity")}
    if name is not None:
        return (name, runs[name]) if name in runs else None
    for kind in ("sensitivity", "transient"):
        for k, a in runs.items():
            if a.type == kind:
                return k, a
    return None


def sensitivity_record(mech, a, parameters, of: str, *, mode: str = "reverse",
                       t_end: float | None = None, initial: str | None = None,
                       where: str = "of") -> dict:
    """Run `flexlink.sensitivity` on the transient run of settings `a` (a `TransientS` or
    `SensitivityS`; t_end and initial overridden where given) for the response `of` and the
    `parameters`; returns the record (module doc) as a dict: of, value, unit, mode, initial,
    t_end, dt, formulation, parameters = [{name, value, unit, gradient, gradient_unit,
    relative}]. Raises `ModelError` for a bad expression or parameter, `SimulationError` if
    the run fails."""
    from ..analyses.sensitivity import sensitivity
    from ..results.expressions import parse_expression

    model = mech.compile(formulation=a.formulation)
    expr = parse_expression(of, model, where=where)
    te = a.t_end if t_end is None else t_end
    start = a.initial if initial is None else initial
    res = sensitivity(mech, list(parameters), expr, t_end=te, dt=a.dt, mode=mode,
                      formulation=a.formulation, integrator=a.integrator(),
                      save_every=a.save_every, initial=start)
    rows = []
    for p in parameters:
        pu, g, x = parameter_unit(mech, p), res.gradient[p], res.parameters[p]
        rel = x / res.value * g if res.value != 0.0 else None
        rows.append({"name": p, "value": x, "unit": pu, "gradient": g,
                     "gradient_unit": gradient_unit(expr.unit, pu), "relative": rel})
    return {"of": of, "value": res.value, "unit": expr.unit, "mode": mode, "initial": start,
            "t_end": te, "dt": a.dt, "formulation": a.formulation, "parameters": rows}


def print_sensitivity(console, rec: dict) -> None:
    """Print a sensitivity record: the value, then a table of the parameters with their
    value, d value / d parameter and the relative sensitivity."""
    from rich.table import Table

    console.print(f"  {rec['of']} = {rec['value']:.10g} {rec['unit']}  (initial = "
                  f"\"{rec['initial']}\", t_end = {rec['t_end']:.6g} s, dt = {rec['dt']:.4g} "
                  f"s, {rec['mode']} mode)", markup=False)
    tab = Table("parameter", "value", f"d {rec['of']} / d parameter",
                "relative (p/v) dv/dp")
    for r in rec["parameters"]:
        rel = "" if r["relative"] is None else f"{r['relative']:+.6g}"
        tab.add_row(r["name"], f"{r['value']:.6g} {r['unit']}".strip(),
                    f"{r['gradient']:+.10g} {r['gradient_unit']}".strip(), rel)
    console.print(tab)


def write_sensitivity_json(path, rec: dict) -> Path:
    """Write a sensitivity record as JSON (atomically; non-finite numbers as null)."""
    from .netcdf import atomic_write_bytes

    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v

    path = Path(path)
    atomic_write_bytes(path, (json.dumps(clean(rec), indent=2) + "\n").encode("utf-8"))
    return path


def run_sensitivity_command(console, model_file, parameters, of: str | None, *,
                            mode: str | None = None, json_path=None, analysis=None,
                            initial: str | None = None, t_end: float | None = None) -> int:
    """What `flexlink sensitivity` does: load the file, take the run of `settings_of` (its
    parameters, of and mode the defaults where the analysis is a "sensitivity" table), run
    `sensitivity_record`, print it (`print_sensitivity`) and write it to `json_path`.
    Returns the exit code: 0 done, 2 bad input, 3 the run failed."""
    loaded = load_checked(console, model_file)
    if loaded is None:
        return EXIT_INPUT
    mech, analyses, _ = loaded
    found = settings_of(analyses, analysis)
    if found is None:
        runs = [k for k, a in analyses.items() if a.type in ("transient", "sensitivity")]
        console.print(f"{model_file}: error: " + (
            f"no transient or sensitivity analysis called {analysis!r} (the file has: "
            f"{', '.join(runs) or 'none'})" if analysis is not None else
            "no [[analysis]] type = \"transient\" (or \"sensitivity\") gives the run to "
            "differentiate; add one with t_end and dt"), style="red", markup=False)
        return EXIT_INPUT
    key, a = found
    is_table = a.type == "sensitivity"
    params = list(parameters) or (list(a.parameters) if is_table else [])
    of = of or (a.of if is_table else None)
    mode = mode or (a.mode if is_table else "reverse")
    if not params or not of:
        console.print("error: give the parameters (--param coupler.diameter, repeatable) and "
                      "the response (--of \"peak(coupler_fibre_stress)\"), or an [[analysis]] "
                      "type = \"sensitivity\" table with parameters and of", style="red",
                      markup=False)
        return EXIT_INPUT
    if t_end is not None and not (math.isfinite(t_end) and t_end >= a.dt):
        console.print(f"error: --t-end must be a number ≥ dt = {a.dt} s, got {t_end}",
                      style="red", markup=False)
        return EXIT_INPUT
    console.print(f"{model_file}: the run of analysis {key!r}, formulation {a.formulation}",
                  markup=False)
    rec = _printed_record(console, model_file, mech, a, params, of, mode=mode, t_end=t_end,
                          initial=initial, where="--of")
    if isinstance(rec, int):
        return rec
    if json_path is not None:
        console.print(f"  sensitivities: {write_sensitivity_json(json_path, rec)}",
                      markup=False)
    return EXIT_OK


def _printed_record(console, path, mech, a, parameters, of, **kw):
    """`sensitivity_record(mech, a, parameters, of, **kw)` printed (`print_sensitivity`), or
    the exit code after printing why: 2 for a bad expression or parameter, 3 for a failed
    run."""
    from ..errors import ModelError, SimulationError

    try:
        rec = sensitivity_record(mech, a, parameters, of, **kw)
    except ModelError as exc:
        print_problems(console, path, exc.problems)
        return EXIT_INPUT
    except SimulationError as exc:
        console.print(f"  FAILED: {exc}", style="bold red", markup=False)
        return EXIT_FAILED
    print_sensitivity(console, rec)
    return rec


def sensitivity_json_path(out: Path, key: str) -> Path:
    """Where `flexlink run` writes the record of sensitivity analysis `key`: next to the
    results file `out`, as <output stem>_<key>.json."""
    out = Path(out)
    return out.with_name(f"{out.stem}_{key}.json")


def run_sensitivity_analysis(console, path, mech, key: str, a, out, t_end=None) -> int:
    """One [[analysis]] type = "sensitivity" of `flexlink run`: run it (`sensitivity_record`,
    the --t-end override `t_end` where given), print it and write it to
    `sensitivity_json_path(out, key)`. Returns the exit code (0, 2 for a bad expression or
    parameter, 3 for a failed run)."""
    rec = _printed_record(console, path, mech, a, a.parameters, a.of, mode=a.mode,
                          t_end=t_end, where=f"analysis {key!r}.of")
    if isinstance(rec, int):
        return rec
    rec = {"analysis": key, "model_file": str(path), **rec}
    p = write_sensitivity_json(sensitivity_json_path(out, key), rec)
    console.print(f"  sensitivities: {p}", markup=False)
    return EXIT_OK
