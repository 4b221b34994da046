"""The energy balance of a transient run, from its saved states.

Along an exact solution the mechanical energy changes only by the work done on the system:

    E(t) − E(0) = W_drives(t) + W_loads(t) − D_Rayleigh(t),    E = T + U + V,

with T kinetic, U strain and V gravity potential energy (`flexlink.kane.energy`), W_drives
the work of the drives (∫ τ q̇ dt over the prescribed coordinates, τ = r + Γᵀλ the generalized
force a drive applies), W_loads the work of the joint and point loads (∫ F_applied · q̇ dt:
springs, dampers and PD controllers of joint loads included) and D_Rayleigh the energy the
links' Rayleigh damping dissipates (∫ f_damping · u̇ dt). The work integrals are trapezoidal
sums over the saved states. What is left over,

    remainder(t) = E(t) − E(0) − W_drives(t) − W_loads(t) + D_Rayleigh(t),

is the integrator's share: at ρ∞ = 1 (no numerical damping) it is the time-discretization
error, O(h²), and should stay small; at ρ∞ < 1 the generalized-α method damps the highest
frequencies on purpose, and an energy loss is its numerical dissipation, not an error; energy
*gained* is never explained. Everything is relative to the energy scale max_t (T + U).

The work integrals are exact to the quadrature only where every step is saved: with
save_every > 1, power oscillations faster than the saving (e.g. a coupler's axial vibration
in a drive torque) alias, which no estimate from the saved states can detect; a balance with
work terms is then reported but not judged (`EnergyBalance.resolved`). Without drives, loads
and damping the balance E(t) − E(0) needs no quadrature and is judged at any save_every.

The check is blind (`EnergyBalance.blind`) where it is not resolved, or where the quadrature
uncertainty of the work integrals reaches the share of the energy scale the check is to see
(the energy monitor's 1 %): an unexplained energy of that size would hide in it. The summary
line (`EnergyBalance.line`) then says so, with what to change, instead of an "unexplained"
figure that means nothing.

Not in the balance: the work of the loop-closing constraint forces (λᵀΓq̇, zero for ideal
joints; a drift of the velocity constraints shows up in the remainder).
"""
from __future__ import annotations

from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..programs import stored
from ..kane.energy import energies
from ..kane.kinematics import body_velocity, element_states
from ..kane.residual import applied_force
from .solution import _drive_forces


#: the share of the energy scale the check is to see: the energy monitor's default limit
BLIND_LIMIT = 0.01


@dataclass
class EnergyBalance:
    """The energy terms of a run over its saved times (each (n_s,) [J]) and their summary.

    t [s]; kinetic, strain, potential (gravity); work_drives, work_loads (done on the system
    since t0); dissipation (Rayleigh damping, since t0); remainder (module doc); scale: max of
    kinetic + strain over the run [J]; rho_inf: the integrator's ρ∞ (None: not known);
    quadrature: an estimate of the error of the work integrals between the saved states,
    relative to the scale (`quadrature_uncertainty`; large where the saved states do not
    resolve the power of the drives and loads); resolved: False where drives, loads or damping
    do work and not every step was saved (save_every > 1): what the power does between saved
    states is then unknown (oscillations faster than the saving alias), and the balance is
    reported but not judged; save_every: the saved states' spacing in steps.
    """

    t: np.ndarray
    kinetic: np.ndarray
    strain: np.ndarray
    potential: np.ndarray
    work_drives: np.ndarray
    work_loads: np.ndarray
    dissipation: np.ndarray
    remainder: np.ndarray
    scale: float
    rho_inf: float | None = None
    quadrature: float = 0.0
    resolved: bool = True
    save_every: int = 1

    @property
    def numerically_damped(self) -> bool:
        """True when the integrator damps numerically (ρ∞ < 1)."""
        return self.rho_inf is not None and self.rho_inf < 1.0

    def _rel(self, v: float) -> float:
        return float(v) / self.scale if self.scale > 0 else 0.0

    @property
    def error(self) -> float:
        """max |remainder| / scale [-] (at ρ∞ = 1 the whole remainder is error)."""
        return self._rel(np.max(np.abs(self.remainder))) if self.remainder.size else 0.0

    @property
    def created(self) -> float:
        """Largest energy gained beyond the work done, max(0, max remainder) / scale [-]."""
        return self._rel(max(0.0, float(np.max(self.remainder)))) if self.remainder.size \
            else 0.0

    @property
    def numerical_dissipation(self) -> float:
        """Energy the integrator's numerical damping removed, max(0, −min remainder) / scale
        [-] (0 at ρ∞ = 1, where a loss is an error)."""
        if not self.numerically_damped or not self.remainder.size:
            return 0.0
        return self._rel(max(0.0, -float(np.min(self.remainder))))

    @property
    def unexplained(self) -> float:
        """The part of the remainder no term explains [-]: all of it at ρ∞ = 1, the energy
        gained at ρ∞ < 1."""
        return self.created if self.numerically_damped else self.error

    def blind(self, limit: float = BLIND_LIMIT) -> bool:
        """True when the balance cannot see an unexplained energy of `limit` × scale [-]: not
        `resolved`, or a quadrature uncertainty of the work terms ≥ limit (module doc)."""
        return self.scale > 0 and (not self.resolved or self.quadrature >= limit)

    def line(self, limit: float = BLIND_LIMIT) -> str:
        """The one-line report of the balance (`flexlink run`): 'energy balance: scale …,
        unexplained … %' with the numerical dissipation and the quadrature uncertainty, or,
        where the check is `blind`, 'energy check blind: …' saying why and what to change."""
        q = f"±{100 * self.quadrature:.2g} %"
        if not self.resolved:
            return ("energy check blind: the drives, loads or damping do work between the saved "
                    f"states (save_every = {self.save_every}), which no sum over them "
                    f"follows (quadrature error of the work terms {q} of the energy scale "
                    f"{self.scale:.4g} J by the saved states alone); save every step "
                    "(save_every = 1) to check the balance")
        if self.quadrature >= limit:
            fix = ("use a smaller dt" if self.save_every == 1 else
                   "save more often (save_every = 1) or use a smaller dt")
            return (f"energy check blind: quadrature error of the work terms {q} of the energy "
                    f"scale {self.scale:.4g} J, not below the {100 * limit:.2g} % the check is "
                    f"to see (unexplained {100 * self.unexplained:.2g} % means nothing); {fix}")
        text = (f"energy balance: scale {self.scale:.4g} J, unexplained "
                f"{100 * self.unexplained:.2g} %")
        if self.quadrature > 0:
            text += f" ({q} quadrature of the work terms)"
        if self.numerically_damped:
            text += f", numerical dissipation {100 * self.numerical_dissipation:.2g} %"
        return text

    def summary(self) -> dict:
        """The figures of the balance as plain numbers (for results files and reports):
        scale [J], relative error, created, numerical dissipation, unexplained [-], and the
        final work and dissipation terms [J]."""
        return {"scale_J": float(self.scale), "rho_inf": self.rho_inf, "resolved": self.resolved,
                "error": self.error, "created": self.created, "quadrature": self.quadrature,
                "blind": self.blind(),
                "numerical_dissipation": self.numerical_dissipation,
                "unexplained": self.unexplained,
                "work_drives_J": float(self.work_drives[-1]),
                "work_loads_J": float(self.work_loads[-1]),
                "rayleigh_dissipation_J": float(self.dissipation[-1])}


def damped_families(model) -> tuple[tuple[int, tuple[str, ...]], ...]:
    """(family index, names of its damping fields) of the element families whose damping
    coefficients (`LinkFamily.damping_fields`) are not all zero."""
    out = []
    for f, ft in enumerate(model.top.families):
        data = model.p.elements[f]
        names = tuple(k for k in ft.kernel.damping_fields
                      if getattr(data, k, None) is not None
                      and np.any(np.asarray(getattr(data, k)) != 0))
        if names:
            out.append((f, names))
    return tuple(out)


def damping_power(model, damped, q, qd):
    """Power [W] dissipated by the links' damping at one state: Σ over the elements of the
    `damped_families` of f_d · (twist, u̇_e), with the damping forces f_d = Σ c ∂f_e/∂c over
    the damping coefficients c (exact: the element forces are linear in them; one jvp)."""
    motion = body_velocity(model, q, qd)
    zero = jnp.zeros_like(q)
    g, form = model.p.gravity, model.top.formulation
    total = jnp.asarray(0.0)
    for f, names in damped:
        fam = model.top.families[f].kernel
        R, tw, twr, u, ud, udd = element_states(model, motion, q, qd, zero, f)

        def damping_force(el, *state, fam=fam, names=names):
            def force(c):
                e = eqx.tree_at(lambda d: [getattr(d, k) for k in names], el, list(c))
                a, b = fam.residual(e, *state, g, form)
                return jnp.concatenate([a, b])

            c = tuple(getattr(el, k) for k in names)
            return jax.jvp(force, (c,), (c,))[1]

        fd = jax.vmap(damping_force)(model.p.elements[f], R, tw, twr, u, ud, udd)
        total = total + jnp.sum(fd * jnp.concatenate([tw, ud], axis=1))
    return total


@stored("energy_terms", states=("t", "q", "qd"))
def _terms(model, damped, t, q, qd):
    """Per saved state: T, U, V [J], power of the applied loads and of the damping [W]."""
    def one(t_, q_, qd_):
        kin, strain, grav = energies(model, q_, qd_)
        p_loads = applied_force(model, q_, qd_, t_) @ qd_
        p_damp = damping_power(model, damped, q_, qd_) if damped else 0.0 * kin
        return kin, strain, grav, p_loads, p_damp

    return jax.vmap(one)(t, q, qd)


def _cumulative(t, p):
    """Trapezoidal ∫ p dt from t[0] to each t[i]."""
    if t.size < 2:
        return np.zeros_like(t)
    return np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))])


def quadrature_uncertainty(t, p) -> float:
    """An estimate [J] of the error of the trapezoidal ∫ p dt over the saved times t: the
    largest difference, over the run, between the sums over every saved state and over every
    second one. Where the samples resolve p that is about 3× the error of the finer sum (both
    O(Δt²), Richardson); where p oscillates faster than every second sample resolves, it is of
    the size of that oscillation's unknown share. (A sum of the intervals' error terms
    (Δt³/12)|p''| without their cancellation grows with the run's length: 13 % of the energy
    scale over 0.03 s of the crank-rocker saved at every step, whose balance closes to 1e-4,
    and would call every long run blind.)"""
    if t.size < 3:
        return 0.0
    return float(np.max(np.abs(_cumulative(t[::2], p[::2]) - _cumulative(t, p)[::2])))


def energy_balance(sol) -> EnergyBalance:
    """The `EnergyBalance` of a transient `Solution` from its saved states (module doc)."""
    model = sol.model
    t, q, qd, qdd = (jnp.asarray(x, dtype=float) for x in (sol.t, sol.q, sol.qd, sol.qdd))
    kin, strain, grav, p_loads, p_damp = (np.asarray(x) for x in _terms(
        model, damped_families(model), t, q, qd))
    presc = np.asarray(model.top.prescribed, dtype=np.int32)
    if presc.size:
        tau = np.asarray(_drive_forces(model, t, q, qd, qdd, jnp.asarray(sol.lam)))
        p_drives = np.sum(tau[:, presc] * np.asarray(sol.qd)[:, presc], axis=1)
    else:
        p_drives = np.zeros_like(kin)
    tt = np.asarray(sol.t, dtype=float)
    w_drives, w_loads = _cumulative(tt, p_drives), _cumulative(tt, p_loads)
    diss = _cumulative(tt, p_damp)
    e = kin + strain + grav
    rem = e - e[0] - w_drives - w_loads + diss
    rho = getattr(sol.integrator, "rho_inf", None)
    scale = float(np.max(kin + strain)) if kin.size else 0.0
    power = p_drives + p_loads - p_damp
    quad = quadrature_uncertainty(tt, power)
    spacing = float(np.median(np.diff(tt))) / float(sol.dt) if tt.size > 1 else 1.0
    every_step = tt.size < 2 or float(np.max(np.diff(tt))) < 1.5 * float(sol.dt)
    return EnergyBalance(tt, kin, strain, grav, w_drives, w_loads, diss, rem, scale,
                         None if rho is None else float(rho),
                         quad / scale if scale > 0 else 0.0,
                         every_step or not np.any(power != 0.0), max(1, round(spacing)))
