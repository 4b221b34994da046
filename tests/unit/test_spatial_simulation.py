"""Spatial rigid bodies through the stepping core (`flexlink.simulate`, index-3 generalized-α
with the quaternion's unit norm as a constraint row): a free body without gravity conserves
energy, linear and angular momentum to the integrator's second order; a heavy symmetric top
on a spherical joint precesses steadily at the closed-form rate.

Both run at the default ρ∞ = 0.9: at ρ∞ = 1 (no numerical damping) the massless radial
direction of the quaternion and its multiplier are not damped and the top's run diverges after
about half a precession (the index-3 generalized-α needs ρ∞ < 1)."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.frames import quaternion_rotation, rot_x
from flexlink.kane.kinematics import body_velocity
from flexlink.spec import FreeJoint, RigidBody, SphericalJoint

J = ((0.02, 0.003, 0.0), (0.003, 0.05, -0.002), (0.0, -0.002, 0.06))   # kg m², about the com
MASS, COM = 2.0, (0.1, -0.05, 0.02)


@pytest.fixture(scope="module")
def free_body():
    m = fl.Mechanism("free_body", gravity=(0.0, 0.0, 0.0), dim=3)
    m.add(RigidBody(name="b", mass=MASS, inertia=J, com=COM))
    m.add(FreeJoint(name="f", parent="ground", child="b", position=(0.2, 0.0, -0.1),
                    orientation=(0.9, 0.1, -0.3, 0.2), velocity=(0.3, -0.1, 0.2),
                    angular_velocity=(1.0, 4.0, 0.5)))      # tumbling, off the principal axes
    return m.compile(formulation="rigid")


def _momenta(model, q, qd):
    """Linear momentum m v_c [kg m/s] and angular momentum about the ground origin
    I_0 ω + c × m v_c [kg m²/s]."""
    mo = body_velocity(model, q, qd)
    R, p, v, w = mo.frame.R[0], mo.frame.p[0], mo.tw[0, :3], mo.tw[0, 3:]
    r = R @ jnp.asarray(COM)
    lin = MASS * (v + jnp.cross(w, r))
    return lin, R @ jnp.asarray(J) @ R.T @ w + jnp.cross(p + r, lin)


def _drift(x):
    x = np.asarray(x)
    return float(np.abs(x - x[0]).max() / np.linalg.norm(x[0]))


@pytest.mark.slow
def test_free_body_conserves_energy_and_momenta_to_second_order(free_body):
    errs = {}
    for dt in (0.02, 0.01):
        sol = fl.simulate(free_body, 2.0, dt)
        kin, _, _ = sol.energy()
        lin, ang = jax.vmap(lambda q, qd: _momenta(free_body, q, qd))(jnp.asarray(sol.q),
                                                                        jnp.asarray(sol.qd))
        errs[dt] = (_drift(kin[:, None]), _drift(lin), _drift(ang))
        norm = np.linalg.norm(sol.q[:, 3:7], axis=1)
        assert np.abs(norm - 1).max() < 1e-10          # the unit norm row holds
    coarse, fine = np.array(errs[0.02]), np.array(errs[0.01])
    # measured at dt = 0.01 s: 1.5e-4 (energy), 1.3e-4 (linear), 5.6e-4 (angular momentum)
    assert np.all(fine < 1e-3), errs
    ratio = coarse / fine
    assert np.all((ratio > 3.5) & (ratio < 4.5)), (errs, ratio)   # second order: ~4× per halving


def _top(theta=0.5, spin=60.0, mass=1.0, l=0.1, i1=0.004, i3=0.006, g=9.81):
    """A heavy symmetric top (axis = body z, com at l on it) on a spherical joint at the
    ground origin, tilted by θ about x, set on its slow steady precession: the rate φ̇ solves
    I1' cos θ φ̇² − I3 ω3 φ̇ + m g l = 0 (I1' = I1 + m l², ω3 the spin about the axis)."""
    i1p = i1 + mass * l * l
    rate = (i3 * spin - np.sqrt((i3 * spin) ** 2 - 4 * i1p * np.cos(theta) * mass * g * l)) / (
        2 * i1p * np.cos(theta))
    R = np.asarray(rot_x(theta))
    w_ground = rate * np.array([0.0, 0.0, 1.0]) + (spin - rate * np.cos(theta)) * R[:, 2]
    m = fl.Mechanism("top", gravity=(0.0, 0.0, -g), dim=3)
    m.add(RigidBody(name="top", mass=mass, com=(0.0, 0.0, l),
                    inertia=((i1, 0, 0), (0, i1, 0), (0, 0, i3))))
    m.add(SphericalJoint(name="tip", parent="ground", child="top",
                         orientation=(np.cos(theta / 2), np.sin(theta / 2), 0.0, 0.0),
                         angular_velocity=tuple(R.T @ w_ground)))
    return m.compile(formulation="rigid"), rate, theta


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_heavy_top_precesses_at_the_closed_form_rate():
    model, rate, theta = _top()
    errs = []
    for dt in (2e-3, 1e-3):
        sol = fl.simulate(model, 2 * np.pi / rate, dt)      # one precession period
        axis = np.asarray(jax.vmap(quaternion_rotation)(jnp.asarray(sol.q))[:, :, 2])
        np.testing.assert_allclose(sol.frame("top")[1][:, :, 2], axis, atol=1e-14)
        azimuth = np.unwrap(np.arctan2(axis[:, 1], axis[:, 0]))
        measured = np.polyfit(sol.t, azimuth, 1)[0]
        errs.append(abs(measured - rate) / rate)
        assert np.abs(np.arccos(axis[:, 2]) - theta).max() < 1e-5    # no nutation: steady
    assert errs[1] < 3e-4, errs
    assert 3.5 < errs[0] / errs[1] < 4.5, errs                      # converges at 2nd order
