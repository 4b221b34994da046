"""Kane's equations F* + F = 0 (eq 25) as a residual r = −(F* + F), and its exact tangent.

Element and body kernels give generalized forces conjugate to their *local* coordinates
z = (pose of the link, u^e). Kane's partial velocities of the global generalized speeds are
∂z/∂q̇ = [∂P/∂q; selection] (eq 16), so the global residual is the transpose product

    r(q, q̇, q̈, t) = (∂P/∂q)ᵀ f_pose + Sᵀ f_u − F_applied,

evaluated with one vjp of the chain map. The tangent is assembled from element-level Jacobians
(one `jacfwd` per element kernel, vmapped) chained with the pose Jacobians — never by
differentiating the global residual.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..elements.beam2d import element_residual
from ..elements.rigid import body_residual
from ..model.model import Model
from .frames import rotation
from .kinematics import body_poses, element_states, nodal_vector, point_position, pose_rates


def _rigid_pose_index(model: Model) -> np.ndarray:
    out = np.zeros(len(model.top.bodies) and sum(b.kind == "rigid" for b in model.top.bodies),
                   dtype=np.int32)
    for i, b in enumerate(model.top.bodies):
        if b.kind == "rigid":
            out[b.index] = i
    return out


def local_forces(model: Model, q, qd, qdd):
    """Generalized forces in local coordinates.

    Returns (f_pose (n_bodies, 3), f_nodal (n_nodes, 3)): −(F* + F) conjugate to each body's
    pose and to each node's link-frame coordinates.
    """
    top, prm = model.top, model.p
    n_b = len(top.bodies)
    f_pose = jnp.zeros((n_b, 3))
    f_nodal = jnp.zeros(3 * top.n_nodes)
    if len(top.elem_body):
        z, zd, zdd = element_states(model, q, qd, qdd)
        r_e = jax.vmap(lambda el, a, b, c: element_residual(el, a, b, c, prm.gravity,
                                                            formulation=top.formulation))(
            prm.elements, z, zd, zdd)
        f_pose = f_pose.at[np.asarray(top.elem_body)].add(r_e[:, :3])
        f_nodal = f_nodal.at[top.elem_dof_array()].add(r_e[:, 3:])
    rig = _rigid_pose_index(model)
    if rig.size:
        p, pd, pdd = pose_rates(model, q, qd, qdd)
        r_b = jax.vmap(lambda m, i, c, a, b, cc: body_residual(m, i, c, a, b, cc, prm.gravity))(
            prm.rigid.mass, prm.rigid.inertia, prm.rigid.com, p[rig], pd[rig], pdd[rig])
        f_pose = f_pose.at[rig].add(r_b)
    return f_pose, f_nodal.reshape(-1, 3)


def _chain(model: Model, q):
    return body_poses(model, q), nodal_vector(model, q)


def project(model: Model, q, f_pose, f_nodal):
    """(∂z/∂q)ᵀ f: local generalized forces → global generalized forces (n_full,) (eq 16)."""
    _, vjp = jax.vjp(lambda x: _chain(model, x), q)
    return vjp((f_pose, f_nodal))[0]


def applied_force(model: Model, q, qd, t):
    """Generalized applied forces (n_full,) of joint loads and point loads (part of F, eq 24)."""
    top, prm = model.top, model.p
    out = jnp.zeros(top.n_full)
    tgt = iter(prm.jl_targets)
    for i, (c, fn, has_t) in enumerate(zip(top.loads.joint_coords, top.loads.joint_fns,
                                           top.loads.joint_has_target)):
        tau = -prm.jl_stiffness[i] * (q[c] - prm.jl_rest[i]) - prm.jl_damping[i] * qd[c]
        if has_t:
            th, thd, _ = next(tgt)(t)
            tau = tau + prm.jl_kp[i] * (th - q[c]) + prm.jl_kd[i] * (thd - qd[c])
        if fn is not None:
            tau = tau + fn(t, q[c], qd[c])
        out = out.at[c].add(tau)
    for i, (b, node, fn, follower) in enumerate(zip(top.loads.point_body, top.loads.point_node,
                                                     top.loads.point_fns,
                                                     top.loads.point_follower)):
        force = prm.pl_force[i] if fn is None else jnp.asarray(fn(t), dtype=float)

        def pos(x, b=b, node=node, i=i):
            return point_position(model, x, b, node, prm.pl_point[i])

        if follower:
            poses = body_poses(model, q)
            ang = poses[b, 2] if b >= 0 else 0.0
            if node >= 0:
                ang = ang + nodal_vector(model, q)[node, 2]
            force = rotation(ang) @ force
        out = out + jax.vjp(pos, q)[1](force)[0]
    return out


def residual(model: Model, q, qd, qdd, t):
    """r = −(F* + F) (n_full,), the left side of Kane's equations (eq 25) for every coordinate.

    Rows of prescribed coordinates are minus the generalized force the drive must apply.
    """
    f_pose, f_nodal = local_forces(model, q, qd, qdd)
    return project(model, q, f_pose, f_nodal) - applied_force(model, q, qd, t)


def tangent(model: Model, q, qd, qdd, t, cK, cC, cM):
    """Exact ∂r/∂δ (n_full, n_free) for q = q + cK δ, q̇ = q̇ + cC δ, q̈ = q̈ + cM δ on the free
    coordinates: cM M + cC C + cK K, from element-level Jacobians."""
    return tangent_columns(model, q, qd, qdd, t, cK, cC, cM, model.top.free)[0]


def tangent_columns(model: Model, q, qd, qdd, t, cK, cC, cM, cols):
    """Columns `cols` of the exact tangent, and the element Jacobians they are built from.

    Args:
        model, q, qd, qdd, t: the state (full vectors) and time [s].
        cK, cC, cM: weights of ∂/∂q, ∂/∂q̇, ∂/∂q̈ (q = q + cK δ, q̇ = q̇ + cC δ, q̈ = q̈ + cM δ).
        cols: indices into q_full (static sequence of ints, free coordinates).
    Returns:
        (s, eu): s = ∂r/∂δ_cols (n_full, len(cols)); eu (n_e, 9, 6) the element Jacobians
        cK ∂f_e/∂u^e + cC ∂f_e/∂u̇^e + cM ∂f_e/∂ü^e of the local forces (rows: 3 pose, 6 nodal)
        with respect to the element's link-frame nodal coordinates. The cost is
        O(n_full · len(cols)): with a few columns it is linear in the model size.
    """
    top, prm = model.top, model.p
    cols = np.asarray(cols, dtype=np.int32)
    nf = cols.size

    def shift(d):
        return (q.at[cols].add(cK * d), qd.at[cols].add(cC * d), qdd.at[cols].add(cM * d))

    zero = jnp.zeros(nf)
    dP = jax.jacfwd(lambda d: pose_rates(model, *shift(d)))(zero)     # 3 × (n_b, 3, nf)
    n_b = len(top.bodies)
    x_pose = jnp.zeros((n_b, 3, nf))
    x_nodal = jnp.zeros((3 * top.n_nodes, nf))
    eu = jnp.zeros((0, 9, 6))
    if len(top.elem_body):
        z, zd, zdd = element_states(model, q, qd, qdd)

        def kern(el, a, b, c):
            return element_residual(el, a, b, c, prm.gravity, formulation=top.formulation)

        jz, jzd, jzdd = jax.vmap(jax.jacfwd(kern, argnums=(1, 2, 3)))(prm.elements, z, zd, zdd)
        eb = np.asarray(top.elem_body, dtype=np.int32)
        dfe = (jnp.einsum("eij,ejk->eik", jz[:, :, :3], dP[0][eb])
               + jnp.einsum("eij,ejk->eik", jzd[:, :, :3], dP[1][eb])
               + jnp.einsum("eij,ejk->eik", jzdd[:, :, :3], dP[2][eb]))
        eu = cK * jz[:, :, 3:] + cC * jzd[:, :, 3:] + cM * jzdd[:, :, 3:]      # (n_e, 9, 6)
        col = _column_map(model, cols)[np.asarray(top.node_dofs)[top.elem_dof_array()]]
        dfe = jnp.concatenate([dfe, jnp.zeros((dfe.shape[0], 9, 1))], axis=2)
        e_idx = np.arange(dfe.shape[0])[:, None]
        dfe = dfe.at[e_idx, :, col].add(jnp.swapaxes(eu, 1, 2))[:, :, :nf]
        x_pose = x_pose.at[eb].add(dfe[:, :3, :])
        x_nodal = x_nodal.at[top.elem_dof_array()].add(dfe[:, 3:, :])
    rig = _rigid_pose_index(model)
    if rig.size:
        p, pd, pdd = pose_rates(model, q, qd, qdd)

        def bk(m, i, c, a, b, cc):
            return body_residual(m, i, c, a, b, cc, prm.gravity)

        jb = jax.vmap(jax.jacfwd(bk, argnums=(3, 4, 5)))(
            prm.rigid.mass, prm.rigid.inertia, prm.rigid.com, p[rig], pd[rig], pdd[rig])
        x_pose = x_pose.at[rig].add(sum(jnp.einsum("bij,bjk->bik", jb[k], dP[k][rig])
                                        for k in range(3)))
    if nf:
        _, vjp = jax.vjp(lambda x: _chain(model, x), q)
        s = jax.vmap(lambda a, b: vjp((a, b.reshape(-1, 3)))[0], in_axes=(2, 1), out_axes=1)(
            x_pose, x_nodal)
    else:
        s = jnp.zeros((top.n_full, 0))
    # change of the partial velocities with q (second derivatives of the chain), f held fixed
    f_pose, f_nodal = local_forces(model, q, qd, qdd)
    s = s + jax.jacfwd(lambda d: project(model, shift(d)[0], f_pose, f_nodal))(zero)
    s = s - jax.jacfwd(lambda d: applied_force(model, shift(d)[0], shift(d)[1], t))(zero)
    return s, eu


def _column_map(model: Model, cols) -> np.ndarray:
    """Map full coordinate index (and the 'fixed' slot n_full) → position in `cols`
    (len(cols) = none)."""
    cols = np.asarray(cols, dtype=np.int32)
    out = np.full(model.top.n_full + 1, cols.size, dtype=np.int32)
    out[cols] = np.arange(cols.size)
    return out


def mass_matrix(model: Model, q, qd=None, t=0.0):
    """Mass matrix M = ∂r/∂q̈ (n_free, n_free) at q."""
    qd = jnp.zeros_like(q) if qd is None else qd
    s = tangent(model, q, qd, jnp.zeros_like(q), t, 0.0, 0.0, 1.0)
    return s[np.asarray(model.top.free)]
