"""Floquet multipliers against Mathieu's equation (issue 25).

A rigid pendulum of length L (a point mass) on a pivot moving vertically as y = A cos Ωt,
A = εL: linearized about the hanging position, θ'' + (4g/(LΩ²) − 4ε cos 2τ) θ = 0 with
τ = Ωt/2, Mathieu's equation y'' + (a − 2q cos 2τ) y = 0 with a = 4g/(LΩ²), q = 2ε. For
q > 0 the characteristic values order a_0 < b_1 < a_1 < b_2 < a_2 and the unstable bands are
a ∈ (b_1, a_1) (first band, Ω ≈ 2ω0) and a ∈ (b_2, a_2) (second band, Ω ≈ ω0), so in Ω
the first band is (2√(g/(L a_1)), 2√(g/(L b_1))) and the second (2√(g/(L a_2)),
2√(g/(L b_2))). Inverted: a = −4g/(LΩ²), stable where a > a_0(q), above
Ω_K = 2√(g/(L |a_0(q)|)) (Kapitza).

The runs: generalized-α at ρ∞ = 1 (no numerical damping), N = 400 steps per drive period;
the monodromy is the forward derivative of the period map of flexlink's own run
(`differentiable_trajectory`, the open chain has no loops) and the multipliers those of
`flexlink.analyses.floquet`. Boundaries by Brent's method on |trace M|/2 − 1 (the 2×2 case),
bracketed by a scan of the verdict over Ω (no closed form used to bracket).
"""
from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import mathieu_a, mathieu_b

from flexlink.analyses.floquet import (algorithmic_factor, amplification,
                                       floquet_of_monodromy)
from flexlink.analyses.sensitivity import differentiable_trajectory
from flexlink.drives import Harmonic
from flexlink.integrators.generalized_alpha import GeneralizedAlpha
from flexlink.joints import PrismaticJoint, RevoluteJoint
from flexlink.model.model import Model
from flexlink.parameters import parameter_function
from flexlink.spec import Mechanism, RigidBody

L, G, N = 1.0, 9.81, 400
W0 = math.sqrt(G / L)
HANG, UP = -math.pi / 2, math.pi / 2      # the pendulum's angle is measured from +x


def pivot_pendulum(eps: float, omega: float) -> Mechanism:
    """The point-mass pendulum on a vertically driven pivot y = εL cos Ωt."""
    m = Mechanism("mathieu", gravity=(0.0, -G))
    m.add(RigidBody(name="pivot", mass=1.0, inertia=1.0))
    m.add(RigidBody(name="bob", mass=1.0, inertia=0.0, com=(L, 0.0)))
    m.add(PrismaticJoint(name="lift", parent="ground", child="pivot", axis_angle=math.pi / 2,
                         drive=Harmonic(amplitude=eps * L, frequency=omega,
                                        phase=math.pi / 2)))
    m.add(RevoluteJoint(name="pin", parent="pivot", child="bob", angle=HANG))
    return m


def _monodromy_program(rho_inf: float, steps: int = N):
    fn, model = parameter_function(pivot_pendulum(0.1, 6.0),
                                   ["lift.drive.frequency", "lift.drive.amplitude"])
    free = np.asarray(model.top.free)
    integ = GeneralizedAlpha(rho_inf=rho_inf, atol=1e-13, rtol=1e-13)

    @jax.jit
    def mono(omega, amplitude, angle):
        m = Model(top=model.top, p=fn(jnp.stack([omega, amplitude])), names=model.names)
        q0 = jnp.asarray(model.p.q0).at[free].set(angle)

        def period_map(x):
            q = q0.at[free].set(x[:1])
            qd = jnp.zeros_like(q0).at[free].set(x[1:])
            s = differentiable_trajectory(m, 2 * jnp.pi / omega / steps, steps,
                                          integrator=integ, q0=q, qd0=qd, save_every=steps,
                                          derivative_solver="direct")
            return jnp.concatenate([s.q[-1][free], s.qd[-1][free]])

        return jax.jacfwd(period_map)(jnp.stack([angle, 0.0]))

    return lambda om, eps, angle: np.asarray(mono(float(om), eps * L, angle))


@pytest.fixture(scope="module")
def mono():
    return _monodromy_program(1.0)


def _floquet(mono, om, eps, angle):
    return floquet_of_monodromy(mono(om, eps, angle), period=2 * math.pi / om,
                                dt=2 * math.pi / om / N, rho_inf=1.0, tol=1e-7)


def _boundaries(mono, eps, angle, lo, hi, count):
    """Ω where |tr M|/2 = 1, bracketed by the verdict's changes on a grid of `count` points."""
    grid = np.geomspace(lo, hi, count)
    unstable = np.array([_floquet(mono, om, eps, angle).verdict == "unstable" for om in grid])
    f = lambda om: abs(np.trace(mono(om, eps, angle))) / 2 - 1     # noqa: E731
    edges = np.nonzero(np.diff(unstable.astype(int)))[0]
    return [(brentq(f, grid[k], grid[k + 1], xtol=1e-12), bool(unstable[k + 1]))
            for k in edges]


def _omega(a):
    return 2 * math.sqrt(G / (L * abs(a)))


@pytest.mark.slow   # band scans with Brent refinement: in .ci/run's slow pass
@pytest.mark.parametrize("eps", [0.1, 0.2])
def test_hanging_first_band(mono, eps):
    """First unstable band (Ω ≈ 2ω0) bounded by a_1(q) and b_1(q), each within 0.1 %."""
    q = 2 * eps
    found = _boundaries(mono, eps, HANG, 1.5 * W0, 3.0 * W0, 60)
    assert [rising for _, rising in found] == [True, False], found
    expect = (_omega(mathieu_a(1, q)), _omega(mathieu_b(1, q)))
    for (om, _), ref in zip(found, expect):
        assert abs(om / ref - 1) < 1e-3, (om, ref)


@pytest.mark.slow   # band scans with Brent refinement: in .ci/run's slow pass
@pytest.mark.parametrize("eps", [0.1, 0.2])
def test_hanging_second_band(mono, eps):
    """Second unstable band (Ω ≈ ω0), bounded by a_2(q) and b_2(q), each within 0.1 %; at
    ε = 0.1 it is 0.25 % wide and found by a scan of 0.05 % spacing, its width within 1 %."""
    q = 2 * eps
    found = _boundaries(mono, eps, HANG, 0.97 * W0, 1.03 * W0, 120)
    assert [rising for _, rising in found] == [True, False], found
    lo, hi = _omega(mathieu_a(2, q)), _omega(mathieu_b(2, q))
    (om_lo, _), (om_hi, _) = found
    assert abs(om_lo / lo - 1) < 1e-3 and abs(om_hi / hi - 1) < 1e-3, (found, lo, hi)
    assert abs((om_hi - om_lo) / (hi - lo) - 1) < 1e-2, (om_hi - om_lo, hi - lo)
    if eps == 0.1:
        assert 2e-3 < (hi - lo) / lo < 3e-3          # the band is 0.25 % wide
        mid = _floquet(mono, 0.5 * (om_lo + om_hi), eps, HANG)
        assert mid.verdict == "unstable" and mid.largest > 1.0


@pytest.mark.slow   # band scans with Brent refinement: in .ci/run's slow pass
@pytest.mark.parametrize("eps", [0.1, 0.2])
def test_inverted_kapitza(mono, eps):
    """The inverted pendulum is stable above Ω_K = 2√(g/(L|a_0(q)|)), within 0.1 %."""
    ref = _omega(mathieu_a(0, 2 * eps))
    found = _boundaries(mono, eps, UP, 0.7 * ref, 1.4 * ref, 30)
    assert [rising for _, rising in found] == [False], found
    assert abs(found[0][0] / ref - 1) < 1e-3, (found, ref)
    assert _floquet(mono, 1.2 * ref, eps, UP).verdict == "marginal"
    assert _floquet(mono, 0.8 * ref, eps, UP).verdict == "unstable"


def test_algorithmic_amplification_of_the_integrator():
    """The free pendulum (ε = 0) at ρ∞ = 0.8, 12 steps per period: flexlink's multipliers have
    the modulus the generalized-α amplification matrix predicts at ω0 (to 1e-8), and their
    physical part |μ|/algorithmic is 1 (the pendulum is undamped)."""
    steps = 12
    mono = _monodromy_program(0.8, steps)
    om = 0.7 * W0                                   # ω0 dt = 0.75 rad
    dt = 2 * math.pi / om / steps
    res = floquet_of_monodromy(mono(om, 0.0, HANG), period=2 * math.pi / om, dt=dt,
                               rho_inf=0.8)
    pred = algorithmic_factor(W0, dt, steps, 0.8)
    assert pred < 0.999                             # measurable numerical damping
    assert np.allclose(np.abs(res.multipliers), pred, rtol=1e-8)
    # |μ|/algorithmic at the multiplier's own (lengthened) frequency: the 2.2e-3 of numerical
    # damping accounted for to 1e-6 (the frequency is inverted through the per-step root)
    assert np.allclose(res.physical_modulus, 1.0, atol=1e-6)
    assert res.verdict == "stable"


def test_spurious_roots_told_apart():
    """A [q, q̇, a] monodromy (the oscillator's own N-step generalized-α map): the spurious
    root goes to `spurious`, the physical pair keeps the algorithmic modulus."""
    w, dt, steps, rho = 3.0, 0.01, 50, 0.95
    A = np.linalg.matrix_power(amplification(w * dt, rho), steps)
    scale = np.diag([1.0, dt, dt * dt])
    M = np.linalg.inv(scale) @ A @ scale           # in (q, q̇, a)
    res = floquet_of_monodromy(M, period=steps * dt, dt=dt, rho_inf=rho, coordinates=[0])
    lam = np.linalg.eigvals(amplification(w * dt, rho))
    spur = lam[np.argmin(np.abs(lam.imag))] ** steps
    assert res.spurious.shape == (1,) and np.isclose(res.spurious[0], spur, rtol=1e-8)
    assert np.allclose(np.abs(res.multipliers),
                       algorithmic_factor(w, dt, steps, rho, restart=False))
    assert np.allclose(res.frequency_hz, w / (2 * np.pi), rtol=1e-3)


def test_bad_monodromy_is_refused():
    """A matrix that is not square, or not finite, gets one clear error each."""
    from flexlink.errors import ModelError, SimulationError

    with pytest.raises(ModelError, match="square"):
        floquet_of_monodromy(np.zeros((2, 3)), period=1.0, dt=0.1, rho_inf=1.0)
    with pytest.raises(SimulationError, match="non-finite"):
        floquet_of_monodromy(np.full((2, 2), np.nan), period=1.0, dt=0.1, rho_inf=1.0)
