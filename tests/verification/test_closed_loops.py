"""Closed loops: rigid slider-crank and four-bar closed forms, redundancy, locking, drift."""
import numpy as np
import pytest

import flexlink as fl
from flexlink import Harmonic, ModelError, PrismaticJoint, RevoluteJoint, SimulationError
from flexlink.analyses.assembly import solve_kinematics
from flexlink.library import four_bar, freudenstein_output, rigid_slider_position, slider_crank

R, L, W = 0.15, 0.30, 150.0


def test_rigid_slider_crank_kinematics_equal_closed_form_over_a_turn():
    model = slider_crank(crank_length=R, rod_length=L, crank_speed=W).compile(formulation="rigid")
    t = np.linspace(0.0, 2 * np.pi / W, 73)
    sol = solve_kinematics(model, t)
    x, xd, xdd = sol.joint("guide")
    th = W * t
    s = np.sqrt(L**2 - R**2 * np.sin(th) ** 2)
    x_ref = rigid_slider_position(th, R, L)
    xd_ref = -R * W * np.sin(th) - R**2 * W * np.sin(th) * np.cos(th) / s
    dxd = jax_free_derivative(th, R, L, W)
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-10 * L)
    np.testing.assert_allclose(xd, xd_ref, rtol=0, atol=1e-10 * R * W)
    np.testing.assert_allclose(xdd, dxd, rtol=0, atol=1e-10 * R * W**2)
    # the slider position output by name agrees too
    np.testing.assert_allclose(sol.position("slider", (0.0, 0.0))[:, 0], x_ref, atol=1e-10)


def jax_free_derivative(th, r, l, w):
    """ẍ of the closed form, differentiated by hand."""
    s2 = l**2 - r**2 * np.sin(th) ** 2
    s = np.sqrt(s2)
    a = -r * w**2 * np.cos(th)
    num = r**2 * w**2 * np.cos(2 * th)
    b = -(num / s + (r**2 * w * np.sin(th) * np.cos(th)) ** 2 / s**3)
    return a + b


def test_rigid_four_bar_output_equals_freudenstein_and_torque_equals_power_balance():
    a, b, c, d, w = 0.1, 0.35, 0.3, 0.3, 20.0
    model = four_bar(crank=a, coupler=b, rocker=c, ground=d, crank_speed=w, theta0=0.3,
                     gravity=9.81).compile(formulation="rigid")
    t = np.linspace(0.0, 2 * np.pi / w, 181)
    sol = solve_kinematics(model, t)
    psi = sol.joint("rocker_joint")[0]
    psi_ref = freudenstein_output(0.3 + w * t, a, b, c, d)
    np.testing.assert_allclose(np.unwrap(psi), np.unwrap(psi_ref), atol=1e-10)
    # virtual work along the motion (power balance): τ θ̇ = d(T + V)/dt, the derivative by a
    # central difference on a fine time grid at several instants of the turn
    h = 1e-5
    for k in (10, 50, 100, 150):
        sub = solve_kinematics(model, [t[k] - h, t[k], t[k] + h], q_guess=sol.q[k],
                               qd_guess=sol.qd[k])
        kin, _, grav = sub.energy()
        de = ((kin + grav)[2] - (kin + grav)[0]) / (2 * h)
        tau = sub.drive_force("crank_joint")[1]
        assert tau * w == pytest.approx(de, rel=1e-6, abs=1e-9)
        assert tau == pytest.approx(sol.drive_force("crank_joint")[k], rel=1e-9)


def test_redundant_four_bar_is_refused_naming_the_joints():
    mech = four_bar()
    mech.add(RevoluteJoint(name="extra", parent="coupler", child="rocker", parent_at="tip",
                           child_at="tip", cut=True))
    model = mech.compile(formulation="rigid")
    with pytest.raises(ModelError) as err:
        fl.simulate(model, 0.01, 1e-3)
    names = {p.item for p in err.value.problems}
    assert names & {"loop", "extra"}
    assert "redundant" in str(err.value)


@pytest.mark.slow
def test_slider_driven_through_dead_centre_stops_with_time_and_joints():
    """Driving the slider past x = R + L (the dead centre) cannot be followed by the crank."""
    mech = slider_crank(crank_length=R, rod_length=L)
    mech = mech.replace("crank_joint", drive=None, speed=0.0, angle=0.8)
    mech = mech.replace("crank_pin", angle=-1.1, speed=0.0)
    mech = mech.replace("guide", drive=Harmonic(amplitude=0.035, frequency=10.0,
                                                mean=R + L - 0.03))
    model = mech.compile(formulation="rigid")
    with pytest.raises(SimulationError) as err:
        fl.simulate(model, 0.2, 1e-3)
    e = err.value
    assert 0.0 < e.time < 0.2
    assert "crank_joint" in str(e) or "slider_pin" in str(e)
    assert "locks" in str(e) or "singular" in str(e)


@pytest.mark.slow
def test_flexible_slider_crank_short_run_constraint_drift_and_rigid_limit():
    model = slider_crank(elements=4).compile()
    sol = fl.simulate(model, 0.01, 1e-5)
    assert sol.constraint_drift() < 1e-10
    rigid = slider_crank(elements=4).compile(formulation="rigid")
    from flexlink.library import midpoint_deflection_over_length
    sr = fl.simulate(rigid, 0.01, 1e-5)
    assert np.max(np.abs(midpoint_deflection_over_length(sr))) < 1e-12
    x = sr.joint("guide")[0]
    np.testing.assert_allclose(x, rigid_slider_position(W * sr.t), atol=1e-9)
