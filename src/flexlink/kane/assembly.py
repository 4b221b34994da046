"""Static index maps between element, body, chain and generalized coordinates.

Assembly is written as gathers from zero-padded sources (each generalized coordinate lists
the element slots that contribute to it, padded to the largest count): a gather with static
indices fuses with its neighbours on CPU, where a scatter-add is an operation of its own.
Every map is built once per `Topology` (cached) from its static index tables.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..model.model import Topology
from .chain import chain_plan


@dataclass(frozen=True)
class AssemblyMaps:
    """Index maps of a topology (all NumPy int32 arrays, held as tuples for hashing).

    elem_q: per family (n_e, n_e_dof) indices into q_full of each element's nodal
    coordinates (n_full where a reference condition fixes the slot: read as 0 from a padded
    vector); elem_flat: per family the offset of its elements' nodal forces in the
    concatenation of all families' (n_e · n_e_dof) element nodal forces; nodal_sum (n_full,
    m): per coordinate the positions in that concatenation (padded with its length, read as
    0) whose sum is its elastic generalized force; from_chain (n_full,): the position of each
    coordinate among the chain coordinates (n_c: none); rigid: the pose index of each rigid
    body, in rigid-body order."""

    elem_q: tuple
    elem_flat: tuple[int, ...]
    n_flat: int
    nodal_sum: tuple
    from_chain: tuple
    rigid: tuple

    def arr(self, name: str, f: int | None = None) -> np.ndarray:
        v = getattr(self, name)
        return np.asarray(v if f is None else v[f], dtype=np.int32)


@functools.lru_cache(maxsize=256)
def assembly_maps(top: Topology) -> AssemblyMaps:
    """The `AssemblyMaps` of `top` (cached)."""
    n = top.n_full
    elem_q, offs, contrib, off = [], [], [[] for _ in range(n)], 0
    for ft in top.families:
        eq = ft.node_dof_array()[ft.elem_dof_array()] if ft.n_elem else np.zeros(
            (0, ft.kernel.nodes_per_element * ft.kernel.dofs_per_node), dtype=np.int32)
        elem_q.append(tuple(map(tuple, eq.tolist())))
        offs.append(off)
        for e in range(eq.shape[0]):
            for k in range(eq.shape[1]):
                if eq[e, k] < n:
                    contrib[eq[e, k]].append(off + e * eq.shape[1] + k)
        off += eq.size
    m = max((len(c) for c in contrib), default=0)
    nodal = np.full((n, max(m, 1)), off, dtype=np.int32)
    for i, c in enumerate(contrib):
        nodal[i, :len(c)] = c
    plan = chain_plan(top)
    from_chain = np.full(n, plan.n_c, dtype=np.int32)
    from_chain[np.asarray(plan.cols, dtype=np.int32)] = np.arange(plan.n_c, dtype=np.int32)
    rigid = np.zeros(sum(b.kind == "rigid" for b in top.bodies), dtype=np.int32)
    for i, b in enumerate(top.bodies):
        if b.kind == "rigid":
            rigid[b.index] = i
    return AssemblyMaps(tuple(elem_q), tuple(offs), off, tuple(map(tuple, nodal.tolist())),
                        tuple(from_chain.tolist()), tuple(rigid.tolist()))
