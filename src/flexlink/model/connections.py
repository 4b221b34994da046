"""Connections of a meshed link's interface over a node set (`MeshedLink.connections`): a joint
or load that attaches at a node set of several nodes (a pin hole's rim) acts at a reference
point P, the set's centroid, held by

- ``"rigid"`` (RBE2-like): the set's nodes move rigidly with P, u_i = u_P + θ_P × (x_i − x_P)
  (in the plane θ_P J (x_i − x_P); θ_P extra coordinates of the reduced link, among its
  shapes), linearized in θ_P here (`connection_transform`; exact under the Green–Lagrange
  strain through the reduced link's rim, `flexlink.elements.reduced_rim`);
- ``"averaging"`` (RBE3-like): P moves with the mean of the set's nodes, u_P = Σ w_i u_i
  (equal weights w_i = 1/n), which leaves the set free to deform (the load spread over its
  nodes by the weights).

P is a virtual local node of the link (no element uses it), after the mesh's nodes; a reduced
link (Craig–Bampton) keeps P's displacement as its interface coordinate. Both connections are
a linear constraint transform u = T ũ (master–slave elimination), applied to K and M before
the reduction (`flexlink.model.reduced_plan.reduce_link`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

#: the connection kinds a node set may have
KINDS = ("rigid", "averaging")


@dataclass(frozen=True)
class Connection:
    """One connection: the node set's name, its kind, the local nodes of the set (mesh node
    k is local node k + 1), P's link-frame position [m] and P's local node index."""

    name: str
    kind: str
    nodes: tuple[int, ...]
    point: tuple[float, ...]
    node: int


def connections(link) -> tuple[Connection, ...]:
    """The `Connection`s of a meshed link (sorted by set name; () for other links and for
    sets the mesh does not have, which the link's checks report)."""
    table = dict(getattr(link, "connections", None) or ())
    if not table:
        return ()
    mesh = link.link_mesh()
    out = []
    for name in sorted(table):
        nodes = np.asarray(mesh.node_sets.get(name, ()), dtype=np.int64)
        if len(nodes) < 2:
            continue
        p = np.asarray(mesh.points, dtype=float)[nodes].mean(axis=0)
        out.append(Connection(name, str(table[name]), tuple(int(k) + 1 for k in nodes),
                              tuple(float(v) for v in p), mesh.n_nodes + 1 + len(out)))
    return tuple(out)


def connection_transform(x_nodes, n: int, groups, d: int = 2):
    """(T (n + r, n + r) sparse, dependent DOFs, extra DOFs): the constraint transform
    u = T ũ of the connections `groups` over a link of n DOFs (d per node, the mesh's
    dimension: 2 plane, 3 solid; node positions x_nodes (·, d) [m]). The extra DOFs n.. (the
    rotation θ_P of each rigid connection: 1 in the plane, 3 in space) are appended; the
    dependent DOFs' columns are zero (they are removed from ũ: hold them as fixed).

    A rigid connection's rotation is linearized here (u_i = u_P + θ × a_i, a_i = x_i − x_P;
    in the plane θ J a_i): under the Green–Lagrange strain that would stretch the set by
    ½ |θ × a_i|² (the slider-crank rod 30-50 % too stiff), so the reduced link moves the set
    on to its exact rigid motion beyond this transform (`flexlink.elements.reduced_rim`,
    `flexlink.model.rim_plan`); the linear strain model uses the transform as it is."""
    x = np.asarray(x_nodes, dtype=float)
    if d not in (2, 3) or x.shape[1] != d:
        raise ValueError("connections over node sets are offered for plane and solid meshes "
                         "(2 or 3 DOFs per node, the translations)")
    n_rot = 1 if d == 2 else 3
    r = n_rot * sum(g.kind == "rigid" for g in groups)
    n_ext = n + r
    T = sp.lil_matrix((n_ext, n_ext))
    T.setdiag(1.0)
    dependent, extra = [], []
    k_extra = n
    for g in groups:
        P = d * g.node + np.arange(d)
        if g.kind == "rigid":
            th = list(range(k_extra, k_extra + n_rot))
            k_extra += n_rot
            extra += th
            for i in g.nodes:
                lever = _levers(x[i] - np.asarray(g.point))     # ∂u_i/∂θ (d, n_rot)
                for c in range(d):
                    row = d * i + c
                    T[row, row] = 0.0
                    T[row, P[c]] = 1.0
                    for j in range(n_rot):
                        T[row, th[j]] = lever[c, j]
                    dependent.append(row)
        else:
            nodes = list(g.nodes)
            w = 1.0 / len(nodes)
            j = nodes[0]                        # the node whose DOFs are eliminated
            for c in range(d):
                row = d * j + c
                T[row, row] = 0.0
                T[row, P[c]] = 1.0 / w
                for i in nodes[1:]:
                    T[row, d * i + c] = -1.0
                dependent.append(row)
    return T.tocsr(), np.array(sorted(dependent), dtype=int), np.array(extra, dtype=int)


def _levers(a) -> np.ndarray:
    """∂(θ × a)/∂θ = −â (3, 3) in space, J a (2, 1) in the plane, for the arm a [m]."""
    if len(a) == 2:
        return np.array([[-a[1]], [a[0]]])
    return np.array([[0.0, a[2], -a[1]], [-a[2], 0.0, a[0]], [a[1], -a[0], 0.0]])
