"""Bad input to the periodic shooting (`flexlink.periodic_orbit`): one clear error each, naming
the item and the fix (issue 25). A drive that is not periodic (spin_up, with and without a
period given), T/dt not whole, a closed loop with no independent coordinate left (a rigid
slider-crank), a loop that over-constrains the mechanism, and an orbit that does not converge
(one Newton iteration allowed: the message names the remedies)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import flexlink as fl
from flexlink.joints import PrismaticJoint, RevoluteJoint
from flexlink.spec import ElasticLink, Mechanism, RigidBody

W = 150.0
T = 2 * math.pi / W
R, L = 0.15, 0.30


def slider_crank(drive, *, rigid: bool = False, pinned_tip: bool = False) -> Mechanism:
    """The slider-crank of examples/slider_crank_periodic.toml (2 elements) with `drive` on
    the crank; rigid: a rigid rod; pinned_tip: the rod's tip pinned to ground instead of to a
    slider (a triangle of crank, rod and ground: over-constrained)."""
    m = Mechanism("sc", gravity=(0.0, 0.0))
    m.add(RigidBody(name="crank", mass=0.0, points={"pin": (R, 0.0)}))
    if rigid:
        m.add(RigidBody(name="rod", mass=0.2, inertia=1e-3, com=(L / 2, 0.0),
                        points={"tip": (L, 0.0)}))
    else:
        m.add(ElasticLink(name="rod", length=L, elements=2, E=2e11, density=7870.0,
                          diameter=0.006, reference="chord", rayleigh_beta=2e-5))
    m.add(RevoluteJoint(name="crank_joint", parent="ground", child="crank", drive=drive))
    m.add(RevoluteJoint(name="crank_pin", parent="crank", child="rod", parent_at="pin",
                        speed=-W * R / L - W))
    if pinned_tip:
        m.add(RevoluteJoint(name="tip_pin", parent="ground", child="rod", parent_at=(R + L, 0.0),
                            child_at="tip", cut=True))
        return m
    m.add(RigidBody(name="slider", mass=0.033379))
    m.add(PrismaticJoint(name="guide", parent="ground", child="slider", position=R + L))
    m.add(RevoluteJoint(name="slider_pin", parent="rod", child="slider", parent_at="tip",
                        cut=True))
    return m


def _problem(exc):
    assert len(exc.value.problems) == 1, exc.value.problems
    return exc.value.problems[0]


def test_spin_up_drive_has_no_period():
    model = slider_crank(fl.SpinUp(final_speed=W, spin_up_time=0.1)).compile()
    with pytest.raises(fl.ModelError) as exc:
        fl.periodic_orbit(model, dt=T / 400)
    p = _problem(exc)
    assert p.item == "period" and "crank_joint (SpinUp)" in p.message
    assert "constant speed or harmonically" in p.fix and "period =" in p.fix


def test_spin_up_drive_refused_with_a_period_given():
    model = slider_crank(fl.SpinUp(final_speed=W, spin_up_time=0.1)).compile()
    with pytest.raises(fl.ModelError) as exc:
        fl.periodic_orbit(model, period=T, dt=T / 400)
    p = _problem(exc)
    assert p.item == "crank_joint.drive" and "SpinUp drive, not periodic" in p.message
    assert "transient" in p.fix


def test_drive_that_does_not_repeat_over_the_period():
    model = slider_crank(fl.ConstantSpeed(W)).compile()
    with pytest.raises(fl.ModelError) as exc:
        fl.periodic_orbit(model, period=1.5 * T, dt=T / 400)
    p = _problem(exc)
    assert p.item == "crank_joint.drive" and "1.5 of its own periods" in p.message


def test_period_not_a_whole_number_of_steps():
    model = slider_crank(fl.ConstantSpeed(W)).compile()
    with pytest.raises(fl.ModelError) as exc:
        fl.periodic_orbit(model, dt=T / 400.5)
    p = _problem(exc)
    assert p.item == "dt" and "T/dt = 400.5" in p.message
    assert f"{T / 400:.10g} s (400 steps)" in p.fix and "(401 steps)" in p.fix


def test_rigid_loop_leaves_no_independent_coordinate():
    model = slider_crank(fl.ConstantSpeed(W), rigid=True).compile()
    with pytest.raises(fl.ModelError) as exc:
        fl.periodic_orbit(model, dt=T / 400)
    p = _problem(exc)
    assert p.item == "periodic" and "no independent coordinate" in p.message
    assert "'slider_pin'" in p.message and "make a link elastic" in p.fix


def test_over_constrained_loop_is_named():
    model = slider_crank(fl.ConstantSpeed(W), rigid=True, pinned_tip=True).compile()
    with pytest.raises(fl.ModelError) as exc:
        fl.periodic_orbit(model, dt=T / 400)
    p = _problem(exc)
    assert p.item == "tip_pin" and "redundant" in p.message
    assert "remove the joint" in p.fix

def pivot_pendulum() -> Mechanism:
    """An elastic pendulum (steel rod L = 0.3 m, d = 6 mm, one element, Rayleigh β = 2e-5 s)
    hanging from a pivot driven vertically as 0.02 m sin(20 t), started 0.3 rad off: a few
    coordinates, a cheap period map."""
    m = Mechanism("pivot", gravity=(0.0, -9.81))
    m.add(RigidBody(name="pivot", mass=1.0, inertia=1.0))
    m.add(ElasticLink(name="rod", length=0.3, elements=1, E=2e11, density=7870.0,
                      diameter=0.006, rayleigh_beta=2e-5))
    m.add(PrismaticJoint(name="lift", parent="ground", child="pivot", axis_angle=math.pi / 2,
                         drive=fl.Harmonic(amplitude=0.02, frequency=20.0)))
    m.add(RevoluteJoint(name="pin", parent="pivot", child="rod", angle=-math.pi / 2 + 0.3))
    return m


def _fake_period_map(monkeypatch, model):
    """Replace the period run by a cheap nonlinear map P(x) = x* + (x − x*)/2 + (x − x*)²
    with its exact Jacobian (Newton converges quadratically, not in one step), and the first
    guess by x* + 0.1: the shooting's own loop and messages, without compiling a period."""
    import jax.numpy as jnp
    import numpy as np

    from flexlink.analyses import periodic

    n_full = len(model.p.q0)
    star = {}

    def first_guess(model_, integ, guess, guess_periods, t0, period, dt, q0, qd0):
        star["q"], star["qd"] = np.asarray(q0) + 1.0, np.asarray(qd0) + 1.0
        return star["q"] + 0.1, star["qd"] + 0.1

    def period_map(model_, integ, x, template, offsets, t0, dt, n_steps, save_every, red):
        ind = np.asarray(red.independent)
        xs = np.concatenate([star["q"][ind], star["qd"][ind]])
        e = np.asarray(x) - xs
        x_end = xs + e / 2 + e ** 2
        jac = np.diag(0.5 + 2 * e)
        q = np.tile(star["q"], (n_steps + 1, 1))
        qd = np.tile(star["qd"], (n_steps + 1, 1))
        out = (np.linspace(t0, t0 + n_steps * dt, n_steps + 1), q, qd, 0 * q,
               np.zeros((n_steps + 1, 2)))
        return (jnp.asarray(x_end), jnp.asarray(jac), offsets, out, 0, 0.0)

    monkeypatch.setattr(periodic, "_first_guess", first_guess)
    monkeypatch.setattr(periodic, "map_and_monodromy", period_map)
    assert n_full > 0


def test_orbit_that_does_not_converge_names_the_remedies(monkeypatch):
    model = slider_crank(fl.ConstantSpeed(W)).compile()
    _fake_period_map(monkeypatch, model)
    with pytest.raises(fl.SimulationError) as exc:
        fl.periodic_orbit(model, dt=T / 400, max_iter=1)
    text = str(exc.value)
    assert "did not converge in 1 Newton iterations" in text
    keys = {r.key for r in exc.value.remedies}
    assert {"analysis.orbit_iterations", "analysis.rho_inf", "analysis.guess",
            "analysis.dt"} <= keys
    assert "orbit_iterations in the model file, max_iter in Python; now 1" in text
    # the same map with the default iterations converges: more iterations was the remedy
    orbit = fl.periodic_orbit(model, dt=T / 400)
    assert orbit.converged and 2 <= orbit.iterations <= 8 and orbit.residuals[-1] <= 1e-10


def test_stalled_residual_names_the_step_tolerances(monkeypatch):
    """A residual stuck above tol (the map carries an error the Jacobian does not see, as
    the steps' own Newton tolerance does) is named first, with the integrator's tolerances."""
    model = slider_crank(fl.ConstantSpeed(W)).compile()
    _fake_period_map(monkeypatch, model)
    from flexlink.analyses import periodic

    exact, calls = periodic.map_and_monodromy, []

    def noisy(*args):             # an error of alternating sign: no fixed point absorbs it
        x_end, jac, *rest = exact(*args)
        calls.append(1)
        return (x_end + 1e-9 * (-1) ** len(calls), jac, *rest)

    monkeypatch.setattr(periodic, "map_and_monodromy", noisy)
    with pytest.raises(fl.SimulationError) as exc:
        fl.periodic_orbit(model, dt=T / 400, max_iter=6)
    assert exc.value.remedies[0].key == "analysis.tol"
    assert "stalls, at the time steps' own Newton tolerance" in str(exc.value)
    assert "loosen tol (now 1e-09)" in str(exc.value)
    assert "atol = 1e-10, rtol = 1e-08" in str(exc.value)


@pytest.mark.slow
def test_real_orbit_that_does_not_converge_in_one_iteration():
    """The same through a real period run: an elastic pendulum on a driven pivot."""
    model = pivot_pendulum().compile()
    with pytest.raises(fl.SimulationError) as exc:
        fl.periodic_orbit(model, dt=2 * math.pi / 20.0 / 100, max_iter=1)
    assert "did not converge in 1 Newton iterations" in str(exc.value)
    assert "analysis.orbit_iterations" in {r.key for r in exc.value.remedies}
    orbit = fl.periodic_orbit(model, dt=2 * math.pi / 20.0 / 100, tol=1e-8)
    assert orbit.converged and orbit.iterations > 1


@pytest.mark.slow   # the period map's compile: about a minute on 2 shared cores
def test_rigid_pendulum_on_a_driven_pivot_hangs_at_rest():
    # a rigid open chain (no elastic coordinate: the quasi-static guess has nothing to
    # solve), whose orbit is at rest: the hanging pendulum under a vertically moving pivot.
    # The guess is the orbit; its speeds are measured against the orbit's size per period,
    # not their own round-off, so the shooting converges at once, and the multipliers are
    # those of the undamped pendulum (|mu| = 1 up to the integrator's damping)
    m = fl.Mechanism("pivot", gravity=(0.0, -9.81))
    m.add(fl.RigidBody(name="pivot", mass=1.0, inertia=1.0))
    m.add(fl.RigidBody(name="bob", mass=1.0, inertia=0.0, com=(1.0, 0.0)))
    m.add(fl.PrismaticJoint(name="lift", parent="ground", child="pivot", axis_angle=np.pi / 2,
                            drive=fl.Harmonic(amplitude=0.1, frequency=12.0, phase=np.pi / 2)))
    m.add(fl.RevoluteJoint(name="pin", parent="pivot", child="bob", angle=-np.pi / 2))
    period = 2 * np.pi / 12.0
    orbit = fl.periodic_orbit(m.compile(), dt=period / 100, tol=1e-9)
    assert orbit.converged and orbit.iterations == 0
    np.testing.assert_allclose(np.asarray(orbit.solution.q)[:, 1], -np.pi / 2, atol=1e-12)
    res = fl.floquet(orbit)
    assert abs(res.largest - 1.0) < 1e-3 and res.verdict in ("marginal", "stable")
