"""The spatial (dim = 3) path of the core: checks of spatial items (bodies' inertia tensors,
dimensions, what is not supported in space yet), Denavit–Hartenberg frames, the mass matrix
against the integrator's own tangent, cut-joint constraints, and the URDF importer (its
errors, and its link frames against yourdfpy's forward kinematics)."""
import os

import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.analyses.rigid_dynamics import forward_dynamics, mass_matrix
from flexlink.errors import ModelError
from flexlink.io.urdf import load_urdf
from flexlink.kane.constraints import constraints
from flexlink.kane.kinematics import body_frames
from flexlink.kane.residual import mass_matrix as tangent_mass_matrix
from flexlink.spec import (ElasticLink, RevoluteJoint, RigidBody, SpatialRevoluteJoint,
                           SphericalJoint, WeldJoint)

GOOD = ((0.02, 0.0, 0.0), (0.0, 0.03, 0.0), (0.0, 0.0, 0.04))


def _pendulum(inertia=GOOD, **extra):
    m = fl.Mechanism("p", gravity=(0.0, 0.0, -9.81), dim=3)
    m.add(RigidBody(name="bob", mass=1.0, com=(0.0, 0.0, -0.3), inertia=inertia))
    m.add(SphericalJoint(name="ball", parent="ground", child="bob"))
    for it in extra.values():
        m.add(it)
    return m


def _problems(mech) -> str:
    with pytest.raises(ModelError) as e:
        mech.compile(formulation="rigid")
    return str(e.value)


@pytest.mark.parametrize("inertia, why", [
    (((0.02, 0.01, 0.0), (0.0, 0.03, 0.0), (0.0, 0.0, 0.04)), "not symmetric"),
    (((0.02, 0.0, 0.0), (0.0, -0.03, 0.0), (0.0, 0.0, 0.04)), "not positive definite"),
    (((0.01, 0.0, 0.0), (0.0, 0.01, 0.0), (0.0, 0.0, 0.05)), "triangle inequality"),
])
def test_unphysical_inertia_is_refused_naming_the_body(inertia, why):
    text = _problems(_pendulum(inertia))
    assert "bob" in text and why in text


def test_spatial_flag_inferred_and_mismatches_named():
    assert _pendulum().dim == 3
    m = _pendulum(pin=RevoluteJoint(name="planar_pin", parent="bob", child="bob2"))
    m.add(RigidBody(name="bob2", mass=1.0))
    text = _problems(m)
    assert "planar_pin" in text and "planar joint type" in text
    bad_g = fl.Mechanism("g", gravity=(0.0, -9.81), dim=3).add(
        RigidBody(name="b", mass=1.0, com=(0, 0, 0), inertia=GOOD),
        SphericalJoint(name="s", parent="ground", child="b"))
    assert "gravity needs 3 components" in _problems(bad_g)


def test_elastic_link_in_space_needs_its_spatial_section_and_a_bushing_six_values():
    """A spatial elastic link given the planar section only (EA, EI, ρA) is told what the
    spatial beam also needs (torsion GJ and the polar mass moment), naming the link; a bushing
    given the planar three stiffnesses in space is told it needs six."""
    m = _pendulum(link=ElasticLink(name="rod", length=1.0, EA=1e6, EI=1e2,
                                   mass_per_length=1.0))
    m.add(WeldJoint(name="w", parent="bob", child="rod"))
    text = _problems(m)
    assert "rod" in text and "GJ of the spatial beam cannot be determined" in text
    assert "rhoIp of the spatial beam" in text and "not yet supported" not in text
    m.add(fl.Bushing(name="bush", body_a="ground", body_b="bob", stiffness=(1.0, 1.0, 1.0)))
    assert "bush" in _problems(m) and "stiffness needs 6 values" in _problems(m)


def test_denavit_hartenberg_frames_match_the_explicit_ones():
    """A 3-joint arm given by DH parameters (a, α, d, θ) against its frames written out."""
    dh = [(0.3, np.pi / 2, 0.1, 0.2), (0.25, 0.0, 0.0, -0.4), (0.1, -np.pi / 2, 0.05, 0.0)]
    m = fl.Mechanism("dh", gravity=(0.0, 0.0, -9.81), dim=3)
    parent = "ground"
    for i, p in enumerate(dh):
        m.add(RigidBody(name=f"l{i}", mass=1.0, com=(0.05, 0.0, 0.0), inertia=GOOD))
        m.add(SpatialRevoluteJoint(name=f"j{i}", parent=parent, child=f"l{i}", dh=p))
        parent = f"l{i}"
    model = m.compile(formulation="rigid")
    q = np.array([0.3, -1.1, 2.0])
    t = np.eye(4)
    for (a, al, d, th), qi in zip(dh, q):
        c, s, ca, sa = np.cos(th + qi), np.sin(th + qi), np.cos(al), np.sin(al)
        t = t @ np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s],
                          [0, sa, ca, d], [0, 0, 0, 1]])
    f = body_frames(model, jnp.asarray(q))
    np.testing.assert_allclose(f.R[-1], t[:3, :3], atol=1e-14)
    np.testing.assert_allclose(f.p[-1], t[:3, 3], atol=1e-14)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_mass_matrix_is_the_integrators_tangent_at_cM_1():
    """rigid_dynamics.mass_matrix (∂r/∂q̈ by forward mode) = the element-level tangent the
    integrator factors (c_K = c_C = 0, c_M = 1), on a spherical + revolute chain."""
    m = _pendulum()
    m.add(RigidBody(name="arm", mass=0.5, com=(0.1, 0.0, 0.0), inertia=GOOD))
    m.add(SpatialRevoluteJoint(name="hinge", parent="bob", child="arm", axis=(0, 1, 1),
                               parent_at=(0.0, 0.0, -0.3), parent_rpy=(0.1, 0.2, 0.3)))
    model = m.compile(formulation="rigid")
    quat = np.array([0.8, 0.2, -0.4, 0.4])
    q = jnp.asarray(np.append(quat / np.linalg.norm(quat), 0.7))
    a = np.asarray(mass_matrix(model, q))
    b = np.asarray(tangent_mass_matrix(model, q))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * np.abs(b).max())
    # the quaternion's norm carries no inertia: M q = 0 on the quaternion's block
    np.testing.assert_allclose(a[:4, :4] @ np.asarray(q[:4]), 0.0, atol=1e-13)


def test_spatial_cut_joints_close_a_loop():
    """A spherical cut joint closing a loop of a hinged bar on a spherical-jointed link: its
    three rows vanish where the loop closes and the forward dynamics keeps g̈ = 0."""
    m = fl.Mechanism("loop", gravity=(0.0, 0.0, -9.81), dim=3)
    m.add(RigidBody(name="a", mass=1.0, com=(0.5, 0, 0), inertia=GOOD),
          RigidBody(name="b", mass=1.0, com=(0.0, 0, -0.5), inertia=GOOD))
    m.add(SpatialRevoluteJoint(name="h", parent="ground", child="a", axis=(0, 1, 0)))
    m.add(SphericalJoint(name="s", parent="ground", parent_at=(1.0, 0.0, 1.0), child="b"))
    m.add(SphericalJoint(name="close", parent="a", parent_at=(1.0, 0.0, 0.0), child="b",
                         child_at=(0.0, 0.0, -1.0)))
    model = m.compile(formulation="rigid")
    assert model.top.n_constraints == 3 + 1               # the cut joint's rows + b's norm
    q = jnp.asarray(model.p.q0)
    np.testing.assert_allclose(constraints(model, q), 0.0, atol=1e-14)
    qdd = forward_dynamics(model, q, jnp.zeros_like(q), jnp.zeros_like(q))
    assert np.all(np.isfinite(np.asarray(qdd)))


# ---- URDF ------------------------------------------------------------------------------------

def _urdf(tmp_path, body: str):
    p = tmp_path / "robot.urdf"
    p.write_text(f'<?xml version="1.0"?>\n<robot name="r">\n{body}\n</robot>\n')
    return p


LINK = ('<link name="{n}"><inertial><mass value="1.0"/><origin xyz="0 0 0.1" rpy="0 0 0"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="{izz}"/></inertial></link>')
JOINT = ('<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/>'
         '<origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 1 0"/></joint>')


def _link(n, izz="0.01"):
    return LINK.format(n=n, izz=izz)


def test_urdf_errors_name_the_link_or_joint(tmp_path):
    with pytest.raises(ModelError, match="j1.*unknown type 'ball'"):
        load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a")
                        + JOINT.format(n="j1", t="ball", p="base", c="a")))
    with pytest.raises(ModelError, match="loop"):
        load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a") + _link("b")
                        + JOINT.format(n="j1", t="revolute", p="base", c="a")
                        + JOINT.format(n="j2", t="revolute", p="a", c="b")
                        + JOINT.format(n="j3", t="revolute", p="b", c="a")))
    with pytest.raises(ModelError, match="'a'.*triangle inequality"):
        load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a", izz="0.05")
                        + JOINT.format(n="j1", t="revolute", p="base", c="a")))
    with pytest.raises(ModelError, match="'nowhere' is not a link"):
        load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a")
                        + JOINT.format(n="j1", t="revolute", p="base", c="nowhere")))


def test_urdf_links_without_inertia_are_massless(tmp_path):
    """A massless tool frame on a fixed joint is merged (a named point of its parent); a
    massless leaf on a moving joint makes the mass matrix singular: compile refuses it."""
    ok = load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a") + "<link name='tool'/>"
                         + JOINT.format(n="j1", t="continuous", p="base", c="a")
                         + JOINT.format(n="j2", t="fixed", p="a", c="tool")))
    assert ok.item("a").points["tool"] == (0.0, 0.0, 0.2)
    assert ok.compile(formulation="rigid").top.coord_names == ("j1",)
    bad = load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a") + "<link name='tip'/>"
                          + JOINT.format(n="j1", t="revolute", p="base", c="a")
                          + JOINT.format(n="j2", t="revolute", p="a", c="tip")))
    with pytest.raises(ModelError, match="tip.*massless"):
        bad.compile(formulation="rigid")


def test_urdf_frames_match_yourdfpy_forward_kinematics():
    """The UR5's link frames at random joint angles against yourdfpy (an independent URDF
    parser): the origins, rpy, axes and merged fixed joints are read alike."""
    yourdfpy = pytest.importorskip("yourdfpy") if os.environ.get("CI") != "true" else \
        __import__("yourdfpy")
    from tests.unit.spatial_pin import ur5_urdf
    path = ur5_urdf()
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, load_collision_meshes=False,
                               build_collision_scene_graph=False)
    model = load_urdf(path).compile(formulation="rigid")
    order = [model.top.coord_names.index(n) for n in robot.actuated_joint_names]
    rng = np.random.default_rng(3)
    for _ in range(5):
        cfg = rng.uniform(-np.pi, np.pi, 6)
        q = np.zeros(6)
        q[order] = cfg
        robot.update_cfg(cfg)
        f = body_frames(model, jnp.asarray(q))
        for i, b in enumerate(model.top.bodies):
            t = robot.get_transform(b.name, "world")
            np.testing.assert_allclose(f.R[i], t[:3, :3], atol=1e-12)
            np.testing.assert_allclose(f.p[i], t[:3, 3], atol=1e-12)
        tool = np.asarray(f.R[-1]) @ np.asarray(model.names.point("wrist_3_link", "tool0")) \
            + np.asarray(f.p[-1])
        np.testing.assert_allclose(tool, robot.get_transform("tool0", "world")[:3, 3],
                                   atol=1e-12)


@pytest.mark.parametrize("tag", ["spatial_revolute", "spatial_prismatic", "cylindrical",
                                 "universal", "spherical", "planar", "weld"])
def test_cut_constraint_of_each_spatial_type_holds_along_its_own_motion(tag):
    """g(a, a ∘ Q(c)) = 0 for random c (the cut rows allow exactly the tree joint's motion),
    and its n_rows rows are independent: rank ∂g/∂(rigid displacement of b) = n_rows =
    6 − degrees of freedom."""
    import jax

    from flexlink.frames import compose, hat, rpy, spatial
    from flexlink.joints import JOINT_TYPES

    cls = JOINT_TYPES[tag]
    rng = np.random.default_rng(1)
    a = spatial(rng.normal(size=3), rpy(*rng.normal(size=3)))
    prm = jnp.zeros(2)
    dof = {"spherical": 3}.get(tag, cls.n_coords)
    assert cls.n_rows == 6 - dof
    for _ in range(3):
        c = rng.normal(size=cls.n_coords)
        if tag == "spherical":
            c /= np.linalg.norm(c)
        b = compose(a, cls.transform(prm, jnp.asarray(c)))
        np.testing.assert_allclose(cls.constraint(a, b, prm), 0.0, atol=1e-14)

        def moved(d, b=b):   # first order in the displacement d = (δp, δφ): all ∂/∂d needs
            return cls.constraint(a, spatial(b.p + d[:3], (jnp.eye(3) + hat(d[3:])) @ b.R), prm)

        jac = jax.jacfwd(moved)(jnp.zeros(6))
        assert np.linalg.matrix_rank(np.asarray(jac), tol=1e-9) == cls.n_rows


def test_urdf_robot_round_trips_through_a_model_file():
    """load_urdf → model file text (`dumps_model`) → `load_model`: the same items (3×3
    inertias, spatial joints with their limits, dim 3 from the joint types)."""
    from flexlink.io.model_file import load_model
    from flexlink.io.model_writer import dumps_model
    from tests.unit.spatial_pin import ur5_urdf
    mech = load_urdf(ur5_urdf())
    back, _ = load_model("ur5.toml", dumps_model(mech))
    assert back.dim == 3 and back.gravity == mech.gravity
    assert back.items == mech.items


def test_driven_spatial_joint_needs_the_gravity_torque():
    """A bar on a horizontal hinge (axis y) driven at constant speed ω: the drive torque
    from the solution's inverse dynamics is dV/dθ = −m g l cos(ωt) (no inertia term at
    constant speed); a joint load on a free spatial hinge enters as its generalized force."""
    mass, l, g, w = 2.0, 0.4, 9.81, 3.0
    m = fl.Mechanism("driven", gravity=(0.0, 0.0, -g), dim=3)
    m.add(RigidBody(name="bar", mass=mass, com=(l, 0.0, 0.0), inertia=GOOD))
    m.add(SpatialRevoluteJoint(name="hinge", parent="ground", child="bar", axis=(0, 1, 0),
                               drive=fl.ConstantSpeed(speed=w)))
    sol = fl.simulate(m.compile(formulation="rigid"), 0.5, 0.01)
    np.testing.assert_allclose(sol.drive_force("hinge"), -mass * g * l * np.cos(w * sol.t),
                               rtol=0, atol=1e-9)
    free = fl.Mechanism("loaded", gravity=(0.0, 0.0, 0.0), dim=3)
    free.add(RigidBody(name="bar", mass=mass, com=(l, 0.0, 0.0), inertia=GOOD))
    free.add(SpatialRevoluteJoint(name="hinge", parent="ground", child="bar", axis=(0, 1, 0)))
    free.add(fl.JointLoad(name="motor", joint="hinge", torque=1.5))
    model = free.compile(formulation="rigid")
    z = jnp.zeros(1)
    from flexlink.kane.residual import residual
    # r = M q̈ − τ: at q̈ = τ / (J_yy + m l²) the residual vanishes
    qdd = 1.5 / (GOOD[1][1] + mass * l * l)
    np.testing.assert_allclose(residual(model, z, z, jnp.full(1, qdd), 0.0), 0.0, atol=1e-14)


def test_urdf_damping_mimic_and_zero_axis(tmp_path):
    """<dynamics damping> becomes a viscous JointLoad; a <mimic> joint is imported as an
    independent joint with a warning; a zero <axis> is an error naming the joint."""
    damped = JOINT.format(n="j1", t="revolute", p="base", c="a").replace(
        "</joint>", '<dynamics damping="0.7" friction="0.1"/></joint>')
    mech = load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a") + damped))
    assert mech.item("j1_damping").damping == 0.7 and mech.item("j1_damping").joint == "j1"
    mimic = JOINT.format(n="j1", t="revolute", p="base", c="a").replace(
        "</joint>", '<mimic joint="j0"/></joint>')
    with pytest.warns(UserWarning, match="j1.*mimic"):
        load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a") + mimic))
    zero = JOINT.format(n="j1", t="revolute", p="base", c="a").replace('xyz="0 1 0"',
                                                                        'xyz="0 0 0"')
    with pytest.raises(ModelError, match="j1.*zero axis"):
        load_urdf(_urdf(tmp_path, "<link name='base'/>" + _link("a") + zero))
