"""A standalone interactive HTML page of a results Dataset: the moving mechanism with a time
slider and a time-series plot of the outputs picked in the page (a selector of the file's
time variables, `flexlink.viz.html_series`; initially `variable`, default `default_series`)
with a marker at the current time: one panel per unit, the series of one unit on one axis.

The page works offline: no CDN, no server; the data are embedded as JSON and drawn on two
canvases by inline JavaScript. ``page.html#frame=K`` opens it at frame K. After each redraw the
page writes its state into the DOM (``#status`` ``data-status="ok"``, ``data-frame``,
``data-scale`` (the deformation scale), ``data-series`` (the plotted outputs, joined by
"; "), ``data-panels``, the slider's ``value`` attribute, the time label and the document title), so a headless browser's
``--dump-dom`` shows it (the status shows no text unless there is an error); a JavaScript
error sets ``data-status="error"``, shows the message and sets the title to ``ERROR: ...``.
``window.flexlinkPage`` holds the page's state (variant, frame, selected, the plotted series
with their values, the panels) and its functions ``select(names)`` and ``show(frame)``.

The mechanism view has axes in m and a scale bar; every body has its own colour, joints their
symbols, and the deformation is magnified as in the other pictures (`flexlink.viz.geometry`:
automatic unless a scale is given, stated in the view).
"""
from __future__ import annotations

import html as _html
import json
import math
from pathlib import Path

import numpy as np

from ..io.netcdf import atomic_write_bytes
from .geometry import (ROUND_OFF, body_colors, check_drawable, extent, mechanism_size,
                       nice_floor, scale_label, scene)
from .plots import select
from .html_script import PAGE_SCRIPT
from .html_series import MAX_VALUES, canonical, variables_data
from .symbols import joint_symbol


def _peak(ds, name) -> float:
    v = np.abs(np.asarray(ds[name].values, dtype=float))
    return float(np.nanmax(v)) if v.size and np.isfinite(v).any() else 0.0


def default_series(ds) -> str | None:
    """The output the page plots when none is named (a `plots.select` spec): the first
    transverse deflection that is not identically ~0 (below 1e-9 of the mechanism's size) —
    per elastic link, its tip (``<link>_tip_transverse``), else its node that moves most
    (``<link>_transverse[K]``: a chord-reference link's tip is fixed); else the first joint
    angle or position that moves, else any time series; None when there is none."""
    links = [n for n in ds.attrs.get("links", "").split(", ") if n]
    try:
        tol = ROUND_OFF * mechanism_size(ds)
    except ValueError:
        tol = 0.0
    for link in links:
        tip, tr = f"{link}_tip_transverse", f"{link}_transverse"
        if tip in ds and _peak(ds, tip) > tol:
            return tip
        if tr in ds and ds[tr].ndim == 2:
            per_node = np.nanmax(np.abs(np.asarray(ds[tr].values, dtype=float)), axis=0)
            if per_node.size and np.nanmax(per_node) > tol:
                return f"{tr}[{int(np.nanargmax(per_node))}]"
    names = [n for n in ds.data_vars if ds[n].dims == ("time",)]
    joints = [n for n in names if n.endswith("_angle") or n.endswith("_position")]
    for n in joints:
        if np.ptp(np.asarray(ds[n].values, dtype=float)) > 0:
            return n
    rest = [n for n in names if n != "newton_iterations"]
    return (joints + rest)[0] if joints + rest else None


def selection(ds, variable) -> list[str]:
    """The page's initial selection: the series of `variable` (a `flexlink.viz.plots.select`
    spec or a list of them; None: `default_series`, or none when the file has no time
    series) by their page names (`html_series.canonical`), repeats dropped. Raises KeyError
    naming the known variables for an unknown one."""
    specs = [variable] if isinstance(variable, str) else list(variable or [])
    if not specs:
        first = default_series(ds)
        specs = [first] if first is not None else []
    out = []
    for s in specs:
        c = canonical(ds, s)
        if c not in out:
            out.append(c)
    return out


def _series_choice(ds, specs: list[str]):
    """(values, name, units) of the first selected output, or zeros named '(no time
    series)'."""
    if not specs:
        return np.zeros(ds.sizes["time"]), "(no time series)", ""
    return select(ds, specs[0])


def _num(a, sig: int | None = None, step: float | None = None):
    """JSON-friendly nested lists: rounded to `sig` significant digits or to multiples of
    `step`, non-finite values as null."""
    a = np.asarray(a, dtype=float)
    if step:
        a = np.round(a / step) * step
        a = np.round(a, max(0, -math.floor(math.log10(step)) + 1))
    elif sig:
        with np.errstate(divide="ignore", invalid="ignore"):
            mag = np.where(a != 0, np.floor(np.log10(np.abs(np.where(a != 0, a, 1.0)))), 0.0)
        f = 10.0 ** (sig - 1 - mag)
        a = np.where(np.isfinite(a), np.round(a * f) / f, a)

    def fix(x):
        if isinstance(x, list):
            return [fix(y) for y in x]
        return x if math.isfinite(x) else None

    return fix(a.tolist())


def _ticks(lo: float, hi: float, n: int = 6) -> list[float]:
    """Tick positions at a 1, 2, 5 × 10^k spacing, about n of them over [lo, hi]."""
    step = nice_floor(max(hi - lo, 1e-12) / n)
    return [round(k * step, 12) for k in range(math.ceil(lo / step), math.floor(hi / step) + 1)]


def page_data(ds, *, title: str | None = None, variable=None, scale: float | None = None,
              max_frames: int = 2000, max_values: int = MAX_VALUES) -> dict:
    """The data embedded in the page: times, per frame the bodies (in their colours), link
    nodes and joint places, the joint symbols, axes ticks, a scale bar, the first selected
    ``series`` (name, units, values) and the pickable variables (`html_series.variables_data`:
    catalog, packed values of at most `max_values` numbers, the initial ``selected`` series
    from `variable` (`selection`), the note on what was left out)."""
    check_drawable(ds)
    n_t = int(ds.sizes["time"])
    if n_t < 1:
        raise ValueError("the results have no saved times")
    idx = np.unique(np.linspace(0, n_t - 1, min(n_t, max(1, max_frames))).round().astype(int))
    t = np.asarray(ds["time"].values, dtype=float)
    if "body_rotation" in ds:                   # spatial: flexlink.viz.html3d
        from .html3d import page_data3d
        specs = selection(ds, variable)
        vals, label, units = _series_choice(ds, specs)
        return {"title": title or str(ds.attrs.get("title", "flexlink results")),
                "model": str(ds.attrs.get("model_name", "")), "t": _num(t[idx], sig=12),
                "t_all": _num(t, sig=12), **page_data3d(ds, idx, _num),
                "series": {"name": label, "units": units, "v": _num(vals, sig=9)},
                **variables_data(ds, specs, max_values)}
    sc = scene(ds, idx, scale)
    lims = extent(sc)
    q = dict(step=1e-7 * sc.size)
    colors = body_colors(len(sc.shapes))
    bodies = [{"name": sh.name, "look": sh.look, "color": colors[sh.index],
               "x": _num(sh.x, **q), "y": _num(sh.y, **q),
               "nx": _num(sc.nodes[sh.name][..., 0], **q) if sh.kind == "link" else None,
               "ny": _num(sc.nodes[sh.name][..., 1], **q) if sh.kind == "link" else None}
              for sh in sc.shapes]
    joints = [{"name": m.name, "type": m.type, "ground": m.ground,
               "x": _num(m.x, **q), "y": _num(m.y, **q), "a": _num(m.angle, sig=7),
               "cx": _num(m.cx, **q), "cy": _num(m.cy, **q),
               "sym": joint_symbol(m, sc.symbol)} for m in sc.marks]
    specs = selection(ds, variable)
    vals, label, units = _series_choice(ds, specs)
    span = lims[1] - lims[0]
    return {"title": title or str(ds.attrs.get("title", "flexlink results")),
            "model": str(ds.attrs.get("model_name", "")),
            "scale": float(sc.scale), "scale_label": scale_label(sc.scale),
            "t": _num(t[idx], sig=12), "t_all": _num(t, sig=12),
            "bodies": bodies, "joints": joints, "extent": _num(lims, sig=9),
            "xticks": _ticks(lims[0], lims[1]), "yticks": _ticks(lims[2], lims[3], 5),
            "bar": nice_floor(span / 5), "symbol": sc.symbol,
            "series": {"name": label, "units": units, "v": _num(vals, sig=9)},
            **variables_data(ds, specs, max_values)}



def sweep_page_data(ds, variants: list[int] | None = None, *, title: str | None = None,
                    variable=None, scale: float | None = None,
                    max_frames: int = 500) -> dict:
    """The data of a sweep file's page: `page_data` of each variant of `variants` (default:
    all), labelled with its parameter values (`flexlink.viz.plots.variant_label`), chosen in
    the page by a selector (or ``page.html#variant=K&frame=J``). All variants are drawn at one
    deformation scale, so their deflections compare by eye: `scale`, else the smallest of their
    automatic scales (the largest deformation of any variant at most 10 % of the size). The
    page's variable selector (`variable`: the initial selection, default the first variant's
    `default_series`) offers the same variables for every variant and keeps its selection when
    the variant changes; the variants share `html_series.MAX_VALUES` numbers."""
    from ..io.results_command import one_variant
    from .geometry import auto_scale
    from .plots import variant_label

    if "variant" not in ds.dims:
        raise ValueError("sweep_page_data needs a sweep file (a 'variant' dimension)")
    ks = list(range(ds.sizes["variant"])) if variants is None else list(variants)
    if not ks:
        raise ValueError("no variants to show")
    views = [one_variant(ds, k) for k in ks]     # a periods sweep: each to its own end time
    if scale is None:
        scale = min(auto_scale(v) for v in views)
    if not variable:                # one output for all, so that switching compares like with like
        variable = default_series(views[0])
    out = []
    for k, v in zip(ks, views):
        d = page_data(v, title=title, variable=variable, scale=scale, max_frames=max_frames,
                      max_values=MAX_VALUES // len(ks))
        d["label"] = variant_label(ds, k)
        out.append(d)
    return {"title": title or str(ds.attrs.get("title", "flexlink sweep")), "variants": out}


def render_html(data: dict) -> str:
    """The page text for `page_data` or `sweep_page_data` output (the latter with a variant
    selector)."""
    blob = json.dumps(data, separators=(",", ":"), allow_nan=False)
    blob = blob.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    title = _html.escape(data["title"])
    first = data["variants"][0] if "variants" in data else data
    script3d = ""
    if first.get("dim") == 3:
        from .html3d import SCRIPT_3D
        script3d = f"<script>{SCRIPT_3D}</script>\n"
    picker = ('<select id="variant" aria-label="variant of the sweep"></select>'
              if "variants" in data else "")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 12px; background: #fafafa; color: #111; }}
canvas {{ display: block; background: #fff; border: 1px solid #ccc; margin: 6px 0; }}
#controls {{ display: flex; align-items: center; gap: 10px; width: 720px; }}
#slider {{ flex: 1; }}
#tlabel {{ font-size: 13px; font-family: monospace; }}
#status {{ font-size: 12px; color: #b00020; }}
#status:empty {{ display: none; }}
#varpick {{ width: 720px; font-size: 13px; }}
#varpick select {{ width: 720px; font-family: monospace; font-size: 12px; }}
#varfilter {{ width: 260px; }}
#varnote {{ font-size: 12px; color: #8a5a00; }}
#varnote:empty {{ display: none; }}
</style>
</head>
<body>
<h3 style="margin:4px 0">{title}</h3>
<canvas id="mech" width="720" height="440"></canvas>
<div id="controls"><button id="play" type="button">play</button>{picker}
<input id="slider" type="range" min="0" max="0" step="1" value="0" aria-label="time frame"></div>
<div id="tlabel"></div>
<canvas id="plot" width="720" height="210"></canvas>
<div id="varpick"><label>plot: <input id="varfilter" type="search" placeholder="filter the variables" aria-label="filter the variables"></label> (pick one or several: ctrl/shift-click; one panel per unit)<br>
<select id="vars" multiple size="8" aria-label="variables to plot"></select>
<div id="varnote"></div></div>
<div id="status" data-status="loading"></div>
<script type="application/json" id="flexlink-data">{blob}</script>
{script3d}<script>{PAGE_SCRIPT}</script>
</body>
</html>
"""


def write_html(ds, path, title: str | None = None, *, variable=None,
               scale: float | None = None, max_frames: int = 2000,
               variants: list[int] | None = None) -> Path:
    """Write a standalone interactive HTML page of the results `ds` to `path` (atomically:
    temp file in the same folder + os.replace). `variable`: the output(s) plotted first (a
    `flexlink.viz.plots.select` spec or a list of them, default `default_series`: the first
    transverse deflection that is not identically zero; the page offers the file's other time
    variables too, `flexlink.viz.html_series`); `scale`: magnification of the elastic
    displacements (None: automatic, `flexlink.viz.geometry.auto_scale`; 1: true scale); at
    most `max_frames` frames (evenly spaced over the saved times). A sweep file (a 'variant'
    dimension) gives a page with a variant selector over `variants` (default: all; at most 500
    frames each), all drawn at one scale (`sweep_page_data`). Returns the path."""
    path = Path(path)
    if "variant" in ds.dims:
        data = sweep_page_data(ds, variants, title=title, variable=variable, scale=scale,
                               max_frames=min(max_frames, 500))
    else:
        data = page_data(ds, title=title, variable=variable, scale=scale,
                         max_frames=max_frames)
    text = render_html(data)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, text.encode("utf-8"))
    return path
