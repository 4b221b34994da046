"""Force elements (`flexlink.forces`) against closed forms: a mass on a spring-damper, a
pendulum held by a spring, a bushing, an actuator ramp; and the model-file tables."""
import math

import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.kane import force_elements


def block(**spring):
    """A 2 kg block on a horizontal prismatic joint, x(0) = 0.05 m, joined to the ground point
    (−0.3, 0) by force element(s)."""
    m = fl.Mechanism("block")
    m.add(fl.RigidBody(name="block", mass=2.0, inertia=0.01),
          fl.PrismaticJoint(name="slide", parent="ground", child="block", position=0.05))
    return m


def test_mass_on_spring_damper_is_the_damped_oscillator():
    k, c, mass, x0 = 400.0, 4.0, 2.0, 0.05
    mech = block().add(fl.SpringDamper(name="spring", body_a="ground", at_a=(-0.3, 0.0),
                                       body_b="block", stiffness=k, damping=c,
                                       rest_length=0.3))
    sol = fl.simulate(mech.compile(formulation="rigid"), 1.0, 5e-4,
                      integrator=fl.GeneralizedAlpha(rho_inf=1.0))
    w0, zeta = math.sqrt(k / mass), c / (2 * math.sqrt(k * mass))
    wd = w0 * math.sqrt(1 - zeta**2)
    t = np.asarray(sol.t)
    exact = np.exp(-zeta * w0 * t) * x0 * (np.cos(wd * t) + zeta * w0 / wd * np.sin(wd * t))
    x = np.asarray(sol.joint("slide")[0])
    # generalized-α at ρ∞ = 1 (trapezoidal): phase error (ω h)²/12 per radian, here 7e-5 rad
    # over the 14 rad of the run
    assert np.max(np.abs(x - exact)) < 2e-3 * x0


def test_pendulum_with_a_spring_small_oscillation_frequency():
    """A bar pendulum hanging from a pivot, a horizontal spring at its tip at rest when the bar
    hangs straight: ω² = (m g l_c + k l²)/I_O."""
    mass, lc, ic, k, l = 0.5, 0.2, 2e-3, 30.0, 0.4
    mech = fl.Mechanism("sprung_pendulum", gravity=(0.0, -9.81))
    mech.add(fl.RigidBody(name="bar", mass=mass, inertia=ic, com=(lc, 0.0),
                          points={"tip": (l, 0.0)}),
             fl.RevoluteJoint(name="pivot", parent="ground", child="bar",
                              angle=-math.pi / 2 + 0.01),
             fl.SpringDamper(name="spring", body_a="bar", at_a="tip", body_b="ground",
                             at_b=(-0.25, -l), stiffness=k, rest_length=0.25))
    io = ic + mass * lc**2
    w = math.sqrt((mass * 9.81 * lc + k * l**2) / io)
    period = 2 * math.pi / w
    sol = fl.simulate(mech.compile(formulation="rigid"), 3 * period, period / 400,
                      integrator=fl.GeneralizedAlpha(rho_inf=1.0))
    th = np.asarray(sol.joint("pivot")[0]) + math.pi / 2
    t = np.asarray(sol.t)
    up = np.where((th[:-1] < 0) & (th[1:] >= 0))[0]
    tz = t[up] - th[up] * (t[up + 1] - t[up]) / (th[up + 1] - th[up])
    assert len(tz) >= 2
    assert np.mean(np.diff(tz)) == pytest.approx(period, rel=1e-4)


def test_bushing_forces_and_generalized_forces_are_the_hand_calculation():
    """A bar on a pivot with a bushing from its point (0.1, 0) to the ground point (0.1, 0):
    at θ the bushing is deformed by s = R(θ)ᵀ... in the ground frame (A = ground), and the
    generalized force is −(k_y · 0.1 sinθ · 0.1 cosθ + k_x (0.1 cosθ − 0.1)(−0.1 sinθ) + k_θ θ)."""
    kx, ky, kt = 1e3, 2e3, 5.0
    mech = fl.Mechanism("bushed")
    mech.add(fl.RigidBody(name="bar", mass=1.0, inertia=0.01, points={"p": (0.1, 0.0)}),
             fl.RevoluteJoint(name="pivot", parent="ground", child="bar"),
             fl.Bushing(name="bush", body_a="ground", at_a=(0.1, 0.0), body_b="bar", at_b="p",
                        stiffness=(kx, ky, kt), damping=(0.0, 0.0, 0.5)))
    model = mech.compile(formulation="rigid")
    th, thd = 0.3, 2.0
    q, qd = jnp.array([th]), jnp.array([thd])
    s, sd, f = force_elements.evaluate(model, q, qd, 0.0)
    dx, dy = 0.1 * math.cos(th) - 0.1, 0.1 * math.sin(th)
    np.testing.assert_allclose(np.asarray(s), [dx, dy, th], rtol=1e-12)
    np.testing.assert_allclose(np.asarray(f), [kx * dx, ky * dy, kt * th + 0.5 * thd],
                               rtol=1e-12)
    ds = np.array([-0.1 * math.sin(th), 0.1 * math.cos(th), 1.0])
    q_gen = force_elements.generalized_force(model, q, qd, 0.0)
    assert float(q_gen[0]) == pytest.approx(-float(np.dot(ds, np.asarray(f))), rel=1e-12)


def test_actuator_smooth_step_ramp_and_tabulated_spring():
    """A free block pushed by an actuator whose force ramps 0 → F by a quintic smooth step in T:
    x(T) − x(0) = F T²/(7 m), v(T) = F T/(2 m). A spring whose tabulated curve is linear gives
    the linear spring's forces."""
    F, T, mass = 30.0, 0.2, 2.0
    mech = block().add(fl.Actuator(name="ram", body_a="ground", at_a=(-0.3, 0.0),
                                   body_b="block",
                                   law=fl.SmoothStep(end_value=F, end_time=T)))
    sol = fl.simulate(mech.compile(formulation="rigid"), T, 2.5e-4)   # 2nd order: 2e-6
    x, v, _ = sol.joint("slide")
    assert float(x[-1]) - 0.05 == pytest.approx(F * T**2 / (7 * mass), rel=1e-5)
    assert float(v[-1]) == pytest.approx(F * T / (2 * mass), rel=1e-5)
    # the results file carries the actuator's state and force, named and with units
    from flexlink.results.dataset import to_dataset
    ds = to_dataset(sol)
    s = np.clip(np.asarray(sol.t) / T, 0, 1)
    np.testing.assert_allclose(ds["ram_force"].values, F * s**3 * (10 - 15 * s + 6 * s**2),
                               atol=1e-9)
    np.testing.assert_allclose(ds["ram_length"].values, np.asarray(x) + 0.3, rtol=1e-12)
    np.testing.assert_allclose(ds["ram_length_rate"].values, np.asarray(v), atol=1e-12)
    assert ds["ram_force"].attrs["units"] == "N" and ds["ram_length"].attrs["units"] == "m"

    lin = block().add(fl.SpringDamper(name="s", body_a="ground", at_a=(-0.3, 0.0),
                                      body_b="block", stiffness=400.0, rest_length=0.3))
    tab = block().add(fl.SpringDamper(name="s", body_a="ground", at_a=(-0.3, 0.0),
                                      body_b="block", rest_length=0.3,
                                      curve=((-0.1, -40.0), (0.0, 0.0), (0.02, 8.0))))
    for x in (-0.2, 0.01, 0.05):       # beyond the table: extrapolated with the end slopes
        args = (jnp.array([x]), jnp.array([0.0]), 0.0)
        q_lin = force_elements.generalized_force(lin.compile(formulation="rigid"), *args)
        q_tab = force_elements.generalized_force(tab.compile(formulation="rigid"), *args)
        np.testing.assert_allclose(np.asarray(q_tab), np.asarray(q_lin), rtol=1e-12)
        assert float(q_lin[0]) == pytest.approx(-400.0 * x)


def test_force_elements_in_model_files_and_bad_input(tmp_path):
    from flexlink.io.model_file import check_model, load_model, save_model
    base = """schema_version = 1
[[rigid_body]]
name = "block"
mass = 2.0
[[joint]]
name = "slide"
type = "prismatic"
parent = "ground"
child = "block"
"""
    good = tmp_path / "good.toml"
    good.write_text(base + """[[spring_damper]]
name = "s"
body_a = "ground"
at_a = [-0.3, 0.0]
body_b = "block"
stiffness = 400.0
rest_length = 0.3
curve = [[0.0, 0.0], [0.1, 50.0]]
[[actuator]]
name = "ram"
body_a = "ground"
at_a = [-0.3, 0.0]
body_b = "block"
law = {law = "smooth_step", end_value = 10.0, end_time = 0.1}
[[bushing]]
name = "b"
body_a = "ground"
body_b = "block"
stiffness = [1.0, 2.0, 3.0]
""")
    assert check_model(good) == []
    mech, _ = load_model(good)
    back = tmp_path / "back.toml"
    save_model(mech, back)
    assert check_model(back) == []
    assert load_model(back)[0].item("ram").law.end_value == 10.0

    bad = tmp_path / "bad.toml"
    bad.write_text(base + """[[spring_damper]]
name = "s"
body_a = "grund"
body_b = "block"
stiffness = -4.0
""")
    probs = check_model(bad)
    text = " ".join(f"{p.item} {p.message} {p.fix}" for p in probs)
    assert "grund" in text and "does not exist" in text
    bad.write_text(base + """[[bushing]]
name = "b"
body_a = "ground"
body_b = "block"
stiffness = [1.0, -2.0, 3.0]
""")
    text = " ".join(f"{p.item} {p.message} {p.fix}" for p in check_model(bad))
    assert text.startswith("b (line") and "stiffness must be ≥ 0" in text
