"""Compile, part one: a validated, static topology of a mechanism.

`build_topology(mech, formulation)` checks every item (every problem at once, one `ModelError`),
builds the spanning tree from ground, numbers the coordinates (joint coordinates in tree order,
then the elastic coordinates node by node), meshes the links with their element families and
resolves every place where a joint or load attaches. It returns the `Topology` (hashable: it
fixes the shape of the computation), a `Plan` (which item goes where, for the parameter
packing of `flexlink.model.pack`) and the `NameIndex`. Nothing numeric is read here except to
check it, so the packing is the only part sweeps and sensitivities re-run.
"""
from __future__ import annotations

import math

import numpy as np
from dataclasses import dataclass

from ..elements.family import FAMILIES
from ..errors import ModelError, Problem, unknown_name
from ..spec import ElasticLink, JointDrive, JointLoad, Mechanism, PointLoad, RigidBody, JointType
from ..forces import ForceElement
from .controllers import plan_controllers, plan_limits, plan_tool_frames
from .visual_checks import check_visuals
from .finite_checks import finite_values
from .force_plan import force_element_values, plan_force_elements
from .meshed_plan import (elastic_link_values, is_meshed, link_family, meshed_fixed_dofs,
                          meshed_layout, meshed_node, meshed_sets, no_family as _no_family)
from .model import BodyTop, FamilyTop, JointTop, LinkTop, LoadTop, Topology
from .names import NameIndex, parse_node
from .reduced_links import coordinate_name, is_reduced, reduced_fixed, reduced_place, reduced_top
from .spatial_checks import dimension_problems, is_massless

FORMULATIONS = ("coupled", "simplified", "linear", "rigid")


@dataclass(frozen=True)
class Place:
    """Where an item attaches: kind 'ground' | 'rigid' | 'link'; node: the link node (local
    index) for 'link'; point: the name of a rigid body's point (None: the coordinates given
    with the item, or (0, 0) on a link)."""

    kind: str
    node: int | None = None
    point: str | None = None


@dataclass(frozen=True)
class Plan:
    """Which spec item fills which slot of the Params (static, hashable): rigid body names,
    (link name, family index), joint names with their (parent, child) places, the names of the
    driven joints (order of Topology.prescribed), joint load names, point load names with
    their places."""

    rigid: tuple[str, ...]
    links: tuple[tuple[str, int], ...]
    joints: tuple[tuple[str, Place, Place], ...]
    drives: tuple[str, ...]
    joint_loads: tuple[str, ...]
    point_loads: tuple[tuple[str, Place], ...]
    force_elements: tuple[tuple[str, Place, Place], ...] = ()


def check_values(mech: Mechanism, formulation: str, problems: list[Problem]):
    """Range checks of every item's values (appended to `problems`)."""
    seen = set()
    for n in (it.name for it in mech.items):
        if n in seen:
            problems.append(Problem(n, "the name is used by more than one item",
                                    "give every body, link, joint and load its own name"))
        seen.add(n)
    if "ground" in seen:
        problems.append(Problem("ground", "'ground' is reserved for the fixed frame",
                                "rename the item"))
    if formulation not in FORMULATIONS:
        problems.append(Problem("model", f"formulation must be one of {FORMULATIONS}, got "
                                f"{formulation!r}", "choose one of those"))
    for b in mech.of_type(RigidBody):
        if not math.isfinite(b.mass) or b.mass < 0:
            problems.append(Problem(b.name, f"mass must be ≥ 0, got {b.mass}",
                                    "give the mass in kg"))
        if isinstance(b.inertia, (int, float)) and (not math.isfinite(b.inertia)
                                                     or b.inertia < 0):
            problems.append(Problem(b.name, f"inertia must be ≥ 0, got {b.inertia}",
                                    "give the centroidal moment of inertia in kg m²"))
    for link in mech.of_type(ElasticLink):
        elastic_link_values(link, problems, mech.dim if mech.dim in (2, 3) else 2)
    for it in mech.items:
        for law in (getattr(it, "drive", None), getattr(it, "law", None),
                    getattr(it, "target", None), getattr(it, "history", None)):
            if law is not None and hasattr(law, "problems"):
                problems.extend(law.problems(it.name))
    for jl in mech.of_type(JointLoad):
        for field in ("stiffness", "damping", "kp", "kd"):
            v = getattr(jl, field)
            if not math.isfinite(v) or v < 0:
                problems.append(Problem(jl.name, f"{field} must be ≥ 0, got {v}",
                                        f"give {field} as a non-negative number"))
        if not math.isfinite(jl.torque):
            problems.append(Problem(jl.name, f"torque must be finite, got {jl.torque}",
                                    "give the constant torque in N m (force in N)"))
        if (jl.kp or jl.kd) and jl.target is None:
            problems.append(Problem(jl.name, "kp/kd are given but there is no target drive "
                                    "law to track", "add target = {law = ...}, or set kp and "
                                    "kd to 0"))
    for fe in mech.of_type(ForceElement):
        force_element_values(fe, problems)


def resolve_place(mech, body_name, at, problems, item, side) -> Place | None:
    """The `Place` of `at` on a body (problems appended when it does not exist)."""
    if body_name == "ground":
        if isinstance(at, str):
            problems.append(Problem(item, f"{side} 'ground' takes a point, got {at!r}",
                                    "give the ground point as coordinates in m"))
            return None
        return Place("ground")
    try:
        body = mech.item(body_name)
    except KeyError:
        msg, fix = unknown_name("bodies", body_name, ["ground"] + [
            b.name for b in mech.items if isinstance(b, (RigidBody, ElasticLink))])
        problems.append(Problem(item, f"{side} {body_name!r} {msg}", fix))
        return None
    if is_reduced(body):
        return reduced_place(mech, body, at, problems, item, side)
    if is_meshed(body):
        node = meshed_node(body, at, problems, item, side)
        return None if node is None else Place("link", node)
    if isinstance(body, ElasticLink):
        n_int = link_intervals(body)
        if isinstance(at, str):
            node = parse_node(at, n_int)
            if node is None:
                problems.append(Problem(item, f"{side}_at {at!r} is not a node of link "
                                        f"{body_name!r} ({n_int + 1} nodes)",
                                        "use 'root', 'tip', 'mid' (an odd node count) or "
                                        f"'node K' with 0 ≤ K ≤ {n_int}"))
                return None
            return Place("link", node)
        if not any(at):                  # the default (0, 0[, 0]): the root node
            return Place("link", 0)
        problems.append(Problem(item, f"{side}_at on elastic link {body_name!r} must name a "
                                f"node, got {at!r}", "use 'root', 'tip', 'mid' or 'node K'"))
        return None
    if isinstance(body, RigidBody):
        if isinstance(at, str):
            if at not in body.points:
                problems.append(Problem(item, f"body {body_name!r} has no point {at!r}",
                                        f"define it in {body_name}.points or give (x, y)"))
                return None
            return Place("rigid", point=at)
        return Place("rigid")
    problems.append(Problem(item, f"{side} {body_name!r} is not a body", "name a body or link"))
    return None


def link_intervals(link: ElasticLink) -> int:
    """Nodes of a link's mesh minus one (elements × (nodes per element − 1))."""
    n_el = link.elements if isinstance(link.elements, int) and link.elements >= 1 else 1
    fam = FAMILIES.get(link.beam)
    return n_el * ((fam.nodes_per_element - 1) if fam is not None else 1)


def _drives(mech, joints, problems):
    drives = {}
    names = {j.name for j in joints}
    for jd in mech.of_type(JointDrive):
        if jd.joint not in names:
            problems.append(Problem(jd.name, f"drive on joint {jd.joint!r}, which does not exist",
                                    "name an existing revolute or prismatic joint"))
            continue
        drives.setdefault(jd.joint, []).append(jd.law)
    for j in joints:
        if getattr(j, "drive", None) is not None:
            drives.setdefault(j.name, []).append(j.drive)
    return drives


def _spanning_tree(joints, body_names):
    """(tree joints, cut joints): joints taken in order from ground outwards; a joint whose
    child is already placed, a `cut=True` joint or a type that cannot place its child is cut."""
    placed, tree, pending, progress = {"ground"}, [], list(joints), True
    while pending and progress:
        progress = False
        for j in list(pending):
            if (j.parent in placed and j.child not in placed and not j.cut
                    and type(j).tree_allowed and j.child in body_names):
                tree.append(j)
                placed.add(j.child)
                pending.remove(j)
                progress = True
    return tree, pending, placed


def _check_structure(mech, joints, tree, cut, placed, bodies, drives, problems):
    for name in bodies:
        if name not in placed:
            problems.append(Problem(name, "the body is attached to nothing (no chain of joints "
                                    "reaches it from ground)", "add a joint that connects it"))
    for j in joints:
        for side, nm in (("parent", j.parent), ("child", j.child)):
            if nm != "ground" and nm not in bodies:
                msg, fix = unknown_name("bodies", nm, ["ground"] + list(bodies))
                problems.append(Problem(j.name, f"{side} {nm!r} {msg}", fix))
        if j.child == "ground":
            problems.append(Problem(j.name, "child may not be ground", "swap parent and child"))
        if j.name in drives:
            if type(j).n_coords != 1:
                problems.append(Problem(j.name, f"a {j.type} joint has no single "
                                        "coordinate to drive", "drive a revolute or prismatic "
                                        "joint"))
            elif j in cut:
                problems.append(Problem(j.name, "a loop-closing (cut) joint cannot be driven",
                                        "drive a joint of the tree, or reorder the joints"))
            if len(drives[j.name]) > 1:
                problems.append(Problem(j.name, "the joint has more than one drive",
                                        "keep one drive per joint"))
    names = {j.name for j in joints}
    for jl in mech.of_type(JointLoad):
        if jl.joint not in names:
            problems.append(Problem(jl.name, f"load on joint {jl.joint!r}, which does not exist",
                                    "name an existing joint"))
        elif jl.joint in drives:
            problems.append(Problem(jl.name, f"joint {jl.joint!r} is driven; a load on it has no "
                                    "effect", "remove the drive or the load"))


def _mesh(mech, links, body_index, formulation):
    """Link tops, family tops and the elastic coordinate names, numbered from `n0`."""
    red = {lk.name: reduced_top(mech, lk, mech.dim) for lk in links if is_reduced(lk)}
    names = {lk.name: red[lk.name].family if lk.name in red else link_family(lk, mech.dim)
             for lk in links}
    fam_names = list(dict.fromkeys(names.values()))
    link_tops, per_fam = [], {f: {"nodes": 0, "elems": [], "body": [], "links": []}
                              for f in fam_names}
    for lk in links:
        fam = FAMILIES[names[lk.name]]
        if lk.name in red:
            n_nodes, n_el = red[lk.name].n_nodes, 1
            conn = np.arange(n_nodes)[None]
        elif is_meshed(lk):
            n_nodes, conn, _ = meshed_layout(lk)
            n_el = len(conn)
        else:
            n_el = lk.elements if isinstance(lk.elements, int) and lk.elements >= 1 else 1
            _, conn = fam.mesh(n_el)
            n_nodes = int(conn.max()) + 1
        pf = per_fam[names[lk.name]]
        link_tops.append(LinkTop(lk.name, body_index[lk.name], fam_names.index(names[lk.name]),
                                 pf["nodes"], n_nodes, len(pf["elems"]), n_el, lk.reference,
                                 is_meshed(lk), *((red[lk.name].nodes, red[lk.name].full_nodes)
                                                  if lk.name in red else ())))
        pf["elems"].extend(tuple(int(x) + pf["nodes"] for x in row) for row in conn)
        pf["body"].extend([body_index[lk.name]] * n_el)
        pf["links"].append((lk, link_tops[-1]))
        pf["nodes"] += n_nodes
    return fam_names, link_tops, per_fam


def _number_elastic(fam_names, per_fam, formulation, coord_names, n_full_hint=None):
    """node_dofs per family (q index, or -1 where a reference condition fixes the slot);
    appends the coordinate names."""
    out = {}
    for f in fam_names:
        fam = FAMILIES[f]
        dofs = []
        for lk, lt in per_fam[f]["links"]:
            fixed = (set(range(fam.dofs_per_node * lt.n_nodes)) if formulation == "rigid"
                     else reduced_fixed(lt, fam.dofs_per_node, fam.m) if lt.nodes
                     else meshed_fixed_dofs(lk, fam.dofs_per_node) if is_meshed(lk)
                     else fam.fixed_dofs(lt.n_nodes, lk.reference))
            for k in range(lt.n_nodes):
                for c, comp in enumerate(fam.dof_names):
                    if fam.dofs_per_node * k + c in fixed:
                        dofs.append(-1)
                    else:
                        dofs.append(len(coord_names))
                        coord_names.append(coordinate_name(lk, lt, k, c, comp,
                                                           fam.dofs_per_node))
        out[f] = dofs
    return out


def build_topology(mech: Mechanism, formulation: str = "coupled", *, validate: bool = True):
    """Validate `mech` and build its (Topology, Plan, NameIndex) (module doc). Raises one
    `ModelError` listing every problem. validate=False skips the range checks of values (the
    structure is always checked)."""
    problems: list[Problem] = []
    if validate:
        check_values(mech, formulation, problems)
        finite_values(mech, problems)
    dim = dimension_problems(mech, problems)
    n_value_problems = len(problems)
    rigid = mech.of_type(RigidBody)
    links = mech.of_type(ElasticLink)
    joints = [it for it in mech.items if isinstance(it, JointType)]
    body_items = {b.name: b for b in rigid + links}
    drives = _drives(mech, joints, problems)
    tree, cut, placed = _spanning_tree(joints, body_items)
    _check_structure(mech, joints, tree, cut, placed, body_items, drives, problems)
    if (any([_no_family(lk, dim, problems) for lk in links]) or len(problems) > n_value_problems
            or any(is_reduced(body_items.get(p.item)) for p in problems)):
        raise ModelError(problems)   # the structure (or a link to reduce) is broken

    order = [j.child for j in tree]
    body_index = {n: i for i, n in enumerate(order)}
    rigid_index = {b.name: i for i, b in enumerate(rigid)}
    link_index = {lk.name: i for i, lk in enumerate(links)}
    tree_joint_of = {j.child: i for i, j in enumerate(tree)}
    all_joints = tree + cut
    fam_names, link_tops, per_fam = _mesh(mech, links, body_index, formulation)

    coord_names, joint_coord = [], {}
    for j in tree:
        kinds = type(j).coordinates
        joint_coord[j.name] = tuple(range(len(coord_names), len(coord_names) + len(kinds)))
        coord_names.extend([j.name] if len(kinds) == 1 else
                           [f"{j.name}.{kind}" for kind, _ in kinds])
    dofs = _number_elastic(fam_names, per_fam, formulation, coord_names)
    n_full = len(coord_names)
    fam_tops = tuple(FamilyTop(f, per_fam[f]["nodes"],
                               tuple(n_full if d < 0 else d for d in dofs[f]),
                               tuple(per_fam[f]["elems"]), tuple(per_fam[f]["body"]))
                     for f in fam_names)

    def node_ref(body_name, place):
        if place.kind != "link":
            return None
        return link_tops[link_index[body_name]].node(place.node)

    jtops, jplaces = [], []
    for j in all_joints:
        pl = resolve_place(mech, j.parent, j.parent_at, problems, j.name, "parent")
        cl = resolve_place(mech, j.child, j.child_at, problems, j.name, "child")
        if pl is None or cl is None:
            continue
        is_cut = j not in tree
        for side, place in (("parent", pl), ("child", cl)):
            off = getattr(j, f"{side}_offset", None)
            if off is not None and any(off) and place.kind != "link":
                problems.append(Problem(j.name, f"{side}_offset is for a joint on an elastic "
                                        f"link's node; {getattr(j, side)!r} is not a link",
                                        f"give the point in {side}_at instead"))
        if not is_cut and cl.kind == "link" and cl.node != 0:
            problems.append(Problem(j.name, f"a tree joint must hold link {j.child!r} at its "
                                    f"root, got child_at={j.child_at!r}",
                                    "attach the link by its root, or mark this joint cut=True"))
        if (not is_cut and cl.kind == "link" and formulation != "rigid"
                and links[link_index[j.child]].reference == "chord"
                and not any(kind == "angle" for kind, _ in type(j).coordinates)):
            problems.append(Problem(j.child, "the chord reference frame needs a revolute joint at "
                                    "the root", "use reference='tangent' for a clamped link"))
        jtops.append(JointTop(j.name, j.type,
                              -1 if j.parent == "ground" else body_index[j.parent],
                              node_ref(j.parent, pl), body_index[j.child],
                              node_ref(j.child, cl), joint_coord.get(j.name, ()), is_cut,
                              type(j).n_rows))
        jplaces.append((j.name, pl, cl))
    if validate:   # massless bodies on free joints make the mass matrix singular
        for b in rigid:
            j = tree[tree_joint_of[b.name]]
            if (is_massless(b) and joint_coord.get(j.name)
                    and j.name not in drives and not any(x.parent == b.name for x in tree)):
                problems.append(Problem(b.name, f"a massless body on the free joint {j.name!r} "
                                        "makes the mass matrix singular",
                                        "give the body mass, or drive the joint"))

    jl_items = mech.of_type(JointLoad)
    for jl in jl_items:
        if len(joint_coord.get(jl.joint, ())) != 1:
            problems.append(Problem(jl.name, f"joint {jl.joint!r} has no single free coordinate "
                                    "(clamp, slider, pin-slot or loop-closing joint)",
                                    "load a tree revolute or prismatic joint"))
    pl_items = mech.of_type(PointLoad)
    pl_body, pl_node, pl_plan = [], [], []
    for pl in pl_items:
        place = resolve_place(mech, pl.body, pl.at, problems, pl.name, "body")
        if place is None:
            continue
        pl_body.append(-1 if pl.body == "ground" else body_index[pl.body])
        pl_node.append(node_ref(pl.body, place))
        pl_plan.append((pl.name, place))
    forces, fe_plan = plan_force_elements(mech, body_index, node_ref, problems)
    controllers = plan_controllers(mech, joint_coord, drives, cut, problems)
    tool_frames = plan_tool_frames(mech, body_index, dim, problems)
    check_visuals(mech, dim, problems)
    if problems:
        raise ModelError(problems)

    driven = [n for n in joint_coord if n in drives]
    prescribed = tuple(joint_coord[n][0] for n in driven)
    free = tuple(i for i in range(n_full) if i not in prescribed)
    bodies = tuple(BodyTop(n, "link" if n in link_index else "rigid",
                           link_index[n] if n in link_index else rigid_index[n],
                           tree_joint_of[n]) for n in order)
    loads = LoadTop(tuple(joint_coord[jl.joint][0] for jl in jl_items),
                    tuple(jl.fn for jl in jl_items),
                    tuple(jl.target is not None for jl in jl_items),
                    tuple(pl_body), tuple(pl_node), tuple(pl.fn for pl in pl_items),
                    tuple(pl.frame == "body" for pl in pl_items),
                    tuple(jl.name for jl in jl_items),
                    tuple(pl.moment is not None for pl in pl_items),
                    tuple(pl.history for pl in pl_items))
    top = Topology(mech.name, formulation, dim, n_full, free, prescribed, tuple(coord_names),
                   bodies, tuple(link_tops), fam_tops, tuple(jtops), tuple(range(len(tree))),
                   tuple(range(len(tree), len(all_joints))),
                   sum(jt.rows for jt in jtops if jt.cut)
                   + sum(type(j).n_coord_rows for j in tree), loads, forces,
                   controllers=controllers, tool_frames=tool_frames,
                   joint_limits=plan_limits(tree, joint_coord))
    plan = Plan(tuple(b.name for b in rigid),
                tuple((lt.name, lt.family) for lt in link_tops), tuple(jplaces), tuple(driven),
                tuple(jl.name for jl in jl_items), tuple(pl_plan), tuple(fe_plan))
    points = tuple(((b.name, pn), tuple(xy)) for b in rigid for pn, xy in b.points.items())
    names = NameIndex(tuple(body_index.items()), tuple(link_index.items()),
                      tuple(rigid_index.items()), tuple((jt.name, i) for i, jt in enumerate(jtops)),
                      points, meshed_sets(links))
    return top, plan, names
