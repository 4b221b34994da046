"""Loops that cannot close (issue 11): found on the rigid kinematics at t = 0 and over one drive
period, with the geometric reason and the crank angle; an error for a loop of rigid bodies, a
warning (with the strain) where elastic links would have to deform; `assemble` names the gap
instead of asking for a better guess, and closes a loop elastically where joints cannot."""
import math

import numpy as np
import pytest

import flexlink as fl
from flexlink.analyses.assembly import assemble
from flexlink.analyses.closure import loop_closure, sweep_window
from flexlink.analyses.loop_geometry import grashof
from flexlink.errors import SimulationError
from flexlink.library import slider_crank
from flexlink.library.four_bar import four_bar

# crank 0.4, coupler 0.35, rocker 0.3, ground 0.3: not Grashof (0.3 + 0.4 > 0.35 + 0.3); the
# crank pin gets farther than coupler + rocker = 0.65 m from the rocker pivot beyond
# cos θ = (0.4² + 0.3² − 0.65²) / (2 · 0.4 · 0.3), θ = 2.3728 rad = 135.95 deg
THETA_LIM = math.acos((0.4**2 + 0.3**2 - 0.65**2) / (2 * 0.4 * 0.3))
T_LIM = (THETA_LIM - 0.3) / 20.0       # driven at 20 rad/s from 0.3 rad


def crank_too_long(elastic=False, crank=0.4):
    return four_bar(crank=crank, elastic_coupler=elastic)


def open_at_start(elastic=False):
    """The same four-bar started at crank angle 180 deg, where the crank pin is 0.7 m from the
    rocker pivot (> 0.65 m): no joint angles close it."""
    m = crank_too_long(elastic).replace("crank_joint", drive=fl.ConstantSpeed(20.0, math.pi))
    return (m.replace("coupler_joint", angle=-math.pi, speed=0.0)
            .replace("rocker_joint", angle=0.0, speed=0.0))


def clamped_beam(offset):
    """A beam clamped at both ends to ground points (1 m + offset) apart."""
    m = fl.Mechanism("clamped_clamped", gravity=(0.0, -9.81))
    m.add(fl.ElasticLink(name="beam", length=1.0, elements=4, EA=1e7, EI=1e3,
                         mass_per_length=1.0))
    m.add(fl.ClampJoint(name="root", parent="ground", child="beam"))
    m.add(fl.ClampJoint(name="end", parent="ground", child="beam", parent_at=(1.0 + offset, 0.0),
                        child_at="tip", cut=True))
    return m


def test_grashof_sentence_names_the_sums_and_what_turns():
    ok = grashof({"ground": 0.3, "crank": 0.1, "coupler": 0.35, "rocker": 0.3})
    assert "Grashof: s + l = 0.1 + 0.35 = 0.45 m ≤ p + q = 0.6 m" in ok
    assert "the crank turns fully" in ok
    bad = grashof({"ground": 0.3, "crank": 0.4, "coupler": 0.35, "rocker": 0.3})
    assert bad.startswith("not Grashof: s + l = 0.3 + 0.4 = 0.7 m > p + q = 0.65 m")
    rocks = grashof({"ground": 0.3, "crank": 0.3, "coupler": 0.35, "rocker": 0.1})
    assert "shortest link is the rocker, so the crank only rocks" in rocks


def test_rigid_four_bar_with_a_crank_too_long_is_an_error_at_the_crank_angle():
    rep = loop_closure(crank_too_long())
    assert rep.joints == ("loop",) and rep.window == pytest.approx(2 * math.pi / 20)
    assert rep.samples == 360 and not rep.warnings
    (f,) = rep.errors
    assert f.joint == "loop" and f.links == () and f.strain is None
    assert f.time == pytest.approx(T_LIM, abs=1e-6)
    (name, theta, unit), = f.drives
    assert (name, unit) == ("crank_joint", "rad") and theta == pytest.approx(THETA_LIM, abs=1e-5)
    assert f.gap == pytest.approx(0.05, rel=1e-3)        # at 180 deg: 0.7 − 0.65 m
    assert "crank_joint at 135.95 deg" in f.message
    assert ("coupler + rocker = 0.35 + 0.3 = 0.65 m < distance from the crank pin to the rocker "
            "pivot = 0.7 m at crank angle 180.") in f.message
    assert "not Grashof" in f.message and "rigid" in f.message
    assert "Grashof (s + l ≤ p + q) with the crank or the ground the shortest link" in f.fix
    # a failure after the end of the analyses is only a warning
    late = loop_closure(crank_too_long(), t_end=0.05)
    assert not late.errors and "after the end of the analyses" in late.warnings[0].message


def test_rigid_four_bar_that_cannot_close_at_the_start_is_an_error_with_the_gap():
    rep = loop_closure(open_at_start())
    (f,) = rep.errors
    assert f.time == 0.0 and f.gap == pytest.approx(0.05, rel=1e-6)
    assert "at the start" in f.message and "closure gap 0.05 m" in f.message
    assert "crank_joint at 180.00 deg" in f.message
    assert "0.65 m < distance from the crank pin to the rocker pivot = 0.7 m" in f.message
    with pytest.raises(SimulationError) as exc:
        assemble(open_at_start().compile(formulation="rigid"))
    text = str(exc.value)
    assert "cannot close" in text and "'loop'" in text and "0.05 m" in text
    assert "better initial guess" not in text


def test_elastic_coupler_strained_beyond_its_family_range_is_an_error():
    # closing needs 0.05 m of 0.35 m, 14 %: far beyond the 1 % of 'moderate_rotation'
    rep = loop_closure(crank_too_long(elastic=True))
    assert not rep.warnings
    (f,) = rep.errors
    assert f.links == ("coupler",) and f.time == pytest.approx(T_LIM, abs=1e-6)
    assert f.strain == pytest.approx(0.05 / 0.35, rel=1e-3) and f.beyond_limit
    assert f.limit.link == "coupler" and f.limit.strain == 0.01
    assert "coupler would have to deform" in f.message and "strain of about 0.14" in f.message
    assert "above the strain range of the element family of link 'coupler', beam = " \
        "'moderate_rotation' (|ε| ≤ 0.01, 1 %)" in f.message
    assert "the links cannot carry it" in f.message
    assert "change the lengths of the loop (" in f.fix and "coupler 0.35 m" in f.fix


def test_elastic_coupler_within_its_range_is_a_warning_with_the_strain():
    # crank 0.352: the pin reaches 0.652 m from the rocker pivot, 2 mm beyond coupler + rocker,
    # a strain of 0.57 % (< 1 %) from cos θ = (0.352² + 0.3² − 0.65²) / (2 · 0.352 · 0.3)
    theta = math.acos((0.352**2 + 0.3**2 - 0.65**2) / (2 * 0.352 * 0.3))
    rep = loop_closure(crank_too_long(elastic=True, crank=0.352))
    assert not rep.errors
    (f,) = rep.warnings
    assert f.time == pytest.approx((theta - 0.3) / 20.0, abs=1e-5)
    assert f.strain == pytest.approx(0.002 / 0.35, rel=1e-3) and not f.beyond_limit
    assert "coupler would have to deform" in f.message and "cannot carry" not in f.message


def test_yield_strength_sets_the_limit_as_a_stress():
    # the same 0.57 % within the family's range, but E·ε = 400 MPa > 250 MPa
    m = crank_too_long(elastic=True, crank=0.352).replace("coupler", yield_strength=250e6)
    (f,) = loop_closure(m).errors
    assert f.limit.yield_strength == 250e6 and f.limit.strain == pytest.approx(250e6 / 70e9)
    assert f.strain == pytest.approx(0.002 / 0.35, rel=1e-3)     # 400 MPa
    assert (f"a stress E·ε of about {70e9 * f.strain / 1e6:.4g} MPa in link 'coupler' (E = "
            "7e+10 Pa), above its yield_strength 250 MPa") in f.message


def test_elastic_coupler_open_at_start_is_an_error_and_assembles_stretched():
    m = open_at_start(elastic=True)
    (f,) = loop_closure(m).errors                          # 14 % > 1 %
    assert f.time == 0.0 and f.strain == pytest.approx(0.05 / 0.35, rel=1e-6)
    model = m.compile()
    q, qd = assemble(model)
    tip_axial = q[model.top.node_dof("coupler", -1, 0)]
    assert tip_axial == pytest.approx(0.05, rel=1e-3)      # the coupler takes up the gap


def test_small_offset_closed_by_an_elastic_link_passes_and_assembles():
    assert loop_closure(clamped_beam(1e-8)).findings == ()
    model = clamped_beam(1e-8).compile()
    q, _ = assemble(model)
    assert q[model.top.node_dof("beam", -1, 0)] == pytest.approx(1e-8, rel=1e-6)
    (f,) = loop_closure(clamped_beam(1e-3)).warnings      # 1e-3 of the beam: warned
    assert f.strain == pytest.approx(1e-3, rel=1e-6)
    assert "cut joint 'end' (on ground and beam) cannot meet" in f.message


@pytest.mark.slow
def test_small_offset_closed_by_an_elastic_link_runs():
    model = clamped_beam(1e-8).compile()
    sol = fl.simulate(model, 0.01, 1e-3, allow_redundant=True)
    assert sol.t[-1] == pytest.approx(0.01) and sol.constraint_drift() < 1e-10


def test_closable_loops_report_nothing():
    rep = loop_closure(four_bar())
    assert rep.findings == () and rep.samples == 360
    # the non-Grashof four-bar rocked within its range closes
    rocked = crank_too_long().replace("crank_joint", drive=fl.Harmonic(1.0, 20.0, mean=0.3))
    rep = loop_closure(rocked)
    assert rep.findings == () and rep.window == pytest.approx(2 * math.pi / 20)


def test_general_loop_names_the_cut_joint_and_the_gap():
    # the slider's guide 0.2 m above the crank pivot: at crank angle 270 deg the crank pin is
    # 0.35 m from the guide line, beyond the 0.3 m rod
    m = slider_crank(elements=2).replace("guide", parent_at=(0.0, 0.2))
    (f,) = loop_closure(m).errors         # the rod is elastic, but 0.05 / 0.3 is beyond 1 %
    assert f.joint == "slider_pin" and f.gap == pytest.approx(0.05, rel=1e-3)
    assert "the attachment points of cut joint 'slider_pin' (on rod and slider)" in f.message
    assert "crank_joint at 270.00 deg" in f.message
    # it opens where the pin is 0.3 m from the line, sin θ = −2/3 (to the 1e-6 × perimeter
    # gap allowed to an elastic loop: 1e-5 rad of crank angle here)
    assert math.degrees(f.drives[0][1]) == pytest.approx(180 + math.degrees(math.asin(2 / 3)),
                                                         abs=2e-3)


def test_sweep_window_of_each_drive_law():
    base = four_bar()
    cases = {fl.ConstantSpeed(-10.0): (2 * math.pi / 10, 360),
             fl.Harmonic(0.5, 4.0): (2 * math.pi / 4, 360),
             fl.SpinUp(6.0, 1.0): (1.0 + 2 * math.pi / 6, math.ceil(360 * (1 + math.pi / 3)
                                                                     / (math.pi / 3))),
             fl.SmoothStep(0.0, 1.0, 0.0, 0.5): (0.5, 360),
             fl.ConstantSpeed(0.0): (0.0, 0)}
    for law, (w, n) in cases.items():
        model = base.replace("crank_joint", drive=law).compile(formulation="rigid")
        assert sweep_window(model) == (pytest.approx(w), n), law
    model = base.replace("crank_joint", drive=fl.SpinUp(6.0, 15.0)).compile(formulation="rigid")
    assert sweep_window(model)[1] == 3600                  # capped
    np.testing.assert_allclose(sweep_window(model, t_end=1.0)[0], 15.0 + 2 * math.pi / 6)


def test_redundant_rigid_loop_is_an_error_as_run_would_refuse_it():
    mech = four_bar()
    mech.add(fl.RevoluteJoint(name="extra", parent="coupler", child="rocker", parent_at="tip",
                              child_at="tip", cut=True))
    rep = loop_closure(mech)
    assert {f.joint for f in rep.errors} & {"loop", "extra"}
    assert all("redundant or at a dead point" in f.message for f in rep.errors)
