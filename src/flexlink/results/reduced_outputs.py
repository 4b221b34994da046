"""Outputs of reduced links: the full link's nodal displacement field recovered from the shape
amplitudes, u = Φ q (`flexlink.elements.reduced`), and the amplitudes themselves."""
from __future__ import annotations

import numpy as np

from ..model.model import Model


def _link(model: Model, link: str):
    lk = model.top.links[model.names.link(link)]
    if not lk.nodes:
        raise KeyError(f"link {link!r} is not reduced")
    return lk


def reduced_coordinates(model: Model, q_hist, link: str) -> np.ndarray:
    """(n_s, m) the reduced coordinates q of a reduced link over the saved states q_hist
    (n_s, n_full): its interface nodes' displacements, then the shape amplitudes."""
    lk = _link(model, link)
    ft = model.top.families[lk.family]
    d, m = ft.kernel.dofs_per_node, ft.kernel.m
    q = np.concatenate([np.asarray(q_hist), np.zeros((len(q_hist), 1))], axis=1)
    dofs = ft.node_dof_array().reshape(ft.n_nodes, d)[lk.node0:lk.node0 + lk.n_nodes]
    return q[:, dofs.reshape(-1)[d:d + m]]


def recovered_displacements(model: Model, q_hist, link: str) -> np.ndarray:
    """(n_s, n_nodes_full, d) link-frame nodal coordinates of the full link, u = Φ q (a
    rigid connection's set at its exact rigid motion under the Green–Lagrange strain)."""
    lk = _link(model, link)
    ft = model.top.families[lk.family]
    import jax
    from ..elements.reduced_rim import recovered
    el = jax.tree_util.tree_map(lambda a: a[lk.elem0], model.p.elements[lk.family])
    geo = model.top.formulation != "linear"          # rigid connections' sets exact
    u = np.asarray(jax.vmap(lambda q: recovered(el, q, geo))(
        reduced_coordinates(model, q_hist, link)))
    return u.reshape(len(u), lk.full_nodes, ft.kernel.dofs_per_node)
