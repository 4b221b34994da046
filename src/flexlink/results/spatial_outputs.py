"""The results-file variables of a spatial (dim = 3) rigid model (`flexlink.results.dataset`).

Dimensions: ``axis`` (x, y, z: components of a vector in the ground frame, the rows of a
rotation matrix), ``body_axis`` (x, y, z: the axes of a body frame, the columns of its rotation
matrix), ``quaternion`` (w, x, y, z), per rigid body ``<body>_point`` (frame origin, centre of
mass, named points) and ``<body>_outline``.

Variables:
- quaternion joints (spherical, free): ``<joint>_quaternion`` (time, quaternion) [1], the
  orientation of the child's joint frame in the parent's (the coordinates qw, qx, qy, qz as
  integrated: |q| = 1 holds as a constraint row), ``<joint>_quaternion_rate`` [1/s] and
  ``_quaternion_acceleration`` [1/s2]; ``<joint>_angular_velocity`` (time, axis) [rad/s] and
  ``<joint>_angular_acceleration`` [rad/s2] of the child relative to the parent, in the child's
  joint frame (ω = 2 vec(q* ⊗ q̇)/|q|², the model-file key ``angular_velocity``'s frame);
- per rigid body: ``<body>_position`` (time, axis) [m] the ground position of its frame origin,
  ``<body>_rotation`` (time, axis, body_axis) [1] its rotation matrix R (column k: the body's
  k axis in ground; a point at r in the body frame is at p + R r), ``<body>_quaternion`` (time,
  quaternion) [1] the same rotation (w ≥ 0 at the first time, then sign-continuous),
  ``<body>_velocity`` [m/s] (origin) and ``<body>_angular_velocity`` [rad/s] (time, axis),
  ground frame; ``<body>_points_x``/``_y``/``_z`` (time, ``<body>_point``) [m] the ground
  positions of the origin, the centre of mass and the named points (a tool-centre point: a
  named point of the last body; its orientation is its body's rotation);
- drawing geometry: ``body`` (tree order, ``body_kind``), ``body_parent``, ``body_position``
  (time, body, axis), ``body_rotation`` (time, body, axis, body_axis), per rigid body
  ``<body>_outline_x``/``_y``/``_z`` (``<body>_outline``) [m] body-frame polyline(s) from the
  joint attachment of its tree joint to its other joint attachments and named points (NaN
  separates strokes); per joint (``joint``, ``joint_type``) ``joint_cut``, ``joint_parent``,
  ``joint_child``, ``joint_x``/``_y``/``_z`` and ``joint_child_x``/``_y``/``_z`` (time, joint)
  [m] the ground places of its parent and child attachments, ``joint_rotation`` (time, joint,
  axis, body_axis) the parent attachment frame (its z axis: the axis of a revolute, prismatic
  or cylindrical joint, its x axis: a universal joint's first axis).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..programs import stored
from ..kane.kinematics import (body_frame_list, body_velocity, child_attachment,
                               nodal_vectors, parent_attachment, stack)
from ..spec import JOINT_TYPES, RigidBody

XYZ = ("x", "y", "z")
QUAT = ("qw", "qx", "qy", "qz")


def spatial_coords() -> dict:
    """The coordinates ``axis``, ``body_axis`` and ``quaternion`` of a spatial results file."""
    return {"axis": ("axis", np.asarray(XYZ), {"long_name": "ground-frame component (x, y, "
                                                "z); row of a rotation matrix"}),
            "body_axis": ("body_axis", np.asarray(XYZ), {"long_name": "axis of the body frame "
                                                          "(column of its rotation matrix)"}),
            "quaternion": ("quaternion", np.asarray(["w", "x", "y", "z"]),
                           {"long_name": "quaternion component (w, x, y, z)"})}


def quaternion_coords(jt) -> list[int]:
    """Indices in q of the quaternion coordinates (w, x, y, z) of tree joint `jt` ([] for a
    joint without one)."""
    kinds = [k for k, _ in JOINT_TYPES[jt.type].coordinates]
    if not all(k in kinds for k in QUAT):
        return []
    return [jt.coords[kinds.index(k)] for k in QUAT]


def _qmul(a, b):
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2],
                    -1)


def relative_angular(q, rate):
    """2 vec(q* ⊗ rate)/|q|² (..., 3): the body-frame angular velocity of q (..., 4) turning
    at q̇ = rate (and the angular acceleration for rate = q̈, as q̇* ⊗ q̇ is real)."""
    conj = q * np.asarray([1.0, -1.0, -1.0, -1.0])
    return 2.0 * _qmul(conj, rate)[..., 1:] / np.sum(q * q, axis=-1, keepdims=True)


def rotation_quaternion(R) -> np.ndarray:
    """Unit quaternions (n, 4) (w, x, y, z) of rotation matrices R (n, 3, 3) (Shepperd's
    method), w ≥ 0 at the first and sign-continuous along the first axis."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    tr = np.trace(R, axis1=1, axis2=2)
    cand = np.stack([
        np.stack([1 + tr, R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0],
                  R[:, 1, 0] - R[:, 0, 1]], -1),
        np.stack([R[:, 2, 1] - R[:, 1, 2], 1 + 2 * R[:, 0, 0] - tr, R[:, 0, 1] + R[:, 1, 0],
                  R[:, 0, 2] + R[:, 2, 0]], -1),
        np.stack([R[:, 0, 2] - R[:, 2, 0], R[:, 0, 1] + R[:, 1, 0], 1 + 2 * R[:, 1, 1] - tr,
                  R[:, 1, 2] + R[:, 2, 1]], -1),
        np.stack([R[:, 1, 0] - R[:, 0, 1], R[:, 0, 2] + R[:, 2, 0], R[:, 1, 2] + R[:, 2, 1],
                  1 + 2 * R[:, 2, 2] - tr], -1)], 1)             # (n, 4 candidates, 4)
    pick = np.argmax(np.stack([tr, R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]], -1), axis=-1)
    q = cand[np.arange(len(R)), pick]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    for i in range(len(q)):
        ref = q[i - 1] if i else np.asarray([1.0, 0.0, 0.0, 0.0])
        if q[i] @ ref < 0:
            q[i] = -q[i]
    return q


@stored("spatial_geometry", states=("q_hist", "qd_hist"))
def spatial_geometry(model, q_hist, qd_hist):
    """Per saved state: body frames (R (n_b, 3, 3), p (n_b, 3)), twists (n_b, 6) (origin
    velocity, angular velocity; ground), and the parent and child attachment frames of every
    joint (R (n_j, 3, 3), p (n_j, 3))."""
    def one(q, qd):
        nodes = nodal_vectors(model, q)
        frames = body_frame_list(model, q, nodes)
        if not frames:                           # nothing to place
            z = jnp.zeros((0, 3))
            return jnp.zeros((0, 3, 3)), z, jnp.zeros((0, 6)), jnp.zeros((0, 3, 3)), z, \
                jnp.zeros((0, 3, 3)), z
        js = range(len(model.top.joints))
        pa = stack([parent_attachment(model, frames, nodes, j) for j in js])
        ca = stack([child_attachment(model, frames, nodes, j) for j in js])
        tw = body_velocity(model, q, qd).tw
        return stack(frames).R, stack(frames).p, tw, pa.R, pa.p, ca.R, ca.p

    return jax.vmap(one)(q_hist, qd_hist)


def joint_variables(top, sol, da) -> tuple[dict, dict]:
    """({name: DataArray}, initial attributes) of the quaternion joints (module doc)."""
    dv, initial = {}, {}
    for jt in top.joints:
        c = quaternion_coords(jt)
        if not c:
            continue
        n = jt.name
        q, qd, qdd = (np.asarray(x)[:, c] for x in (sol.q, sol.qd, sol.qdd))
        who = f"of joint {n}: child joint frame in the parent's"
        dv[f"{n}_quaternion"] = da(q, ("time", "quaternion"), "1", f"orientation quaternion "
                                   f"(w, x, y, z) {who}")
        dv[f"{n}_quaternion_rate"] = da(qd, ("time", "quaternion"), "1/s",
                                        f"rate of the quaternion {who}")
        dv[f"{n}_quaternion_acceleration"] = da(qdd, ("time", "quaternion"), "1/s2",
                                                f"second derivative of the quaternion {who}")
        rel = f"of the child of joint {n} relative to its parent, in the child's joint frame"
        w = relative_angular(q, qd)
        dv[f"{n}_angular_velocity"] = da(w, ("time", "axis"), "rad/s", f"angular velocity {rel}")
        dv[f"{n}_angular_acceleration"] = da(relative_angular(q, qdd), ("time", "axis"),
                                             "rad/s2", f"angular acceleration {rel}")
        if q.shape[0]:
            initial[f"initial_{n}_quaternion"] = q[0]
            initial[f"initial_{n}_angular_velocity"] = w[0]
    return dv, initial


def _outline(places: list) -> np.ndarray:
    """Body-frame polyline (n, 3) of a rigid body: from its first place (its tree joint's
    attachment) to each other place, strokes separated by NaN rows."""
    pts = []
    for p in places:                      # each place once (a joint at a named point, ...)
        p = np.asarray(p, dtype=float)
        if not any(np.linalg.norm(p - o) <= 1e-12 for o in pts):
            pts.append(p)
    if len(pts) <= 1:
        return np.asarray(pts or [np.zeros(3)]).reshape(-1, 3)
    hub, rows = pts[0], []
    for p in pts[1:]:
        rows += [hub, p, np.full(3, np.nan)]
    return np.asarray(rows[:-1] if rows else [hub])


def body_variables(model, mechanism, geo, da) -> tuple[dict, dict]:
    """(coordinates, variables) of every rigid body's frame and points (module doc)."""
    R, p, tw = geo[0], geo[1], geo[2]
    coords, dv = {}, {}
    if mechanism is None:
        return coords, dv
    for b in mechanism.of_type(RigidBody):
        try:
            bi = model.names.body(b.name)
        except KeyError:
            continue
        n = b.name
        dv[f"{n}_position"] = da(p[:, bi], ("time", "axis"), "m", f"ground position of the "
                                 f"frame origin of {n}")
        dv[f"{n}_rotation"] = da(R[:, bi], ("time", "axis", "body_axis"), "1",
                                 f"rotation matrix of the frame of {n} (column k: its k axis in "
                                 "the ground frame)")
        dv[f"{n}_quaternion"] = da(rotation_quaternion(R[:, bi]), ("time", "quaternion"), "1",
                                   f"orientation quaternion (w, x, y, z) of the frame of {n} "
                                   "in the ground frame")
        dv[f"{n}_velocity"] = da(tw[:, bi, :3], ("time", "axis"), "m/s", f"ground velocity of "
                                 f"the frame origin of {n}")
        dv[f"{n}_angular_velocity"] = da(tw[:, bi, 3:], ("time", "axis"), "rad/s",
                                         f"angular velocity of {n} (ground frame)")
        names = ["origin", "com"] + list(b.points)
        com = tuple(b.com) if any(b.com) else (0.0, 0.0, 0.0)   # the default (0, 0)
        loc = np.asarray([(0.0, 0.0, 0.0), com] + [tuple(v) for v in b.points.values()],
                         dtype=float)
        xyz = p[:, bi, None, :] + np.einsum("tij,nj->tni", R[:, bi], loc)
        pd = f"{n}_point"
        coords[pd] = (pd, np.asarray(names, dtype=str), {"long_name": f"point of {n}"})
        for k, ax in enumerate(XYZ):
            dv[f"{n}_points_{ax}"] = da(xyz[..., k], ("time", pd), "m",
                                        f"ground {ax} of {n} points")
    return coords, dv


def drawing_variables(model, geo, da) -> tuple[dict, dict]:
    """(coordinates, variables) of the spatial drawing geometry (module doc)."""
    top = model.top
    R, p, _, pR, pp, _, cp = geo
    coords, dv = {}, {}
    coords["body"] = ("body", np.asarray([b.name for b in top.bodies], dtype=str),
                      {"long_name": "body (tree order)"})
    coords["body_kind"] = ("body", np.asarray([b.kind for b in top.bodies], dtype=str),
                           {"long_name": "kind of body: rigid or (elastic) link"})
    dv["body_parent"] = da(np.asarray([top.joints[b.joint].parent_body for b in top.bodies],
                                      dtype=np.int32), ("body",), "1",
                           "index of the parent body along body (-1: ground)")
    dv["body_position"] = da(p, ("time", "body", "axis"), "m", "ground position of the body "
                             "frame origins")
    dv["body_rotation"] = da(R, ("time", "body", "axis", "body_axis"), "1", "rotation matrices "
                             "of the body frames (column k: the body's k axis in ground)")
    pf, cf = np.asarray(model.p.parent_frame.p), np.asarray(model.p.child_frame.p)
    for bi, b in enumerate(top.bodies):
        if b.kind != "rigid":
            continue
        places = [cf[b.joint]]
        places += [cf[j] for j, jt in enumerate(top.joints)
                   if jt.child_body == bi and j != b.joint]
        places += [pf[j] for j, jt in enumerate(top.joints) if jt.parent_body == bi]
        places += [xyz for (body, _), xyz in model.names.points if body == b.name]
        ol = _outline(places)
        od = f"{b.name}_outline"
        for k, ax in enumerate(XYZ):
            dv[f"{b.name}_outline_{ax}"] = da(ol[:, k], (od,), "m", f"body-frame {ax} of the "
                                              f"lines drawn for {b.name} (NaN: a new stroke)")
    if top.joints:
        js = top.joints
        coords["joint"] = ("joint", np.asarray([jt.name for jt in js], dtype=str),
                           {"long_name": "joint name"})
        coords["joint_type"] = ("joint", np.asarray([jt.type for jt in js], dtype=str),
                                {"long_name": "joint type"})
        ints = {"cut": ([int(jt.cut) for jt in js], "1 for a loop-closing (cut) joint"),
                "parent": ([jt.parent_body for jt in js], "parent body index (-1: ground)"),
                "child": ([jt.child_body for jt in js], "child body index")}
        for k, (v, long) in ints.items():
            dv[f"joint_{k}"] = da(np.asarray(v, dtype=np.int32), ("joint",), "1", long)
        for k, ax in enumerate(XYZ):
            dv[f"joint_{ax}"] = da(pp[..., k], ("time", "joint"), "m", f"ground {ax} of "
                                   "joints (parent attachment)")
        for k, ax in enumerate(XYZ):
            dv[f"joint_child_{ax}"] = da(cp[..., k], ("time", "joint"), "m", f"ground {ax} of "
                                         "the joints' child attachments")
        dv["joint_rotation"] = da(pR, ("time", "joint", "axis", "body_axis"), "1",
                                  "rotation of the parent attachment frames (z: the axis of a "
                                  "revolute, prismatic or cylindrical joint; x: a universal "
                                  "joint's first axis)")
    return coords, dv
