"""Compile-time layout of meshed links (`flexlink.meshed_link.MeshedLink`): their local nodes
(node 0 the link frame's origin, mesh node k as local node k + 1), element connectivity, the
coordinates the root interface fixes, the places joints and loads attach at, and the node
positions the packing reads.
"""
from __future__ import annotations

import numpy as np

from ..elements.family import family_for
from ..errors import ModelError, Problem
from ..meshed_link import MeshedLink, meshed_link_values
from .link_checks import link_values

#: a full meshed link in the time loop uses the dense solver: above this many nodes `check`
#: says a reduced link is the one to use (the dense LU of ~2 × nodes unknowns per Newton
#: matrix grows as n³)
FULL_MESH_NODE_LIMIT = 800


def is_meshed(link) -> bool:
    """True for a `MeshedLink`."""
    return isinstance(link, MeshedLink)


def meshed_layout(link: MeshedLink):
    """(n_nodes, conn (n_e, k) local node indices, fixed local node indices) of a meshed
    link: the origin node 0 and the root interface's nodes are fixed."""
    mesh = link.link_mesh()
    conn = np.asarray(mesh.cells[0][1], dtype=np.int64) + 1
    root = np.asarray(mesh.node_sets.get(link.root, ()), dtype=np.int64) + 1
    return mesh.n_nodes + 1, conn, {0, *map(int, root)}


def meshed_fixed_dofs(link: MeshedLink, dofs_per_node: int) -> set[int]:
    """Local node-DOF slots fixed by the link's reference condition (its root interface)."""
    _, _, nodes = meshed_layout(link)
    return {dofs_per_node * k + c for k in nodes for c in range(dofs_per_node)}


def meshed_positions(xp, link: MeshedLink):
    """Link-frame positions (n_nodes, 2) [m] of the link's local nodes (origin first)."""
    pts = np.asarray(link.link_mesh().points, dtype=float)
    return xp.asarray(np.concatenate([np.zeros((1, pts.shape[1])), pts]))


def meshed_node(link: MeshedLink, at, problems: list[Problem], item: str, side: str):
    """The local node of a place `at` on a meshed link (module doc of
    `flexlink.meshed_link`), or None with a problem appended."""
    from ..meshing.link_mesh import nodes_at
    from .connections import connections
    mesh = link.link_mesh()
    if isinstance(at, str):
        key = at.strip()
        if key.lower() == "root":
            return 0
        if key.lower().startswith("node") and key[4:].strip().lstrip("-").isdigit():
            k = int(key[4:].strip())
            if 0 <= k < mesh.n_nodes:
                return k + 1
            problems.append(Problem(item, f"{side}_at {at!r}: the mesh of {link.name!r} has "
                                    f"nodes 0..{mesh.n_nodes - 1}", "give a node of the mesh"))
            return None
        where = key
        for g in connections(link):                  # a connected node set: its point P
            if g.name == key:
                return g.node
    else:
        if not any(at):
            return 0
        where = tuple(float(v) for v in at[:mesh.points.shape[1]])
        if not all(np.isfinite(where)):
            problems.append(Problem(item, f"{side}_at must be a finite number pair, got "
                                    f"{list(where)}", "give the point [x, y] in m"))
            return None
        for g in connections(link):
            if np.linalg.norm(np.asarray(where) - g.point) <= 1e-6 * mesh.size:
                return g.node
    try:
        nodes = (nodes_at(mesh, where, item=item) if mesh.points.shape[1] == 2
                 else solid_nodes_at(mesh, where, item))
    except ModelError as exc:
        problems.extend(exc.problems)
        return None
    if len(nodes) != 1:
        problems.append(Problem(item, f"{side}_at {at!r} on meshed link {link.name!r} is "
                                f"{len(nodes)} nodes; a joint or load attaches at one node",
                                "give a node set of one node (a physical point) or the "
                                "coordinates of one node, or connect the set: connections = "
                                f"{{{at} = \"rigid\"}} (or \"averaging\") on a reduced "
                                "link"))
        return None
    return int(nodes[0]) + 1


def solid_nodes_at(mesh, where, item: str) -> np.ndarray:
    """The nodes of a solid mesh at a node set's name or a point (x, y, z) [m] (within 1e-6
    of the mesh size); ModelError naming the sets or the nearest node."""
    if isinstance(where, str):
        if where not in mesh.node_sets:
            known = ", ".join(sorted(mesh.node_sets)) or "none"
            raise ModelError([Problem(item, f"the mesh has no node set {where!r} (its sets: "
                                      f"{known})", "name a node set of the mesh")])
        return np.asarray(mesh.node_sets[where])
    d = np.linalg.norm(mesh.points - np.asarray(where, dtype=float), axis=1)
    if d.min() > 1e-6 * mesh.size:
        raise ModelError([Problem(item, f"no mesh node at {where}: the nearest is "
                                  f"{d.min():.4g} m away at {tuple(mesh.points[d.argmin()])}",
                                  "give the coordinates of a node")])
    return np.array([int(d.argmin())])


def meshed_size_hints(link: MeshedLink) -> list[Problem]:
    """A hint when a full meshed link is too large for the time loop's dense solver."""
    n = link.link_mesh().n_nodes
    if n <= FULL_MESH_NODE_LIMIT:
        return []
    return [Problem(link.name, f"the full mesh has {n} nodes ({2 * n} elastic coordinates): "
                    "each step factors a dense matrix of that size, which is slow above "
                    f"{FULL_MESH_NODE_LIMIT} nodes", "coarsen the mesh, or reduce the link "
                    "to a few modes (docs/reduction.md)")]


def link_family(link, dim: int) -> str:
    """The registered family name that meshes `link` in a mechanism of dimension `dim`
    (`family_for`: in space the spatial twin of a planar family name)."""
    if is_meshed(link):
        return link.family_name()
    fam = family_for(link.beam, dim)
    return link.beam if fam is None else fam.name


def no_family(link, dim, problems) -> bool:
    """True when no element family meshes `link` (a meshed link whose mesh cannot be read
    adds its problems unless they are there already)."""
    try:
        return family_for(link_family(link, dim), dim) is None
    except ModelError as exc:
        problems.extend(p for p in exc.problems if p not in problems)
        return True


def meshed_sets(links) -> tuple:
    """((link, set name), local node) of every one-node set of the meshed links."""
    return tuple(((lk.name, n), int(nodes[0]) + 1) for lk in links if is_meshed(lk)
                 for n, nodes in sorted(lk.link_mesh().node_sets.items()) if len(nodes) == 1)


def elastic_link_values(link, problems: list[Problem], dim: int) -> None:
    """The range checks of an elastic link, meshed or beam (appended to `problems`)."""
    if is_meshed(link):
        meshed_link_values(link, problems, dim)
    else:
        link_values(link, problems, dim)
