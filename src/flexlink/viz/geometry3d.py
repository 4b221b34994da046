"""The spatial (dim = 3) mechanism as drawn, from a results file alone.

A spatial results file carries every body's ground frame (``body_position``,
``body_rotation``), its body-frame outline polyline (``<body>_outline_x``/``_y``/``_z``: lines
from its tree joint's attachment to its other joints and named points, NaN between strokes)
and the joints' ground places and frames (`flexlink.results.spatial_outputs`); an elastic
link is drawn through the ground positions of its deformed nodes (``<link>_x``/``_y``/``_z``)
at true scale: nothing is magnified (the scale is 1). Every spatial picture (snapshots, animations, the
HTML page, VTU) takes its positions from here, and the bodies' visual triangles where the file
carries them (`flexlink.viz.visuals3d`).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .geometry import body_colors
from .visuals3d import face_rgba, visual_faces

TRIAD = 0.08     # body-frame axes drawn this long, as a fraction of the mechanism's size
AXIAL = {"spatial_revolute": 2, "spatial_prismatic": 2, "cylindrical": 2, "universal": 0,
         "planar": 2}   # which axis of the parent attachment frame a joint's symbol shows


class Shape3(NamedTuple):
    """A body as drawn: name, its index along ``body`` (its colour), x, y, z (n_frames,
    n_points) ground coordinates [m] of its polyline (NaN: a new stroke)."""

    name: str
    index: int
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray


class Mark3(NamedTuple):
    """A joint as drawn: name, type, ground (its parent is the ground), cut, p (n_frames, 3)
    ground place of the parent attachment, c (n_frames, 3) of the child attachment [m], axis
    (n_frames, 3) the unit direction its symbol shows (None: a point symbol)."""

    name: str
    type: str
    ground: bool
    cut: bool
    p: np.ndarray
    c: np.ndarray
    axis: np.ndarray | None


class Scene3(NamedTuple):
    """The drawing of some saved times: shapes (bodies), marks (joints), origins (n_frames,
    n_bodies, 3) and rotations (n_frames, n_bodies, 3, 3) of the body frames (drawn as short
    triads), size (the mechanism's size [m]), triad (the triads' length [m]), scale (1) and
    visuals: None, or (faces (n_frames, n_t, 3, 3) [m] the visual triangles in the ground
    frame, body (n_t,) their body index (−1 ground), rgba (n_t, 4) their colours)
    (`flexlink.viz.visuals3d`)."""

    shapes: list
    marks: list
    origins: np.ndarray
    rotations: np.ndarray
    size: float
    triad: float
    scale: float = 1.0
    visuals: tuple | None = None


def is_spatial(ds) -> bool:
    """True for the results file of a spatial model (it carries ``body_rotation``)."""
    return "body_rotation" in ds


def _bodies(ds, idx):
    p = ds["body_position"].values[idx]
    R = ds["body_rotation"].values[idx]
    shapes = []
    for b, name in enumerate(str(n) for n in ds["body"].values):
        if f"{name}_x" in ds and f"{name}_z" in ds:        # an elastic link: its deformed nodes
            shapes.append(Shape3(name, b, *(ds[f"{name}_{a}"].values[idx] for a in "xyz")))
            continue
        if f"{name}_outline_x" not in ds:
            continue
        ol = np.stack([ds[f"{name}_outline_{a}"].values for a in "xyz"], -1)     # (n, 3)
        g = p[:, b, None, :] + np.einsum("fij,nj->fni", R[:, b], ol)
        shapes.append(Shape3(name, b, g[..., 0], g[..., 1], g[..., 2]))
    return shapes, p, R


def mechanism_size3(ds) -> float:
    """The size of the spatial mechanism [m]: the largest side of the box around every drawn
    point and joint over the saved times (1 when all coincide)."""
    idx = np.arange(ds.sizes["time"])
    shapes, p, _ = _bodies(ds, idx)
    pts = [np.stack([s.x, s.y, s.z], -1).reshape(-1, 3) for s in shapes] + [p.reshape(-1, 3)]
    if "joint_x" in ds:
        pts.append(np.stack([ds[f"joint_{a}"].values for a in "xyz"], -1).reshape(-1, 3))
    a = np.concatenate(pts)
    a = a[np.isfinite(a).all(axis=1)]
    size = float(np.max(np.ptp(a, axis=0))) if a.size else 0.0
    return size if size > 0 else 1.0


def scene3d(ds, indices=None) -> Scene3:
    """The drawing (`Scene3`) of the saved times `indices` (default all) of a spatial file."""
    if not is_spatial(ds):
        raise ValueError("not a spatial results file (no body_rotation)")
    idx = np.arange(ds.sizes["time"]) if indices is None else np.asarray(indices, dtype=int)
    shapes, p, R = _bodies(ds, idx)
    size = mechanism_size3(ds)
    marks = []
    if "joint_type" in ds.coords:
        for j, jt in enumerate(str(t) for t in ds["joint_type"].values):
            pj = np.stack([ds[f"joint_{a}"].values[idx, j] for a in "xyz"], -1)
            cj = np.stack([ds[f"joint_child_{a}"].values[idx, j] for a in "xyz"], -1)
            k = AXIAL.get(jt)
            ax = ds["joint_rotation"].values[idx, j][..., k] if k is not None else None
            marks.append(Mark3(str(ds["joint"].values[j]), jt,
                               int(ds["joint_parent"].values[j]) < 0,
                               bool(ds["joint_cut"].values[j]), pj, cj, ax))
    vis = visual_faces(ds, idx)
    if vis is not None:
        vis = (*vis, face_rgba(ds, body_colors(max(len(shapes), 1))))
    return Scene3(shapes, marks, p, R, size, TRIAD * size, visuals=vis)


def bounds3d(sc: Scene3) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) corners (3,) [m] of the box around every drawn point of the scene."""
    pts = [np.stack([s.x, s.y, s.z], -1).reshape(-1, 3) for s in sc.shapes]
    pts += [m.p for m in sc.marks] + [sc.origins.reshape(-1, 3)]
    if sc.visuals is not None:
        pts.append(sc.visuals[0].reshape(-1, 3))
    a = np.concatenate(pts) if pts else np.zeros((1, 3))
    a = a[np.isfinite(a).all(axis=1)]
    return (a.min(axis=0), a.max(axis=0)) if a.size else (-np.ones(3), np.ones(3))


def extent3d(sc: Scene3) -> tuple[np.ndarray, float]:
    """(centre (3,), half side) [m] of a cube around everything in the scene, with a margin:
    equal scales on the three axes."""
    lo, hi = bounds3d(sc)
    half = 0.5 * float(np.max(hi - lo)) + sc.triad + 0.05 * sc.size
    return 0.5 * (lo + hi), half


def triads(sc: Scene3, k: int) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """The body-frame axes at frame k: (start (3,), end (3,), colour) per body and axis (x red,
    y green, z blue), each `sc.triad` long."""
    out = []
    for b in range(sc.origins.shape[1]):
        o = sc.origins[k, b]
        for a, col in enumerate(("#d62728", "#2ca02c", "#1f77b4")):
            out.append((o, o + sc.triad * sc.rotations[k, b, :, a], col))
    return out
