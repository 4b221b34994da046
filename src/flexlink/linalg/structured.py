"""Structured Newton matrix of long elastic links: block-tridiagonal band + small dense border.

The unknowns x = [q̈_free, λ] of the iteration matrix A = [[S, Γᵀ], [Γ, 0]] are split into

* the band: the elastic coordinates of the link nodes. Along each link, the nodes are grouped
  into blocks of (nodes per element − 1) consecutive nodes, so an element couples its block
  with the first node of the next one only; each block has (nodes per element − 1) × (DOFs
  per node) slots, padded to the largest block of the model's element families. No body pose
  depends on these coordinates, so their part of A is block-tridiagonal. Slots of coordinates
  removed by a reference condition (and padding) get an identity row and column;
* the border: the free joint coordinates, the elastic coordinates of the nodes that carry a
  joint (the pose of a child body depends on them) or a point load, and the multipliers λ.
  m = its size stays small whatever the mesh.

    A = [[T, B], [C, W]]   (after the permutation),   T band (nB × nB), B (nB × m),
                                                       C (m × nB), W (m × m)

is assembled without forming A: T from the element Jacobians (scattered into the blocks),
B and W from the m border columns of the exact tangent (`tangent_columns`, O(n m)), C from
the element Jacobians projected on the twist Jacobians of the border coordinates. It is solved
by the block-tridiagonal LU of T and the dense LU (partial pivoting) of the Schur complement
W − C T⁻¹ B, which holds the λ rows (zero diagonal) and the joint coordinates. Cost per
factorization O(N m) + O(m³), per solve O(N m). Everything is jittable, vmappable and
differentiable.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl
import numpy as np

from ..kane.chain import chain_pass, chain_plan
from ..kane.residual import tangent_columns
from ..model.model import Model, NodeRef
from . import blocktri


@dataclass(frozen=True)
class Layout:
    """Static ordering of the structured system (all index tuples; hashable).

    n_blocks, block: number and size of the band blocks; n_free, n_c: sizes of q̈_free and λ.
    active: n_blocks · block flags, True for band slots that hold an unknown.
    band_slot / band_x / band_full: per band unknown, its slot, its position in x and its
    index in q_full. border_x / border_full: the border coordinates (positions in x, indices
    in q_full); the multipliers follow them in the border. slots: per element family, the band
    slot of each node DOF slot (−1: not in the band); elem_block: per family, the block of
    each element's first node; elem_split: per family, (nodes per element − 1) · DOFs per node.
    """

    n_blocks: int
    block: int
    n_free: int
    n_c: int
    active: tuple[bool, ...]
    band_slot: tuple[int, ...]
    band_x: tuple[int, ...]
    band_full: tuple[int, ...]
    border_x: tuple[int, ...]
    border_full: tuple[int, ...]
    slots: tuple[tuple[int, ...], ...]
    elem_block: tuple[tuple[int, ...], ...]
    elem_split: tuple[int, ...]

    @property
    def m(self) -> int:
        """Size of the dense border (border coordinates + multipliers)."""
        return len(self.border_full) + self.n_c

    @property
    def n_slots(self) -> int:
        return self.n_blocks * self.block


def border_nodes(model: Model) -> set:
    """Nodes (`NodeRef`) whose coordinates go to the border: parent side of every joint, child
    side of loop-closing joints, nodes with a point load or a force element."""
    top = model.top
    out = set()
    for jt in top.joints:
        if jt.parent_node is not None:
            out.add(jt.parent_node)
        if jt.cut and jt.child_node is not None:
            out.add(jt.child_node)
    out.update(n for n in top.loads.point_node if n is not None)
    out.update(n for n in top.forces.node_a + top.forces.node_b if n is not None)
    return out


def _link_blocks(model: Model):
    """Per link: (first block, nodes per block, DOFs per node); and the block size."""
    out, b0, size = [], 0, 0
    for lt in model.top.links:
        fam = model.top.families[lt.family].kernel
        m = fam.nodes_per_element - 1
        out.append((b0, m, fam.dofs_per_node))
        b0 += lt.n_elem + 1
        size = max(size, m * fam.dofs_per_node)
    return out, b0, size


def layout(model: Model) -> Layout | None:
    """The structured ordering of `model`'s Newton system, or None when no elastic coordinate
    is left for the band (rigid models, or every node in the border)."""
    top = model.top
    xpos = {c: i for i, c in enumerate(top.free)}
    border = border_nodes(model)
    blocks, n_blocks, size = _link_blocks(model)
    slots = [[-1] * ft.node_dof_array().size for ft in top.families]
    elem_block = [[0] * ft.n_elem for ft in top.families]
    split = [0] * len(top.families)
    for lt, (b0, m, dpn) in zip(top.links, blocks):
        ft = top.families[lt.family]
        split[lt.family] = m * dpn
        for k in range(lt.n_nodes):
            node = lt.node0 + k
            if NodeRef(lt.family, node) in border:
                continue
            for c in range(dpn):
                slots[lt.family][dpn * node + c] = (b0 + k // m) * size + (k % m) * dpn + c
        for e in range(lt.n_elem):
            elem_block[lt.family][lt.elem0 + e] = b0 + e
    active = [False] * (n_blocks * size)
    band_slot, band_x, band_full = [], [], []
    for f, ft in enumerate(top.families):
        for i, d in enumerate(ft.node_dofs):
            sl = slots[f][i]
            if sl >= 0 and d != top.n_full and d in xpos:
                active[sl] = True
                band_slot.append(sl)
                band_x.append(xpos[d])
                band_full.append(d)
            else:
                slots[f][i] = -1
    if not band_slot:
        return None
    in_band = set(band_full)
    border_full = tuple(c for c in top.free if c not in in_band)
    return Layout(n_blocks, size, len(top.free), top.n_constraints, tuple(active),
                  tuple(band_slot), tuple(band_x), tuple(band_full),
                  tuple(xpos[c] for c in border_full), border_full,
                  tuple(tuple(s) for s in slots), tuple(tuple(b) for b in elem_block),
                  tuple(split))


class StructuredMatrix(NamedTuple):
    """A = [[T, B], [C, W]]: T by blocks D, L, U (n_blocks, b, b) (see `blocktri`), B (nB, m),
    C (m, nB), W (m, m)."""

    D: jax.Array
    L: jax.Array
    U: jax.Array
    B: jax.Array
    C: jax.Array
    W: jax.Array


class StructuredFactor(NamedTuple):
    """Factorization of a `StructuredMatrix`: the band factors, Z = T⁻¹ B (nB, m), C, and the
    LU (lu, piv) of the Schur complement W − C Z."""

    tri: blocktri.BlockTriFactor
    Z: jax.Array
    C: jax.Array
    lu: jax.Array
    piv: jax.Array


def _band_blocks(lay: Layout, eus, n_tw: int):
    """D, L, U (n_blocks, b, b) of the band from the element Jacobians."""
    nb, b = lay.n_blocks, lay.block
    D = jnp.zeros((nb, b, b))
    L = jnp.zeros((nb, b, b))
    U = jnp.zeros((nb, b, b))
    for f, eu in enumerate(eus):
        if eu.shape[0] == 0:
            continue
        E = eu[:, n_tw:, :]                                   # nodal rows (n_e, n, n)
        a = lay.elem_split[f]
        n = E.shape[1]
        blk = np.asarray(lay.elem_block[f], dtype=np.int32)
        pa = np.zeros((a, b)), np.zeros((n - a, b))           # embed in the padded blocks
        ia, ib = np.arange(a), np.arange(n - a)
        pa[0][ia, ia] = 1.0
        pa[1][ib, ib] = 1.0
        Pa, Pb = jnp.asarray(pa[0]), jnp.asarray(pa[1])
        D = D.at[blk].add(jnp.einsum("ia,eij,jb->eab", Pa, E[:, :a, :a], Pa))
        D = D.at[blk + 1].add(jnp.einsum("ia,eij,jb->eab", Pb, E[:, a:, a:], Pb))
        U = U.at[blk].add(jnp.einsum("ia,eij,jb->eab", Pa, E[:, :a, a:], Pb))
        L = L.at[blk + 1].add(jnp.einsum("ia,eij,jb->eab", Pb, E[:, a:, :a], Pa))
    act = np.asarray(lay.active, dtype=float).reshape(nb, b)
    nxt = np.concatenate([act[1:], np.zeros((1, b))])
    prv = np.concatenate([np.zeros((1, b)), act[:-1]])
    D = D * (act[:, :, None] * act[:, None, :]) + np.eye(b)[None] * (1.0 - act)[:, None, :]
    return D, L * (act[:, :, None] * prv[:, None, :]), U * (act[:, :, None] * nxt[:, None, :])


def structured_matrix(model: Model, lay: Layout, q, qd, qdd, lam, t, cK, cC, cM
                      ) -> StructuredMatrix:
    """The iteration matrix of `kane.equations.iteration_matrix` in structured form.

    Args:
        model, lay: the model and its `layout`.
        q, qd, qdd (n_full,), lam (n_c,), t [s]: the state at which it is taken.
        cK, cC, cM: weights of ∂/∂q, ∂/∂q̇, ∂/∂q̈ (as in `tangent`).
    Returns:
        A `StructuredMatrix` equal (after the permutation of `lay`) to the dense matrix
        [[S, Γᵀ], [Γ, 0]] with S = tangent + cK ∂(Γᵀλ)/∂q; cost linear in the number of nodes.
    """
    top = model.top
    nc, n_tw = top.n_constraints, top.n_twist
    R = np.asarray(lay.border_full, dtype=np.int32)
    mq, m, ns = R.size, lay.m, lay.n_slots
    s_r, eus = tangent_columns(model, q, qd, qdd, t, cK, cC, cM, R,
                               lam=lam if nc else None)                 # (n_full, mq)
    g_r = jnp.zeros((nc, mq))
    if nc:
        plan = chain_plan(top)
        G = chain_pass(model, q, qd, qdd, twists=False).G                 # (nc, n_c)
        pos = {c: i for i, c in enumerate(plan.cols)}
        at = np.asarray([k for k, c in enumerate(R) if c in pos], dtype=np.int32)
        g_r = g_r.at[:, at].set(G[:, np.asarray([pos[c] for c in R[at]], dtype=np.int32)])
    slot = np.asarray(lay.band_slot, dtype=np.int32)
    B = jnp.zeros((ns, m)).at[slot, :mq].set(s_r[np.asarray(lay.band_full, dtype=np.int32)])
    W = jnp.zeros((m, m)).at[:mq, :mq].set(s_r[R])
    if nc:
        W = W.at[:mq, mq:].set(g_r.T).at[mq:, :mq].set(g_r)
    D, L, U = _band_blocks(lay, eus, n_tw)

    C = jnp.zeros((m, ns))
    if mq:
        # rows of the border coordinates in the band columns: body twists (chain) and the
        # nodal rows of border nodes
        n_b = len(top.bodies)
        x_tw = jnp.zeros((n_b, n_tw, ns + 1))
        x_nod = jnp.zeros((mq + 1, ns + 1))
        pos_r = {c: i for i, c in enumerate(lay.border_full)}
        for f, (ft, eu) in enumerate(zip(top.families, eus)):
            if eu.shape[0] == 0:
                continue
            edofs = ft.elem_dof_array()
            colslot = np.asarray(lay.slots[f], dtype=np.int32)
            colslot = np.where(colslot < 0, ns, colslot)[edofs]              # (n_e, n)
            eb = np.asarray(ft.elem_body, dtype=np.int32)
            x_tw = x_tw.at[eb[:, None, None], np.arange(n_tw)[None, :, None],
                           colslot[:, None, :]].add(eu[:, :n_tw, :])
            rowmap = np.asarray([pos_r.get(d, mq) for d in ft.node_dofs], dtype=np.int32)
            x_nod = x_nod.at[rowmap[edofs][:, :, None], colslot[:, None, :]].add(
                eu[:, n_tw:, :])
        # the twist Jacobian of the bodies on the border columns (all chain coordinates)
        cs = chain_pass(model, q, qd, qdd, twists=False)
        plan = chain_plan(top)
        pos = {c: i for i, c in enumerate(plan.cols)}
        jcols = np.asarray([pos.get(c, plan.n_c) for c in R], dtype=np.int32)
        j_p = jnp.concatenate([cs.J, jnp.zeros(cs.J.shape[:2] + (1,))], axis=2)[:, :, jcols]
        c_q = jnp.einsum("bir,bic->rc", j_p, x_tw[:, :, :ns]) + x_nod[:mq, :ns]
        C = C.at[:mq].set(c_q * np.asarray(lay.active, dtype=float)[None, :])
    return StructuredMatrix(D, L, U, B, C, W)


def factor(sm: StructuredMatrix) -> StructuredFactor:
    """Block-tridiagonal LU of the band, Z = T⁻¹ B, LU of the Schur complement W − C Z."""
    N, b = sm.D.shape[0], sm.D.shape[1]
    m = sm.W.shape[0]
    tri = blocktri.factor(sm.D, sm.L, sm.U)
    if m == 0:
        return StructuredFactor(tri, sm.B, sm.C, sm.W, jnp.zeros(0, dtype=jnp.int32))
    Z = blocktri.solve(tri, sm.B.reshape(N, b, m)).reshape(N * b, m)
    lu, piv = jsl.lu_factor(sm.W - sm.C @ Z)
    return StructuredFactor(tri, Z, sm.C, lu, piv)


def empty_factor(lay: Layout) -> StructuredFactor:
    """A zero `StructuredFactor` of the right shapes (initial scan carry)."""
    N, b, m = lay.n_blocks, lay.block, lay.m
    z3 = jnp.zeros((N, b, b))
    return StructuredFactor(blocktri.BlockTriFactor(z3, z3, z3), jnp.zeros((N * b, m)),
                            jnp.zeros((m, N * b)), jnp.zeros((m, m)),
                            jnp.zeros(m, dtype=jnp.int32))


def solve(lay: Layout, f: StructuredFactor, b):
    """Solve A x = b; b and x (n_free + n_c,) in the unstructured order [q̈_free, λ]."""
    N, bs = lay.n_blocks, lay.block
    slot = np.asarray(lay.band_slot, dtype=np.int32)
    bx = np.asarray(lay.band_x, dtype=np.int32)
    rx = np.concatenate([np.asarray(lay.border_x, dtype=np.int32),
                         lay.n_free + np.arange(lay.n_c, dtype=np.int32)])
    bb = jnp.zeros(N * bs, dtype=b.dtype).at[slot].set(b[bx])
    y = blocktri.solve(f.tri, bb.reshape(N, bs)).reshape(-1)
    x = jnp.zeros_like(b)
    if lay.m:
        x_r = jsl.lu_solve((f.lu, f.piv), b[rx] - f.C @ y)
        y = y - f.Z @ x_r
        x = x.at[rx].set(x_r)
    return x.at[bx].set(y[slot])


def to_dense(lay: Layout, sm: StructuredMatrix):
    """The dense matrix (n_free + n_c, n_free + n_c) in the order [q̈_free, λ] (for tests)."""
    n = lay.n_free + lay.n_c
    slot = np.asarray(lay.band_slot, dtype=np.int32)
    bx = np.asarray(lay.band_x, dtype=np.int32)
    rx = np.concatenate([np.asarray(lay.border_x, dtype=np.int32),
                         lay.n_free + np.arange(lay.n_c, dtype=np.int32)])
    t = blocktri.to_dense(sm.D, sm.L, sm.U)
    a = jnp.zeros((n, n)).at[np.ix_(bx, bx)].set(t[np.ix_(slot, slot)])
    if lay.m:
        a = a.at[np.ix_(bx, rx)].set(sm.B[slot]).at[np.ix_(rx, bx)].set(sm.C[:, slot])
        a = a.at[np.ix_(rx, rx)].set(sm.W)
    return a
