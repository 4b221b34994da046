"""Compile-time plan of the rim of a reduced link's rigid connections under the Green–Lagrange
strain (`flexlink.elements.reduced_rim`): which elements form the ring (those with a node in
a rigid connection's set), the exact rigid motion of the sets over the reduction's coordinates
ũ (for the modal derivatives), and the `Rim` data of the reduced link.
"""
from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..elements.reduced_rim import Rim, rim_energy, rotation_excess


def rigid_sets(groups, x_nodes, extra) -> list:
    """[(nodes (n_s,), arms (n_s, d) [m], θ DOFs of ũ)] of the rigid connections among
    `groups` (`flexlink.model.connections.Connection`, in the order their rotations were
    appended as the DOFs `extra`)."""
    x = np.asarray(x_nodes, dtype=float)
    n_rot = 1 if x.shape[1] == 2 else 3
    out, k = [], 0
    for g in groups:
        if g.kind == "rigid":
            nodes = np.asarray(g.nodes, dtype=int)
            out.append((nodes, x[nodes] - np.asarray(g.point), list(extra[k:k + n_rot])))
            k += n_rot
    return out


def ring_mask(conn, sets) -> np.ndarray:
    """(n_e,) bool: the elements with a node in a rigid set (the ring)."""
    if not sets:
        return np.zeros(len(conn), dtype=bool)
    nodes = np.concatenate([s[0] for s in sets])
    return np.isin(np.asarray(conn), nodes).any(axis=1)


def exact_full_u(linear_u, sets, d: int):
    """ũ ↦ u (jax): the linear map `linear_u` (ũ ↦ (T ũ)[:n]) with each rigid set's nodes
    moved on to their exact rigid motion, + (R(θ) − I − θ̂) a_i (θ = ũ at the set's θ DOFs)."""
    if not sets:
        return linear_u
    rows = [jnp.asarray((d * s[0][:, None] + np.arange(d)).reshape(-1)) for s in sets]

    def u_of(ut):
        u = linear_u(ut)
        for (_, arms, th), r in zip(sets, rows):
            delta = rotation_excess(ut[jnp.asarray(th)][None, :], jnp.asarray(arms))
            u = u.at[r].add(delta.reshape(-1))
        return u

    return u_of


def build_rim(fam, data, conn, phi, sets, bdofs) -> Rim:
    """The `Rim` of a reduced link: the ring's element data (of family `fam`, its Data
    `data` over all elements conn (n_e, k)), the basis phi (n, m) at its DOFs, each ring
    node's arm and the rows of q holding its set's rotation (θ's position among the
    boundary DOFs `bdofs`, which are q's first coordinates), and the ring's linear
    stiffness in the basis."""
    d = fam.dofs_per_node
    mask = ring_mask(conn, sets)
    rconn = np.asarray(conn)[mask]
    n_r, k = rconn.shape
    m = phi.shape[1]
    n_rot = len(sets[0][2])
    edofs = (d * rconn[:, :, None] + np.arange(d)).reshape(n_r, -1)
    arms = np.zeros((n_r, k, d))
    sel = np.zeros((n_r, k, n_rot, m))
    col = {int(b): j for j, b in enumerate(bdofs)}
    for nodes, a, th in sets:                  # the sets are disjoint (the link's checks)
        for i, a_i in zip(nodes, a):
            e, j = np.nonzero(rconn == int(i))
            arms[e, j] = a_i
            for c, dof in enumerate(th):
                sel[e, j, c, col[int(dof)]] = 1.0
    elements = jax.tree_util.tree_map(lambda a: np.asarray(a)[mask], data)
    rim = Rim(elements=elements, Phi=phi[edofs], arms=arms, Sel=sel, K=np.zeros((m, m)),
              dofs=edofs.astype(float))
    const = fam.constants(jax.tree_util.tree_map(jnp.asarray, elements))
    K = np.asarray(jax.jit(jax.hessian(lambda q: rim_energy(       # the ring's linear part
        fam.constant_strain_energy, const, rim, q)))(jnp.zeros(m)))
    return eqx.tree_at(lambda r: r.K, rim, 0.5 * (K + K.T))
