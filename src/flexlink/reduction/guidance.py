"""Guidance for a reduced link: how many modes, how much of the rigid-body mass and of a load
the basis carries, and an a-posteriori check of its frequencies against the full model.

The mode-count rule (modes_for_frequency): keep every normal mode below `factor` times the
highest load frequency, factor 2 by default. Why 2: a mode of frequency f_j driven at f < f_j
responds with the dynamic amplification 1/(1 − r²), r = f/f_j; a mode left out answers
statically (it is carried, to first order, by the static part of the basis: the constraint
modes of Craig–Bampton), so truncating at f_j = 2 f leaves out at most r²/(1 − r²) = 1/3 of the
*dynamic excess* of modes that are themselves above the load band; at 1.5 f it is 0.8. The
practitioners' range (1.5–3 × the highest excitation frequency, quoted in FE vendors' modal
guides) brackets it; the a-posteriori check and `load_representation` say whether the pick is
enough for a given link and load.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .craig_bampton import (RIGID_TOL, ReducedBasis, _dofs, _lambda_scale, _lu, _matrix,
                            _pair, free_interface)

#: default factor of modes_for_frequency: modes up to 2 × the highest load frequency
FREQUENCY_FACTOR = 2.0
#: default limit of the static load-representation error (energy norm) before a warning
LOAD_ERROR_LIMIT = 0.01


def modes_for_frequency(frequencies_hz, f_load_hz, factor: float = FREQUENCY_FACTOR) -> int:
    """The number of normal modes to keep: those with frequency ≤ factor × the highest load
    frequency. Takes the candidate modes' frequencies [Hz] (any order; rigid-body modes
    excluded), the load frequency or frequencies [Hz] (a scalar or the spectrum's lines:
    the highest counts) and the factor (default 2, see the module text). Returns an int."""
    f = np.asarray(frequencies_hz, float).ravel()
    fl = np.asarray(f_load_hz, float).ravel()
    if fl.size == 0 or not np.all(np.isfinite(fl)) or np.any(fl < 0):
        raise ValueError(f"f_load_hz = {f_load_hz!r}: give the load frequencies [Hz], ≥ 0")
    if not factor >= 1:
        raise ValueError(f"factor = {factor}: give a factor ≥ 1 (2 is the default)")
    return int(np.sum(f <= factor * fl.max()))


@dataclass(frozen=True, eq=False)
class Participation:
    """Modal participation of normal modes in rigid-body directions d_r.

    Attributes (m modes, r directions):
        gamma: (m, r) participation factors Γ_jr = φ_jᵀ M d_r / φ_jᵀ M φ_j.
        effective_mass: (m, r) m_jr = (φ_jᵀ M d_r)² / φ_jᵀ M φ_j [kg, or kg m² for a
            rotation]: the mass the mode carries when its support is driven along d_r.
        total: (r,) the sum of m_jr over the complete set of modes on the support I:
            g_Iᵀ M_II⁻¹ g_I with g = M d_r (for Craig–Bampton modes: the mass the interior
            moves with the interface; with a lumped mass, the interior's mass).
        rigid_mass: (r,) d_rᵀ M d_r, the whole link's mass (inertia) in direction r.
        fraction: (m, r) effective_mass / total; cumulative: its running sum over the modes.
    """

    gamma: np.ndarray
    effective_mass: np.ndarray
    total: np.ndarray
    rigid_mass: np.ndarray
    fraction: np.ndarray
    cumulative: np.ndarray


def planar_rigid_directions(xy, *, rotation_dof: bool = True, origin=(0.0, 0.0)) -> np.ndarray:
    """Rigid-body displacement fields of a planar link: columns x and y translation and the
    rotation about z through `origin`, for nodes at `xy` [m] (n_nodes, 2) whose DOFs are
    (u_x, u_y, θ) per node (rotation_dof) or (u_x, u_y) (plane-stress nodes). A unit rotation
    moves a node by (−(y − y0), x − x0) and turns θ by 1. Returns (n_dofs, 3)."""
    xy = np.asarray(xy, float).reshape(-1, 2) - np.asarray(origin, float)
    per = 3 if rotation_dof else 2
    D = np.zeros((xy.shape[0] * per, 3))
    D[0::per, 0] = 1.0
    D[1::per, 1] = 1.0
    D[0::per, 2], D[1::per, 2] = -xy[:, 1], xy[:, 0]
    if rotation_dof:
        D[2::per, 2] = 1.0
    return D


def spatial_rigid_directions(xyz, *, rotation_dofs: bool = True) -> np.ndarray:
    """Rigid-body displacement fields of a spatial link: columns the x, y, z translations and
    the rotations about the x, y, z axes through the link frame's origin, for nodes at `xyz`
    [m] (n_nodes, 3) whose DOFs are (u_x, u_y, u_z, θ_x, θ_y, θ_z) per node (rotation_dofs, a
    beam) or (u_x, u_y, u_z) (solid nodes). A unit rotation about e_k moves a node by
    e_k × x (and turns θ_k by 1). Returns (n_dofs, 6)."""
    xyz = np.asarray(xyz, float).reshape(-1, 3)
    per = 6 if rotation_dofs else 3
    D = np.zeros((xyz.shape[0] * per, 6))
    for k in range(3):
        D[k::per, k] = 1.0
        e = np.eye(3)[k]
        rot = np.cross(e, xyz)
        for a in range(3):
            D[a::per, 3 + k] = rot[:, a]
        if rotation_dofs:
            D[3 + k::per, 3 + k] = 1.0
    return D


def _normal_modes(basis_or_phi, support, n):
    if isinstance(basis_or_phi, ReducedBasis):
        b = basis_or_phi
        start = b.n_constraint + b.n_rigid
        phi = b.phi[:, start:start + b.n_normal]
        if support is None:
            support = np.setdiff1d(np.arange(n), np.concatenate([b.boundary, b.fixed]))
        return phi, support
    phi = np.asarray(basis_or_phi, float)
    return phi, np.arange(n) if support is None else _dofs(support, n, "support")


def participation(M, phi_modes, directions, *, support=None) -> Participation:
    """Participation factors and effective masses of normal modes in rigid directions.

    Takes: M (n, n) the link's mass matrix [kg...]; `phi_modes`: a ReducedBasis (its normal
    modes are taken, and its interior as the support) or an (n, m) array of modes; the
    (n, r) rigid-body fields `directions` (e.g. planar_rigid_directions); `support`: the DOFs
    the modes live on (default: a basis's interior, else all DOFs). Returns a Participation;
    its `cumulative` fraction tends to 1 as the modes complete the support. Free-free elastic
    modes carry no rigid mass (they are M-orthogonal to the rigid modes): use it on
    constrained (Craig–Bampton or reference-constrained) modes."""
    M = _matrix(M, "M")
    n = M.shape[0]
    phi, I = _normal_modes(phi_modes, support, n)
    D = np.asarray(directions, float)
    D = D[:, None] if D.ndim == 1 else D
    if D.ndim != 2 or D.shape[0] != n:
        raise ValueError(f"directions is {D.shape}: give (n, r) = ({n}, r) rigid fields "
                         "(planar_rigid_directions)")
    if phi.shape[0] != n:
        raise ValueError(f"the modes have {phi.shape[0]} rows, M has {n}: give modes over all "
                         "the link's DOFs")
    G = M @ D                                                   # g_r = M d_r
    L = phi.T @ G
    mj = np.einsum("ij,ij->j", phi, M @ phi)
    m_eff = L**2 / mj[:, None]
    M_II = M[I][:, I]
    total = np.einsum("ir,ir->r", G[I], _lu(M_II, "M is singular on the modes' support: "
                                            "give a consistent mass").solve(G[I]))
    frac = m_eff / np.where(total > 0, total, np.inf)          # a massless direction: 0
    return Participation(gamma=L / mj[:, None], effective_mass=m_eff, total=total,
                         rigid_mass=np.einsum("ir,ir->r", D, M @ D), fraction=frac,
                         cumulative=np.cumsum(frac, axis=0))


def acceleration_load(M, direction, a: float = 1.0) -> np.ndarray:
    """Inertia load of a uniform acceleration a [m/s²] (or [rad/s²] for a rotation field)
    along the rigid field `direction` (n,): f = −a M d [N...] (d'Alembert)."""
    return -a * (_matrix(M, "M") @ np.asarray(direction, float))


def planar_positions(xy, *, rotation_dof: bool = True) -> np.ndarray:
    """The DOF vector of the nodes' positions [m]: x at u_x, y at u_y, 0 at θ (per-node DOFs
    (u_x, u_y, θ) with rotation_dof, else (u_x, u_y)); the field a spin's load acts on."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    per = 3 if rotation_dof else 2
    r = np.zeros(xy.shape[0] * per)
    r[0::per], r[1::per] = xy[:, 0], xy[:, 1]
    return r


def spin_load(M, positions, omega: float) -> np.ndarray:
    """Centrifugal load of a steady spin ω [rad/s] about the link frame's z axis through its
    origin: f = ω² M r [N...], r (n,) the DOFs' positions (planar_positions)."""
    return omega**2 * (_matrix(M, "M") @ np.asarray(positions, float))


def load_representation(K, basis, f, *, fixed=None) -> float:
    """The fraction of a load f [N...] (n,) the basis misses, as the static response error
    ||u − u_r||_K / ||u||_K with u = K⁻¹ f (the fixed DOFs removed) and u_r = Φ (ΦᵀKΦ)⁻¹ Φᵀ f
    the Ritz solution in the basis. Takes K (n, n), a ReducedBasis (its fixed DOFs used) or
    an (n, m) array with `fixed`, and f. Returns the dimensionless error (0: represented
    exactly); callers warn above LOAD_ERROR_LIMIT (1 %, see check_load)."""
    K = _matrix(K, "K")
    n = K.shape[0]
    if isinstance(basis, ReducedBasis):
        phi, fx = basis.phi, basis.fixed
    else:
        phi, fx = np.asarray(basis, float), _dofs(fixed, n, "fixed")
    fr = np.setdiff1d(np.arange(n), fx)
    f = np.asarray(f, float).ravel()
    if f.shape != (n,) or not np.all(np.isfinite(f)):
        raise ValueError(f"f must be a finite load over the link's {n} DOFs, got {f.shape}")
    K_ff = K[fr][:, fr]
    lu = _lu(K_ff, "the link floats (K singular with the fixed DOFs removed): a static "
                   "response needs the reference condition; give `fixed`")
    u = lu.solve(f[fr])
    P = phi[fr]
    q = np.linalg.solve(P.T @ (K_ff @ P), P.T @ f[fr])
    e = u - P @ q
    uKu = u @ (K_ff @ u)
    return 0.0 if uKu <= 0 else float(np.sqrt(max(e @ (K_ff @ e), 0.0) / uKu))


def check_load(K, basis, f, *, name: str = "the load", limit: float = LOAD_ERROR_LIMIT,
               fixed=None) -> float:
    """load_representation with a warning (UserWarning naming `name` and the fix) when the
    error exceeds `limit`. Returns the error."""
    err = load_representation(K, basis, f, fixed=fixed)
    if err > limit:
        warnings.warn(f"the reduced basis represents {name} with a static error of "
                      f"{100 * err:.2g} % (> {100 * limit:.2g} %): add normal modes, put the "
                      "loaded DOFs in the boundary, or add the load's static shape to the "
                      "basis", UserWarning, stacklevel=2)
    return err


@dataclass(frozen=True, eq=False)
class APosteriori:
    """Reduced against full frequencies: f_full, f_reduced [Hz] (n_check,) of the lowest
    elastic modes (rigid-body modes excluded in both), rel_error = f_reduced/f_full − 1 (≥ 0
    up to round-off: a Ritz basis bounds each frequency from above)."""

    f_full: np.ndarray
    f_reduced: np.ndarray
    rel_error: np.ndarray


def a_posteriori(K, M, basis: ReducedBasis, n_check: int) -> APosteriori:
    """Compare the lowest `n_check` elastic eigenfrequencies of the reduced model (K_r, M_r)
    with those of the full model (K, M) under the same fixed DOFs. Returns an APosteriori;
    ValueError when the reduced model has fewer than n_check elastic modes."""
    K, M = _pair(K, M)
    n_check = int(n_check)
    fr = np.setdiff1d(np.arange(K.shape[0]), basis.fixed)
    scale = _lambda_scale(K[fr][:, fr], M[fr][:, fr])
    lam = sla.eigh(basis.K_r, basis.M_r, eigvals_only=True)
    lam = lam[lam > RIGID_TOL * scale]
    if lam.size < n_check:
        raise ValueError(f"n_check = {n_check} but the reduced model has {lam.size} elastic "
                         "modes: check fewer or keep more modes")
    f_red = np.sqrt(lam[:n_check]) / (2 * np.pi)
    f_full = free_interface(K, M, n_check, fixed=basis.fixed).frequencies_hz
    return APosteriori(f_full=f_full, f_reduced=f_red, rel_error=f_red / f_full - 1.0)
