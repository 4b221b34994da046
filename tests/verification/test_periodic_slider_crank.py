"""The periodic orbit by shooting against a long transient and the monodromy against central
differences (issue 25), on the flexible slider-crank of examples/slider_crank_periodic.toml.

Mechanism: rigid massless crank R = 0.15 m driven at 150 rad/s (T = 2π/150 s), steel rod
L = 0.30 m, d = 6 mm, 4 elements, slider 0.033379 kg, no gravity. Damping: Rayleigh on the
rod, rayleigh_alpha = 0, rayleigh_beta = 2e-5 s (ζ = βω/2 = 0.83 % in the rod's first
pinned-pinned bending mode, 829 rad/s; more in the higher modes).

Integrator: generalized-α, ρ∞ = 0.9, N = 400 steps per period (dt = T/400), full Newton
(modified = False) at atol = 1e-14, rtol = 1e-13, atol_velocity = 1e-12, atol_acceleration =
1e-10 (rtol_acceleration at its default 1e-7: at 1e-10 the long transient's steps stagnate and
the run fails after 41 periods; at the default tolerances and modified Newton the transient's
distance from the orbit at the period ends jumps now and then, by up to 1e-5, and does not
settle below 1e-8 in 64 periods). Shooting tolerance: 1e-9, not the 1e-12 the issue asks: the
period map of this model carries a round-off floor, and Newton's residual after its third
iteration wanders between 1e-11 and 3e-10 over 27 further iterations (the same history, digit
for digit, at rtol_acceleration = 1e-7 and 1e-10: it is not the steps' Newton tolerance), so
tol = 1e-12 is never met; 1e-9 is met at the third iteration.

1. The orbit equals the last period of a transient run with the same integrator and dt,
   started from the same first guess (the quasi-static running state) and run for the
   periods that the orbit's spectral radius ρ (0.505) says bring it within 1e-10 of the orbit,
   plus 2 (32 periods; a longer run at these tolerances fails at t = 1.73 s, 41 periods, where
   a step's Newton iteration diverges): every free coordinate (the rod's elastic coordinates,
   the crank-pin angle, the slider position), the difference over the period normalized by
   that coordinate's own peak |value| over the period (the crank-pin angle's difference taken
   modulo 2π: it loses one turn per period), to 1e-8 (measured 2.6e-10). The speeds: the
   difference normalized by the orbit's peak speed of the same kind (the largest |q̇| over
   the period of the coordinates of that unit: m/s, rad/s), to 1e-8 (measured 7.9e-11 m/s,
   4.2e-10 rad/s). Normalized by each speed's own peak they reach 1.6e-8 (one nodal rotation
   speed of small peak; the others ≤ 3e-9): that is the transient's own noise, whose distance
   from the orbit at the period ends stays between 1e-9 and 7e-9 after 24 periods instead of
   decaying as ρ^k, so the per-coordinate speeds are checked to 1e-7 only.
2. The monodromy (forward sensitivities through the period run) equals central differences of
   the same period map (same template and integrator offsets; the five-point central stencil
   with the step h = 1e-3 of each coordinate's scale, max |q_I| or max |q̇_I| over the period)
   to 1e-6 of max |entry|, both for the matrix itself and for the one scaled to those
   coordinate scales. (The two-point stencil gets 9.0e-7 at h = 1e-4, its best: 2.4e-5 at
   h = 1e-3 from truncation, and the map's speed floor, about 2e-10, over 2h below.)
Compile of the period map with its tangents takes minutes on 2 cores: slow.
"""
from __future__ import annotations

import math
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.analyses.linearize import coordinate_units
from flexlink.analyses.periodic_map import Offsets, Reduction, map_and_monodromy
from flexlink.io.model_file import load_model

pytestmark = pytest.mark.slow

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "slider_crank_periodic.toml"
TIGHT = dict(rho_inf=0.9, atol=1e-14, rtol=1e-13, atol_velocity=1e-12,
             atol_acceleration=1e-10, modified=False)
TOL = 1e-9          # the shooting's tolerance: 1e-12 is below the period map's own noise


@pytest.fixture(scope="module")
def case():
    mech, analyses = load_model(EXAMPLE)
    a = analyses["periodic"]
    model = mech.compile()
    integ = fl.GeneralizedAlpha(**TIGHT)
    orbit = fl.periodic_orbit(model, dt=a.dt, integrator=integ, tol=TOL, max_iter=30)
    return model, integ, orbit


def _revolute_coordinates(model):
    return {c for jt in model.top.joints if jt.type == "revolute" for c in jt.coords}


@pytest.fixture(scope="module")
def errors(case):
    """Per free coordinate, max over the last period of |transient − orbit| / its own peak,
    for q and q̇ (test 1 of the module doc), and the transient's first-period distance."""
    model, integ, orbit = case
    periods = int(orbit.transient_periods(1e-10)) + 2
    n = orbit.steps_per_period
    sol = fl.simulate(model, periods * orbit.period, orbit.dt, integrator=integ,
                      initial="quasi_static", monitors=None)
    assert sol.q.shape[0] == periods * n + 1
    assert sol.retried_steps == 0                # no sub-steps: the same discrete solution
    last = slice((periods - 1) * n, periods * n + 1)
    free = np.asarray(orbit.model.top.free)
    rev = _revolute_coordinates(orbit.model)
    units = np.asarray(coordinate_units(orbit.model))[free]
    out = {}
    for what, tr, orb in (("q", sol.q, orbit.solution.q), ("qd", sol.qd, orbit.solution.qd)):
        tr, orb = np.asarray(tr)[:, free], np.asarray(orb)[:, free]
        peak = np.max(np.abs(orb), axis=0)
        assert np.all(peak > 0)
        for name, rows in (("last", last), ("first", slice(0, n + 1))):
            diff = tr[rows] - orb
            for k, c in enumerate(free):
                if what == "q" and int(c) in rev:
                    diff[:, k] -= 2 * math.pi * np.round(diff[:, k] / (2 * math.pi))
            out[what, name] = np.max(np.abs(diff), axis=0) / peak
            out[what, name, "kind"] = max(
                float(np.max(np.abs(diff[:, units == u])) / np.max(np.abs(orb[:, units == u])))
                for u in set(units))
    print(f"periods {periods}, rho {orbit.spectral_radius:.6f}, last period: q "
          f"{np.max(out['q', 'last']):.3e}, qd {np.max(out['qd', 'last']):.3e}")
    return out


def test_orbit_equals_last_period_of_long_transient(case, errors):
    _, _, orbit = case
    assert orbit.converged and orbit.residuals[-1] <= TOL
    assert orbit.steps_per_period == 400 and 0.0 < orbit.spectral_radius < 1.0
    assert float(np.max(errors["q", "last"])) <= 1e-8, errors["q", "last"]
    # the transient's first period is far from the orbit: the equality is not trivial
    assert float(np.max(errors["q", "first"])) > 1e-4


def test_orbit_speeds_equal_last_period_of_long_transient(errors):
    assert errors["qd", "last", "kind"] <= 1e-8, errors["qd", "last", "kind"]
    assert float(np.max(errors["qd", "last"])) <= 1e-7, errors["qd", "last"]


def test_monodromy_equals_central_differences(case):
    model, integ, orbit = case
    m = orbit.model
    red = Reduction(orbit.coordinates, orbit.dependent)
    offsets = Offsets(*(jnp.asarray(v) for v in orbit.offsets))
    template = jnp.asarray(orbit.template)
    ind = np.asarray(orbit.coordinates)
    n = ind.size
    sq = float(np.max(np.abs(np.asarray(orbit.solution.q)[:, ind])))
    sqd = float(np.max(np.abs(np.asarray(orbit.solution.qd)[:, ind])))
    scale = np.r_[np.full(n, sq), np.full(n, sqd)]

    def period_map(x):
        out = map_and_monodromy(m, integ, jnp.asarray(x), template, offsets, orbit.t0,
                                orbit.dt, orbit.steps_per_period, 1, red)
        assert int(out[4]) == 0
        return np.asarray(out[0]), np.asarray(out[1])

    p0, phi = period_map(orbit.x)
    np.testing.assert_allclose(phi, orbit.monodromy, rtol=0, atol=1e-12 * np.abs(phi).max())
    fd = np.empty_like(phi)
    for j in range(2 * n):        # the five-point central stencil: truncation O(h⁴)
        h = 1e-3 * scale[j]
        e = np.zeros(2 * n)
        e[j] = h
        d1 = period_map(orbit.x + e)[0] - period_map(orbit.x - e)[0]
        d2 = period_map(orbit.x + 2 * e)[0] - period_map(orbit.x - 2 * e)[0]
        fd[:, j] = (8 * d1 - d2) / (12 * h)
    raw = np.max(np.abs(fd - phi)) / np.max(np.abs(phi))
    scaled_phi = phi * scale[None, :] / scale[:, None]
    scaled_fd = fd * scale[None, :] / scale[:, None]
    scaled = np.max(np.abs(scaled_fd - scaled_phi)) / np.max(np.abs(scaled_phi))
    print(f"n_I = {n}, monodromy vs central differences: raw {raw:.3e}, scaled {scaled:.3e}")
    assert raw <= 1e-6 and scaled <= 1e-6
