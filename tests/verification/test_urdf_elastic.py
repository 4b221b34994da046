"""Flexible robots from URDF (`[urdf_elastic_links]`, flexlink.io.urdf_elastic): the UR5 with
an elastic upper arm and forearm keeps the rigid robot's geometry exactly, sags under gravity,
runs its point-to-point move under computed torque, and bad entries are named errors."""
from pathlib import Path

import numpy as np
import pytest

import flexlink as fl
from flexlink.io.model_file import load_model

EXAMPLES = Path(__file__).parents[2] / "examples"
RIGID, FLEX = EXAMPLES / "ur5_point_to_point.toml", EXAMPLES / "ur5_flexible.toml"


def _tcp(path, formulation):
    """(model, TCP position (3,)) at the file's initial joint angles, joints held."""
    mech, _ = load_model(path)
    model = mech.compile(formulation=formulation)
    joints = [n for n in model.top.coord_names if n.endswith("_joint")]
    sol = fl.solve_static(model, hold=joints).as_solution()
    return model, np.asarray(sol.tool_frame("tool0")[0])[0]


@pytest.mark.slow
def test_elastic_links_from_urdf_keep_the_robots_geometry():
    """In formulation = "rigid" the flexible UR5's TCP is the rigid UR5's to 1e-12 m: the
    link frames turned onto the beams' axes and the elbow's 0.12 m lever re-expressed
    exactly; the links are elastic links of the given length (the upper arm 0.425 m along the
    URDF z axis, the forearm 0.39225 m)."""
    _, p_rigid = _tcp(RIGID, "rigid")
    model, p_flex = _tcp(FLEX, "rigid")
    np.testing.assert_allclose(p_flex, p_rigid, atol=1e-12)
    mech, _ = load_model(FLEX)
    lengths = {it.name: it.length for it in mech.of_type(fl.ElasticLink)}
    assert lengths == pytest.approx({"upper_arm_link": 0.425, "forearm_link": 0.39225})


@pytest.mark.slow
def test_the_flexible_ur5_sags_and_runs_its_move_under_computed_torque():
    """Elastic (coupled): the static TCP sags below the rigid one by a fraction of a mm; the
    move runs to the end with the energy balance closed (no warning); the TCP's deviation from
    the rigid robot's path starts at the static sag and grows during the move by the links'
    dynamic bending (measured with 4 elements: 0.71 mm at the start, 1.93 mm at t = 0.515 s,
    docs/concepts.md), staying a few mm (the tubes are stiff: their first modes are far above
    the move's 1.7 Hz)."""
    _, p_rigid = _tcp(FLEX, "rigid")
    _, p_flex = _tcp(FLEX, "coupled")
    sag = p_flex - p_rigid
    assert -2e-3 < sag[2] < -1e-5
    mech, analyses = load_model(FLEX)
    a = next(iter(analyses.values()))
    sol = fl.simulate(mech.compile(), a.t_end, a.dt, initial="static")
    ref = fl.simulate(mech.compile(formulation="rigid"), a.t_end, a.dt)
    dev = np.linalg.norm(np.asarray(sol.tool_frame("tool0")[0])
                         - np.asarray(ref.tool_frame("tool0")[0]), axis=1)
    assert not sol.warnings, sol.warnings
    assert dev[0] == pytest.approx(np.linalg.norm(sag), rel=1e-6)
    assert dev[0] < dev.max() < 5e-3


@pytest.mark.parametrize("entry, says", [
    ({"elbow_link": {"E": 7e10}}, "'elbow_link' is not a link of the URDF"),
    ({"wrist_3_link": {"E": 7e10}}, "0 child joints"),
    ({"upper_arm_link": {"E": 7e10, "inertia": "lumped"}}, "inertia must be one of"),
    ({"upper_arm_link": {"along": [1.0, 0.0, 0.0], "E": 7e10}}, "not ahead of the root"),
])
def test_bad_urdf_elastic_entries_are_named_errors(entry, says):
    from flexlink.io.urdf import load_urdf
    from flexlink.io.urdf_elastic import elastic_urdf_links
    items = load_urdf(EXAMPLES / "ur5_robot.urdf").items
    probs = []
    elastic_urdf_links(items, entry, probs)
    text = "\n".join(f"{p.item}: {p.message}" for p in probs)
    assert f"urdf_elastic_links.{next(iter(entry))}" in text and says in text, text
