"""How many modes a reduced link needs, and an a-posteriori check of its basis against the full
link (docs/reduction.md).

`suggest_reduction(mech, link, load_frequency_hz)`: the link's fixed-interface modes (its
interface nodes held, where its joints, loads and force elements attach; its root by the
reference condition), the mode count by `flexlink.reduction.guidance.modes_for_frequency`
(every mode below twice the highest load frequency, at least `minimum`), the cumulative
effective-mass fractions of those modes, and the `Reduction` to give the link.

`check_reduction(mech, link)`: the lowest frequencies of the link held by its reference only,
reduced against full, and the share of the inertia loads' static response the basis misses.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..elements.family import FAMILIES
from ..model.reduced_links import (_attachments, base_family, full_layout, full_node,
                                   is_reduced)
from ..model.reduced_plan import full_matrices, reduce_link
from ..reduction.craig_bampton import craig_bampton, free_interface
from ..reduction.guidance import (modes_for_frequency, participation, planar_rigid_directions,
                                  spatial_rigid_directions)
from ..reduction.settings import Reduction


@dataclass(frozen=True)
class ReductionAdvice:
    """The suggestion for one link: reduction (the `Reduction` to use), modes (its count),
    frequencies_hz (the fixed-interface modes looked at, [Hz]), load_frequency_hz (the
    highest load frequency), cumulative_mass (the cumulative effective-mass fraction of the
    modes in the link's x, y and rotation directions, (n, 3)), text (the reasoning)."""

    reduction: Reduction
    modes: int
    frequencies_hz: np.ndarray
    load_frequency_hz: float
    cumulative_mass: np.ndarray
    text: str


def _link_matrices(mech, name: str):
    link = mech.item(name)
    x, conn, fixed = full_layout(link, mech.dim)
    fam = FAMILIES[base_family(link, mech.dim)]
    if getattr(link, "mass_matrix", None) is not None:     # an imported body
        from ..reduction.fe_import import imported_matrices
        K, M, _ = imported_matrices(link, len(x))
    else:
        K, M = full_matrices(fam, fam.element_data(link, x, conn), conn, len(x))
    problems: list = []
    nodes = sorted({k for it, at, side in _attachments(mech, name)
                    if (k := full_node(link, at, mech.dim, problems, it.name, side))})
    d = fam.dofs_per_node
    # connections over node sets: the full link as the reduction sees it, u = T ũ
    from ..model.reduced_plan import _connection_space, _padded
    n = d * len(x)
    T, fixed_t, extra, _ = _connection_space(link, x, n, d, nodes, sorted(fixed))
    K, M = ((T.T @ _padded(A, T.shape[0]) @ T).tocsr() for A in (_padded(K, n),
                                                                 _padded(M, n)))
    bdofs = np.array([d * b + c for b in nodes for c in range(d)] + list(extra), dtype=int)
    return link, fam, x, conn, set(int(k) for k in fixed_t), K, M, nodes, bdofs


def suggest_reduction(mech, link: str, load_frequency_hz, *, factor: float = 2.0,
                      minimum: int = 2, candidates: int = 12) -> ReductionAdvice:
    """The `ReductionAdvice` for link `link` of `mech` under loads up to `load_frequency_hz`
    [Hz] (a number or the spectrum's lines; e.g. the drive speed's first harmonics k Ω/2π):
    every fixed-interface mode below `factor` × that, at least `minimum` (in space `minimum`
    per bending plane: 2 × minimum), never splitting a pair of equal frequencies (a symmetric
    section's two bending planes)."""
    lk, fam, x, conn, fixed, K, M, nodes, bdofs = _link_matrices(mech, link)
    fixed = np.array(sorted(fixed), dtype=int)
    n_int = K.shape[0] - len(fixed) - len(bdofs)
    k = min(candidates, n_int)
    basis = (craig_bampton(K, M, bdofs, k, fixed=fixed) if len(bdofs)
             else free_interface(K, M, k, fixed=fixed))
    f = np.asarray(basis.frequencies_hz)
    f_load = float(np.max(np.asarray(load_frequency_hz, dtype=float)))
    spatial = x.shape[1] == 3
    least = 2 * minimum if spatial else minimum        # in space: `minimum` per bending plane
    n = min(max(least, modes_for_frequency(f, f_load, factor)), len(f))
    while 0 < n < len(f) and f[n] - f[n - 1] <= 1e-6 * f[n]:
        n += 1                                          # never split a pair of equal modes
    dirs = (spatial_rigid_directions(x, rotation_dofs=fam.dofs_per_node == 6)
            if x.shape[1] == 3 else planar_rigid_directions(x, rotation_dof=fam.dofs_per_node
                                                            == 3))
    if len(dirs) < K.shape[0]:          # a rigid connection's θ: the rotation's direction
        extra = np.zeros((K.shape[0] - len(dirs), dirs.shape[1]))
        if x.shape[1] == 3:              # θ_x, θ_y, θ_z per connection
            extra[np.arange(len(extra)), 3 + np.arange(len(extra)) % 3] = 1.0
        else:
            extra[:, -1] = 1.0
        dirs = np.vstack([dirs, extra])
    cum = participation(M, basis, dirs).cumulative
    text = (f"{link}: {len(nodes)} interface node(s); fixed-interface modes "
            f"{', '.join(f'{v:.4g}' for v in f[:6])} Hz; the loads reach {f_load:.4g} Hz, so "
            f"every mode below {factor:g} x {f_load:.4g} Hz = {factor * f_load:.4g} Hz is "
            f"kept, at least {least}{' (two bending planes)' if spatial else ''}: modes = "
            f"{n} (with the modal derivatives of the "
            "constraint modes and the lowest modes, and the inertia load shapes)")
    return ReductionAdvice(Reduction(modes=n), n, f, f_load, np.asarray(cum), text)


def check_reduction(mech, link: str, n_check: int = 4) -> dict:
    """The a-posteriori check of a reduced link of `mech` against its full mesh: {'f_full',
    'f_reduced' [Hz] (n_check lowest, the link held by its reference only), 'rel_error'}."""
    lk, fam, x, conn, fixed, K, M, nodes, bdofs = _link_matrices(mech, link)
    if not is_reduced(lk):
        raise ValueError(f"link {link!r} has no reduction to check")
    red = reduce_link(lk, fam.name, x, conn, full_layout(lk, mech.dim)[2], nodes,
                      lk.reduction)
    free = np.setdiff1d(np.arange(K.shape[0]), np.array(sorted(fixed), dtype=int))
    w_full = sla.eigh(K[free][:, free].toarray(), M[free][:, free].toarray(),
                      eigvals_only=True, subset_by_index=[0, n_check - 1])
    w_red = sla.eigh(red.K[0], red.Mff[0], eigvals_only=True)[:n_check]
    f_full, f_red = np.sqrt(np.abs(w_full)) / (2 * np.pi), np.sqrt(np.abs(w_red)) / (2 * np.pi)
    return {"f_full": f_full, "f_reduced": f_red, "rel_error": f_red / f_full - 1}
