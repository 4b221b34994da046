"""One pass over the chain: body frames, twists, twist rates and the twist Jacobian.

The frame of every body is the product of joint transforms along the tree (the paper's
T_0i, eqs 1–8 by the 4×4 matrix method):

    T_0i = T_0,parent · T_node · A_p · Q_j(φ_j) · A_c⁻¹

with T_node the frame of the deformed node when the joint sits on an elastic link node (its
element family's `node_frame`), A_p, A_c the constant attachment frames and Q_j the joint
type's transform. The pass walks the tree **by levels**: the joints whose children sit at
the same depth are grouped by joint type and each group is one vectorized composition (the
grouping of MJX's `scan.body_tree`), so the program grows with the depth of the tree and the
number of joint types, not with the number of bodies.

The body frames depend only on the *chain coordinates* (`ChainPlan.cols`): the joint
coordinates and the elastic coordinates of the link nodes that carry a joint, a point load
or a force element (the structured solver's border). A pass therefore forms, for every body,

* the frame (R, p), its twist tw = (v, ω) and its rate twr = (a, α) in the ground frame
  (ω = vee(Ṙ Rᵀ), α = vee(R̈ Rᵀ + Ṙ Ṙᵀ): eqs 13–15 by forward-mode autodiff);
* the twist Jacobian J = ∂tw/∂q̇_c (n_b, n_tw, n_c): Kane's partial velocities of the body
  frames (eq 16), reused for the projection Σ Jᵀ f of the body forces,

and, for the loop-closing joints and the places loads act at, the constraint values g, the
place frames and their Jacobians (Γ = ∂g/∂q_c), in the same pass (`jax.jacfwd` over the
n_c chain columns: a batch of tangents, not one pass per coordinate).
"""
from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..frames import Frame, compose, mm, planar, tr, vee
from ..model.chain_plan import ChainConstants, ChainPlan, chain_plan, cut_groups
from ..model.derived import chain_constants_of
from ..model.model import Model, Topology
from ..spec import JOINT_TYPES


def pick(fr: Frame, idx) -> Frame:
    """The frames at positions idx (static) of a stacked frame: a slice when idx is one
    position repeated or a contiguous run (broadcast by `compose`), else a gather."""
    idx = tuple(int(i) for i in idx)
    n = fr.R.shape[0]
    if idx == tuple(range(n)):
        return fr
    if len(set(idx)) == 1:
        sl = slice(idx[0], idx[0] + 1)
    elif idx == tuple(range(idx[0], idx[0] + len(idx))):
        sl = slice(idx[0], idx[0] + len(idx))
    else:
        sl = np.asarray(idx, dtype=np.int32)
    return Frame(fr.R[sl], fr.p[sl], None if fr.angle is None else fr.angle[sl])


def _cat(frames: list[Frame]) -> Frame:
    if len(frames) == 1:
        return frames[0]
    ang = None if frames[0].angle is None else jnp.concatenate([f.angle for f in frames])
    return Frame(jnp.concatenate([f.R for f in frames]), jnp.concatenate([f.p for f in frames]),
                 ang)


def _identity(model: Model, n: int = 1) -> Frame:
    d = model.top.dim
    return Frame(jnp.broadcast_to(jnp.eye(d), (n, d, d)), jnp.zeros((n, d)),
                 jnp.zeros(n) if d == 2 else None)


def _consts(model: Model) -> ChainConstants:
    return chain_constants_of(model)


def node_frames(model: Model, plan: ChainPlan, qc) -> list[Frame]:
    """Link-frame poses of the border nodes at the chain coordinates qc, per border group."""
    qz = jnp.concatenate([qc, jnp.zeros(1, qc.dtype)])
    out = []
    for (f, ns, dofs), x in zip(plan.border, _consts(model).nodes):
        fam = model.top.families[f].kernel
        out.append(jax.vmap(fam.node_frame)(x, qz[np.asarray(dofs, dtype=np.int32)]))
    return out


def chain_frames(model: Model, plan: ChainPlan, qc) -> tuple[Frame, list[Frame]]:
    """(body frames in tree order (n_b, ...), border-node frames per border group) at the
    chain coordinates qc (n_c,)."""
    nodes = node_frames(model, plan, qc)
    qz = jnp.concatenate([qc, jnp.zeros(1, qc.dtype)])
    done: list[Frame] = []
    for g, (a_p, c_inv, prm) in zip(plan.groups, _consts(model).groups):
        n = len(g.joints)
        base = None if g.parent is None else pick(done[g.parent[0]], g.parent[1])
        if g.node is not None:
            nf = pick(nodes[g.node[0]], g.node[1])
            base = nf if base is None else compose(base, nf)
        attach = a_p if base is None else compose(base, a_p)
        c = qz[np.asarray(g.coords, dtype=np.int32).reshape(n, -1)]
        q_j = jax.vmap(JOINT_TYPES[g.type].transform)(prm, c)
        if g.probe is not None:
            e = qz[np.asarray(g.probe, dtype=np.int32)]
            q_j = compose(q_j, jax.vmap(planar)(e[:, 0], e[:, 1], e[:, 2]))
        done.append(compose(compose(attach, q_j), c_inv))
    if not done:
        d = model.top.dim
        return Frame(jnp.zeros((0, d, d)), jnp.zeros((0, d)),
                     jnp.zeros(0) if d == 2 else None), nodes
    order = plan.body_order
    bodies = _cat(done)
    if order != tuple(range(len(order))):
        bodies = pick(bodies, order)
    return bodies, nodes


def place_frames(model: Model, plan: ChainPlan, bodies: Frame, nodes: list[Frame], body, node,
                 local: Frame) -> Frame:
    """Ground frames of places on bodies (−1 ground) or their nodes (`NodeRef` or None), with
    constant local frames `local` (stacked, one per place)."""
    ext = _cat([_identity(model), bodies])
    base = pick(ext, [b + 1 for b in body])
    if any(n is not None for n in node):
        ids = [0] * len(node)
        allnodes = _cat([_identity(model)] + nodes)
        offs = np.cumsum([1] + [f.R.shape[0] for f in nodes])
        for i, n in enumerate(node):
            if n is not None:
                gi, k = plan.node(n)
                ids[i] = int(offs[gi] + k)
        base = compose(base, pick(allnodes, ids))
    return compose(base, local)


@functools.lru_cache(maxsize=256)
def constraint_layout(top: Topology):
    """Static layout of the constraint rows: per coordinate-constraint type (type, joints),
    and the permutation that puts the stacked rows (cut-joint type groups, then the
    coordinate-constraint groups) in constraint order (cut joints' kept rows in order, then
    the tree joints' conditions on their coordinates)."""
    rows_at, k = {}, 0
    for t, members in cut_groups(top):
        n = JOINT_TYPES[t].n_rows
        for m, i in enumerate(members):
            rows_at[i] = [k + m * n + r for r in range(n)]
        k += n * len(members)
    order = []
    for i, j in enumerate(top.cut_joints):
        keep = top.joints[j].keep
        rows = rows_at[i]
        order.extend(rows if keep is None else [rows[r] for r in keep])
    cjs = [j for j in top.tree_joints if JOINT_TYPES[top.joints[j].type].n_coord_rows]
    coord_groups, at = [], {}
    for t in dict.fromkeys(top.joints[j].type for j in cjs):
        members = tuple(j for j in cjs if top.joints[j].type == t)
        n = JOINT_TYPES[t].n_coord_rows
        coord_groups.append((t, members))
        for m, j in enumerate(members):
            at[j] = [k + m * n + r for r in range(n)]
        k += n * len(members)
    for j in cjs:
        order.extend(at[j])
    return tuple(coord_groups), tuple(order)


def constraint_values(model: Model, plan: ChainPlan, qc, bodies: Frame, nodes: list[Frame]):
    """g (n_cons,): the cut joints' rows (kept ones), then the conditions of the tree joints
    on their own coordinates, in constraint order (`kane.constraints`)."""
    top = model.top
    if not top.n_constraints:
        return jnp.zeros(0)
    coord_groups, order = constraint_layout(top)
    pieces = []
    cj = list(top.cut_joints)
    for (t, members), (a_loc, b_loc, prm) in zip(cut_groups(top), _consts(model).cuts):
        js = [cj[i] for i in members]
        a = place_frames(model, plan, bodies, nodes, [top.joints[j].parent_body for j in js],
                         [top.joints[j].parent_node for j in js], a_loc)
        b = place_frames(model, plan, bodies, nodes, [top.joints[j].child_body for j in js],
                         [top.joints[j].child_node for j in js], b_loc)
        pieces.append(jax.vmap(JOINT_TYPES[t].constraint)(a, b, prm).reshape(-1))
    qz = jnp.concatenate([qc, jnp.zeros(1, qc.dtype)])
    pos = {c: i for i, c in enumerate(plan.cols)}
    for t, members in coord_groups:
        c = qz[np.asarray([[pos[x] for x in top.joints[j].coords] for j in members],
                          dtype=np.int32)]
        pieces.append(jax.vmap(JOINT_TYPES[t].coordinate_constraint)(c).reshape(-1))
    g = jnp.concatenate(pieces)
    return g if order == tuple(range(g.shape[0])) else g[np.asarray(order, dtype=np.int32)]


class ChainState(NamedTuple):
    """The result of a chain pass (module doc).

    R (n_b, d, d), p (n_b, d): body frames; tw, twr (n_b, n_tw): twists and twist rates in
    the ground frame; J (n_b, n_tw, n_c): twist Jacobian over the chain coordinates (None
    when not asked for); g (n_cons,): constraint values; G (n_cons, n_c): their Jacobian
    (None when not asked for); angle (n_b,) the planar bodies' accumulated angles (None in
    space)."""

    R: jax.Array
    p: jax.Array
    tw: jax.Array
    twr: jax.Array
    J: jax.Array | None
    g: jax.Array
    G: jax.Array | None
    angle: jax.Array | None = None


def twist_from(R, Rd, pd):
    """(v, ω) (…, n_tw) of frames R with rate Rd and origin rate pd: ω = vee(Ṙ Rᵀ)."""
    return jnp.concatenate([pd, vee(mm(Rd, tr(R)))], axis=-1)


def _chain_function(model: Model, plan: ChainPlan):
    """F(q_c) → ((p, R) of the bodies, g, planar angles)."""
    def F(x):
        bodies, nodes = chain_frames(model, plan, x)
        return (bodies.p, bodies.R), constraint_values(model, plan, x, bodies, nodes), \
            bodies.angle
    return F


def twist_jacobian(R, Jp, JR):
    """J (n_b, n_tw, n_c) from the frame derivatives ∂p/∂q_c (n_b, d, n_c) and ∂R/∂q_c
    (n_b, d, d, n_c): (∂p/∂q_c, vee(∂R/∂q_c Rᵀ))."""
    Jw = vee(mm(jnp.moveaxis(JR, -1, 1), tr(R)[:, None]))     # (n_b, n_c, r)
    return jnp.concatenate([Jp, jnp.swapaxes(Jw, 1, 2)], axis=1)


def chain_pass(model: Model, q, qd, qdd, *, jacobian: bool = True,
               twists: bool = True) -> ChainState:
    """Frames, twists and twist rates (`twists`), and with `jacobian` the twist Jacobian J
    and Γ, of all bodies at the state (q, q̇, q̈) (full vectors, n_full each), module doc.
    Without twists, tw and twr are zeros."""
    plan = chain_plan(model.top)
    cols = np.asarray(plan.cols, dtype=np.int32)
    qc = q[cols]
    F = _chain_function(model, plan)
    (p, R), g, angle = F(qc)
    if twists:
        qdc, qddc = qd[cols], qdd[cols]

        def vel(x, xd):
            return jax.jvp(lambda y: F(y)[0], (x,), (xd,))

        ((p, R), (pd, Rd)), (_, (pdd, Rdd)) = jax.jvp(vel, (qc, qdc), (qdc, qddc))
        tw = twist_from(R, Rd, pd)
        twr = jnp.concatenate([pdd, vee(mm(Rdd, tr(R)) + mm(Rd, tr(Rd)))], axis=-1)
    else:
        tw = twr = jnp.zeros((p.shape[0], model.top.n_twist))
    J = G = None
    if jacobian:
        (Jp, JR), G, _ = jax.jacfwd(F)(qc)                 # (n_b, d, n_c), (n_b, d, d, n_c)
        J = twist_jacobian(R, Jp, JR)
    return ChainState(R, p, tw, twr, J, g, G, angle)


def constraint_function(model: Model):
    """q_c ↦ g (n_cons,): the constraint values as a function of the chain coordinates."""
    plan = chain_plan(model.top)
    F = _chain_function(model, plan)
    return lambda x: F(x)[1]


def body_jacobian_function(model: Model):
    """q_c ↦ J (n_b, n_tw, n_c): the twist Jacobian as a function of the chain coordinates."""
    plan = chain_plan(model.top)
    F = _chain_function(model, plan)

    def frames(x):
        return F(x)[0]

    def J(x):
        (_, R) = frames(x)
        Jp, JR = jax.jacfwd(frames)(x)
        return twist_jacobian(R, Jp, JR)

    return J
