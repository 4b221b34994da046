"""The static plan of the chain pass (`flexlink.kane.chain`) and its packed constants.

The bodies are placed level by level from ground; the joints of one level are grouped by
joint type and by where their parents come from, so that a group's parent frames are one
slice or gather of a single earlier group (or the ground frame), and each group is one
vectorized composition. The constants a group needs — its attachment frames, the inverse of
the child attachment, the joint types' packed parameters, the border nodes' positions, the
cut joints' attachment frames — are gathered into group order once, at pack time
(`chain_constants`), so that a step reads them directly: inside the time loop, a gather of
parameters is not hoisted out of the step's conditionals and would run at every step.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import equinox as eqx
import numpy as np

from ..frames import Frame
from .model import NodeRef, Topology


@dataclass(frozen=True)
class JointGroup:
    """Tree joints of one level, one joint type and one parent source (static tuples).

    type: the joint type tag; joints: their indices (into Topology.joints); child: their child
    bodies; parent: None (ground) or (group index, positions in that group's frames);
    node: None (the parent attachment is on the body) or (border group, positions in its
    node frames); coords: (n, n_coords) positions among the chain coordinates; probe: (n, 3)
    positions of the reaction probe's coordinates, or None."""

    type: str
    joints: tuple[int, ...]
    child: tuple[int, ...]
    parent: tuple[int, tuple[int, ...]] | None
    node: tuple[int, tuple[int, ...]] | None
    coords: tuple[tuple[int, ...], ...]
    probe: tuple[tuple[int, ...], ...] | None


@dataclass(frozen=True)
class ChainPlan:
    """The static plan of the chain pass of a `Topology` (module doc).

    cols: the chain coordinates (indices into q_full), ascending. border: per element family
    with border nodes, (family, nodes, dofs) with dofs (n, dofs_per_node) positions among the
    chain coordinates (n_c: a slot fixed by a reference condition). groups: the
    `JointGroup`s in the order they are computed. where: per body (tree order), (group,
    position) of its frame; node_at: per border node, (border group, position)."""

    cols: tuple[int, ...]
    border: tuple[tuple[int, tuple[int, ...], tuple[tuple[int, ...], ...]], ...]
    groups: tuple[JointGroup, ...]
    where: tuple[tuple[int, int], ...]
    node_at: tuple[tuple[NodeRef, tuple[int, int]], ...]

    @property
    def n_c(self) -> int:
        return len(self.cols)

    def node(self, ref: NodeRef) -> tuple[int, int]:
        """(border group, position) of a border node's frame."""
        return dict(self.node_at)[ref]

    @property
    def body_order(self) -> tuple[int, ...]:
        """Per body, its position in the concatenation of the groups' frames."""
        offs = np.cumsum([0] + [len(g.joints) for g in self.groups])
        return tuple(int(offs[g] + k) for g, k in self.where)


def border_nodes(top: Topology) -> list[NodeRef]:
    """Nodes whose coordinates move a body or a place: both sides of every joint, point loads
    and force elements, sorted."""
    out = set()
    for jt in top.joints:
        for n in (jt.parent_node, jt.child_node):
            if n is not None:
                out.add(n)
    out.update(n for n in top.loads.point_node if n is not None)
    out.update(n for n in top.forces.node_a + top.forces.node_b if n is not None)
    return sorted(out, key=lambda n: (n.family, n.node))


@functools.lru_cache(maxsize=256)
def chain_plan(top: Topology) -> ChainPlan:
    """The `ChainPlan` of a topology (cached)."""
    nodes = border_nodes(top)
    cols = {c for jt in top.joints for c in jt.coords}
    for n in nodes:
        ft = top.families[n.family]
        d = ft.kernel.dofs_per_node
        cols.update(c for c in ft.node_dofs[d * n.node:d * (n.node + 1)] if c < top.n_full)
    if top.probe is not None:
        cols.update(range(top.probe, top.probe + 3 * len(top.tree_joints)))
    cols = tuple(sorted(cols))
    pos = {c: i for i, c in enumerate(cols)}
    n_c = len(cols)
    border, node_at = [], []
    for f in sorted({n.family for n in nodes}):
        ft = top.families[f]
        d = ft.kernel.dofs_per_node
        ns = tuple(n.node for n in nodes if n.family == f)
        dofs = tuple(tuple(pos.get(c, n_c) for c in ft.node_dofs[d * i:d * (i + 1)])
                     for i in ns)
        for k, i in enumerate(ns):
            node_at.append((NodeRef(f, i), (len(border), k)))
        border.append((f, ns, dofs))
    node_pos = dict(node_at)
    depth = {}
    for j in top.tree_joints:
        jt = top.joints[j]
        depth[jt.child_body] = 1 if jt.parent_body < 0 else depth[jt.parent_body] + 1
    where: dict[int, tuple[int, int]] = {}
    groups: list[JointGroup] = []
    for lv in range(1, max(depth.values(), default=0) + 1):
        js = [j for j in top.tree_joints if depth[top.joints[j].child_body] == lv]

        def key(j):
            jt = top.joints[j]
            src = -1 if jt.parent_body < 0 else where[jt.parent_body][0]
            nsrc = -1 if jt.parent_node is None else node_pos[jt.parent_node][0]
            return (jt.type, src, nsrc)

        for k in dict.fromkeys(key(j) for j in js):
            g = [j for j in js if key(j) == k]
            t, src, nsrc = k
            parent = None if src < 0 else (src, tuple(where[top.joints[j].parent_body][1]
                                                      for j in g))
            node = None if nsrc < 0 else (nsrc, tuple(node_pos[top.joints[j].parent_node][1]
                                                      for j in g))
            probe = None
            if top.probe is not None:
                probe = tuple(tuple(pos[top.probe + 3 * top.tree_joints.index(j) + i]
                                    for i in range(3)) for j in g)
            for m, j in enumerate(g):
                where[top.joints[j].child_body] = (len(groups), m)
            groups.append(JointGroup(t, tuple(g), tuple(top.joints[j].child_body for j in g),
                                     parent, node,
                                     tuple(tuple(pos[c] for c in top.joints[j].coords)
                                           for j in g), probe))
    return ChainPlan(cols, tuple(border), tuple(groups),
                     tuple(where[b] for b in range(len(top.bodies))), tuple(node_at))


@functools.lru_cache(maxsize=256)
def cut_groups(top: Topology):
    """The cut joints grouped by joint type: ((type, positions among the cut joints), ...)."""
    cj = list(top.cut_joints)
    return tuple((t, tuple(i for i, j in enumerate(cj) if top.joints[j].type == t))
                 for t in dict.fromkeys(top.joints[j].type for j in cj))


class ChainConstants(eqx.Module):
    """The packed constants of the chain pass, in group order (module doc): per joint group
    (A_p (n, …) the parent attachment frames, C (n, …) the inverses of the child attachment
    frames, prm (n, JOINT_PARAMS)); per border group the nodes' undeformed positions
    (n, d); per cut-joint type group (A_p, A_c, prm) of its joints."""

    groups: tuple
    nodes: tuple
    cuts: tuple


def _take(xp, fr: Frame, idx) -> Frame:
    idx = np.asarray(idx, dtype=np.int32)
    return Frame(fr.R[idx], fr.p[idx], None if fr.angle is None else fr.angle[idx])


def _invert(xp, fr: Frame) -> Frame:
    rt = xp.swapaxes(fr.R, -1, -2)
    return Frame(rt, -xp.einsum("...ij,...j->...i", rt, fr.p),
                 None if fr.angle is None else -fr.angle)


def chain_constants(xp, top: Topology, parent_frame: Frame, child_frame: Frame, joint_param,
                    node_pos) -> ChainConstants:
    """The `ChainConstants` of a topology from its packed joint frames and parameters and the
    node positions (per family), with the array namespace xp (NumPy or jax.numpy)."""
    plan = chain_plan(top)
    groups = tuple((_take(xp, parent_frame, g.joints),
                    _invert(xp, _take(xp, child_frame, g.joints)),
                    joint_param[np.asarray(g.joints, dtype=np.int32)]) for g in plan.groups)
    nodes = tuple(node_pos[f][np.asarray(ns, dtype=np.int32)] for f, ns, _ in plan.border)
    cj = np.asarray(top.cut_joints, dtype=np.int32)
    cuts = tuple((_take(xp, parent_frame, cj[np.asarray(m, dtype=np.int32)]),
                  _take(xp, child_frame, cj[np.asarray(m, dtype=np.int32)]),
                  joint_param[cj[np.asarray(m, dtype=np.int32)]])
                 for _, m in cut_groups(top))
    return ChainConstants(groups, nodes, cuts)

