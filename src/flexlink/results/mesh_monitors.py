"""Validity monitors of full meshed links (plane-stress and solid elements; `flexlink.results.
monitors` for the checks and their settings): a meshed link has no fibre stress or axial
strain, so its `strain` and `stress` checks use the von Mises stress σ_vm at the Gauss points of
its elements over the saved states:

* ``strain`` — the equivalent strain σ_vm / E against the range of the element family's strain
  measure (`LinkFamily.max_axial_strain`: 1 % for the plane-stress and solid families, whose
  Green–Lagrange strain with a linear law is for moderate strains) or a limit;
* ``stress`` — σ_vm against the link's `yield_strength` or a limit in Pa.

A run that diverged while its Newton iterations still converged (a formulation outside its
range) is caught so: its stresses run to many times the material's strength.
"""
from __future__ import annotations

import numpy as np

from .mesh_fields import _gauss_stresses, meshed_links, von_mises_np
from .solid_fields import _von_mises


def _element_von_mises(g) -> np.ndarray:
    """(n_s, n_e) the largest von Mises stress [Pa] at each element's Gauss points."""
    g = np.asarray(g)
    return (von_mises_np(g) if g.shape[-1] == 3 else _von_mises(g)).max(axis=-1)


def mesh_warnings(sol, strain_limit, stress_limit) -> list:
    """`strain` and `stress` findings (`ValidityWarning`s) of the full meshed links of a
    solution; a limit None switches its check off ('family' / 'yield' or a number)."""
    from .monitors import ValidityWarning, _eng
    model, out, cache = sol.model, [], {}
    t = np.asarray(sol.t, dtype=float)
    for lt in meshed_links(model):
        if strain_limit is None and stress_limit is None:
            break
        if lt.family not in cache:
            cache[lt.family] = _element_von_mises(_gauss_stresses(model, sol.q, lt.family))
        el = slice(lt.elem0, lt.elem0 + lt.n_elem)
        vm = cache[lt.family][:, el]
        data = model.p.elements[lt.family]
        E = np.asarray(data.E)[el]
        it, k = np.unravel_index(int(np.argmax(vm)), vm.shape)
        fam = model.top.families[lt.family].kernel
        lim = fam.max_axial_strain if strain_limit == "family" else strain_limit
        eq = vm / E
        if lim is not None and eq.max() > lim:
            ie, ke = np.unravel_index(int(np.argmax(eq)), eq.shape)
            first = int(np.argmax(np.any(eq > lim, axis=1)))
            where = (f"the range of {fam.name!r} ({100 * lim:.3g} %)" if strain_limit ==
                     "family" else f"the limit monitors.strain = {lim:g}")
            out.append(ValidityWarning(
                "strain", lt.name, float(t[ie]), float(eq[ie, ke]), float(lim), "1",
                f"link {lt.name!r}: equivalent strain σ_vm/E {eq[ie, ke]:.3g} "
                f"({100 * eq[ie, ke]:.3g} %) at t = {t[ie]:.4g} s (element {ke}; above the "
                f"limit from t = {t[first]:.4g} s) exceeds {where}",
                "stiffen the link or reduce its loads; if the deformation grows without "
                "bound the run is unstable: reduce dt, or use formulation = \"coupled\""))
        ys = np.asarray(getattr(data, "yield_strength", np.full(len(E), np.nan)))[el]
        lim = (float(np.nanmin(ys)) if np.isfinite(ys).any() else None) \
            if stress_limit == "yield" else stress_limit
        if lim is not None and vm[it, k] > lim:
            what = "the yield strength" if stress_limit == "yield" else \
                "the limit monitors.stress ="
            out.append(ValidityWarning(
                "stress", lt.name, float(t[it]), float(vm[it, k]), float(lim), "Pa",
                f"link {lt.name!r}: von Mises stress {_eng(vm[it, k], 'Pa')} at t = "
                f"{t[it]:.4g} s (element {k}) exceeds {what} {_eng(lim, 'Pa')}",
                "the link would yield and its elastic model no longer holds: reduce the "
                "loads or drive speeds, or strengthen the link"))
    return out
