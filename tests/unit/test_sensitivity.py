"""flexlink.sensitivity equals central finite differences (1e-5 relative) for a deflection, a
stress and a frequency, in forward and reverse mode."""
import numpy as np
import pytest

import flexlink as fl
from flexlink.library import slider_crank, spin_up_beam, spinning_beam
from flexlink.parameters import with_parameters
from flexlink.results.stresses import link_stresses

TIGHT = fl.GeneralizedAlpha(atol=1e-14, rtol=1e-13)


def central(f, mech, path, x, rel=1e-4):
    h = abs(x) * rel
    return (f(with_parameters(mech, {path: x + h})) - f(with_parameters(mech, {path: x - h}))) / (2 * h)


@pytest.mark.parametrize("mode", [pytest.param("reverse", marks=pytest.mark.slow), pytest.param("forward", marks=pytest.mark.slow)])
def test_tip_deflection_of_spin_up_beam(mode):
    m = spin_up_beam(elements=2)
    t_end, dt = 2.0, 1e-2
    # the sensitivity run is simulate's run (same step, Newton and retries): at tight Newton
    # tolerance both are converged to round-off, and compared with central differences
    sens = fl.sensitivity(m, ["beam.EI", "beam.mass_per_length", "hub.drive.final_speed"],
                          lambda s: s.node_displacement("beam", "tip")[-1, 1],
                          t_end=t_end, dt=dt, mode=mode, integrator=TIGHT)

    def tip(mech):
        sol = fl.simulate(mech.compile(), t_end, dt, integrator=TIGHT)
        return sol.node_displacement("beam", "tip")[-1, 1]

    assert sens.value == pytest.approx(tip(m), rel=1e-8)
    for path, g in sens.gradient.items():
        fd = central(tip, m, path, sens.parameters[path])
        assert g == pytest.approx(fd, rel=1e-5), path
        assert abs(g) > 0


@pytest.mark.slow
def test_peak_fibre_stress_of_slider_crank_rod():
    m = slider_crank(elements=4)
    t_end, dt = 0.01, 1e-4
    sens = fl.sensitivity(m, ["rod.diameter", "crank_joint.drive.speed"],
                          lambda s: s.peak(s.fibre_stress("rod")), t_end=t_end, dt=dt,
                          integrator=TIGHT)

    def peak(mech):
        model = mech.compile()
        sol = fl.simulate(model, t_end, dt, integrator=TIGHT)
        return link_stresses(model, sol.q, mech)["rod"].envelope()["sigma_max"]

    assert sens.value == pytest.approx(peak(m), rel=1e-7)
    for path, g in sens.gradient.items():
        assert g == pytest.approx(central(peak, m, path, sens.parameters[path]), rel=1e-5), path


@pytest.mark.parametrize("mode", [pytest.param("reverse", marks=pytest.mark.slow), pytest.param("forward", marks=pytest.mark.slow)])
def test_first_frequency_of_spinning_beam(mode):
    m = spinning_beam(speed=3.0, elements=6)
    sens = fl.sensitivity(m, ["beam.EI", "hub.drive.speed", "beam.length"], lambda w: w[0],
                          analysis="modes", mode=mode)

    def w1(mech):
        return float(fl.modes(mech.compile(), gyroscopic=False).frequencies[0])

    assert sens.value == pytest.approx(w1(m), rel=1e-9)
    for path, g in sens.gradient.items():
        assert g == pytest.approx(central(w1, m, path, sens.parameters[path]), rel=1e-5), path
    # the speed stiffens the beam: ω₁ grows with the hub speed
    assert sens.gradient["hub.drive.speed"] > 0


def test_bad_requests():
    m = spin_up_beam(elements=2)
    with pytest.raises(fl.ModelError, match="integer"):
        fl.sensitivity(m, ["beam.elements"], lambda s: s.q[-1, 0], t_end=0.1, dt=0.01)
    with pytest.raises(fl.ModelError, match="t_end and dt"):
        fl.sensitivity(m, ["beam.EI"], lambda s: s.q[-1, 0])
    with pytest.raises(fl.ModelError, match="mode"):
        fl.sensitivity(m, ["beam.EI"], lambda s: s.q[-1, 0], t_end=0.1, dt=0.01, mode="sideways")
    with pytest.raises(fl.ModelError, match="derivative_solver"):
        fl.sensitivity(m, ["beam.EI"], lambda s: s.q[-1, 0], t_end=0.1, dt=0.01,
                       derivative_solver="guess")


@pytest.mark.slow
def test_iterative_and_direct_derivative_solvers_agree():
    """The iterative solves preconditioned with the modified-Newton matrix (default) against the
    exact matrix factored at every step: the same discrete derivatives to ~1e-9."""
    m = spin_up_beam(elements=2)
    paths = ["beam.EI", "beam.mass_per_length", "hub.drive.final_speed"]
    resp = lambda s: s.node_displacement("beam", "tip")[-1, 1]   # noqa: E731
    a = fl.sensitivity(m, paths, resp, t_end=2.0, dt=1e-2)
    b = fl.sensitivity(m, paths, resp, t_end=2.0, dt=1e-2, derivative_solver="direct")
    assert a.value == pytest.approx(b.value, rel=1e-8)
    for p in paths:
        assert a.gradient[p] == pytest.approx(b.gradient[p], rel=1e-7), p


@pytest.mark.slow
def test_richardson_and_gmres_adjoint_solves_agree(monkeypatch):
    """The adjoint solves by preconditioned Richardson iterations (default) and by GMRES alone
    (what a step falls back to when Richardson stalls): the same derivatives, and both finite."""
    import jax

    from flexlink.integrators import adjoint

    m = spin_up_beam(elements=2)
    paths = ["beam.EI", "hub.drive.final_speed"]
    resp = lambda s: s.node_displacement("beam", "tip")[-1, 1]   # noqa: E731
    a = fl.sensitivity(m, paths, resp, t_end=1.0, dt=1e-2)
    jax.clear_caches()
    monkeypatch.setattr(adjoint, "RICHARDSON_MAX", 0)
    b = fl.sensitivity(m, paths, resp, t_end=1.0, dt=1e-2)
    for p in paths:
        assert np.isfinite(a.gradient[p]) and a.gradient[p] != 0.0, p
        assert a.gradient[p] == pytest.approx(b.gradient[p], rel=1e-8), p


@pytest.mark.slow
def test_spatial_arm_sensitivity_equals_central_differences():
    """A spatial model (universal shoulder, revolute elbow, falling under gravity): the
    reverse-mode derivatives of the final elbow angle with respect to a mass, a length (the
    elbow's place on the upper body), an inertia and an initial angle equal central
    differences."""
    from flexlink import RigidBody, SpatialRevoluteJoint, UniversalJoint

    def arm():
        m = fl.Mechanism("arm3d", gravity=(0.0, 0.0, -9.81), dim=3)
        m.add(RigidBody(name="upper", mass=1.2, com=(0.15, 0.0, 0.0),
                        inertia=((1e-3, 0, 0), (0, 9e-3, 0), (0, 0, 9e-3)),
                        points={"elbow": (0.3, 0.0, 0.0)}),
              RigidBody(name="fore", mass=0.7, com=(0.12, 0.0, 0.0),
                        inertia=((5e-4, 0, 0), (0, 3e-3, 0), (0, 0, 3e-3))),
              UniversalJoint(name="shoulder", parent="ground", child="upper",
                             angles=(0.3, -0.2)),
              SpatialRevoluteJoint(name="elbow", parent="upper", child="fore",
                                   parent_at="elbow", axis=(0.0, 1.0, 0.0), angle=0.4))
        return m

    mech = arm()
    t_end, dt = 0.3, 5e-3
    sens = fl.sensitivity(mech, ["fore.mass", "upper.points.elbow[0]", "fore.inertia[1][1]",
                                 "shoulder.angles[0]"],
                          lambda s: s.joint("elbow")[0][-1], t_end=t_end, dt=dt,
                          formulation="rigid", integrator=TIGHT)

    def final(mv):
        sol = fl.simulate(mv.compile(formulation="rigid"), t_end, dt, integrator=TIGHT)
        return sol.joint("elbow")[0][-1]

    assert sens.value == pytest.approx(final(mech), rel=1e-8)
    for path, g in sens.gradient.items():
        fd = central(final, mech, path, sens.parameters[path])
        assert g == pytest.approx(fd, rel=1e-5), path
        assert abs(g) > 1e-6
