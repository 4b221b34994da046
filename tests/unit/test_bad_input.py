"""Every bad input gets one ModelError listing each problem with its item and a fix."""
import pytest

import flexlink as fl
from flexlink import (ClampJoint, ElasticLink, JointDrive, Mechanism, ModelError,
                      RevoluteJoint, RigidBody)


def _names(err):
    return [p.item for p in err.value.problems]


def test_all_problems_reported_at_once():
    m = Mechanism("bad")
    m.add(ElasticLink(name="rod", length=-1.0, elements=0, EA=0.0, EI=-5.0,
                      mass_per_length=1.0))
    m.add(RigidBody(name="blob", mass=-2.0))
    m.add(RigidBody(name="floating", mass=1.0))
    m.add(RevoluteJoint(name="pin", parent="ground", child="rod"))
    m.add(ClampJoint(name="weld", parent="rod", child="blob", parent_at="tip"))
    m.add(RevoluteJoint(name="ghost", parent="nothing", child="blob", cut=True))
    m.add(JointDrive(name="motor", joint="missing_joint", law=fl.ConstantSpeed(1.0)))
    with pytest.raises(ModelError) as err:
        m.compile()
    text = str(err.value)
    probs = err.value.problems
    assert len(probs) >= 8
    for needle in ("length", "elements", "EA", "EI", "mass", "attached to nothing",
                   "missing_joint", "'nothing' does not exist"):
        assert needle in text, needle
    assert {"rod", "blob", "floating", "ghost", "motor"} <= set(_names(err))
    assert all(p.fix for p in probs)


def test_missing_section_and_zero_mass_on_free_joint():
    m = Mechanism()
    m.add(ElasticLink(name="rod", length=1.0, elements=2, EA=1.0))
    m.add(RigidBody(name="bob", mass=0.0))
    m.add(RevoluteJoint(name="pin", parent="ground", child="rod"))
    m.add(RevoluteJoint(name="pin2", parent="rod", child="bob", parent_at="tip"))
    with pytest.raises(ModelError) as err:
        m.compile()
    text = str(err.value)
    assert "EI cannot be determined" in text and "rhoA cannot be determined" in text
    assert "massless body" in text and "bob" in _names(err)


def test_bad_node_name_and_unknown_formulation():
    m = Mechanism()
    m.add(ElasticLink(name="rod", length=1.0, elements=3, EA=1.0, EI=1.0, mass_per_length=1.0))
    m.add(RigidBody(name="bob", mass=1.0))
    m.add(RevoluteJoint(name="pin", parent="ground", child="rod"))
    m.add(RevoluteJoint(name="pin2", parent="rod", child="bob", parent_at="mid"))
    with pytest.raises(ModelError) as err:
        m.compile(formulation="wobbly")
    text = str(err.value)
    assert "formulation" in text and "'mid'" in text


@pytest.mark.parametrize("dt", [0.0, -1e-3, float("nan")])
def test_bad_time_step(dt):
    from flexlink.library import pendulum
    model = pendulum().compile()
    with pytest.raises(ModelError) as err:
        fl.simulate(model, 1.0, dt)
    assert "dt" in str(err.value) and err.value.problems[0].item == "simulation"


def test_failed_newton_stops_with_time_residual_iterations_and_remedy():
    from flexlink.library import pendulum
    model = pendulum(elastic=True, EI=1e3, elements=2).compile()
    integ = fl.GeneralizedAlpha(max_iter=1, max_halvings=0, atol=1e-16, rtol=0.0)
    with pytest.raises(fl.SimulationError) as err:
        fl.simulate(model, 0.1, 1e-2, integrator=integ)
    e = err.value
    assert e.time == pytest.approx(0.01)
    assert e.iterations == 1 and e.residual is not None and "dt" in e.remedy
    assert "at t = 0.01 s" in str(e)


def test_failure_not_raised_keeps_only_converged_states():
    from flexlink.library import pendulum
    import numpy as np
    model = pendulum(elastic=True, EI=1e3, elements=2).compile()
    integ = fl.GeneralizedAlpha(max_iter=1, max_halvings=0, atol=1e-16, rtol=0.0)
    sol = fl.simulate(model, 0.1, 1e-2, integrator=integ, raise_on_failure=False)
    assert sol.failure is not None
    assert np.all(np.isfinite(sol.q))
    assert sol.t[-1] < 0.01


def test_non_finite_numbers_are_named_once_per_item_and_field():
    """NaN and ±inf anywhere (a joint's place, a drive law's speed, gravity) are problems
    naming the item and the field; a field another check names is not reported twice."""
    m = Mechanism("inf", gravity=(0.0, float("nan")))
    m.add(RigidBody(name="crank", mass=float("inf"), points={"pin": (0.1, 0.0)}))
    m.add(RevoluteJoint(name="hub", parent="ground", child="crank",
                        child_at=(float("-inf"), 0.0),
                        drive=fl.ConstantSpeed(float("nan"))))
    with pytest.raises(ModelError) as err:
        m.compile()
    probs = err.value.problems
    text = [f"{p.item}: {p.message}" for p in probs]
    assert any(t.startswith("hub: child_at[0] must be a finite number") for t in text), text
    assert any(t.startswith("gravity: gravity[1] must be a finite number") for t in text), text
    assert any(p.item == "hub" and "speed" in p.message for p in probs), text
    assert sum(p.item == "crank" and p.message.startswith("mass") for p in probs) == 1, text
    assert all(p.fix for p in probs)
