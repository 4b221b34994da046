"""A meshed elastic link: a plane-stress mesh read from a file (Gmsh .msh, Abaqus .inp, VTU, ...),
for links whose shape a beam cannot describe (tapered, perforated, curved plates).

The mesh's coordinates are the link frame's (x, y) [m, after `units`]. The link frame is held by
its root interface: the nodes of the node set `root` are clamped in the link frame (a rigid,
RBE2-like connection; the paper's link frame attached at the joint), and the joint that places
the link (its tree joint) holds the link frame at its origin (0, 0), which need not be a mesh
node (the centre of a pin hole, say). Other joints, loads and force elements attach at one mesh
node, named by `at`:

- ``"root"`` or ``(0, 0)``: the link frame's origin (the root interface);
- a node set of the mesh with one node (a Gmsh physical point, an Abaqus NSET);
- ``(x, y)``: the mesh node at that point (within 1e-6 of the mesh size);
- ``"node K"``: the mesh's node K (0-based, in the file's order after unused nodes are dropped).

Internally a meshed link's local node 0 is the link frame's origin (no element uses it, its
coordinates are fixed) and mesh node k is local node k + 1.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import ClassVar, Literal

from pydantic import field_serializer, field_validator

from .errors import Problem
from .keys import key
from .spec import ElasticLink


class MeshedLink(ElasticLink):
    """An elastic link meshed with isoparametric plane-stress elements read from `mesh`
    (module doc). Each key's meaning, unit and allowed values: docs/model-file.md."""

    length: float | None = key(None, unit="m", allowed="unused", doc="not used: the mesh "
                               "gives the link's geometry")
    mesh: str | object = key(unit="", type_text="string (a path)", doc="the mesh file "
                             "(Gmsh .msh, Abaqus .inp, VTU, ... read by meshio; a relative "
                             "path is taken from the model file's folder); in Python also a "
                             "`LinkMesh`")
    units: Literal["m", "mm", "cm", "in"] | None = key(
        None, unit="", doc="the length unit of the mesh file's coordinates (default m; a mesh "
        "larger than 20 units without units is refused as likely being in mm)")
    thickness: float | None = key(None, unit="m", allowed="> 0 (plane-stress meshes only)",
                                  doc="the plate's thickness (plane stress; a solid mesh in a "
                                  "spatial model has none)")
    root: str = key("root", unit="", doc="the node set of the mesh clamped in the link frame "
                    "(the root interface)")
    reorient: bool = key(False, unit="", doc="reverse the node order of the mesh's "
                         "inverted (clockwise or mirrored) elements instead of refusing them")
    remedy: Literal["incompatible", "none"] = key(
        "incompatible", unit="", doc="quad4 meshes: 'incompatible' (Taylor's incompatible "
        "modes, no shear locking) or 'none' (the plain bilinear element, which locks in "
        "bending)")
    beam: str = key("plane_stress", unit="", doc="the element family: plane-stress elements "
                    "of the mesh's kind (set by the mesh; leave it out)")
    mass_matrix: str | None = key(None, unit="", type_text="string (a path)", doc="an "
                                  "imported body: the link's assembled mass matrix from an FE "
                                  "code (Matrix Market .mtx, Harwell–Boeing .rb/.rua, SciPy "
                                  ".npz; 2 DOFs per node for a plane mesh, 3 for a solid, in the "
                                  "mesh file's node order); with "
                                  "stiffness_matrix and a reduction, replaces the elements "
                                  "(docs/reduction.md)")
    stiffness_matrix: str | None = key(None, unit="", type_text="string (a path)",
                                       doc="an imported body: its assembled, unconstrained "
                                       "stiffness matrix (as mass_matrix)")
    modes: str | None = key(None, unit="", type_text="string (a path)", doc="an imported "
                            "body: its normal modes with the interface held, a (DOFs × modes) "
                            "array (.mtx, .npy, .csv); default: computed from the matrices")
    matrix_units: Literal["SI", "mm-t-s"] = key(
        "SI", unit="", doc="the units of the imported matrices: 'SI' (kg, N/m) or 'mm-t-s' "
        "(tonne, N/mm)")

    connections: tuple[tuple[str, Literal["rigid", "averaging"]], ...] = key(
        (), unit="", type_text="inline table {node set = kind}", doc="node sets of several "
        "nodes (a pin hole's rim) that joints and loads attach to at the set's centroid: "
        "'rigid' (RBE2-like: the set moves rigidly with it) or 'averaging' (RBE3-like: it "
        "moves with the set's mean displacement); reduced links only (docs/meshed_links.md)")

    @field_validator("connections", mode="before")
    @classmethod
    def _connection_pairs(cls, v):
        """A table {set: kind} as sorted (set, kind) pairs (hashable)."""
        return tuple(sorted(v.items())) if isinstance(v, dict) else v

    @field_serializer("connections")
    def _connection_table(self, v):
        return dict(v) if isinstance(v, dict) else {k: kind for k, kind in v}

    #: the keys that name files (taken relative to the model file's folder)
    FILE_KEYS: ClassVar[tuple[str, ...]] = ("mesh", "mass_matrix", "stiffness_matrix", "modes")

    def imported(self) -> bool:
        """True for an imported body (its matrices from an FE code)."""
        return self.mass_matrix is not None or self.stiffness_matrix is not None

    def link_mesh(self):
        """The `LinkMesh` of this link (read once per file, units and modification time)."""
        from .meshing.link_mesh import LinkMesh
        from .meshing.solid_mesh import SolidMesh
        if isinstance(self.mesh, (LinkMesh, SolidMesh)):
            return self.mesh
        p = Path(str(self.mesh)).expanduser().resolve()
        if not p.is_file():
            from .errors import ModelError
            raise ModelError([Problem(self.name, f"mesh file {str(self.mesh)!r} does not "
                                      "exist", "give the path of a .msh, .inp or .vtu file "
                                      "(relative to the model file's folder)")])
        return _read(str(p), p.stat().st_mtime_ns, self.units, self.name, self.reorient)

    def family_name(self) -> str:
        """The registered plane-stress family of the mesh's element kind."""
        mesh = self.link_mesh()
        kind = mesh.cells[0][0]
        if mesh.points.shape[1] == 3:
            return f"solid_{kind}" + ("_full" if kind == "hex8" and self.remedy == "none"
                                      else "")
        return f"plane_stress_{kind}" + ("_full" if kind == "quad4" and self.remedy == "none"
                                         else "")


@lru_cache(maxsize=32)
def _read(path: str, mtime: int, units, name: str, reorient: bool = False):
    """A plane mesh (`read_link_mesh`) or, when the file has volume cells, a solid one."""
    import meshio
    from .meshing.link_mesh import read_link_mesh
    from .meshing.solid_mesh import read_solid_mesh
    try:
        solid = any(c.type.startswith(("tetra", "hexahedron", "wedge", "pyramid"))
                    for c in meshio.read(path).cells)
    except Exception:            # unreadable: the plane reader says why
        solid = False
    return (read_solid_mesh if solid else read_link_mesh)(path, units=units, item=name,
                                                          reorient=reorient)


def meshed_link_values(link: MeshedLink, problems: list[Problem], dim: int = 2) -> None:
    """Range and consistency problems of a meshed link (appended to `problems`): the mesh
    readable, one element kind, its root set present, positive material values."""
    from .meshing.link_mesh import LinkMesh
    from .meshing.solid_mesh import SolidMesh
    from .errors import ModelError
    if link.imported():
        _imported_values(link, problems, dim)
    for field, unit in () if link.imported() else (("E", "Pa"), ("density", "kg/m³")):
        v = getattr(link, field)
        if not isinstance(v, (int, float)) or not v > 0 or v != v or v == float("inf"):
            problems.append(Problem(link.name, f"{field} must be a finite number > 0, got "
                                    f"{v!r}", f"give {field} in {unit}"))
    if not link.imported() and (not isinstance(link.nu, (int, float))
                                or not -1 < link.nu < 0.5):
        problems.append(Problem(link.name, f"nu must lie in (-1, 0.5), got {link.nu!r}",
                                "give Poisson's ratio (0.3 for steel)"))
    for field in ("rayleigh_alpha", "rayleigh_beta"):
        if not getattr(link, field) >= 0:
            problems.append(Problem(link.name, f"{field} must be ≥ 0, got "
                                    f"{getattr(link, field)}", "use a non-negative value"))
    if not isinstance(link.mesh, (str, LinkMesh, SolidMesh)):
        problems.append(Problem(link.name, f"mesh must be a file path, got {link.mesh!r}",
                                "give the mesh file's path"))
        return
    if isinstance(link.mesh, str) and not Path(link.mesh).expanduser().is_file():
        problems.append(Problem(link.name, f"mesh file {link.mesh!r} does not exist",
                                "give the path of a .msh, .inp or .vtu file (relative to the "
                                "model file's folder)"))
        return
    try:
        mesh = link.link_mesh()
    except ModelError as exc:
        problems.extend(exc.problems)
        return
    except Exception as exc:          # meshio's own errors: an unreadable file
        problems.append(Problem(link.name, f"mesh {link.mesh!r} cannot be read: {exc}",
                                "give a mesh file meshio reads (.msh, .inp, .vtu, ...)"))
        return
    solid = mesh.points.shape[1] == 3
    if solid != (dim == 3):
        problems.append(Problem(link.name, f"a {'solid' if solid else 'plane'} mesh in a "
                                f"{'spatial' if dim == 3 else 'planar'} model",
                                "mesh a spatial link with volume elements (hex, tet) and a "
                                "planar one with plane elements (quad, tri)"))
    t = link.thickness
    if solid and t is not None:
        problems.append(Problem(link.name, "a solid mesh has no thickness",
                                "remove thickness"))
    elif link.imported():
        pass                                  # the matrices hold the section
    elif not solid and not (isinstance(t, (int, float)) and 0 < t < float("inf")):
        problems.append(Problem(link.name, f"thickness must be a finite number > 0, got {t!r}",
                                "give the plate's thickness in m"))
    kinds = sorted({k for k, _ in mesh.cells})
    if len(kinds) != 1:
        problems.append(Problem(link.name, f"the mesh mixes element kinds {kinds}",
                                "mesh the link with one kind (e.g. all quads: Gmsh's "
                                "Mesh.RecombineAll = 1)"))
    if link.root not in mesh.node_sets:
        known = ", ".join(sorted(mesh.node_sets)) or "none"
        problems.append(Problem(link.name, f"the mesh has no node set {link.root!r} for the "
                                f"root interface (its node sets: {known})",
                                "name the node set clamped to the link frame in root = "
                                "\"...\", or add a physical group to the mesh"))
    elif len(mesh.node_sets[link.root]) < 2:
        problems.append(Problem(link.name, f"the root node set {link.root!r} has "
                                f"{len(mesh.node_sets[link.root])} node(s): one node does not "
                                "hold a plate against rotation", "clamp an edge or a hole's "
                                "rim (two or more nodes)"))
    else:
        _connection_values(link, mesh, problems)


def _imported_values(link: MeshedLink, problems: list[Problem], dim: int = 2) -> None:
    """Problems of an imported body's keys: both matrices, a reduction, files present, the
    material for its stiffening all or none (E, nu and, plane, thickness)."""
    if link.mass_matrix is None or link.stiffness_matrix is None:
        problems.append(Problem(link.name, "an imported body needs both mass_matrix and "
                                "stiffness_matrix", "give both matrix files"))
    if link.reduction is None:
        problems.append(Problem(link.name, "an imported body (mass_matrix, "
                                "stiffness_matrix) is used as a reduced link only",
                                "add reduction = {method = \"craig_bampton\", modes = 4}"))
    keys = ("E", "nu", "thickness") if dim == 2 else ("E", "nu")
    need = " and ".join([", ".join(keys[:-1]), keys[-1]])
    given = [k for k in keys if getattr(link, k) is not None]
    t_ok = dim == 3 or (isinstance(link.thickness, (int, float))
                        and 0 < link.thickness < float("inf"))
    if given and len(given) < len(keys):
        problems.append(Problem(link.name, f"an imported body with {', '.join(given)} needs "
                                f"all of {need} (its geometric stiffening is formed from them "
                                "and the mesh)", f"give {need}, or none of them (a "
                                "linear-elastic body)"))
    elif given and not (isinstance(link.E, (int, float)) and 0 < link.E < float("inf")
                        and isinstance(link.nu, (int, float)) and -1 < link.nu < 0.5
                        and t_ok):
        values = ", ".join(f"{k} = {getattr(link, k)!r}" for k in keys)
        problems.append(Problem(link.name, f"{values} are not a material", "give E > 0 [Pa], "
                                "-1 < nu < 0.5" + (" and thickness > 0 [m]" if dim == 2
                                                   else "")))
    for k in ("mass_matrix", "stiffness_matrix", "modes"):
        v = getattr(link, k)
        if isinstance(v, str) and not Path(v).expanduser().is_file():
            problems.append(Problem(link.name, f"{k} file {v!r} does not exist",
                                    "give the path of the file (relative to the model file's "
                                    "folder)"))


def _connection_values(link: MeshedLink, mesh, problems: list[Problem]) -> None:
    """Problems of a link's connections: sets the mesh has, of 2 or more nodes, apart from the
    root and from each other, on a reduced link."""
    seen = {int(k) for k in mesh.node_sets[link.root]}
    for name in sorted(dict(link.connections)):
        if name not in mesh.node_sets:
            known = ", ".join(sorted(mesh.node_sets)) or "none"
            problems.append(Problem(link.name, f"connections: the mesh has no node set "
                                    f"{name!r} (its node sets: {known})", "name a node set "
                                    "of the mesh (a physical group)"))
            continue
        nodes = {int(k) for k in mesh.node_sets[name]}
        if len(nodes) < 2:
            problems.append(Problem(link.name, f"connections: node set {name!r} has "
                                    f"{len(nodes)} node(s)", "attach at the node itself "
                                    "(a connection ties two or more nodes)"))
        if nodes & seen:
            problems.append(Problem(link.name, f"connections: node set {name!r} shares nodes "
                                    "with the root or another connection", "connect disjoint "
                                    "node sets (the root is clamped to the link frame)"))
        seen |= nodes
    if link.connections and link.reduction is None:
        problems.append(Problem(link.name, "connections over node sets are offered for "
                                "reduced meshed links", "add reduction = {method = "
                                "\"craig_bampton\", modes = 4}, or attach at single nodes"))
