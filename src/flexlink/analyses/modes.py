"""Linearized modes about an equilibrium (static, or steady with drives at constant speed).

M δq̈ + (C + G) δq̇ + K δq = 0 with M, C + G (damping + gyroscopic), K (elastic + geometric +
centrifugal) the exact tangents of Kane's residual; loop constraints are eliminated with a null
space of the constraint Jacobian.
"""
from __future__ import annotations

from dataclasses import dataclass

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import scipy.linalg

from ..kane.constraints import constraint_jacobian
from ..kane.residual import tangent
from ..model.model import Model
from .static import solve_static
from ..runtime import release_programs_if_needed


@dataclass
class ModalResult:
    """Modes sorted by frequency.

    frequencies: ω [rad/s] (n_modes,); NaN where the mode is unstable (see `omega_squared`).
    omega_squared: ω² [rad²/s²] of the undamped, non-gyroscopic problem K x = ω² M x
        (negative: the state is statically unstable, the frequency is imaginary).
    damping_ratio: ζ per mode (with gyroscopic/damping terms; 0 without).
    shapes: (n_full, n_modes) mode shapes in full coordinates (zero on prescribed ones).
    M, C, K: the matrices (free coordinates, constraints eliminated).
    """

    frequencies: np.ndarray
    omega_squared: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray


@eqx.filter_jit
def _matrices(model, q, qd, t):
    zero = jnp.zeros_like(q)
    m = tangent(model, q, qd, zero, t, 0.0, 0.0, 1.0)
    c = tangent(model, q, qd, zero, t, 0.0, 1.0, 0.0)
    k = tangent(model, q, qd, zero, t, 1.0, 0.0, 0.0)
    return m, c, k, constraint_jacobian(model, q)


def modes(model: Model, t: float = 0.0, *, q=None, gyroscopic: bool = True,
          n_modes: int | None = None) -> ModalResult:
    """Natural frequencies and mode shapes linearized about the equilibrium at time t.

    Args:
        model: compiled model (drives at constant speed give the steady rotating state).
        t: time [s] of the drive state; q: state (n_full,) to linearize about (default: the
            equilibrium from `solve_static`).
        gyroscopic: include the velocity-proportional (Coriolis and damping) terms; without
            them the frequencies are those of K x = ω² M x.
        n_modes: keep the lowest n_modes (default all).
    Returns:
        `ModalResult`.
    """
    release_programs_if_needed()
    if q is None:
        st = solve_static(model, t)
        q, qd = st.q, st.qd
    else:
        qd = np.asarray(model.p.qd0) * 0
    free = np.asarray(model.top.free)
    m, c, k, gam = (np.asarray(x) for x in _matrices(model, jnp.asarray(q), jnp.asarray(qd),
                                                      jnp.asarray(t, dtype=float)))
    m, c, k = m[free], c[free], k[free]
    if model.top.n_constraints:
        nsp = scipy.linalg.null_space(gam[:, free])
    else:
        nsp = np.eye(free.size)
    mr, cr, kr = (nsp.T @ x @ nsp for x in (m, c, k))
    ks = 0.5 * (kr + kr.T)
    w2, vecs = scipy.linalg.eigh(ks, 0.5 * (mr + mr.T))
    if gyroscopic and np.any(cr != 0):
        n = mr.shape[0]
        a = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(mr, kr), -np.linalg.solve(mr, cr)]])
        s, sv = scipy.linalg.eig(a)
        keep = s.imag >= -1e-9 * (1 + np.abs(s))
        s, sv = s[keep], sv[:n, keep]
        order = np.argsort(np.abs(s))
        s, sv = s[order], sv[:, order]
        freq = np.abs(s)
        zeta = np.where(freq > 0, -s.real / np.maximum(freq, 1e-300), 0.0)
        unstable = s.real > 1e-9 * (1 + freq)
        freq = np.where(unstable, np.nan, freq)
        shapes_r = np.real(sv)
        # one entry per conjugate pair
        if freq.size > n:
            freq, zeta, shapes_r = freq[:n], zeta[:n], shapes_r[:, :n]
    else:
        freq = np.where(w2 >= 0, np.sqrt(np.abs(w2)), np.nan)
        zeta = np.zeros_like(freq)
        shapes_r = vecs
    shapes = np.zeros((model.top.n_full, shapes_r.shape[1]))
    shapes[free] = nsp @ shapes_r
    if n_modes is not None:
        freq, zeta, shapes, w2 = freq[:n_modes], zeta[:n_modes], shapes[:, :n_modes], w2[:n_modes]
    return ModalResult(freq, w2, zeta, shapes, mr, cr, kr)
