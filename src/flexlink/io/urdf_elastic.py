"""Flexible robots from URDF: turn URDF links into elastic links between their joint frames
(the model file's ``[urdf_elastic_links]`` table, `elastic_urdf_links`).

A URDF link L (a `RigidBody` of `flexlink.io.urdf.load_urdf`) held by the joint J_p and
carrying the one moving joint J_c becomes an `ElasticLink` named L:

* **axis and length.** The beam runs from the origin of J_p's frame (the URDF link frame)
  along the unit direction d: `along` (given in the URDF link frame), by default the line to
  the origin p of J_c. Its length is L = p · d; what p has beside the beam,
  p − L d, is carried as a rigid lever from the tip node (`parent_offset` of J_c): the UR5's
  elbow sits 0.12 m beside its upper arm's axis. The link frame is the URDF link frame
  turned by Q (Q e_x = d; the section's z axis is the URDF frame's x, or y when d is along x),
  so J_p's child frame and J_c's parent frame are re-expressed in it (`child_rpy`,
  `parent_rpy`).
* **section and material.** Every other key of the table is an `ElasticLink` key (E, nu or
  G, density, diameter and wall, ..., elements, beam).
* **the URDF link's own inertia.** `inertia = "replace"` (default): the beam's mass replaces
  it; `"ends"`: the URDF mass is kept as two point masses of half of it welded at the root and
  tip nodes (`<L>_root_mass`, `<L>_tip_mass`), for a beam that carries a rigid link's mass
  (then give the beam a small density). The URDF link's visuals are dropped (the beam is drawn
  along its nodes).

Problems (each names the table entry): a link that is not in the URDF, one without exactly one
child joint, `along` not a 3-vector or perpendicular to the joint offset, a bad key.
"""
from __future__ import annotations

import numpy as np
from pydantic import ValidationError

from ..errors import Problem
from ..spec import ElasticLink, RigidBody, ToolFrame, Visual, WeldJoint

INERTIA = ("replace", "ends")


def _rpy(r) -> tuple[float, float, float]:
    from .urdf import _matrix_rpy
    return _matrix_rpy(r)


def _frame_rotation(d) -> np.ndarray:
    """Q (3, 3) with Q e_x = d: the link frame in the URDF link frame."""
    ref = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e3 = ref - (ref @ d) * d
    e3 /= np.linalg.norm(e3)
    return np.stack([d, np.cross(e3, d), e3], axis=1)


def _rpy_matrix(rpy) -> np.ndarray:
    from ..frames import rpy as rpy_matrix
    return np.asarray(rpy_matrix(*rpy))


def elastic_urdf_links(items: list, table: dict, probs: list) -> list:
    """The URDF's items with the links of `table` ({link: {keys}}) made elastic (module doc);
    problems appended to `probs`, named ``urdf_elastic_links.<link>``."""
    items = list(items)
    for name, keys in (table or {}).items():
        where = f"urdf_elastic_links.{name}"
        body = next((it for it in items if isinstance(it, RigidBody) and it.name == name), None)
        if body is None or not isinstance(keys, dict):
            known = ", ".join(it.name for it in items if isinstance(it, RigidBody))
            probs.append(Problem(where, f"{name!r} is not a link of the URDF" if body is None
                                 else "must be a table of keys", f"name one of: {known}"
                                 if body is None else f"write {where} = {{E = ..., ...}}"))
            continue
        keys = dict(keys)
        inertia = keys.pop("inertia", "replace")
        along = keys.pop("along", None)
        holder = next((it for it in items if getattr(it, "child", None) == name), None)
        children = [it for it in items if getattr(it, "parent", None) == name
                    and hasattr(it, "child")]
        if inertia not in INERTIA:
            probs.append(Problem(where, f"inertia must be one of {INERTIA}, got {inertia!r}",
                                 "'replace' (the beam's mass) or 'ends' (the URDF mass at the "
                                 "two ends)"))
            continue
        if holder is None or len(children) != 1:
            probs.append(Problem(where, f"link {name!r} has {len(children)} child joints (an "
                                 "elastic link runs between its holding joint and one child)",
                                 "make elastic a link of the chain with one child joint"))
            continue
        tools = [it.name for it in items if isinstance(it, ToolFrame) and it.body == name]
        if tools:
            probs.append(Problem(where, f"link {name!r} carries the tool frames {tools} (a "
                                 "frame on a merged fixed link)", "make elastic a link "
                                 "without tool frames"))
            continue
        child = children[0]
        p = np.asarray(child.parent_at if not isinstance(child.parent_at, str) else
                       body.points[child.parent_at], dtype=float)
        d = p / np.linalg.norm(p) if along is None else np.asarray(along, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0:
            probs.append(Problem(where, f"along must be a 3-vector ≠ 0, got {along!r}",
                                 "give the beam's direction in the URDF link frame"))
            continue
        d = d / np.linalg.norm(d)
        length = float(p @ d)
        if length <= 0:
            probs.append(Problem(where, f"the child joint {child.name!r} lies {length:.4g} m "
                                 "along `along` (not ahead of the root)",
                                 "give along pointing from the link's joint to its child"))
            continue
        Q = _frame_rotation(d)
        try:
            link = ElasticLink(name=name, length=length, **keys)
        except ValidationError as exc:
            for err in exc.errors():
                probs.append(Problem(where, f"{'.'.join(map(str, err['loc']))}: {err['msg']}",
                                     "give the keys of an elastic link (docs/model-file.md)"))
            continue
        hold_rot = Q.T @ _rpy_matrix(holder.child_rpy)
        new_holder = holder.model_copy(update={"child_rpy": _rpy(hold_rot),
                                               "child_at": (0.0, 0.0, 0.0)})
        new_child = child.model_copy(update={
            "parent_at": "tip", "parent_offset": tuple(float(x) for x in Q.T @ (p - length * d)),
            "parent_rpy": _rpy(Q.T @ _rpy_matrix(child.parent_rpy))})
        out = []
        for it in items:
            if it is body:
                out.append(link)
            elif it is holder:
                out.append(new_holder)
            elif it is child:
                out.append(new_child)
            elif isinstance(it, Visual) and getattr(it, "body", None) == name:
                continue
            else:
                out.append(it)
        if inertia == "ends":
            for end in ("root", "tip"):
                out.append(RigidBody(name=f"{name}_{end}_mass", mass=body.mass / 2,
                                     inertia=np.zeros((3, 3)).tolist(), com=(0.0, 0.0, 0.0)))
                out.append(WeldJoint(name=f"{name}_{end}_mount", parent=name, parent_at=end,
                                     child=f"{name}_{end}_mass"))
        items = out
    return items
