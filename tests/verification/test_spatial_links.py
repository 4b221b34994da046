"""Elastic links in spatial chains: the bundled flexible turret (a spatial tube arm on a
driven turret carrying a welded payload) in statics against the closed form, through the
command line to a results file and a drawing, and in modes."""
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import flexlink as fl
from flexlink.cli import app
from flexlink.elements.sections import tube
from flexlink.io.model_file import load_model

EXAMPLE = Path(__file__).parents[2] / "examples" / "flexible_turret.toml"
E, RHO, L, M_PAYLOAD, G0 = 7.0e10, 2700.0, 1.2, 2.0, 9.81


def _turret(formulation="linear"):
    mech, _ = load_model(EXAMPLE)
    return mech.compile(formulation=formulation)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_static_sag_of_the_arm_with_its_payload_is_the_cantilever_closed_form():
    """At rest the tube arm (welded to the turret at its root) carries its own weight q = ρAg
    and the payload's m g at the tip node (a weld at 'tip'): δ = mgL³/3EI + qL⁴/8EI,
    θ = mgL²/2EI + qL³/6EI (Euler–Bernoulli, linear statics)."""
    model = _turret()
    sol = fl.solve_static(model, linear=True)
    sec = tube(0.04, 0.003)
    ei, q = E * sec.Iy, RHO * sec.A * G0
    P = M_PAYLOAD * G0
    names = list(model.top.coord_names)
    n = model.top.links[0].n_nodes - 1
    uz = float(np.asarray(sol.q)[names.index(f"arm.node{n}.uz")])
    thy = float(np.asarray(sol.q)[names.index(f"arm.node{n}.thy")])
    assert uz == pytest.approx(-(P * L**3 / (3 * ei) + q * L**4 / (8 * ei)), rel=1e-9)
    assert thy == pytest.approx(P * L**2 / (2 * ei) + q * L**3 / (6 * ei), rel=1e-9)


@pytest.mark.slow
def test_first_frequencies_are_the_tip_loaded_cantilever_in_both_planes():
    """The first two modes (bending in x–y and x–z, equal for a tube) against a converged
    reference of the tip-loaded cantilever: a 24-element model of the same arm on a fixed
    base (the turret's drive holds it): the 6-element example is within 0.1 %, and the two
    planes agree."""
    res = fl.modes(_turret("coupled"), 0.0)
    f = np.asarray(res.frequencies)[:2]
    assert f[0] == pytest.approx(f[1], rel=1e-4)
    m = fl.Mechanism("fine", gravity=(0.0, 0.0, -G0), dim=3)
    m.add(fl.ElasticLink(name="arm", length=L, elements=24, E=E, nu=0.33, density=RHO,
                         diameter=0.04, wall=0.003))
    m.add(fl.RigidBody(name="payload", mass=M_PAYLOAD, inertia=np.eye(3) * 0.002))
    m.add(fl.WeldJoint(name="root", parent="ground", child="arm"))
    m.add(fl.WeldJoint(name="grip", parent="arm", parent_at="tip", child="payload"))
    ref = np.asarray(fl.modes(m.compile(), 0.0).frequencies)[0]
    assert f[0] == pytest.approx(ref, rel=1e-3)


@pytest.mark.slow
def test_the_example_runs_from_the_command_line_to_a_results_file_and_a_drawing(tmp_path):
    out = tmp_path / "turret.nc"
    r = CliRunner().invoke(app, ["run", str(EXAMPLE), "-o", str(out), "--t-end", "0.1",
                                 "--quiet"])
    assert r.exit_code == 0, r.output
    assert "arm tip transverse z displacement" in r.output
    import xarray as xr

    from flexlink.viz.geometry3d import scene3d
    with xr.open_dataset(out) as ds:
        for v in ("arm_tip_transverse_y", "arm_tip_transverse_z", "arm_twist", "arm_x",
                  "arm_z", "arm_bending_moment_y", "arm_von_mises"):
            assert v in ds, v
        z = ds["arm_z"].values
        assert np.all(np.isfinite(z)) and z[-1, -1] < z[-1, 0]     # the tip sags
        sc = scene3d(ds)
        arm = next(s for s in sc.shapes if s.name == "arm")
        np.testing.assert_allclose(arm.z, z)


@pytest.mark.slow
def test_a_spatial_link_bent_past_its_familys_range_is_warned_with_the_remedy():
    """A spatial moderate-rotation cantilever bent out of plane by its own weight past 0.3 rad
    (the angle of the node rotation by the log map): the elastic-rotation monitor warns, naming
    the link, and advises the large-rotation family by its user-facing name."""
    m = fl.Mechanism("floppy", gravity=(0.0, 0.0, -G0), dim=3)
    m.add(fl.ElasticLink(name="strip", length=1.0, elements=4, EA=1e6, EI=2.0, GJ=2.0,
                         mass_per_length=1.0, polar_mass_moment=1e-4, rayleigh_alpha=5.0))
    m.add(fl.WeldJoint(name="root", parent="ground", child="strip"))
    with pytest.warns(fl.FlexlinkValidityWarning, match="elastic rotation"):
        sol = fl.simulate(m.compile(), 0.6, 0.01, raise_on_failure=False)
    w = [x for x in sol.warnings if x.check == "elastic_rotation"]
    assert w and w[0].item == "strip" and 'beam = "reissner"' in w[0].remedy, sol.warnings
    assert w[0].value > 0.3


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_a_joint_offset_from_a_link_node_is_a_lever_carried_by_the_node():
    """A 5 kg mass welded 0.12 m beside the tip of a massless tube (parent_offset in the tip
    node's frame): its weight twists the tube by T L/GJ with T = m g e and bends it by
    P L³/3EI (linear statics; the one Newton step's tangent has the offset weight's load
    stiffness, a 1e-6 relative effect on the deflection). An offset on a rigid body is an
    error that says to give the point instead."""
    L, E, G, d, m, e = 1.0, 7e10, 2.6e10, 0.03, 5.0, 0.12
    mech = fl.Mechanism("lever", gravity=(0.0, 0.0, -G0), dim=3)
    mech.add(fl.ElasticLink(name="arm", length=L, elements=4, E=E, G=G, diameter=d,
                            mass_per_length=1e-9, polar_mass_moment=1e-9))
    mech.add(fl.RigidBody(name="mass", mass=m, inertia=np.eye(3) * 1e-4))
    mech.add(fl.WeldJoint(name="root", parent="ground", child="arm"))
    mech.add(fl.WeldJoint(name="grip", parent="arm", parent_at="tip", parent_offset=(0, e, 0),
                          child="mass"))
    model = mech.compile(formulation="linear")
    q, names = np.asarray(fl.solve_static(model, linear=True).q), list(model.top.coord_names)
    i = np.pi * d**4 / 64
    assert q[names.index("arm.node4.thx")] == pytest.approx(-m * G0 * e * L / (G * 2 * i),
                                                            rel=1e-10)
    assert q[names.index("arm.node4.uz")] == pytest.approx(-m * G0 * L**3 / (3 * E * i),
                                                           rel=1e-5)
    bad = fl.Mechanism("bad", gravity=(0.0, 0.0, -G0), dim=3)
    bad.add(fl.RigidBody(name="a", mass=1.0, inertia=np.eye(3) * 1e-3))
    bad.add(fl.RigidBody(name="b", mass=1.0, inertia=np.eye(3) * 1e-3))
    bad.add(fl.WeldJoint(name="root", parent="ground", child="a"))
    bad.add(fl.WeldJoint(name="w", parent="a", parent_offset=(0, 0.1, 0), child="b"))
    with pytest.raises(fl.ModelError, match="parent_offset is for a joint on an elastic"):
        bad.compile()


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_a_spring_from_the_ground_to_a_spatial_link_tip_adds_its_stiffness():
    """A spring-damper from the ground point (L, 0, −1) to the tip of a straight tube along x
    (stiffness k, rest length 0.5: a tension k/2 at the undeformed state) pulls the tip down:
    linear statics gives u_z = −(k/2)/(3EI/L³ + k), the cantilever and the spring in parallel."""
    L, E, d, k = 1.0, 7e10, 0.02, 2.0e3
    mech = fl.Mechanism("spring", gravity=(0.0, 0.0, 0.0), dim=3)
    mech.add(fl.ElasticLink(name="arm", length=L, elements=4, E=E, nu=0.3, diameter=d,
                            density=2700.0))
    mech.add(fl.WeldJoint(name="root", parent="ground", child="arm"))
    mech.add(fl.SpringDamper(name="spring", body_a="ground", at_a=(L, 0.0, -1.0), body_b="arm",
                             at_b="tip", stiffness=k, rest_length=0.5))
    model = mech.compile(formulation="linear")
    q, names = np.asarray(fl.solve_static(model, linear=True).q), list(model.top.coord_names)
    kb = 3 * E * np.pi * d**4 / 64 / L**3
    assert q[names.index("arm.node4.uz")] == pytest.approx(-0.5 * k / (kb + k), rel=1e-10)


def _flexible_arm(stiff=1.0, formulation="coupled", elements=3):
    """A turret and two elastic aluminium tube links (0.6 m, 0.5 m) on spatial revolutes with
    a 2 kg payload, every joint driven by a quintic move in 0.6 s."""
    m = fl.Mechanism("flex_arm", gravity=(0.0, 0.0, -G0), dim=3)
    m.add(fl.RigidBody(name="base", mass=3.0, inertia=np.diag([0.02, 0.02, 0.03]),
                       com=(0, 0, 0.05)))
    link = dict(E=7e10 * stiff, nu=0.33, density=2700.0, diameter=0.05, wall=0.004,
                elements=elements)
    m.add(fl.ElasticLink(name="upper", length=0.6, **link))
    m.add(fl.ElasticLink(name="fore", length=0.5, **link))
    m.add(fl.RigidBody(name="payload", mass=2.0, inertia=np.eye(3) * 2e-3, com=(0.05, 0, 0)))
    for name, parent, at, child, axis, end in (("j1", "ground", (0, 0, 0), "base", (0, 0, 1), 1.0),
                                               ("j2", "base", (0, 0, 0.1), "upper", (0, 1, 0), -0.6),
                                               ("j3", "upper", "tip", "fore", (0, 1, 0), 0.9)):
        m.add(fl.SpatialRevoluteJoint(name=name, parent=parent, parent_at=at, child=child,
                                      axis=axis, drive=fl.Quintic(end=end, duration=0.6)))
    m.add(fl.WeldJoint(name="grip", parent="fore", parent_at="tip", child="payload"))
    return m.compile(formulation=formulation)


@pytest.mark.slow
def test_a_flexible_arm_with_stiffened_links_drives_like_the_rigid_model():
    """Rigid limit: the elastic links made 1e4× stiffer, started from static equilibrium
    (initial = "static") and integrated with rho_inf = 0 (the stiffened links' modes are far
    above 1/dt and are damped out), give the drive torques of formulation = "rigid" to 2e-4
    of each torque's peak over the whole move (the start of the move excites the stiff links:
    the largest difference is at t ≈ 0.02 s) and to 1e-5 after it (t ≥ 0.2 s; measured 1.3e-6,
    the quasi-static deflection). With rho_inf = 0.9 the start transient lingers: 1.5e-3 at
    1e4, 2.6e-4 at 1e5, 3.0e-5 at 1e6 (it vanishes with the stiffness)."""
    ig = fl.GeneralizedAlpha(rho_inf=0.0)
    ref = fl.simulate(_flexible_arm(formulation="rigid"), 0.6, 2e-3)
    R = np.stack([np.asarray(ref.drive_force(j)) for j in ("j1", "j2", "j3")], 1)
    sol = fl.simulate(_flexible_arm(stiff=1e4), 0.6, 2e-3, initial="static", integrator=ig)
    r = np.stack([np.asarray(sol.drive_force(j)) for j in ("j1", "j2", "j3")], 1)
    peak = np.abs(R).max(axis=0)
    late = np.asarray(sol.t) >= 0.2
    assert np.all(np.abs(r - R).max(axis=0) < 2e-4 * peak)
    assert np.all(np.abs(r - R)[late].max(axis=0) < 1e-5 * peak)
