"""Compile-time plan of reduced links (`ElasticLink.reduction`, `flexlink.elements.reduced`):
their interface nodes (every node of the full link where a joint, load, force element or tool
frame attaches, other than the root), the reduction (`flexlink.model.reduced_plan`, cached per
link values and interface), and the local layout: node 0 the root, then the interface nodes,
then the modal nodes carrying the shape amplitudes.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..elements.family import FAMILIES, family_for
from ..elements.reduced import reduced_family
from ..errors import ModelError, Problem
from .meshed_plan import is_meshed, meshed_fixed_dofs, meshed_layout, meshed_node
from .names import parse_node


def is_reduced(link) -> bool:
    """True for a link with a `reduction`."""
    return getattr(link, "reduction", None) is not None


def base_family(link, dim: int) -> str:
    """The element family the full link is meshed with."""
    if is_meshed(link):
        return link.family_name()
    return family_for(link.beam, dim).name


def full_layout(link, dim: int):
    """(x_nodes (n, dim) [m], conn (n_e, k), fixed DOF slots) of the full (unreduced) link."""
    from .pack import node_positions
    fam = FAMILIES[base_family(link, dim)]
    if is_meshed(link):
        from .connections import connections
        n, conn, _ = meshed_layout(link)
        pts = np.asarray(link.link_mesh().points, dtype=float)
        virtual = [g.point for g in connections(link)]      # their reference points P
        dim_m = pts.shape[1]
        return (np.concatenate([np.zeros((1, dim_m)), pts, np.reshape(virtual, (-1, dim_m))]),
                conn,
                meshed_fixed_dofs(link, fam.dofs_per_node))
    n_el = link.elements if isinstance(link.elements, int) and link.elements >= 1 else 1
    xi, conn = fam.mesh(n_el)
    x = node_positions(np, link, np.asarray(xi, dtype=float), dim)
    return x, conn, fam.fixed_dofs(len(x), link.reference)


def full_node(link, at, dim: int, problems: list[Problem], item: str, side: str):
    """The node of the full link at a place `at` (None with a problem appended)."""
    if is_meshed(link):
        return meshed_node(link, at, problems, item, side)
    x, _, _ = full_layout(link, dim)
    if not isinstance(at, str):
        if not any(at):
            return 0
        problems.append(Problem(item, f"{side}_at on elastic link {link.name!r} must name a "
                                f"node, got {at!r}", "use 'root', 'tip', 'mid' or 'node K'"))
        return None
    k = parse_node(at, len(x) - 1)
    if k is None:
        problems.append(Problem(item, f"{side}_at {at!r} is not a node of link {link.name!r} "
                                f"({len(x)} nodes)", "use 'root', 'tip', 'mid' or 'node K'"))
    return k


def _attachments(mech, name):
    """(item, at, side) of every place on body `name`."""
    for it in mech.items:
        for body, at, side in (("parent", "parent_at", "parent"), ("child", "child_at", "child"),
                               ("body", "at", "body"), ("body_a", "at_a", "body_a"),
                               ("body_b", "at_b", "body_b")):
            if getattr(it, body, None) == name and it is not None:
                yield it, getattr(it, at, (0.0, 0.0)), side


@dataclass(frozen=True)
class ReducedTop:
    """A reduced link's plan: its family name, the full nodes of its local nodes (root and
    interface nodes), the number of local nodes, the number of full nodes."""

    family: str
    nodes: tuple[int, ...]
    n_nodes: int
    full_nodes: int


def reduced_top(mech, link, dim: int) -> ReducedTop:
    """The `ReducedTop` of a reduced link of `mech` (ModelError where it cannot be reduced)."""
    problems: list[Problem] = []
    nodes = set()
    for it, at, side in _attachments(mech, link.name):
        k = full_node(link, at, dim, problems, it.name, side)
        if k is not None and k != 0:
            nodes.add(int(k))
    if problems:
        raise ModelError(problems)
    if link.reduction.method == "free_interface" and nodes:
        raise ModelError([Problem(link.name, f"a free-interface reduction has no coordinates "
                                  f"at the link's interface nodes {sorted(nodes)}",
                                  "use method = 'craig_bampton' for a link with joints or "
                                  "loads away from its root")])
    data = reduced_data(link, base_family(link, dim), tuple(sorted(nodes)), dim)
    fam = FAMILIES[base_family(link, dim)]
    m = data.K.shape[-1]
    rim = getattr(data, "rim", None)            # rigid connections' ring elements
    n_rim = 0 if rim is None else int(rim.Phi.shape[1])
    rfam = reduced_family(fam.name, len(nodes), m - len(nodes) * fam.dofs_per_node, n_rim)
    x, _, _ = full_layout(link, dim)
    return ReducedTop(rfam.name, (0, *sorted(nodes)), rfam.nodes_per_element, len(x))


@lru_cache(maxsize=16)
def _reduced(link, base: str, boundary: tuple, dim: int):
    from .reduced_plan import reduce_link
    x, conn, fixed = full_layout(link, dim)
    try:
        return reduce_link(link, base, x, conn, fixed, list(boundary), link.reduction)
    except ModelError:
        raise
    except ValueError as exc:
        raise ModelError([Problem(link.name, f"the link cannot be reduced: {exc}",
                                  "change reduction = {...} (fewer modes, craig_bampton with "
                                  "its interface nodes) or the mesh")]) from None


def reduced_data(link, base: str, boundary: tuple, dim: int):
    """The `ReducedData` of a link (cached per link values and interface nodes); a ModelError
    naming the value when one is traced (a sweep or a gradient through the reduction)."""
    import jax
    for f in type(link).model_fields:
        if isinstance(getattr(link, f), jax.core.Tracer):
            raise ModelError([Problem(link.name, f"{f} of a reduced link cannot be swept or "
                                      "differentiated: its reduction (eigenvectors, static "
                                      "shapes) is computed outside JAX",
                                      "sweep it on the full link (remove reduction), or "
                                      "sweep other parameters")])
    return _reduced(link, base, boundary, dim)


def reduced_positions(link, top: ReducedTop, dim: int):
    """Link-frame positions (n_nodes, dim) of a reduced link's local nodes (modal nodes at
    0)."""
    x, _, _ = full_layout(link, dim)
    out = np.zeros((top.n_nodes, x.shape[1]))
    out[:len(top.nodes)] = x[list(top.nodes)]
    return out


def reduced_fixed(top, d: int, m: int) -> set[int]:
    """Fixed local slots of a reduced link (its `ReducedTop` or `LinkTop`): the root node and
    the padding."""
    n = top.n_nodes * d
    return set(range(d)) | set(range(d + m, n))


def coordinate_name(link, top, k: int, c: int, comp: str, d: int) -> str:
    """The name of local slot (node k, component c of d) of a link with `LinkTop` top: the
    node's coordinate (the full link's node number on a reduced link), or the amplitude
    "shapeJ" of a reduced link's modal node (J counted from 0 over the shapes)."""
    if not top.nodes:
        return f"{link.name}.node{k}.{comp}"
    if k < len(top.nodes):
        return f"{link.name}.node{top.nodes[k]}.{comp}"
    return f"{link.name}.shape{(k - len(top.nodes)) * d + c}"


def reduced_place(mech, link, at, problems, item, side):
    """The `Place` on a reduced link (its local interface node) of `at`."""
    from .topology import Place
    k = full_node(link, at, mech.dim, problems, item, side)
    if k is None:
        return None
    nodes = reduced_top(mech, link, mech.dim).nodes
    return Place("link", nodes.index(k))
