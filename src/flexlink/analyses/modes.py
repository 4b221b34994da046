"""Linearized modes about the running state of a mechanism (static equilibrium, steady rotation,
or the quasi-static motion of a driven loop).

The state: where the drives fix every joint coordinate (through the loops' kinematics), the
quasi-static running state at t (`running_state.quasi_static`: joint coordinates, speeds and
accelerations of the driven motion, every link's speed the loop's, the elastic links in
equilibrium with its inertia loads, λ the joints' forces); else the equilibrium of
`static.solve_static` (free joints found at rest, drives at their speed). At zero drive speed
both are the static equilibrium.

M δq̈ + (C + G) δq̇ + K δq = 0 with M, C + G (damping + gyroscopic), K (elastic + geometric +
centrifugal, and with loops the joint forces' own stiffness ∂(Γᵀλ)/∂q) the exact tangents of
Kane's residual (eq 25) at (q, q̇, q̈); loop constraints are eliminated with a null space N of
the constraint Jacobian (δq = N η). A loop driven at speed is a time-varying system: these are
its frozen-time modes at t (the change of N along the motion left out), not a stability
statement over a period.

Two problems are solved and kept together row by row:

- the undamped one, K φ = ω₀² M φ (symmetric parts; ω₀² < 0: statically unstable), which gives
  the rows, their shapes φ (mass-normalized) and ω₀;
- with `gyroscopic` and C + G ≠ 0, the quadratic one, (s² M + s (C + G) + K) ψ = 0, solved as a
  first-order eigenproblem. Each of its roots is paired with the undamped row whose shape it
  matches best (the modal assurance criterion, MAC, maximized over all rows at once by
  `scipy.optimize.linear_sum_assignment`): a complex pair s = −ζω ± iω_d gives the row's natural
  frequency ω = |s|, damped frequency ω_d and ζ; an overdamped mode gives two real roots s₁, s₂
  on one row: ω = √(s₁ s₂), ζ = −(s₁ + s₂)/(2ω) > 1, ω_d = 0.

ζ is set to 0 below what the eigenvalues resolve (|Re s| under ~1e3 ε ‖A‖: an undamped
gyroscopic system gives round-off of either sign, not damping).
"""
from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from ..programs import stored
from ..errors import Remedy, SimulationError
from ..kane.constraints import constraint_jacobian
from ..kane.equations import iteration_matrix
from ..kane.residual import tangent
from ..model.model import Model
from ..runtime import release_programs_if_needed
from .static import solve_static


@dataclass
class ModalResult:
    """Modes, one row each, sorted by natural frequency (of the undamped problem without
    gyroscopic terms; of the full problem with them).

    frequencies: natural frequency ω [rad/s] of each row (|s| of the full problem, ω₀ without
        gyroscopic/damping terms); NaN where the row is unstable.
    omega_squared: ω₀² [rad²/s²] of the row's undamped mode K φ = ω₀² M φ (negative:
        statically unstable).
    undamped_frequencies: ω₀ [rad/s] (NaN where ω₀² < 0).
    damped_frequencies: ω_d [rad/s] (Im s; 0 for an overdamped row).
    damping_ratio: ζ [-] (0 below the resolution of the eigenvalues; > 1 overdamped).
    shapes: (n_full, n_modes) the undamped mode shapes φ in full coordinates (zero on
        prescribed ones), mass-normalized (φᵀ M φ = 1).
    complex_shapes: (n_full, n_modes) the displacement part of the full problem's ψ paired
        with each row (None without gyroscopic/damping terms).
    M, C, K: the matrices (free coordinates, constraints eliminated).
    q, qd, qdd: (n_full,) the state linearized about (coordinates, speeds, accelerations);
        equilibrium: what that state is, in words.
    gyroscopic: whether the velocity terms were included.
    """

    frequencies: np.ndarray
    omega_squared: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    undamped_frequencies: np.ndarray | None = None
    damped_frequencies: np.ndarray | None = None
    complex_shapes: np.ndarray | None = None
    q: np.ndarray | None = None
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    equilibrium: str = ""
    gyroscopic: bool = True

    @property
    def n_modes(self) -> int:
        return int(self.frequencies.size)


@stored("modes_tangent")
def _tangent(model, q, qd, qdd, lam, t, weights):
    """One compiled program for the three matrices: cK K + cC C + cM M at (q, q̇, q̈, t) over
    the free coordinates, K with the constraint forces' own stiffness ∂(Γᵀλ)/∂q."""
    if model.top.n_constraints:
        nf = model.top.n_free
        return iteration_matrix(model, q, qd, qdd, lam, t, weights[0], weights[1],
                                weights[2])[:nf, :nf]
    free = np.asarray(model.top.free, dtype=np.int32)
    return tangent(model, q, qd, qdd, t, weights[0], weights[1], weights[2])[free]


@stored("modes_gamma")
def _gamma(model, q):
    return constraint_jacobian(model, q)


def _matrices(model, q, qd, qdd, lam, t):
    """(M, C, K) over the free coordinates and Γ (n_c, n_full) at the state."""
    args = (model, jnp.asarray(q), jnp.asarray(qd), jnp.asarray(qdd), jnp.asarray(lam),
            jnp.asarray(t, dtype=float))
    m, c, k = (np.asarray(_tangent(*args, jnp.asarray(w, dtype=float)))
               for w in ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)))
    return m, c, k, np.asarray(_gamma(model, jnp.asarray(q)))


def mac(a, b, M=None) -> np.ndarray:
    """Modal assurance criterion between two sets of shapes (columns of a (n, p) and b (n, r),
    real or complex): |aᵢᴴ W bⱼ|² / ((aᵢᴴ W aᵢ)(bⱼᴴ W bⱼ)), W = M (default identity). 1: the
    same shape up to scale, 0: orthogonal. Returns (p, r)."""
    a, b = np.atleast_2d(np.asarray(a)), np.atleast_2d(np.asarray(b))
    if a.shape[0] != b.shape[0]:
        raise ValueError(f"shapes of different length: {a.shape[0]} and {b.shape[0]} "
                         "coordinates (compare modes of the same model)")
    w = np.eye(a.shape[0]) if M is None else np.asarray(M)
    cross = np.abs(a.conj().T @ w @ b) ** 2
    na = np.real(np.einsum("ip,ij,jp->p", a.conj(), w, a))
    nb = np.real(np.einsum("ir,ij,jr->r", b.conj(), w, b))
    return cross / np.maximum(np.outer(na, nb), 1e-300)


def _pair(phi, mr, s, psi, tol_re):
    """Rows of the full problem's roots s (first-order eigenvalues with their displacement
    parts psi) matched to the undamped shapes phi: (ω, ω_d, ζ, unstable, ψ per row)."""
    import scipy.optimize   # here, not at import: a run that computes no modes needs no SciPy
    n = phi.shape[1]
    scale = 1.0 + np.abs(s)
    cplx = np.nonzero(s.imag > 1e-9 * scale)[0]
    real = np.nonzero(np.abs(s.imag) <= 1e-9 * scale)[0]
    w, wd, zeta = np.full(n, np.nan), np.zeros(n), np.zeros(n)
    unstable = np.zeros(n, dtype=bool)
    shapes = np.zeros((psi.shape[0], n), dtype=complex)
    m = mac(phi, psi, mr)
    taken = np.zeros(n, dtype=bool)
    if cplx.size:
        rows, cols = scipy.optimize.linear_sum_assignment(-m[:, cplx])
        for r, c in zip(rows, cplx[cols]):
            w[r], wd[r] = abs(s[c]), s[c].imag
            zeta[r] = -s[c].real / abs(s[c]) if abs(s[c].real) > tol_re else 0.0
            unstable[r] = s[c].real > tol_re
            shapes[:, r] = psi[:, c]
            taken[r] = True
    free_rows = np.nonzero(~taken)[0]
    if free_rows.size and real.size:
        # every remaining row takes (up to) two real roots: an overdamped pair
        dup = np.repeat(free_rows, 2)
        rows, cols = scipy.optimize.linear_sum_assignment(-m[np.ix_(dup, real)])
        got: dict[int, list[int]] = {}
        for r, c in zip(dup[rows], real[cols]):
            got.setdefault(int(r), []).append(int(c))
        for r, cs in got.items():
            roots = np.sort(s[cs].real)
            shapes[:, r] = psi[:, cs[0]]
            unstable[r] = bool(np.any(roots > tol_re))
            if len(roots) == 2 and np.all(roots < -tol_re):
                w[r] = np.sqrt(roots[0] * roots[1])
                zeta[r] = -(roots[0] + roots[1]) / (2.0 * w[r])
            else:                        # a rigid-body (zero) mode, or a single root
                w[r] = float(np.min(np.abs(roots)))
                zeta[r] = 0.0
    return w, wd, zeta, unstable, shapes


def _equilibrium(model: Model, t: float):
    """The state (q, q̇, q̈, λ, what) to linearize about: the quasi-static running state at t
    where the drives fix every joint coordinate (through the loops), else the equilibrium of
    `solve_static` at t; refused with a clear message where the model has none."""
    from .assembly import assemble
    from .initial_state import dependent_coordinates
    from .running_state import quasi_static

    q0, qd0 = assemble(model, t) if model.top.n_constraints else (model.p.q0, model.p.qd0)
    _, held = dependent_coordinates(model, np.asarray(q0))
    moving = any(abs(float(v)) > 0 for v in np.asarray(_drive_speeds(model, t)))
    try:
        if not held:
            st = quasi_static(model, t, q0, qd0)
            how = (f"running_state.quasi_static, {st.iterations} Newton iterations, residual "
                   f"{st.residual:.2e}")
            if not moving:
                what = f"static equilibrium at t = {t:g} s (drives at rest: {how})"
            elif model.top.n_constraints:
                what = (f"quasi-static running state at t = {t:g} s (joint motion from the "
                        "drives through the loops' kinematics, elastic links in equilibrium "
                        f"with its inertia loads: {how})")
            else:
                what = (f"steady state at t = {t:g} s with the drives at their speed (rotating "
                        f"frame, the drives' accelerations included: {how})")
            return st.q, st.qd, st.qdd, st.lam, what
        st = solve_static(model, t)
    except SimulationError as exc:
        raise SimulationError(
            f"modes need an equilibrium to linearize about, and none was found at t = {t:g} s "
            f"({exc.args[0] if exc.args else exc})", time=t,
            remedies=[Remedy("a free joint with nothing to hold it under a load (a mechanism "
                             "that moves on its own) has no equilibrium: hold it with a drive or "
                             "a spring (joint_load stiffness), or remove the load"),
                      Remedy("linearize about a state you choose: "
                             "flexlink.modes(model, q=...)")]) from None
    spinning = any(abs(float(v)) > 0 for v in np.asarray(st.qd)[list(model.top.prescribed)])
    what = (f"steady state at t = {t:g} s with the drives at their speed (rotating frame)"
            if spinning else f"static equilibrium at t = {t:g} s")
    return st.q, st.qd, np.zeros_like(st.q), st.lam, (
        f"{what}: solve_static, {st.iterations} Newton iterations, residual "
        f"{st.residual:.2e}")


def _drive_speeds(model: Model, t: float):
    """The prescribed coordinates' speeds at t [rad/s or m/s]."""
    from .static import equilibrium_motion

    qd, _ = equilibrium_motion(model, jnp.asarray(t, dtype=float), "drives")
    return np.asarray(qd)[list(model.top.prescribed)]


def modes(model: Model, t: float = 0.0, *, q=None, gyroscopic: bool = True,
          n_modes: int | None = None) -> ModalResult:
    """Natural frequencies, damping ratios and mode shapes linearized about the equilibrium at
    time t (module doc).

    Args:
        model: compiled model (drives at constant speed give the steady rotating state).
        t: time [s] of the drive state; q: state (n_full,) to linearize about (default: the
            equilibrium from `solve_static`; refused with a `SimulationError` where there is
            none).
        gyroscopic: include the velocity-proportional (Coriolis, gyroscopic and damping) terms;
            without them the frequencies are those of K φ = ω² M φ.
        n_modes: keep the lowest n_modes (default all).
    Returns:
        `ModalResult`, one row per mode.
    """
    import scipy.linalg

    release_programs_if_needed()
    if q is None:
        q, qd, qdd, lam, what = _equilibrium(model, t)
    else:
        q = np.asarray(q, dtype=float)
        qd, qdd, lam = np.zeros_like(q), np.zeros_like(q), np.zeros(model.top.n_constraints)
        what = f"the given state at t = {t:g} s (speeds zero)"
    free = np.asarray(model.top.free)
    m, c, k, gam = _matrices(model, q, qd, qdd, lam, t)
    nsp = (scipy.linalg.null_space(gam[:, free]) if model.top.n_constraints
           else np.eye(free.size))
    mr, cr, kr = (nsp.T @ x @ nsp for x in (m, c, k))
    ms = 0.5 * (mr + mr.T)
    w2, phi = scipy.linalg.eigh(0.5 * (kr + kr.T), ms)      # φᵀ M φ = 1
    w0 = np.where(w2 >= 0, np.sqrt(np.abs(w2)), np.nan)
    n = mr.shape[0]
    if gyroscopic and np.any(cr != 0):
        a = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(mr, kr), -np.linalg.solve(mr, cr)]])
        s, sv = scipy.linalg.eig(a)
        tol_re = 1e3 * np.finfo(float).eps * np.linalg.norm(a, 2)
        freq, wd, zeta, unstable, psi = _pair(phi, ms, s, sv[:n], tol_re)
        order = np.argsort(freq)
        freq = np.where(unstable, np.nan, freq)
        cshapes = psi
    else:
        order = np.arange(n)
        freq, wd, zeta, cshapes = w0.copy(), w0.copy(), np.zeros(n), None
    pick = order if n_modes is None else order[:n_modes]

    def full(x):
        out = np.zeros((model.top.n_full, x.shape[1]), dtype=x.dtype)
        out[free] = nsp @ x
        return out

    return ModalResult(frequencies=freq[pick], omega_squared=w2[pick],
                       damping_ratio=zeta[pick], shapes=full(phi[:, pick]), M=mr, C=cr, K=kr,
                       undamped_frequencies=w0[pick], damped_frequencies=wd[pick],
                       complex_shapes=None if cshapes is None else full(cshapes[:, pick]),
                       q=np.asarray(q), qd=np.asarray(qd), qdd=np.asarray(qdd),
                       equilibrium=what,
                       gyroscopic=bool(gyroscopic and np.any(cr != 0)))
