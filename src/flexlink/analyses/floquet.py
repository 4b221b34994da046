"""Floquet stability of a periodic orbit: the multipliers μ (eigenvalues of the monodromy
matrix Φ(T), x(T) = Φ(T) x(0) for a perturbation x = [δq_I, δq̇_I] of the independent
coordinates), their exponents λ = ln(μ)/T [1/s], mode shapes in full coordinates, the
integrator's share of |μ|, the largest |μ| and a verdict.

    orbit = flexlink.periodic_orbit(model, dt=1e-4)
    res = flexlink.floquet(orbit)
    res.largest, res.verdict, res.algorithmic

The orbit is stable when every |μ| < 1 (asymptotically), unstable when one |μ| > 1.

Algorithmic multipliers. The monodromy is that of the discrete generalized-α map over the
N = T/dt steps of one period, so numerical damping moves |μ|. Two things are reported apart:

- `spurious`: multipliers of the integrator's own pseudo-acceleration state a, where the
  monodromy includes it (layout [q_I, q̇_I, a_I]); they are told from the physical ones by
  their eigenvectors (a spurious mode moves a, and q̇ only by h·γ·a);
- `algorithmic`: for each physical multiplier, the integrator's amplification of a free
  undamped oscillator of that multiplier's frequency over N steps (the ω whose discrete solution turns
  at the multiplier's ω: `continuous_frequency`): the N-th power of
  the generalized-α amplification matrix (`amplification`, from α_m, α_f, β, γ), as the
  monodromy sees it (`algorithmic_factor`: started from a = q̈ for a [q, q̇] monodromy,
  |λ_h(ω dt)|^N of its principal eigenvalue for a [q, q̇, a] one). |μ| / algorithmic is then the physical part of |μ|. At ρ∞ = 1 the
  method has no numerical damping (algorithmic = 1).

The frequency of a multiplier is ω = (|arg μ| + 2πk)/T for the k (Floquet exponents are
defined modulo 2π/T) that lies nearest the mode's own rate |δq̇|/|δq| of its eigenvector.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelError, Problem, SimulationError
from ..integrators.generalized_alpha import GeneralizedAlpha

__all__ = ["FloquetResult", "floquet", "floquet_of_monodromy", "amplification",
           "algorithmic_factor", "continuous_frequency", "verdict_of"]


def amplification(omega_dt: float, rho_inf: float) -> np.ndarray:
    """The 3×3 amplification matrix of the generalized-α method (the integrator's α_m, α_f,
    β, γ from ρ∞) for the free undamped oscillator q̈ + ω² q = 0 at ω·dt (dimensionless),
    acting on (q, dt·q̇, dt²·a). Its principal eigenvalues are the discrete e^{±iω dt}."""
    am, af, beta, gamma = GeneralizedAlpha(rho_inf=rho_inf).coefficients()
    w2 = float(omega_dt) ** 2
    # unknowns (q1, v1, a1) with v = dt q̇, A = dt² a; q̈ = −ω² q:
    # (1 − α_m) A1 + α_m A0 = −(1 − α_f) w² q1 − α_f w² q0
    # q1 = q0 + v0 + (½ − β) A0 + β A1,   v1 = v0 + (1 − γ) A0 + γ A1
    lhs = np.array([[(1 - af) * w2, 0.0, 1 - am],
                    [1.0, 0.0, -beta],
                    [0.0, 1.0, -gamma]])
    rhs = np.array([[-af * w2, 0.0, -am],
                    [1.0, 1.0, 0.5 - beta],
                    [0.0, 1.0, 1 - gamma]])
    return np.linalg.solve(lhs, rhs)


def algorithmic_factor(omega: float, dt: float, steps: int, rho_inf: float, *,
                       restart: bool = True) -> float:
    """The generalized-α amplification of a free undamped oscillator of angular frequency
    ω [rad/s] over N = `steps` steps of dt [s] (1 at ω = 0 and at ρ∞ = 1).

    restart=True (a [q, q̇] monodromy, whose period map starts each period from a = q̈0 as
    every run does): the spectral radius of the 2×2 map (q0, q̇0) → (q_N, q̇_N) of the
    amplification matrix to the N with a0 = −ω² q0; restart=False (a [q, q̇, a] monodromy):
    |λ_h(ω dt)|^N of the principal eigenvalue λ_h."""
    wdt = abs(float(omega)) * float(dt)
    if wdt == 0.0:
        return 1.0
    A = amplification(wdt, rho_inf)
    if restart:
        start = np.array([[1.0, 0.0], [0.0, 1.0], [-wdt * wdt, 0.0]])   # (q, v) → (q, v, A)
        M = np.linalg.matrix_power(A, int(steps))[:2] @ start
        return float(np.max(np.abs(np.linalg.eigvals(M))))
    lam = np.linalg.eigvals(A)
    cplx = lam[np.abs(lam.imag) > 1e-14 * np.abs(lam)]
    if cplx.size:        # the principal pair e^{±iω dt}: the one whose phase is nearest ω dt
        principal = cplx[np.argmin(np.abs(np.abs(np.angle(cplx)) - wdt))]
    else:                # past the bifurcation: the largest real root
        principal = lam[np.argmax(np.abs(lam))]
    return float(abs(principal)) ** int(steps)


def _principal_phase(wdt: float, rho_inf: float) -> float:
    """The phase per step [rad] of the principal root of the amplification matrix at ω dt."""
    lam = np.linalg.eigvals(amplification(wdt, rho_inf))
    return float(np.max(np.abs(np.angle(lam[np.abs(lam.imag) > 0])), initial=0.0))


def continuous_frequency(omega_h: float, dt: float, rho_inf: float) -> float:
    """ω [rad/s] of the free oscillator whose generalized-α solution at step dt [s] turns at
    ω_h [rad/s] (the method lengthens periods): ω_h itself where ω_h dt is past the
    principal roots' range (ω_h dt ≥ 2.5)."""
    from scipy.optimize import brentq

    target = abs(float(omega_h)) * float(dt)
    if target == 0.0 or target >= 2.5:
        return abs(float(omega_h))
    f = lambda x: _principal_phase(x, rho_inf) - target      # noqa: E731
    hi = target
    while f(hi) < 0 and hi < 50 * target:
        hi *= 1.5
    if f(hi) < 0:
        return abs(float(omega_h))
    return brentq(f, target * 0.5, hi, xtol=1e-14 * hi) / float(dt)


def verdict_of(largest: float, tol: float) -> str:
    """'unstable' (|μ|max > 1 + tol), 'stable' (< 1 − tol) or 'marginal' (|μ| = 1 within
    tol: undamped, or a neutral mode)."""
    if not math.isfinite(largest):
        return "unknown (non-finite multipliers)"
    if largest > 1.0 + tol:
        return "unstable"
    if largest < 1.0 - tol:
        return "stable"
    return "marginal"


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers of a periodic orbit (module doc), sorted by |μ| descending.

    multipliers (m,) complex; exponents (m,) complex λ = ln(μ)/T [1/s] with the imaginary part
    the frequency ω [rad/s] chosen as in the module doc; frequency_hz, damping_ratio (m,);
    modes (2·n_full, m) complex: [δq; δq̇] of each multiplier in full coordinates (prescribed
    coordinates 0, loops' dependent ones from Γ δq = 0), each scaled to max |·| = 1 of its δq
    (or δq̇ where δq is 0); algorithmic (m,): the integrator's amplification at each
    multiplier's frequency over N steps; physical_modulus (m,) = |μ| / algorithmic;
    spurious (k,) complex: the multipliers of the integrator's pseudo-acceleration state
    (empty where the monodromy has none); largest: max |μ| of the physical multipliers;
    verdict: 'stable' | 'unstable' | 'marginal'; period [s], dt [s], steps_per_period N,
    rho_inf, tol; coordinates: indices of the independent coordinates in q_full."""

    multipliers: np.ndarray
    exponents: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    modes: np.ndarray
    algorithmic: np.ndarray
    physical_modulus: np.ndarray
    spurious: np.ndarray
    largest: float
    verdict: str
    period: float
    dt: float
    steps_per_period: int
    rho_inf: float
    tol: float
    coordinates: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @property
    def stable(self) -> bool:
        """True where the verdict is 'stable' (every physical |μ| < 1 − tol)."""
        return self.verdict == "stable"

    def summary(self) -> str:
        """Lines for a console: largest |μ|, verdict, ρ∞, N, the algorithmic part."""
        alg = self.algorithmic[0] if self.algorithmic.size else 1.0
        lines = [f"largest |μ| = {self.largest:.9g}: {self.verdict} (tolerance {self.tol:g})",
                 f"integrator: rho_inf = {self.rho_inf:g}, {self.steps_per_period} steps per "
                 f"period (dt = {self.dt:.6g} s, T = {self.period:.6g} s); its own damping of "
                 f"the largest multiplier's frequency over a period: {alg:.9g}"]
        if self.spurious.size:
            lines.append(f"spurious (pseudo-acceleration) multipliers, left out: max |μ| = "
                         f"{np.max(np.abs(self.spurious)):.3e}")
        return "\n".join(lines)

    def table(self) -> list[dict]:
        """One dict per physical multiplier: mu (complex), modulus, physical_modulus,
        algorithmic, frequency_hz, damping_ratio."""
        return [{"mu": complex(m), "modulus": float(abs(m)), "physical_modulus": float(p),
                 "algorithmic": float(a), "frequency_hz": float(f), "damping_ratio": float(z)}
                for m, p, a, f, z in zip(self.multipliers, self.physical_modulus,
                                         self.algorithmic, self.frequency_hz,
                                         self.damping_ratio)]


def _split_spurious(vals, vecs, n, dt, gamma):
    """(physical indices, spurious indices) of a [q, q̇, a] monodromy's eigenpairs: the n
    whose a part is largest against their q̇ part / (γ dt) are spurious (module doc)."""
    vq, va = vecs[n:2 * n], vecs[2 * n:]
    score = np.linalg.norm(va, axis=0) * gamma * dt / (np.linalg.norm(vq, axis=0) + 1e-300)
    order = np.argsort(score)
    return order[:2 * n], order[2 * n:]


def _frequency(mu, vq, vqd, period):
    """ω [rad/s] of a multiplier: |arg μ|/T + 2πk/T nearest the eigenvector's rate."""
    base = abs(np.angle(mu)) / period
    nq = np.linalg.norm(vq)
    if nq == 0.0:
        return base
    rate = np.linalg.norm(vqd) / nq
    w0 = 2 * np.pi / period
    cands = [base + k * w0 for k in range(0, int(rate / w0) + 2)]
    cands += [k * w0 - base for k in range(1, int(rate / w0) + 2)]
    return float(min(cands, key=lambda w: abs(w - rate)))


def _full_shapes(vq, vqd, coordinates, n_full, null):
    """[δq; δq̇] in full coordinates (module doc of `FloquetResult`)."""
    m = vq.shape[1]
    out = np.zeros((2 * n_full, m), dtype=complex)
    if null is not None:
        out[:n_full], out[n_full:] = null @ vq, null @ vqd
    else:
        out[coordinates], out[n_full + np.asarray(coordinates)] = vq, vqd
    for j in range(m):
        s = np.max(np.abs(out[:n_full, j]))
        s = s if s > 0 else np.max(np.abs(out[:, j]))
        if s > 0:
            k = np.argmax(np.abs(out[:, j]))
            out[:, j] *= np.exp(-1j * np.angle(out[k, j])) / s
    return out


def floquet_of_monodromy(monodromy, *, period: float, dt: float, rho_inf: float,
                         coordinates=None, n_full: int | None = None, null=None,
                         tol: float = 1e-6, item: str = "floquet") -> FloquetResult:
    """Floquet analysis of a monodromy matrix (module doc).

    monodromy: (2n, 2n) in the order [δq_I, δq̇_I], or (3n, 3n) with the integrator's
    pseudo-accelerations [.., a_I] last; period T [s]; dt [s] the step (N = round(T/dt));
    rho_inf of the generalized-α run; coordinates: the n indices of q_I in q_full (default
    0..n−1); n_full: the full coordinate count (default n); null: optional (n_full, n) map
    δq_full = null · δq_I (closed loops); tol: the band of |μ| = 1 called marginal.
    Returns a `FloquetResult`; raises `ModelError` for a malformed matrix and
    `SimulationError` for non-finite entries."""
    M = np.asarray(monodromy, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.shape[0] == 0 or (
            M.shape[0] % 2 and M.shape[0] % 3):
        raise ModelError([Problem(item, f"the monodromy matrix must be square of size 2n "
                                  f"([q, q̇]) or 3n ([q, q̇, a]), got shape {M.shape}",
                                  "pass the PeriodicOrbit's monodromy")])
    if not np.all(np.isfinite(M)):
        raise SimulationError(f"{item}: the monodromy matrix has non-finite entries",
                              remedy="reduce dt, or check the periodic orbit converged")
    if not (period > 0 and dt > 0 and math.isfinite(period) and math.isfinite(dt)):
        raise ModelError([Problem(item, f"period ({period}) and dt ({dt}) must be finite "
                                  "and > 0", "give them in s")])
    size = M.shape[0]
    three = size % 2 != 0 or (coordinates is not None and size == 3 * len(coordinates))
    n = size // 3 if three else size // 2
    coordinates = np.arange(n) if coordinates is None else np.asarray(coordinates, dtype=int)
    if coordinates.size != n:
        raise ModelError([Problem(item, f"{coordinates.size} coordinates for a monodromy of "
                                  f"{n} independent coordinates", "pass the orbit's "
                                  "coordinates")])
    n_full = int(coordinates.max()) + 1 if n_full is None else int(n_full)
    steps = int(round(period / dt))
    gamma = GeneralizedAlpha(rho_inf=rho_inf).coefficients()[3]
    vals, vecs = np.linalg.eig(M)
    if three:
        phys, spur = _split_spurious(vals, vecs, n, dt, gamma)
    else:
        phys, spur = np.arange(size), np.zeros(0, dtype=int)
    mu, v = vals[phys], vecs[:2 * n, phys]
    order = np.argsort(-np.abs(mu), kind="stable")
    mu, v = mu[order], v[:, order]
    omega = np.array([_frequency(m, v[:n, j], v[n:, j], period) for j, m in enumerate(mu)])
    with np.errstate(divide="ignore"):
        sigma = np.log(np.abs(mu)) / period
    lam = sigma + 1j * omega
    zeta = np.where(np.abs(lam) > 0, -sigma / np.maximum(np.abs(lam), 1e-300), 0.0)
    alg = np.array([algorithmic_factor(continuous_frequency(w, dt, rho_inf), dt, steps,
                                       rho_inf, restart=not three) for w in omega])
    largest = float(np.max(np.abs(mu)))
    return FloquetResult(
        multipliers=mu, exponents=lam, frequency_hz=omega / (2 * np.pi), damping_ratio=zeta,
        modes=_full_shapes(v[:n], v[n:], coordinates, n_full, null), algorithmic=alg,
        physical_modulus=np.abs(mu) / np.where(alg > 0, alg, np.nan),
        spurious=vals[spur][np.argsort(-np.abs(vals[spur]))], largest=largest,
        verdict=verdict_of(largest, tol), period=float(period), dt=float(dt),
        steps_per_period=steps, rho_inf=float(rho_inf), tol=float(tol),
        coordinates=coordinates)


def _null_map(model, q0, coordinates):
    """(n_full, n) map δq_full = N δq_I at q0: the loops' dependent coordinates from
    Γ δq = 0, the prescribed ones 0 (None for a model without loop constraints)."""
    if model is None or model.top.n_constraints == 0:
        return None
    from ..kane.constraints import constraint_jacobian

    G = np.asarray(constraint_jacobian(model, q0), dtype=float)
    n_full = G.shape[1]
    free = np.asarray(model.top.free, dtype=int)
    dep = np.setdiff1d(free, coordinates)
    out = np.zeros((n_full, len(coordinates)))
    out[coordinates, np.arange(len(coordinates))] = 1.0
    if dep.size:
        out[dep] = -np.linalg.lstsq(G[:, dep], G[:, coordinates], rcond=None)[0]
    return out


def floquet(orbit, *, tol: float = 1e-6) -> FloquetResult:
    """Floquet stability of a `PeriodicOrbit` (`flexlink.periodic_orbit`): its monodromy,
    period [s], dt [s], rho_inf and coordinates; mode shapes in the full coordinates of its
    solution's model (module doc). tol: |μ| within 1 ± tol is 'marginal'.
    Returns a `FloquetResult`."""
    sol = getattr(orbit, "solution", None)
    model = getattr(orbit, "model", None) or getattr(sol, "model", None)
    coords = np.asarray(orbit.coordinates, dtype=int)
    null, n_full = None, None
    if model is not None:
        q0 = np.asarray(sol.q)[0]
        n_full = q0.size
        null = _null_map(model, q0, coords)
    if not getattr(orbit, "converged", True):
        raise SimulationError("floquet: the periodic orbit did not converge, so its "
                              "monodromy is not that of a periodic orbit",
                              remedy="tighten or raise the Newton iterations of the "
                                     "periodic analysis, or start from more guess periods")
    return floquet_of_monodromy(orbit.monodromy, period=float(orbit.period),
                                dt=float(orbit.dt), rho_inf=float(orbit.rho_inf),
                                coordinates=coords, n_full=n_full, null=null, tol=tol)
