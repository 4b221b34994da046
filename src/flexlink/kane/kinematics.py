"""Kinematics of the chain: link frames T_0i as poses, node frames, attachment frames.

The pose of body i is the product of joint transforms along the tree (the paper's T_0i):

    T_0i = T_0,parent · T_attach(parent) · Q_j(φ_j) · T_attach(child)⁻¹

where a parent attachment on an elastic link node k moves with the node:
T_attach = T(p_k + u_k, θ_k) (DESIGN §3). Velocities and accelerations of the poses, and their
partial velocities, are obtained by forward-mode autodiff of `body_poses`.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..model.model import Model
from .frames import compose, inverse


def nodal_vector(model: Model, q_full):
    """Stacked link-frame nodal coordinates (n_nodes, 3) (zeros where a reference condition
    fixes them)."""
    qz = jnp.concatenate([q_full, jnp.zeros(1, dtype=q_full.dtype)])
    return qz[model.top.node_dof_array()].reshape(-1, 3)


def node_frame(model: Model, nodes, k):
    """Link-frame pose of the deformed node k: (p_k + u_k, θ_k)."""
    return jnp.concatenate([model.p.node_pos[k] + nodes[k, :2], nodes[k, 2:3]])


def _joint_transform(model: Model, j: int, jt, q_full):
    if jt.type == "revolute":
        return jnp.array([0.0, 0.0, q_full[jt.coord]])
    if jt.type == "prismatic":
        a = model.p.axis[j]
        s = q_full[jt.coord]
        return jnp.array([s * jnp.cos(a), s * jnp.sin(a), model.p.joint_angle[j]])
    return jnp.array([0.0, 0.0, model.p.joint_angle[j]])  # clamp


def parent_attachment(model: Model, poses, nodes, j: int):
    """Ground pose of the parent-side attachment frame of joint j."""
    jt = model.top.joints[j]
    base = jnp.zeros(3) if jt.parent_body < 0 else poses[jt.parent_body]
    if jt.parent_node >= 0:
        base = compose(base, node_frame(model, nodes, jt.parent_node))
    return compose(base, model.p.parent_frame[j])


def child_attachment(model: Model, poses, nodes, j: int):
    """Ground pose of the child-side attachment frame of joint j."""
    jt = model.top.joints[j]
    base = poses[jt.child_body]
    if jt.child_node >= 0:
        base = compose(base, node_frame(model, nodes, jt.child_node))
    return compose(base, model.p.child_frame[j])


def body_poses(model: Model, q_full):
    """Ground poses (x, y, α) of all bodies in tree order, shape (n_bodies, 3)."""
    nodes = nodal_vector(model, q_full)
    poses = jnp.zeros((len(model.top.bodies), 3), dtype=q_full.dtype)
    for j in model.top.tree_joints:
        jt = model.top.joints[j]
        attach = parent_attachment(model, poses, nodes, j)
        child = compose(compose(attach, _joint_transform(model, j, jt, q_full)),
                        inverse(model.p.child_frame[j]))
        poses = poses.at[jt.child_body].set(child)
    return poses


def pose_rates(model: Model, q, qd, qdd):
    """(P, Ṗ, P̈) of all bodies, each (n_bodies, 3), by nested jvp of `body_poses`."""
    def rate(q_, qd_):
        return jax.jvp(lambda x: body_poses(model, x), (q_,), (qd_,))

    (p, pd), (_, pdd) = jax.jvp(rate, (q, qd), (qd, qdd))
    return p, pd, pdd


def point_position(model: Model, q_full, body: int, node: int, point):
    """Ground position of a place: node `node` of a link (global index, ≥ 0) or a body-frame
    point of body `body` (−1 = ground)."""
    poses = body_poses(model, q_full)
    nodes = nodal_vector(model, q_full)
    base = jnp.zeros(3) if body < 0 else poses[body]
    if node >= 0:
        base = compose(base, node_frame(model, nodes, node))
        return base[:2]
    return compose(base, jnp.array([point[0], point[1], 0.0]))[:2]


def element_states(model: Model, q, qd, qdd):
    """Per-element local states z, ż, z̈ (n_e, 9): (pose of its link, u^e in the link frame)."""
    p, pd, pdd = pose_rates(model, q, qd, qdd)
    dofs = model.top.elem_dof_array()
    eb = np.asarray(model.top.elem_body, dtype=np.int32)

    def loc(pp, x):
        return jnp.concatenate([pp[eb], nodal_vector(model, x).reshape(-1)[dofs]], axis=1)

    return loc(p, q), loc(pd, qd), loc(pdd, qdd)
