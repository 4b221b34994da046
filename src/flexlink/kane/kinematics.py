"""Kinematics of the chain: body frames T_0i, node frames, attachment frames, twists.

The frame of body i is the product of joint transforms along the tree (the paper's T_0i):

    T_0i = T_0,parent · T_node · T_attach(parent) · Q_j(φ_j) · T_attach(child)⁻¹

where T_node is the frame of the deformed node when the parent attachment sits on an elastic
link node (its element family's `node_frame`, DESIGN §3) and Q_j the joint type's transform.
Velocities and accelerations of the frames, and their partial velocities, are obtained by
forward-mode autodiff of `body_frames` (what eqs 13–15 expand by hand), as twists.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..frames import Frame, apply, compose, identity, inverse, planar, vee
from ..model.model import Model, NodeRef
from ..spec import JOINT_TYPES


class Motion(NamedTuple):
    """Frames of all bodies (stacked, n_b) with their twists tw = (v, ω) and twist rates
    twr = (a, α) in the ground frame, each (n_b, n_tw)."""

    frame: Frame
    tw: jax.Array
    twr: jax.Array


def nodal_vectors(model: Model, q_full) -> tuple:
    """Link-frame nodal coordinates of every element family: a tuple of (n_nodes_f, dofs_f)
    arrays (zeros where a reference condition fixes them)."""
    qz = jnp.concatenate([q_full, jnp.zeros(1, dtype=q_full.dtype)])
    return tuple(qz[ft.node_dof_array()].reshape(ft.n_nodes, -1) for ft in model.top.families)


def node_frame(model: Model, nodes, ref: NodeRef) -> Frame:
    """Link-frame pose of a deformed node (its family's `node_frame`)."""
    ft = model.top.families[ref.family]
    return ft.kernel.node_frame(model.p.node_pos[ref.family][ref.node], nodes[ref.family][ref.node])


def _joint_frame(model: Model, j: int, which: str) -> Frame:
    fr = model.p.parent_frame if which == "parent" else model.p.child_frame
    return jax.tree_util.tree_map(lambda a: a[j], fr)


def _body(frames: list, b: int, dim: int) -> Frame:
    return identity(dim) if b < 0 else frames[b]


def parent_attachment(model: Model, frames, nodes, j: int) -> Frame:
    """Ground frame of the parent-side attachment of joint j."""
    jt = model.top.joints[j]
    base = _body(frames, jt.parent_body, model.top.dim)
    if jt.parent_node is not None:
        base = compose(base, node_frame(model, nodes, jt.parent_node))
    return compose(base, _joint_frame(model, j, "parent"))


def child_attachment(model: Model, frames, nodes, j: int) -> Frame:
    """Ground frame of the child-side attachment of joint j."""
    jt = model.top.joints[j]
    base = frames[jt.child_body]
    if jt.child_node is not None:
        base = compose(base, node_frame(model, nodes, jt.child_node))
    return compose(base, _joint_frame(model, j, "child"))


def body_frame_list(model: Model, q_full, nodes=None) -> list[Frame]:
    """Ground frames of all bodies in tree order, as a list."""
    nodes = nodal_vectors(model, q_full) if nodes is None else nodes
    frames: list = [None] * len(model.top.bodies)
    probe = model.top.probe
    for k, j in enumerate(model.top.tree_joints):
        jt = model.top.joints[j]
        attach = parent_attachment(model, frames, nodes, j)
        q_j = JOINT_TYPES[jt.type].transform(model.p.joint_param[j],
                                             q_full[np.asarray(jt.coords, dtype=np.int32)])
        if probe is not None:      # reaction probe: a rigid displacement of the child side
            e = q_full[probe + 3 * k:probe + 3 * k + 3]
            q_j = compose(q_j, planar(e[0], e[1], e[2]))
        frames[jt.child_body] = compose(compose(attach, q_j),
                                        inverse(_joint_frame(model, j, "child")))
    return frames


def elastic_coordinates(model: Model) -> np.ndarray:
    """Indices in q_full of the elastic (nodal) coordinates, sorted (the joint coordinates are
    the others)."""
    top = model.top
    idx = [d for ft in top.families for d in ft.node_dofs if 0 <= d < top.n_full]
    return np.unique(np.asarray(idx, dtype=np.int32))


def magnified(model: Model, q_full, scale):
    """q_full with its elastic coordinates multiplied by `scale` and the joint coordinates
    kept: the configuration a drawing with the deformation magnified shows. Its
    `body_frame_list` places every child on the magnified deformed parent node, so a chain
    stays connected (a loop-closing joint opens by (scale − 1) times the elastic motion
    across it)."""
    idx = elastic_coordinates(model)
    return q_full.at[idx].multiply(scale) if idx.size else q_full


def body_placements(model: Model, q_full) -> list[Frame]:
    """Per body (tree order), its frame in the frame of the place its tree joint sits on —
    the parent body frame, moved to the deformed parent node when the joint sits on a link
    node (ground for a ground joint): A_p · Q_j(φ_j) · A_c⁻¹, so that T_0i = T_0,parent ·
    T_node · placement_i (`body_frame_list`). It depends on the joint coordinates only."""
    out = []
    for b in model.top.bodies:
        j = b.joint
        jt = model.top.joints[j]
        q_j = JOINT_TYPES[jt.type].transform(model.p.joint_param[j],
                                             q_full[np.asarray(jt.coords, dtype=np.int32)])
        out.append(compose(compose(_joint_frame(model, j, "parent"), q_j),
                           inverse(_joint_frame(model, j, "child"))))
    return out


def stack(frames: list[Frame]) -> Frame:
    """One `Frame` with a leading axis from a list of frames."""
    return jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *frames)


def body_frames(model: Model, q_full) -> Frame:
    """Ground frames of all bodies in tree order, stacked (n_bodies, ...)."""
    if not model.top.bodies:
        d = model.top.dim
        return Frame(jnp.zeros((0, d, d)), jnp.zeros((0, d)), jnp.zeros(0))
    return stack(body_frame_list(model, q_full))


def twists(frame: Frame, rate: Frame, accel: Frame):
    """(tw, twr) (n_b, n_tw) from frames and their first and second time derivatives:
    v = ṗ, ω = vee(Ṙ Rᵀ), a = p̈, α = vee(R̈ Rᵀ + Ṙ Ṙᵀ)."""
    rt = jnp.swapaxes(frame.R, -1, -2)
    w = vee(rate.R @ rt)
    al = vee(accel.R @ rt + rate.R @ jnp.swapaxes(rate.R, -1, -2))
    return (jnp.concatenate([rate.p, w], axis=-1), jnp.concatenate([accel.p, al], axis=-1))


def body_motion(model: Model, q, qd, qdd) -> Motion:
    """Frames, twists and twist rates of all bodies, by nested jvp of `body_frames`."""
    def rate(q_, qd_):
        return jax.jvp(lambda x: body_frames(model, x), (q_,), (qd_,))

    (f, fd), (_, fdd) = jax.jvp(rate, (q, qd), (qd, qdd))
    tw, twr = twists(f, fd, fdd)
    return Motion(f, tw, twr)


def body_velocity(model: Model, q, qd) -> Motion:
    """Frames and twists of all bodies by one jvp of `body_frames` (twist rates left zero:
    for what needs only velocities, such as the kinetic energy)."""
    f, fd = jax.jvp(lambda x: body_frames(model, x), (q,), (qd,))
    w = vee(fd.R @ jnp.swapaxes(f.R, -1, -2))
    tw = jnp.concatenate([fd.p, w], axis=-1)
    return Motion(f, tw, jnp.zeros_like(tw))


def rotation_variation(frame0: Frame, frame: Frame):
    """vee(R R0ᵀ) (n_b, r): its derivative at R = R0 is the rotation variation δφ of the
    frames (δR = hat(δφ) R0)."""
    return vee(frame.R @ jnp.swapaxes(frame0.R, -1, -2))


def point_position(model: Model, q_full, body: int, node: NodeRef | None, point):
    """Ground position of a place: a node of a link, or a body-frame point of body `body`
    (−1 = ground)."""
    frames = body_frame_list(model, q_full)
    base = _body(frames, body, model.top.dim)
    if node is not None:
        return compose(base, node_frame(model, nodal_vectors(model, q_full), node)).p
    return apply(base, jnp.asarray(point, dtype=float))


def element_states(model: Model, motion: Motion, q, qd, qdd, f: int):
    """The states of the elements of family f: (R (n_e, d, d), tw, twr (n_e, n_tw), u, u̇, ü
    (n_e, n_e_dof)) — the body state of each element and its nodal coordinates."""
    ft = model.top.families[f]
    eb = np.asarray(ft.elem_body, dtype=np.int32)
    dofs = ft.elem_dof_array()

    def loc(x):
        return nodal_vectors(model, x)[f].reshape(-1)[dofs]

    return motion.frame.R[eb], motion.tw[eb], motion.twr[eb], loc(q), loc(qd), loc(qdd)
