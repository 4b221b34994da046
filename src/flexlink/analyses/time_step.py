"""Is the time step small enough to follow the mesh's modes? An element-level bound, before
stepping.

The highest natural frequency of an assembled, constrained finite-element model is bounded by
the highest natural frequency of its elements taken one by one, free (Irons & Treharne 1971;
the Rayleigh quotient of the assembly is a weighted mean of the elements' quotients, and
constraints, joints and attached rigid masses restrict or add to the mass only). So

    ω_max ≤ max_e ω_max(K_e, M_e),   K_e = ∂²U_e/∂u²,  M_e = ∂²T_e/∂u̇²  (at u = 0, at rest),

both from the element family's own energy kernels (any family, no assembly, no compiled step),
and T_min = 2π/ω_max is the shortest period the mesh represents. For uniform meshes the bound is
close (within a factor 2, typically a few %). Spin stiffening adds to ω_max only by terms of
the order of the spin rate, small beside the element frequencies.

A step dt above T_min does not follow those modes: generalized-α stays stable, damps them by
the spectral radius ρ∞ (ρ∞ = 1: they keep their energy but ring at an aliased frequency).
That is the usual and right choice where they carry no energy of interest (axial modes of a
bending problem). With ρ∞ < 1 that damping is the integrator's purpose (generalized-α damps the
modes above the step's Nyquist frequency on purpose), so `time_step_note` is silent; only at
ρ∞ = 1, where those modes keep their energy and ring at an aliased frequency, does `run` say so
before stepping, so that the choice is a conscious one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..model.model import Model
from ..programs import stored


@dataclass(frozen=True)
class HighestMode:
    """The element-level bound on a model's highest natural frequency: omega [rad/s] (its
    upper bound), period = 2π/omega [s] (a lower bound of the shortest period), link (the
    elastic link whose element gives it) and element (its index within that link)."""

    omega: float
    period: float
    link: str
    element: int


@stored("element_matrices")
def _element_matrix_program(fam, data, formulation: str):
    """(K, M) of every element of a family (element data → stacked matrices), free, at u = 0,
    at rest; one program per family, formulation and mesh size, kept on disk."""
    n = fam.nodes_per_element * fam.dofs_per_node

    def one(el):
        z = jnp.zeros(n)
        K = jax.hessian(lambda u: fam.strain_energy(el, u, formulation))(z)
        d = fam.dim
        M = jax.hessian(lambda ud: fam.kinetic_energy(el, jnp.eye(d), jnp.zeros(3 * (d - 1)),
                                                      z, ud))(z)
        return K, M

    return jax.vmap(one)(data)


def _element_matrices(fam, data, formulation: str):
    """(K (n_e, m, m), M (n_e, m, m)) of a family's elements, free, at u = 0, at rest."""
    K, M = _element_matrix_program(fam, data, formulation)
    return np.asarray(K), np.asarray(M)


def _largest_generalized_eigenvalue(k, m) -> float:
    """The largest λ of K φ = λ M φ for symmetric K and symmetric positive definite M (by the
    Cholesky factor M = L Lᵀ: the eigenvalues of L⁻¹ K L⁻ᵀ; numpy only, so a run does not
    import SciPy). Raises LinAlgError when M is not positive definite."""
    ell = np.linalg.cholesky(m)
    a = np.linalg.solve(ell, np.linalg.solve(ell, k).T)
    return float(np.linalg.eigvalsh(0.5 * (a + a.T))[-1])


def highest_mode(model: Model) -> HighestMode | None:
    """The element-level bound on the highest natural frequency of `model` (module doc); None
    for a model without elastic links or a rigid formulation."""
    top = model.top
    if top.formulation == "rigid" or not top.links:
        return None
    best = None
    for f, ft in enumerate(top.families):
        K, M = _element_matrices(ft.kernel, model.p.elements[f], top.formulation)
        for e in range(K.shape[0]):
            k = 0.5 * (K[e] + K[e].T)
            m = 0.5 * (M[e] + M[e].T)
            if not (np.all(np.isfinite(k)) and np.all(np.isfinite(m))):
                continue
            try:
                lam = _largest_generalized_eigenvalue(k, m)
            except (np.linalg.LinAlgError, ValueError):   # a massless element: no bound
                continue
            if lam > 0 and (best is None or lam > best[0]):
                best = (float(lam), f, e)
    if best is None:
        return None
    lam, f, e = best
    link = next(lk for lk in top.links if lk.family == f and lk.elem0 <= e < lk.elem0 + lk.n_elem)
    omega = math.sqrt(lam)
    return HighestMode(omega, 2.0 * math.pi / omega, link.name, e - link.elem0)


def time_step_note(model: Model, dt: float, rho_inf: float = 1.0) -> str | None:
    """A warning text when the step `dt` [s] is above the shortest period the mesh of `model`
    represents (`highest_mode`) and the integrator does not damp those modes (ρ∞ = `rho_inf`
    ≥ 1: they ring aliased), saying what that means and how to change it; None when dt
    resolves every mode, the model has none, or ρ∞ < 1 damps the unresolved modes numerically
    on purpose (module doc)."""
    if rho_inf < 1.0:
        return None
    hm = highest_mode(model)
    if hm is None or dt <= hm.period:
        return None
    f_dt = 1.0 / (10.0 * dt)
    return (f"dt = {dt:.3g} s is above the period of the highest mode the mesh resolves "
            f"({hm.period:.3g} s, {hm.omega / (2 * math.pi):.4g} Hz, from element {hm.element} "
            f"of {hm.link!r}): modes above about {f_dt:.3g} Hz (10 steps per period) are not "
            "followed, and with rho_inf = 1 they are not damped either but aliased: they ring "
            "at a wrong frequency. To damp them numerically give rho_inf < 1 (e.g. 0.9); to "
            f"follow every mode use dt <= {hm.period / 10:.2g} s or longer elements")
