"""Joint symbols as drawing primitives in the joint's own frame (x along the symbol's
direction, lengths in m), shared by the matplotlib pictures and the HTML page: a ground pivot
(pin on a hatched triangle), a pin, a clamp to ground (hatched wall), a clamp between bodies,
a guide (a track along the axis, hatched on ground) with the slider block drawn as its body,
and a pin in a slot.

A primitive is a dict: ``kind`` ('line' | 'poly' | 'circle'), ``pts`` ([[x, y], ...] in the
joint frame; a circle's centre), ``r`` (circle radius), ``fill`` (colour or None), ``stroke``,
``lw`` (line width, points), ``at`` ('parent': the joint frame at the parent attachment;
'child': a circle drawn at the child attachment), ``z`` (drawing order).
"""
from __future__ import annotations

import numpy as np

INK = "#222222"
GROUND_FILL = "#d9d9d9"


def _line(pts, lw=1.0, z=1, stroke=INK):
    return {"kind": "line", "pts": [[float(x), float(y)] for x, y in pts], "fill": None,
            "stroke": stroke, "lw": lw, "at": "parent", "z": z}


def _poly(pts, fill, lw=1.0, z=1):
    d = _line(pts, lw, z)
    d.update(kind="poly", fill=fill)
    return d


def _circle(r, at="parent", z=5, fill="#ffffff"):
    return {"kind": "circle", "pts": [[0.0, 0.0]], "r": float(r), "fill": fill, "stroke": INK,
            "lw": 1.3, "at": at, "z": z}


def _hatch(x0, x1, y, dx, dy, n):
    """Short parallel strokes from points along y = const, x in [x0, x1]."""
    return [_line([(x, y), (x + dx, y + dy)], 0.8) for x in np.linspace(x0, x1, n)]


def ground_pivot(h):
    """A pin on a hatched ground triangle (a revolute joint to ground)."""
    base = -1.5 * h
    return ([_poly([(0, 0), (-0.9 * h, base), (0.9 * h, base)], GROUND_FILL, 1.0, 2),
             _line([(-1.4 * h, base), (1.4 * h, base)], 1.4, 2)]
            + _hatch(-1.2 * h, 1.4 * h, base, -0.5 * h, -0.55 * h, 6) + [_circle(0.42 * h)])


def wall(h):
    """A hatched wall across the child's axis (a clamp to ground; the child leaves along +x)."""
    return ([_line([(0, -1.6 * h), (0, 1.6 * h)], 2.2, 2)]
            + [_line([(0, y), (-0.6 * h, y - 0.6 * h)], 0.8) for y in
               np.linspace(-1.2 * h, 1.6 * h, 7)])


def track(lo, hi, h, ground: bool):
    """A guide from lo to hi along x: two rails either side of the slider block, hatched on
    the outside when the guide is on ground."""
    out = [_line([(lo, y), (hi, y)], 1.4, 1) for y in (-0.75 * h, 0.75 * h)]
    if ground:
        n = max(3, int((hi - lo) / (0.6 * h)))
        out += _hatch(lo + 0.5 * h, hi, -0.75 * h, -0.5 * h, -0.5 * h, n)
        out += _hatch(lo, hi - 0.5 * h, 0.75 * h, 0.5 * h, 0.5 * h, n)
    return out


def joint_symbol(mark, h) -> list[dict]:
    """The primitives of a joint (`flexlink.viz.geometry.Mark`) with symbol size h [m]."""
    if mark.type == "revolute":
        return ground_pivot(h) if mark.ground else [_circle(0.42 * h)]
    if mark.type == "clamp":
        if mark.ground:
            return wall(h)
        s = 0.45 * h
        return [_poly([(-s, -s), (s, -s), (s, s), (-s, s)], INK, 1.0, 5)]
    if mark.type in ("prismatic", "slider", "pin_slot") and mark.guide is not None:
        lo, hi = mark.guide
        if mark.type == "pin_slot":
            out = [_line([(lo, y), (hi, y)], 1.4, 1) for y in (-0.5 * h, 0.5 * h)]
            if mark.ground:
                out += _hatch(lo + 0.5 * h, hi, -0.5 * h, -0.5 * h, -0.5 * h,
                              max(3, int((hi - lo) / (0.6 * h))))
        else:
            out = track(lo, hi, h, mark.ground)
        if mark.type != "prismatic":
            out.append(_circle(0.42 * h, at="child"))
        return out
    return [_circle(0.42 * h)]
