"""Meshes of solid links (spatial mechanisms): `SolidMesh`, read from files with meshio (Gmsh
.msh, Abaqus .inp, VTU, ...) and checked.

A `SolidMesh` holds the nodes in the link frame [m], its 3D cells in meshio's (VTK's) node
order (`flexlink.elements.isoparametric3d`: hex8, hex20, tet4, tet10; meshio's hexahedron,
hexahedron20, tetra, tetra10) and named node sets. Element numbers in messages are 0-based
indices over the mesh's elements in the order of `SolidMesh.cells`, with the element's
centroid so that it can be found in a viewer.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..elements import isoparametric3d as iso
from ..errors import Problem
from .link_mesh import UNITS, MeshError, _fail, _node_sets, drop_unused_nodes
from .mesh_checks import MeshQualityWarning, _topology_problems

KINDS = iso.KINDS
ORDER = {"hex8": 1, "tet4": 1, "hex20": 2, "tet10": 2}
_FROM_MESHIO = {"hexahedron": "hex8", "hexahedron20": "hex20", "tetra": "tet4",
                "tetra10": "tet10"}
# node permutation that mirrors an element (reverses its orientation)
_REVERSE = {"hex8": [0, 3, 2, 1, 4, 7, 6, 5],
            "hex20": [0, 3, 2, 1, 4, 7, 6, 5, 11, 10, 9, 8, 15, 14, 13, 12, 16, 19, 18, 17],
            "tet4": [0, 2, 1, 3], "tet10": [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]}


@dataclass(frozen=True, eq=False)
class SolidMesh:
    """A 3D mesh of a link in its frame.

    Attributes:
        points: (n, 3) node coordinates [m].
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
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"points must be (n, 3); got shape {pts.shape}")
        pts.setflags(write=False)
        cells = []
        for kind, conn in self.cells:
            if kind not in KINDS:
                raise ValueError(f"unknown solid element kind {kind!r}; known: "
                                 f"{', '.join(KINDS)}")
            c = np.array(conn, dtype=np.int64).reshape(-1, iso.N_NODES[kind])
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
        """Polynomial order of the elements: 1 (hex8, tet4) or 2 (hex20, tet10)."""
        return max((ORDER[k] for k, _ in self.cells), default=1)

    @property
    def size(self) -> float:
        """Diagonal of the mesh's bounding box [m]."""
        return float(np.linalg.norm(np.ptp(self.points, axis=0))) if self.n_nodes else 0.0

    def key(self) -> str:
        """A stable sha1 (hex) of the points, cells and node sets (not source or units)."""
        h = hashlib.sha1(b"SolidMesh1")
        h.update(np.ascontiguousarray(self.points, dtype="<f8").tobytes())
        for kind, conn in self.cells:
            h.update(kind.encode() + b"|" + np.ascontiguousarray(conn, "<i8").tobytes())
        for name in sorted(self.node_sets):
            h.update(b"#" + name.encode() + b"|")
            h.update(np.ascontiguousarray(self.node_sets[name], "<i8").tobytes())
        return h.hexdigest()

    def __eq__(self, other):
        return isinstance(other, SolidMesh) and self.key() == other.key()

    def __hash__(self):
        return hash(self.key())


def jacobian_determinants(mesh: SolidMesh) -> list[np.ndarray]:
    """det J of every element at its nodes and default Gauss points: one (n_e, g) array per
    cell block [m³; the tetrahedra's natural volume is 1/6]."""
    from ..elements.solid_constants import jacobians
    out = []
    for kind, conn in mesh.cells:
        pts = np.concatenate([np.asarray(iso.NATURAL_NODES[kind], float),
                              iso.default_rule(kind)[0]])
        out.append(jacobians(kind, mesh.points[conn], pts)[1])
    return out


def _listed(idx, cents) -> str:
    shown = ", ".join(f"{i} at ({cents[i][0]:.6g}, {cents[i][1]:.6g}, {cents[i][2]:.6g})"
                      for i in idx[:8])
    return shown + (f", … ({len(idx)} in all)" if len(idx) > 8 else "")


def solid_mesh_problems(mesh: SolidMesh, item: str = "link", *,
                        min_quality: float = 0.05) -> list[Problem]:
    """Every problem of a solid mesh as a list of `Problem` (empty when usable): no elements;
    degenerate elements (zero volume); inverted elements (det J < 0 everywhere: mirrored node
    order; or det J <= 0 somewhere: folded); coincident nodes no element shares (a crack); a
    mesh in several pieces. Valid but distorted elements (min/max det J below min_quality)
    give a MeshQualityWarning."""
    import warnings
    if mesh.n_elements == 0:
        return [Problem(item, "the mesh has no elements", "give a mesh with 3D elements")]
    det = jacobian_determinants(mesh)
    dmin = np.concatenate([d.min(axis=1) for d in det])
    dmax = np.concatenate([d.max(axis=1) for d in det])
    cents = np.concatenate([mesh.points[c].mean(axis=1) for _, c in mesh.cells])
    scale = np.abs(np.concatenate([d.ravel() for d in det])).mean()
    problems = []
    degenerate = np.maximum(np.abs(dmin), np.abs(dmax)) <= 1e-12 * scale
    if degenerate.any():
        problems.append(Problem(item, "degenerate elements (zero volume): "
                                + _listed(np.flatnonzero(degenerate), cents),
                                "remesh: no element may have coincident or coplanar corners"))
    mirrored = (dmax < 0) & ~degenerate
    folded = (dmin <= 0) & ~mirrored & ~degenerate
    if mirrored.any():
        problems.append(Problem(item, "inverted elements (mirrored node order, det J < 0): "
                                + _listed(np.flatnonzero(mirrored), cents),
                                "reverse their node order (reorient = true on the "
                                "[[meshed_link]], read_solid_mesh(..., reorient=True) in "
                                "Python), or export with meshio's (VTK's) node order"))
    if folded.any():
        problems.append(Problem(item, "inverted elements (det J <= 0 inside: folded, or "
                                "mid-edge nodes outside the element): "
                                + _listed(np.flatnonzero(folded), cents),
                                "remesh (finer near curved faces, or first order)"))
    ok = ~degenerate & ~mirrored & ~folded
    bad = np.flatnonzero(ok & (dmin < min_quality * dmax))
    if len(bad):
        warnings.warn(f"{item}: badly distorted elements (min/max det J below {min_quality}): "
                      + _listed(bad, cents) + "; remesh for accuracy", MeshQualityWarning,
                      stacklevel=2)
    return problems + _topology_problems(mesh, item)


def reoriented(mesh: SolidMesh) -> SolidMesh:
    """The mesh with the node order of mirrored elements (det J < 0 everywhere) reversed."""
    cells = []
    for (kind, conn), det in zip(mesh.cells, jacobian_determinants(mesh)):
        flip = (det < 0).all(axis=1)
        conn = np.array(conn)
        conn[flip] = conn[flip][:, _REVERSE[kind]]
        cells.append((kind, conn))
    return SolidMesh(mesh.points, tuple(cells), mesh.node_sets, mesh.source, mesh.units)


def read_solid_mesh(path, *, units: str | None = None, scale: float | None = None,
                    reorient: bool = False, check: bool = True, item: str | None = None
                    ) -> SolidMesh:
    """Read a 3D link mesh with meshio (Gmsh .msh, Abaqus .inp, VTU, ...).

    Args:
        path: the mesh file.
        units: the file's length unit, one of UNITS ("m", "mm", "cm", "in"); the points are
            scaled to metres. None: metres are assumed, unless the mesh spans more than 20
            (then MeshError with a hint to give units: the file is likely in mm).
        scale: instead of units, a factor from the file's numbers to metres.
        reorient: reverse the node order of mirrored elements instead of reporting them.
        check: run `solid_mesh_problems` and raise MeshError with all the problems found.
        item: the name used in messages (default: the file name).

    Only 3D cells are elements (meshio's hexahedron, hexahedron20, tetra, tetra10; meshio
    converts Gmsh's node order to VTK's); vertex, line and surface cells only feed node sets
    (Gmsh physical groups of points, lines and surfaces, Abaqus *NSET / *ELSET, meshio point
    and cell sets, VTU point-data flags 'node_set:<name>'). Unused nodes are dropped.

    Raises MeshError: unreadable file, unknown units, a mesh in mm without units, no 3D
    elements, unsupported 3D cells (named), mixed element orders, and (check) every problem
    of `solid_mesh_problems`.
    """
    import meshio

    path = Path(path)
    item = item or path.name
    if not path.is_file():
        _fail(item, f"mesh file {str(path)!r} not found", "give the path of an existing file")
    if units is not None and scale is not None:
        _fail(item, "both units and scale given", "give one of them")
    if units is not None and units not in UNITS:
        _fail(item, f"unknown units {units!r}", f"give one of {', '.join(UNITS)}")
    if scale is not None and not scale > 0:
        _fail(item, f"scale must be positive; got {scale!r}", "give the file's size in "
              "metres, e.g. scale = 0.001 for mm")
    try:
        m = meshio.read(str(path))
    except (Exception, SystemExit) as e:    # meshio raises many kinds, or exits
        _fail(item, f"meshio cannot read {str(path)!r}: {e}", "give a mesh file meshio reads")
    factor = UNITS[units] if units is not None else (scale if scale is not None else 1.0)
    solid3d = ("tetra", "hexahedron", "wedge", "pyramid")
    cells, other = [], []
    for block in m.cells:
        if block.type in _FROM_MESHIO:
            cells.append((_FROM_MESHIO[block.type], block.data))
        elif block.type.startswith(solid3d):
            other.append(block.type)
    if other:
        _fail(item, f"unsupported cells {', '.join(sorted(set(other)))} (solid links take "
              f"{', '.join(_FROM_MESHIO)})", "mesh the volume with tetrahedra or hexahedra "
              "of first or second order (gmsh -3; Mesh.ElementOrder; Mesh.SecondOrder"
              "Incomplete = 1 for hex20)")
    if not cells or not sum(len(c) for _, c in cells):
        _fail(item, f"the mesh has no 3D elements (cells found: "
              f"{', '.join(b.type for b in m.cells) or 'none'})",
              "mesh the volume (gmsh -3) and save its elements")
    if len({ORDER[k] for k, _ in cells}) > 1:
        _fail(item, f"mixed element orders ({', '.join(sorted({k for k, _ in cells}))})",
              "mesh with one order: all linear or all quadratic")
    points, cells, sets = drop_unused_nodes(np.asarray(m.points, float), tuple(cells),
                                            _node_sets(m))
    if points.shape[1] != 3:
        _fail(item, "the mesh's points are not 3D", "give a volume mesh")
    if units is None and scale is None:
        span = float(np.ptp(points, axis=0).max())
        if span > 20.0:
            _fail(item, f"the mesh spans {span:.4g} m: if it is in mm, give units = \"mm\"",
                  "give units (\"m\", \"mm\", \"cm\", \"in\") or scale; meshes without units "
                  "are taken in metres")
    mesh = SolidMesh(points=points * factor, cells=cells, node_sets=sets, source=str(path),
                     units=units or ("m" if scale is None else f"scale {scale:g}"))
    if reorient:
        mesh = reoriented(mesh)
    if check:
        problems = solid_mesh_problems(mesh, item)
        if problems:
            raise MeshError(problems)
    return mesh


def write_solid_mesh(mesh: SolidMesh, path) -> None:
    """Write a solid mesh with meshio (format from the suffix; points in metres); node sets as
    physical groups of vertices (.msh, Gmsh 2.2), point sets (.inp) or point-data flags
    'node_set:<name>' (VTU and the like); read_solid_mesh reads them all back."""
    import meshio
    from .link_mesh import write_gmsh_with_sets
    to = {v: k for k, v in _FROM_MESHIO.items()}
    cells = [(to[k], np.asarray(c)) for k, c in mesh.cells]
    sets = {n: s for n, s in mesh.node_sets.items() if len(s)}
    if Path(path).suffix == ".msh":
        write_gmsh_with_sets(path, mesh.points, cells, sets)
        return
    if Path(path).suffix == ".inp":
        meshio.write(str(path), meshio.Mesh(mesh.points, cells, point_sets=sets))
        return
    flags = {"node_set:" + n: np.isin(np.arange(mesh.n_nodes), s).astype(np.int8)
             for n, s in sets.items()}
    meshio.write(str(path), meshio.Mesh(mesh.points, cells, point_data=flags))


__all__ = ["SolidMesh", "MeshError", "MeshQualityWarning", "read_solid_mesh",
           "solid_mesh_problems", "write_solid_mesh", "jacobian_determinants"]
