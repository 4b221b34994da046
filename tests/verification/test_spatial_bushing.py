"""The 6-axis bushing in space: a rigid body held to the ground by one bushing only, loaded by a
force and a moment, rests where each of the six stiffnesses carries its own component (small
loads: linear statics to the closed form k⁻¹ f about A's axes, any orientation of the bushing's
frame); the elastic part is conservative (a free swing keeps its energy at ρ∞ = 1); its outputs
have six components; the wrong number of components is named; the planar bushing is unchanged."""
import numpy as np
import pytest

import flexlink as fl

K = (2.0e4, 3.0e4, 5.0e4, 300.0, 500.0, 700.0)
C = (5.0, 6.0, 7.0, 0.1, 0.2, 0.3)
TURN = (0.3, -0.2, 0.5)              # the bushing's frame on the ground, roll-pitch-yaw


def _mount(stiffness=K, damping=(0.0,) * 6, force=(0.0, 0.0, 0.0), moment=None, rest=None):
    """A 3 kg block on a free joint, held by a bushing from a turned ground frame; gravity
    off."""
    m = fl.Mechanism("mount", gravity=(0.0, 0.0, 0.0), dim=3)
    m.add(fl.RigidBody(name="block", mass=3.0, inertia=np.diag([0.02, 0.03, 0.04]),
                       points={"pad": (0.0, 0.0, 0.0)}))
    m.add(fl.FreeJoint(name="float", parent="ground", child="block",
                       parent_at=(0.1, 0.2, 0.3), parent_rpy=TURN))
    extra = {} if rest is None else {"rest": rest}
    m.add(fl.RigidBody(name="frame", mass=0.0, inertia=np.zeros((3, 3))))
    m.add(fl.WeldJoint(name="base", parent="ground", child="frame", parent_at=(0.1, 0.2, 0.3),
                       parent_rpy=TURN))
    m.add(fl.Bushing(name="mount_bushing", body_a="frame", at_a=(0.0, 0.0, 0.0),
                     body_b="block", at_b="pad", stiffness=stiffness, damping=damping, **extra))
    if any(force) or moment is not None:
        m.add(fl.PointLoad(name="load", body="block", at="pad", force=force, moment=moment,
                           frame="body"))
    return m


def test_each_stiffness_carries_its_own_component():
    f, mo = np.array([2.0, -3.0, 4.0]), np.array([0.05, -0.04, 0.03])
    model = _mount(force=tuple(f), moment=tuple(mo)).compile()
    sol = fl.solve_static(model)
    from flexlink.kane.force_elements import measures

    s = np.asarray(measures(model, sol.q))
    # loads in the block's frame (frame = "body"), which stays nearly A's frame: s = f / k
    np.testing.assert_allclose(s[:3], f / np.array(K[:3]), rtol=2e-3, atol=1e-12)
    np.testing.assert_allclose(s[3:], mo / np.array(K[3:]), rtol=2e-3, atol=1e-12)


def test_the_rest_pose_is_where_the_bushing_holds_the_body():
    rest = (0.01, -0.02, 0.03, 0.1, -0.05, 0.2)
    model = _mount(rest=rest).compile()
    from flexlink.kane.force_elements import measures

    sol = fl.solve_static(model)
    np.testing.assert_allclose(np.asarray(measures(model, sol.q)), rest, atol=1e-9)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_the_free_swing_keeps_its_energy():
    """Released from s = 0 around a rest pose: T + ½ Σ k (s − rest)² is constant up to the
    integrator's second-order energy error at ρ∞ = 1 (measured 1.1e-4 at dt = 5e-4 s and
    2.7e-5 at 2.5e-4 s over 0.3 s: it vanishes as dt², so the bushing itself is conservative)."""
    import jax
    from flexlink.kane.force_elements import measures

    rest = np.array([0.0, 0.01, 0.02, 0.2, -0.1, 0.15])
    model = _mount(rest=tuple(rest)).compile()
    drift = []
    for dt in (5e-4, 2.5e-4):
        sol = fl.simulate(model, 0.3, dt, integrator=fl.GeneralizedAlpha(rho_inf=1.0))
        assert sol.failure is None
        kin = sol.energy()[0]
        s = np.asarray(jax.vmap(lambda q: measures(model, q))(np.asarray(sol.q)))
        total = kin + 0.5 * np.sum(np.array(K) * (s - rest)**2, axis=1)
        assert np.ptp(kin) > 0.5 * np.max(total)                   # it really swings
        drift.append(np.ptp(total) / np.max(total))
    assert drift[0] < 2e-4 and drift[1] < drift[0] / 3.5, drift


def test_spatial_outputs_and_wrong_sizes_are_named():
    from flexlink.results.load_outputs import load_histories

    model = _mount(damping=C, rest=(0.0, 0.0, 0.01, 0.0, 0.0, 0.1)).compile()
    sol = fl.simulate(model, 0.01, 1e-3)
    out = load_histories(model, np.asarray(sol.t), np.asarray(sol.q), np.asarray(sol.qd))
    for lab in ("x", "y", "z", "rotation_x", "rotation_y", "rotation_z", "force_x", "force_y",
                "force_z", "moment_x", "moment_y", "moment_z"):
        assert f"mount_bushing_{lab}" in out, lab
    with pytest.raises(fl.ModelError) as e:
        _mount(stiffness=(1.0, 2.0, 3.0)).compile()
    assert "mount_bushing" in str(e.value) and "needs 6 values" in str(e.value)
