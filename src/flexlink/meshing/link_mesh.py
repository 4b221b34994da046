"""Meshes of plane-stress links: read from files (meshio: Gmsh .msh, Abaqus .inp, VTU, ...),
checked, and searched for interface nodes.

A `LinkMesh` holds the nodes in the link's planar frame [m], its 2D cells in Gmsh's node order
(corners counter-clockwise, then the mid-side nodes of the sides 0–1, 1–2, …, then the centre
node of quad9) and named node sets. Element numbers in messages are 0-based indices over the
mesh's elements in the order of `LinkMesh.cells` (the file's order of its 2D elements), with the
element's centroid so that it can be found in a viewer. See docs/meshes.md.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ModelError, Problem
from .mesh_checks import (MeshQualityWarning, jacobian_determinants,  # noqa: F401
                          mesh_problems)

KINDS = ("tri3", "tri6", "quad4", "quad8", "quad9")
N_NODES = {"tri3": 3, "tri6": 6, "quad4": 4, "quad8": 8, "quad9": 9}
ORDER = {"tri3": 1, "quad4": 1, "tri6": 2, "quad8": 2, "quad9": 2}
#: length units a mesh file may be in, and their size in metres
UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}
_FROM_MESHIO = {"triangle": "tri3", "triangle6": "tri6", "quad": "quad4", "quad8": "quad8",
                "quad9": "quad9"}
_TO_MESHIO = {v: k for k, v in _FROM_MESHIO.items()}
# node permutation that reverses an element's orientation (clockwise <-> counter-clockwise)
_REVERSE = {"tri3": [0, 2, 1], "tri6": [0, 2, 1, 5, 4, 3], "quad4": [0, 3, 2, 1],
            "quad8": [0, 3, 2, 1, 7, 6, 5, 4], "quad9": [0, 3, 2, 1, 7, 6, 5, 4, 8]}
_SET_PREFIX = "node_set:"       # VTU point-data flags that carry node sets (write_link_mesh)


class MeshError(ModelError):
    """A link mesh that cannot be used; `problems` lists every problem found (`Problem`: the
    item, what is wrong, how to fix it)."""


def _fail(item: str, message: str, fix: str):
    raise MeshError([Problem(item, message, fix)])


@dataclass(frozen=True, eq=False)
class LinkMesh:
    """A 2D mesh of a link in its planar frame.

    Attributes:
        points: (n, 2) node coordinates [m] (a z column given is dropped when it is zero; a
            mesh off the plane z = 0 raises MeshError).
        cells: tuple of (kind, conn) with kind in KINDS and conn (n_e, k) node indices.
        node_sets: name -> sorted node indices.
        source: where the mesh came from (a path or the call that made it).
        units: the length unit the source was in (points are always in metres).
    Equality and hash go by `key()`.
    """

    points: np.ndarray
    cells: tuple
    node_sets: dict = field(default_factory=dict)
    source: str = ""
    units: str = "m"

    def __post_init__(self):
        pts = np.array(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] not in (2, 3):
            raise ValueError(f"points must be (n, 2) or (n, 3); got shape {pts.shape}")
        if pts.shape[1] == 3:
            span = float(np.ptp(pts[:, :2], axis=0).max()) if len(pts) else 0.0
            z = pts[:, 2]
            if len(pts) and np.abs(z).max() > 1e-9 * max(span, 1e-300):
                _fail(self.source or "mesh", f"the mesh is not in the plane z = 0: z runs "
                      f"from {z.min():.6g} to {z.max():.6g} m",
                      "give a planar mesh in the x-y plane of the link frame (z = 0)")
            pts = pts[:, :2]
        pts = np.ascontiguousarray(pts)
        pts.setflags(write=False)
        cells = []
        for kind, conn in self.cells:
            if kind not in KINDS:
                raise ValueError(f"unknown element kind {kind!r}; known: {', '.join(KINDS)}")
            c = np.array(conn, dtype=np.int64).reshape(-1, N_NODES[kind])
            if c.size and (c.min() < 0 or c.max() >= len(pts)):
                raise ValueError(f"{kind} cells refer to nodes outside 0..{len(pts) - 1}")
            c.setflags(write=False)
            cells.append((kind, c))
        sets = {}
        for name, idx in dict(self.node_sets).items():
            s = np.unique(np.asarray(idx, dtype=np.int64))
            s.setflags(write=False)
            sets[str(name)] = s
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "cells", tuple(cells))
        object.__setattr__(self, "node_sets", sets)

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return len(self.points)

    @property
    def n_elements(self) -> int:
        """Number of elements (all kinds)."""
        return sum(len(c) for _, c in self.cells)

    @property
    def order(self) -> int:
        """Polynomial order of the elements: 1 (tri3, quad4) or 2 (tri6, quad8, quad9)."""
        return max((ORDER[k] for k, _ in self.cells), default=1)

    @property
    def size(self) -> float:
        """Diagonal of the mesh's bounding box [m]."""
        return float(np.hypot(*np.ptp(self.points, axis=0))) if self.n_nodes else 0.0

    def key(self) -> str:
        """A stable sha1 (hex) of the points, cells and node sets (not source or units)."""
        h = hashlib.sha1(b"LinkMesh1")
        h.update(np.ascontiguousarray(self.points, dtype="<f8").tobytes())
        for kind, conn in self.cells:
            h.update(kind.encode() + b"|" + np.ascontiguousarray(conn, "<i8").tobytes())
        for name in sorted(self.node_sets):
            h.update(b"#" + name.encode() + b"|")
            h.update(np.ascontiguousarray(self.node_sets[name], "<i8").tobytes())
        return h.hexdigest()

    def __eq__(self, other):
        return isinstance(other, LinkMesh) and self.key() == other.key()

    def __hash__(self):
        return hash(self.key())


def drop_unused_nodes(points, cells, node_sets):
    """Remove the nodes no cell uses and renumber the rest in their order: returns (points,
    cells, node_sets) with the sets restricted to the kept nodes (a set may become empty)."""
    points = np.asarray(points)
    used = np.zeros(len(points), bool)
    for _, conn in cells:
        used[np.asarray(conn).ravel()] = True
    new = np.cumsum(used) - 1
    cells = tuple((k, new[np.asarray(c)]) for k, c in cells)
    sets = {n: new[np.asarray(s, dtype=np.int64)[used[np.asarray(s, dtype=np.int64)]]]
            for n, s in node_sets.items()}
    return points[used], cells, sets


def _block_dim(t: str) -> int:
    if t == "vertex":
        return 0
    if t.startswith("line"):
        return 1
    return 2 if t in _FROM_MESHIO else -1


def _node_sets(m) -> dict:
    """Node sets of a meshio mesh: point sets, the nodes of cell sets, of Gmsh physical groups
    and of VTU point-data flags named 'node_set:<name>'."""
    sets: dict[str, set] = {}

    def add(name, nodes):
        sets.setdefault(str(name), set()).update(int(i) for i in np.asarray(nodes).ravel())

    for name, idx in (m.point_sets or {}).items():
        add(name, idx)
    for name, per_block in (m.cell_sets or {}).items():
        if name.startswith("gmsh:"):
            continue
        for block, idx in zip(m.cells, per_block):
            if idx is not None and len(idx):
                add(name, block.data[np.asarray(idx, dtype=np.int64)])
    phys = (m.cell_data or {}).get("gmsh:physical")
    if phys is not None:
        for name, (tag, dim) in ((n, v[:2]) for n, v in (m.field_data or {}).items()
                                 if len(v) >= 2):
            for block, tags in zip(m.cells, phys):
                if _block_dim(block.type) == int(dim):
                    add(name, block.data[np.asarray(tags) == int(tag)])
    for name, vals in (m.point_data or {}).items():
        if name.startswith(_SET_PREFIX):
            add(name[len(_SET_PREFIX):], np.flatnonzero(np.asarray(vals) > 0))
    return {n: np.array(sorted(s), dtype=np.int64) for n, s in sets.items()}


def read_link_mesh(path, *, units: str | None = None, scale: float | None = None,
                   reorient: bool = False, check: bool = True, item: str | None = None
                   ) -> LinkMesh:
    """Read a 2D link mesh with meshio (Gmsh .msh 2.2/4.1, Abaqus .inp, VTU, ...).

    Args:
        path: the mesh file.
        units: the file's length unit, one of UNITS ("m", "mm", "cm", "in"); the points are
            scaled to metres. None: metres are assumed, unless the mesh spans more than 20
            (then MeshError with a hint to give units, since the file is likely in mm).
        scale: instead of units, a factor from the file's numbers to metres.
        reorient: reverse the node order of elements that are clockwise everywhere (instead
            of reporting them as inverted).
        check: run `mesh_problems` and raise MeshError with all the problems found.
        item: the name used in messages (default: the file name).

    Only the 2D cells are elements (tri3, tri6, quad4, quad8, quad9: meshio's triangle,
    triangle6, quad, quad8, quad9); vertex and line cells only feed node sets. Node sets come
    from Gmsh physical groups (the nodes of their points, lines and surfaces), Abaqus *NSET and
    *ELSET (the nodes of the set's elements), meshio point and cell sets, and VTU point-data
    flags 'node_set:<name>' (as write_link_mesh writes them). Nodes that no element uses are
    dropped and the rest renumbered in their order; node sets keep their used nodes.

    Raises MeshError: unreadable file, unknown units, a mesh in mm without units, no 2D
    elements, unsupported 2D or 3D cells (named), mixed element orders (e.g. tri3 with quad8),
    a mesh off the plane z = 0, and (check) every problem of `mesh_problems`.
    """
    import meshio

    path = Path(path)
    item = item or path.name
    if not path.is_file():
        _fail(item, f"mesh file {str(path)!r} not found", "give the path of an existing file "
              "(relative paths are taken from the current directory)")
    if units is not None and scale is not None:
        _fail(item, "both units and scale given", "give one of them")
    if units is not None and units not in UNITS:
        _fail(item, f"unknown units {units!r}", f"give one of {', '.join(UNITS)}")
    if scale is not None and not scale > 0:
        _fail(item, f"scale must be positive; got {scale!r}", "give the file's size in metres, "
              "e.g. scale = 0.001 for mm")
    if path.suffix.lower() == ".inp":
        _teach_meshio_abaqus()
    try:
        m = meshio.read(str(path))
    except (Exception, SystemExit) as e:    # meshio raises many kinds, or exits
        _fail(item, f"meshio cannot read {str(path)!r}: {e}", "give a mesh file meshio reads "
              "(.msh, .inp, .vtu, ...), or export it again from the mesher")
    factor = UNITS[units] if units is not None else (scale if scale is not None else 1.0)
    cells, other = [], []
    for block in m.cells:
        dim = _block_dim(block.type)
        if dim == 2:
            cells.append((_FROM_MESHIO[block.type], block.data))
        elif dim < 0:
            other.append(block.type)
    if other:
        _fail(item, f"unsupported cells {', '.join(sorted(set(other)))} (plane-stress links take "
              f"{', '.join(_FROM_MESHIO)}: {', '.join(KINDS)})",
              "mesh the link's plane with first- or second-order triangles or quads "
              "(gmsh: -2 -order 1 or 2; Mesh.ElementOrder)")
    if not cells or not sum(len(c) for _, c in cells):
        _fail(item, f"the mesh has no 2D elements (cells found: "
              f"{', '.join(b.type for b in m.cells) or 'none'})",
              "mesh the surface (gmsh -2) and save its elements")
    orders = {ORDER[k] for k, _ in cells}
    if len(orders) > 1:
        kinds = ", ".join(sorted({k for k, _ in cells}))
        _fail(item, f"mixed element orders ({kinds})", "mesh with one order: all linear "
              "(tri3/quad4) or all quadratic (tri6/quad8/quad9)")
    points = np.asarray(m.points, dtype=float)
    points, cells, sets = drop_unused_nodes(points, tuple(cells), _node_sets(m))
    if units is None and scale is None:
        span = float(np.ptp(points[:, :2], axis=0).max())
        if span > 20.0:
            _fail(item, f"the mesh spans {span:.4g} m: if it is in mm, give units = \"mm\"",
                  "give units (\"m\", \"mm\", \"cm\", \"in\") or scale; meshes without units "
                  "are taken in metres")
    mesh = LinkMesh(points=points * factor, cells=cells, node_sets=sets, source=str(path),
                    units=units or ("m" if scale is None else f"scale {scale:g}"))
    if reorient:
        mesh = _reoriented(mesh)
    if check:
        problems = mesh_problems(mesh, item)
        if problems:
            raise MeshError(problems)
    return mesh


def _reoriented(mesh: LinkMesh) -> LinkMesh:
    cells = []
    for (kind, conn), det in zip(mesh.cells, jacobian_determinants(mesh)):
        flip = (det < 0).all(axis=1)
        conn = np.array(conn)
        conn[flip] = conn[flip][:, _REVERSE[kind]]
        cells.append((kind, conn))
    return LinkMesh(mesh.points, tuple(cells), mesh.node_sets, mesh.source, mesh.units)


# Abaqus plane-stress/strain types meshio 5.3 does not know (their node order is Gmsh's)
_ABAQUS_PLANE = {"CPS3": "triangle", "CPE3": "triangle", "CPS4": "quad", "CPS4R": "quad",
                 "CPS4I": "quad", "CPE4": "quad", "CPE4R": "quad", "CPE4I": "quad",
                 "CPS6": "triangle6", "CPS6M": "triangle6", "CPE6": "triangle6",
                 "CPE6M": "triangle6", "CPS8": "quad8", "CPS8R": "quad8", "CPE8": "quad8",
                 "CPE8R": "quad8"}


def _teach_meshio_abaqus():
    try:
        from meshio.abaqus import _abaqus
    except ImportError:                                         # another meshio layout
        return
    for k, v in _ABAQUS_PLANE.items():
        _abaqus.abaqus_to_meshio_type.setdefault(k, v)


def nodes_at(mesh: LinkMesh, where, *, tol: float | None = None, item: str = "link"
             ) -> np.ndarray:
    """The (sorted) indices of the mesh nodes at `where`, for joints' interface nodes.

    `where` is one of:
      - a node-set name ("root"): its nodes;
      - a point (x, y) [m]: the nodes within tol of it;
      - {"x": a} / {"y": b}: the nodes on the line x = a (y = b), within tol;
      - {"x": [a, b], "y": [c, d]} (either key alone, either as a number): the nodes in the box,
        its edges widened by tol;
      - {"segment": [(x1, y1), (x2, y2)]}: the nodes within tol of the segment.
    tol [m]: default 1e-6 of the mesh's bounding-box diagonal.

    Raises MeshError when nothing matches (naming the sets there are, or the nearest node and
    its distance, or the mesh's extent) or when `where` is none of these.
    """
    tol = 1e-6 * mesh.size if tol is None else float(tol)
    P = mesh.points
    lo, hi = P.min(axis=0), P.max(axis=0)
    extent = f"the mesh spans x {lo[0]:.6g}..{hi[0]:.6g}, y {lo[1]:.6g}..{hi[1]:.6g} m"
    if isinstance(where, str):
        if where not in mesh.node_sets:
            from ..errors import unknown_name
            msg, fix = unknown_name("node sets of the mesh", where, sorted(mesh.node_sets))
            _fail(item, f"node set {where!r} {msg}", fix)
        if not len(mesh.node_sets[where]):
            _fail(item, f"node set {where!r} is empty (no element uses its nodes)",
                  "give a set on the meshed surface, or select by coordinates")
        return np.array(mesh.node_sets[where])
    if isinstance(where, dict):
        keys = set(where)
        if keys == {"segment"}:
            (a, b) = np.asarray(where["segment"], dtype=float).reshape(2, 2)
            d = b - a
            t = np.clip((P - a) @ d / max(d @ d, 1e-300), 0.0, 1.0)
            mask = np.hypot(*(P - a - t[:, None] * d).T) <= tol
        elif keys and keys <= {"x", "y"}:
            mask = np.ones(len(P), bool)
            for axis, name in enumerate("xy"):
                if name in where:
                    v = np.atleast_1d(np.asarray(where[name], dtype=float))
                    mask &= (P[:, axis] >= v.min() - tol) & (P[:, axis] <= v.max() + tol)
        else:
            _fail(item, f"unknown node selection {where!r}", "give {'x': a}, {'y': b}, "
                  "{'x': [a, b], 'y': [c, d]} or {'segment': [(x1, y1), (x2, y2)]} [m]")
        idx = np.flatnonzero(mask)
        if not len(idx):
            _fail(item, f"no node on {where!r} within {tol:.3g} m; {extent}",
                  "give a selection that meets the mesh, or a larger tol")
        return idx
    pt = np.asarray(where, dtype=float) if not isinstance(where, (bytes, bool)) else None
    if pt is None or pt.shape != (2,):
        _fail(item, f"cannot select nodes by {where!r}", "give a node-set name, a point "
              "(x, y) or a selection such as {'x': 0.0} [m]")
    dist = np.hypot(*(P - pt).T)
    idx = np.flatnonzero(dist <= tol)
    if not len(idx):
        k = int(np.argmin(dist))
        _fail(item, f"no node within {tol:.3g} m of ({pt[0]:.6g}, {pt[1]:.6g}); the nearest is "
              f"node {k} at ({P[k, 0]:.6g}, {P[k, 1]:.6g}), at distance {dist[k]:.3g} m",
              f"give a point on the mesh, a node set ({', '.join(sorted(mesh.node_sets)) or 'none'}"
              "), or a larger tol")
    return idx


def write_gmsh_with_sets(path, points, cells, sets) -> None:
    """Write points (n, 3) [m] and meshio cells as Gmsh 2.2 ASCII with each node set
    {name: node indices} a physical group of vertex elements (one per node), which
    read_link_mesh and read_solid_mesh read back."""
    import meshio
    cells = list(cells)
    phys = [np.zeros(len(c), int) for _, c in cells]             # 0: no physical group
    geom = [np.ones(len(c), int) for _, c in cells]
    field_data = {}
    for tag, (name, s) in enumerate(sets.items(), start=1):
        cells.append(("vertex", np.asarray(s)[:, None]))
        phys.append(np.full(len(s), tag))
        geom.append(np.full(len(s), tag))
        field_data[name] = np.array([tag, 0])
    m = meshio.Mesh(points, cells, field_data=field_data,
                    cell_data={"gmsh:physical": phys, "gmsh:geometrical": geom})
    meshio.write(str(path), m, file_format="gmsh22", binary=False)


def write_link_mesh(mesh: LinkMesh, path) -> None:
    """Write a link mesh with meshio; the format follows the suffix. Node sets are kept: in .msh
    (Gmsh 2.2 ASCII) as physical groups of vertex elements (one per node), in .inp as *NSET,
    in any other format as point-data flags 'node_set:<name>' (1 on the set's nodes);
    read_link_mesh reads them all back. Points are written in metres (z = 0)."""
    import meshio

    path = Path(path)
    cells = [(_TO_MESHIO[k], np.asarray(c)) for k, c in mesh.cells]
    pts = np.column_stack([mesh.points, np.zeros(mesh.n_nodes)])
    sets = {n: s for n, s in mesh.node_sets.items() if len(s)}
    if path.suffix == ".msh":
        write_gmsh_with_sets(path, pts, cells, sets)
    elif path.suffix == ".inp":
        meshio.write(str(path), meshio.Mesh(pts, cells, point_sets=sets))
    else:
        flags = {_SET_PREFIX + n: np.isin(np.arange(mesh.n_nodes), s).astype(np.int8)
                 for n, s in sets.items()}
        meshio.write(str(path), meshio.Mesh(pts, cells, point_data=flags))
