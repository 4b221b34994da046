"""compile(mechanism) → Model: validation (every problem at once), numbering, parameter arrays."""
from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from ..elements.beam2d import BeamElements2D
from ..elements.rigid import RigidBodies
from ..errors import ModelError, Problem
from ..spec import (ClampJoint, ElasticLink, JointDrive, JointLoad, Mechanism, PointLoad,
                    PrismaticJoint, RevoluteJoint, RigidBody, SliderJoint)
from .model import BodyTop, JointTop, LinkTop, LoadTop, Model, Params, Topology
from .names import NameIndex, parse_node

FORMULATIONS = ("coupled", "simplified", "linear", "rigid")
_CONSTRAINT_ROWS = {"revolute": 2, "prismatic": 2, "clamp": 3, "slider": 1}
_JOINT_TYPE = {RevoluteJoint: "revolute", PrismaticJoint: "prismatic", ClampJoint: "clamp",
               SliderJoint: "slider"}


def _positive(problems, item, field, value, unit):
    if value is None:
        problems.append(Problem(item, f"{field} is missing", f"give {field} [{unit}] > 0"))
    elif not (isinstance(value, (int, float)) and math.isfinite(value)) or value <= 0:
        problems.append(Problem(item, f"{field} must be a finite number > 0, got {value!r}",
                                f"set {field} to a positive value in {unit}"))


def _check_items(mech: Mechanism, formulation: str, problems: list[Problem]):
    names = [it.name for it in mech.items]
    seen = set()
    for n in names:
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
            problems.append(Problem(b.name, f"mass must be ≥ 0, got {b.mass}", "give the mass in kg"))
        if not math.isfinite(b.inertia) or b.inertia < 0:
            problems.append(Problem(b.name, f"inertia must be ≥ 0, got {b.inertia}",
                                    "give the centroidal moment of inertia in kg m²"))
    for link in mech.of_type(ElasticLink):
        _positive(problems, link.name, "length", link.length, "m")
        if not isinstance(link.elements, int) or link.elements < 1:
            problems.append(Problem(link.name, f"elements must be an integer ≥ 1, got "
                                    f"{link.elements!r}", "mesh the link with 1 or more elements"))
        sec = link.section()
        if link.diameter is not None:
            _positive(problems, link.name, "diameter", link.diameter, "m")
            for k in ("A", "I"):
                if getattr(link, k) is not None:
                    problems.append(Problem(link.name, f"both diameter and {k} are given",
                                            f"give either the diameter or {k}"))
        for key, unit, how in (("EA", "N", "EA, or E and A"), ("EI", "N m²", "EI, or E and I"),
                               ("rhoA", "kg/m", "mass_per_length, or density and A")):
            if sec[key] is None:
                problems.append(Problem(link.name, f"{key} cannot be determined",
                                        f"give {how}"))
            else:
                _positive(problems, link.name, key, sec[key], unit)
        for field in ("rayleigh_alpha", "rayleigh_beta"):
            v = getattr(link, field)
            if not math.isfinite(v) or v < 0:
                problems.append(Problem(link.name, f"{field} must be ≥ 0, got {v}",
                                        "use a non-negative damping coefficient"))


def _place(mech, body_name, at, problems, item, side):
    """Resolve `at` on a body → ('ground'|'rigid'|'link', node or None, (x, y))."""
    if body_name == "ground":
        if isinstance(at, str):
            problems.append(Problem(item, f"{side} 'ground' takes a point (x, y), got {at!r}",
                                    "give the ground point as two numbers in m"))
            return None
        return ("ground", None, tuple(at))
    try:
        body = mech.item(body_name)
    except KeyError:
        known = ", ".join(["ground"] + [b.name for b in mech.items
                                        if isinstance(b, (RigidBody, ElasticLink))])
        problems.append(Problem(item, f"{side} {body_name!r} does not exist",
                                f"name one of: {known}"))
        return None
    if isinstance(body, ElasticLink):
        if isinstance(at, str):
            n_el = body.elements if isinstance(body.elements, int) and body.elements >= 1 else 1
            node = parse_node(at, n_el)
            if node is None:
                problems.append(Problem(item, f"{side}_at {at!r} is not a node of link "
                                        f"{body_name!r} ({n_el} elements)",
                                        "use 'root', 'tip', 'mid' (even element count) or "
                                        f"'node K' with 0 ≤ K ≤ {n_el}"))
                return None
            return ("link", node, (0.0, 0.0))
        if tuple(at) == (0.0, 0.0):
            return ("link", 0, (0.0, 0.0))
        problems.append(Problem(item, f"{side}_at on elastic link {body_name!r} must name a "
                                f"node, got {at!r}", "use 'root', 'tip', 'mid' or 'node K'"))
        return None
    if isinstance(body, RigidBody):
        if isinstance(at, str):
            if at not in body.points:
                problems.append(Problem(item, f"body {body_name!r} has no point {at!r}",
                                        f"define it in {body_name}.points or give (x, y)"))
                return None
            return ("rigid", None, tuple(body.points[at]))
        return ("rigid", None, tuple(at))
    problems.append(Problem(item, f"{side} {body_name!r} is not a body", "name a body or link"))
    return None


def compile_mechanism(mech: Mechanism, formulation: str = "coupled", *,
                      validate: bool = True) -> Model:
    """Validate `mech` and build its `Model` (see `Mechanism.compile`).

    validate=False skips the checks on values (not on structure): used to rebuild the
    parameters of an already validated mechanism from traced values (`flexlink.parameters`),
    so every number in the spec may be a jax tracer and the Params are differentiable in it.
    """
    problems: list[Problem] = []
    if validate:
        _check_items(mech, formulation, problems)
    n_value_problems = len(problems)
    rigid = mech.of_type(RigidBody)
    links = mech.of_type(ElasticLink)
    joints = [it for it in mech.items if type(it) in _JOINT_TYPE]
    body_items = {b.name: b for b in rigid + links}

    drives = {}
    for jd in mech.of_type(JointDrive):
        if jd.joint not in {j.name for j in joints}:
            problems.append(Problem(jd.name, f"drive on joint {jd.joint!r}, which does not exist",
                                    "name an existing revolute or prismatic joint"))
            continue
        drives.setdefault(jd.joint, []).append(jd.law)
    for j in joints:
        if getattr(j, "drive", None) is not None:
            drives.setdefault(j.name, []).append(j.drive)

    # --- spanning tree from ground (joint order decides; SliderJoint is always cut) --------------
    placed = {"ground"}
    tree, cut = [], []
    pending = list(joints)
    progress = True
    while pending and progress:
        progress = False
        for j in list(pending):
            if j.parent in placed and j.child not in placed and not j.cut \
                    and not isinstance(j, SliderJoint) and j.child in body_items:
                tree.append(j)
                placed.add(j.child)
                pending.remove(j)
                progress = True
    cut = pending
    for name, b in body_items.items():
        if name not in placed:
            problems.append(Problem(name, "the body is attached to nothing (no chain of joints "
                                    "reaches it from ground)", "add a joint that connects it"))
    for j in joints:
        for side, nm in (("parent", j.parent), ("child", j.child)):
            if nm != "ground" and nm not in body_items:
                known = ", ".join(["ground"] + list(body_items))
                problems.append(Problem(j.name, f"{side} {nm!r} does not exist",
                                        f"name one of: {known}"))
        if j.child == "ground":
            problems.append(Problem(j.name, "child may not be ground",
                                    "swap parent and child"))
        if j.name in drives:
            if isinstance(j, (ClampJoint, SliderJoint)):
                problems.append(Problem(j.name, "a clamp or slider joint has no coordinate to drive",
                                        "drive a revolute or prismatic joint"))
            elif j in cut:
                problems.append(Problem(j.name, "a loop-closing (cut) joint cannot be driven",
                                        "drive a joint of the tree, or reorder the joints"))
            if len(drives[j.name]) > 1:
                problems.append(Problem(j.name, "the joint has more than one drive",
                                        "keep one drive per joint"))
    joint_names = {j.name for j in joints}
    for jl in mech.of_type(JointLoad):
        if jl.joint not in joint_names:
            problems.append(Problem(jl.name, f"load on joint {jl.joint!r}, which does not exist",
                                    "name an existing joint"))
        elif jl.joint in drives:
            problems.append(Problem(jl.name, f"joint {jl.joint!r} is driven; a load on it has no "
                                    "effect", "remove the drive or the load"))
    if len(problems) > n_value_problems:
        raise ModelError(problems)   # the structure is broken: numbering cannot go on

    # --- bodies in tree order, links, nodes and elements ----------------------------------------
    order = [j.child for j in tree]
    body_index = {n: i for i, n in enumerate(order)}
    rigid_index = {b.name: i for i, b in enumerate(rigid)}
    link_index = {lk.name: i for i, lk in enumerate(links)}
    tree_joint_of = {j.child: i for i, j in enumerate(tree)}
    all_joints = tree + cut

    link_tops, node_pos, elem_rows, elem_nodes, elem_body, sect_c = [], [], [], [], [], []
    sect_a, sect_i = [], []
    node0 = 0
    for lk in links:
        n_el = lk.elements if isinstance(lk.elements, int) and lk.elements >= 1 else 1
        sec = lk.section()
        area = lk.area() if lk.area() is not None else (
            lk.EA / lk.E if lk.EA is not None and lk.E is not None else None)
        inertia = lk.second_moment() if lk.second_moment() is not None else (
            lk.EI / lk.E if lk.EI is not None and lk.E is not None else None)
        xs = [lk.length * (k / n_el) for k in range(n_el + 1)]   # traceable in the length
        node_pos.extend([(x, 0.0) for x in xs])
        e0 = len(elem_rows)
        for e in range(n_el):
            elem_rows.append((xs[e], 0.0, xs[e + 1] - xs[e], 0.0, sec["EA"], sec["EI"], sec["rhoA"],
                              lk.rayleigh_alpha, lk.rayleigh_beta))
            elem_nodes.append((node0 + e, node0 + e + 1))
            elem_body.append(body_index[lk.name])
            sect_c.append(lk.fibre() if lk.fibre() is not None else np.nan)
            sect_a.append(area if area is not None else np.nan)
            sect_i.append(inertia if inertia is not None else np.nan)
        link_tops.append(LinkTop(lk.name, body_index[lk.name], node0, n_el + 1, e0, n_el,
                                 lk.reference))
        node0 += n_el + 1
    n_nodes = node0

    # --- coordinates: joint coordinates (tree order), then elastic coordinates ------------------
    coord_names, q0, qd0 = [], [], []
    joint_coord = {}
    for j in tree:
        if isinstance(j, (RevoluteJoint, PrismaticJoint)):
            joint_coord[j.name] = len(coord_names)
            coord_names.append(j.name)
            q0.append(j.angle if isinstance(j, RevoluteJoint) else j.position)
            qd0.append(j.speed)
    node_dofs = []
    for lk, lt in zip(links, link_tops):
        fixed = set()
        if formulation == "rigid":
            fixed = set(range(3 * lt.n_nodes))
        elif lk.reference == "tangent":
            fixed = {0, 1, 2}
        else:
            fixed = {0, 1, 3 * (lt.n_nodes - 1) + 1}
        for k in range(lt.n_nodes):
            for c, comp in enumerate(("ux", "uy", "theta")):
                if 3 * k + c in fixed:
                    node_dofs.append(-1)
                else:
                    node_dofs.append(len(coord_names))
                    coord_names.append(f"{lk.name}.node{k}.{comp}")
                    q0.append(0.0)
                    qd0.append(0.0)
    n_full = len(coord_names)
    node_dofs = tuple(n_full if d < 0 else d for d in node_dofs)

    # --- joints -------------------------------------------------------------------------------
    jtops, pframe, cframe, axis, jangle = [], [], [], [], []
    for j in all_joints:
        pl = _place(mech, j.parent, j.parent_at, problems, j.name, "parent")
        cl = _place(mech, j.child, j.child_at, problems, j.name, "child")
        if pl is None or cl is None:
            continue
        is_cut = j not in tree
        pnode = link_tops[link_index[j.parent]].node0 + pl[1] if pl[0] == "link" else -1
        cnode = link_tops[link_index[j.child]].node0 + cl[1] if cl[0] == "link" else -1
        if not is_cut and cl[0] == "link" and cl[1] != 0:
            problems.append(Problem(j.name, f"a tree joint must hold link {j.child!r} at its "
                                    f"root, got child_at={j.child_at!r}",
                                    "attach the link by its root, or mark this joint cut=True"))
        if not is_cut and cl[0] == "link" and links[link_index[j.child]].reference == "chord" \
                and not isinstance(j, RevoluteJoint) and formulation != "rigid":
            problems.append(Problem(j.child, "the chord reference frame needs a revolute joint at "
                                    "the root", "use reference='tangent' for a clamped link"))
        jtops.append(JointTop(j.name, _JOINT_TYPE[type(j)],
                              -1 if j.parent == "ground" else body_index[j.parent], pnode,
                              body_index[j.child], cnode, joint_coord.get(j.name, -1), is_cut))
        pframe.append((pl[2][0], pl[2][1], j.parent_angle))
        cframe.append((cl[2][0], cl[2][1], 0.0))
        axis.append(getattr(j, "axis_angle", 0.0))
        jangle.append(j.angle if isinstance(j, (ClampJoint, PrismaticJoint)) else 0.0)
    # massless bodies on free joints make the mass matrix singular
    for b in rigid if validate else ():
        j = tree[tree_joint_of[b.name]]
        if b.mass == 0 and b.inertia == 0 and j.name in joint_coord and j.name not in drives:
            carried = [x.child for x in tree if x.parent == b.name]
            if not carried:
                problems.append(Problem(b.name, f"a massless body on the free joint {j.name!r} "
                                        "makes the mass matrix singular",
                                        "give the body mass, or drive the joint"))

    # --- loads ---------------------------------------------------------------------------------
    jl_items = mech.of_type(JointLoad)
    for jl in jl_items:
        if jl.joint not in joint_coord:
            problems.append(Problem(jl.name, f"joint {jl.joint!r} has no free coordinate (clamp, "
                                    "slider or loop-closing joint)", "load a tree revolute or "
                                    "prismatic joint"))
    pl_items = mech.of_type(PointLoad)
    pl_body, pl_node, pl_pt = [], [], []
    for pl in pl_items:
        place = _place(mech, pl.body, pl.at, problems, pl.name, "body")
        if place is None:
            continue
        pl_body.append(-1 if pl.body == "ground" else body_index[pl.body])
        pl_node.append(link_tops[link_index[pl.body]].node0 + place[1] if place[0] == "link" else -1)
        pl_pt.append(place[2])
    if problems:
        raise ModelError(problems)

    prescribed = tuple(joint_coord[n] for n in joint_coord if n in drives)
    free = tuple(i for i in range(n_full) if i not in prescribed)
    drive_list = tuple(drives[n][0] for n in joint_coord if n in drives)

    n_c = sum(_CONSTRAINT_ROWS[jt.type] for jt in jtops if jt.cut)
    bodies = tuple(BodyTop(n, "link" if n in link_index else "rigid",
                           link_index[n] if n in link_index else rigid_index[n],
                           tree_joint_of[n]) for n in order)
    loads = LoadTop(tuple(joint_coord[jl.joint] for jl in jl_items),
                    tuple(jl.fn for jl in jl_items),
                    tuple(jl.target is not None for jl in jl_items),
                    tuple(pl_body), tuple(pl_node), tuple(pl.fn for pl in pl_items),
                    tuple(pl.frame == "body" for pl in pl_items))
    top = Topology(mech.name, formulation, n_full, free, prescribed, tuple(coord_names), bodies,
                   tuple(link_tops), tuple(jtops), tuple(range(len(tree))),
                   tuple(range(len(tree), len(all_joints))), n_c, n_nodes, node_dofs,
                   tuple(elem_nodes), tuple(elem_body), loads)
    # jnp.asarray (not np) so that traced spec values flow into the Params
    f = lambda a: jnp.asarray(a, dtype=float)  # noqa: E731
    er = f(elem_rows).reshape(-1, 9)
    elements = BeamElements2D(origin=f(er[:, 0:2]), length=f(er[:, 2]), angle=f(er[:, 3]),
                              EA=f(er[:, 4]), EI=f(er[:, 5]), rhoA=f(er[:, 6]),
                              alpha_m=f(er[:, 7]), beta_k=f(er[:, 8]))
    rb = RigidBodies(mass=f([b.mass for b in rigid]), inertia=f([b.inertia for b in rigid]),
                     com=f([b.com for b in rigid]).reshape(-1, 2))
    params = Params(
        elements=elements, rigid=rb, node_pos=f(node_pos).reshape(-1, 2),
        parent_frame=f(pframe).reshape(-1, 3),
        child_frame=f(cframe).reshape(-1, 3), axis=f(axis), joint_angle=f(jangle),
        drives=drive_list, gravity=f(mech.gravity), q0=f(q0), qd0=f(qd0),
        jl_stiffness=f([jl.stiffness for jl in jl_items]),
        jl_damping=f([jl.damping for jl in jl_items]), jl_rest=f([jl.rest for jl in jl_items]),
        jl_kp=f([jl.kp for jl in jl_items]), jl_kd=f([jl.kd for jl in jl_items]),
        jl_targets=tuple(jl.target for jl in jl_items if jl.target is not None),
        pl_force=f([pl.force for pl in pl_items]).reshape(-1, 2),
        pl_point=f(pl_pt).reshape(-1, 2), section_c=f(sect_c),
        section_A=f(sect_a), section_I=f(sect_i))
    points = tuple(((b.name, pn), tuple(xy)) for b in rigid for pn, xy in b.points.items())
    names = NameIndex(tuple(body_index.items()), tuple(link_index.items()),
                      tuple(rigid_index.items()), tuple((jt.name, i) for i, jt in enumerate(jtops)),
                      points)
    return Model(top=top, p=params, names=names)
