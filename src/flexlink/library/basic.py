"""Small reference systems: cantilever, spinning beam, pendulums."""
from __future__ import annotations

from ..drives import ConstantSpeed
from ..spec import (ClampJoint, ElasticLink, Mechanism, PointLoad, RevoluteJoint, RigidBody)


def cantilever(*, length: float = 1.0, EA: float = 1e8, EI: float = 1e3,
               mass_per_length: float = 1.0, elements: int = 8,
               tip_force: tuple[float, float] = (0.0, 0.0), gravity: float = 0.0) -> Mechanism:
    """A beam ("beam") clamped to ground at the origin along +x, optional tip force [N]."""
    m = Mechanism("cantilever", gravity=(0.0, -gravity))
    m.add(ElasticLink(name="beam", length=length, elements=elements, EA=EA, EI=EI,
                      mass_per_length=mass_per_length))
    m.add(ClampJoint(name="clamp", parent="ground", child="beam"))
    if tip_force != (0.0, 0.0):
        m.add(PointLoad(name="tip_load", body="beam", at="tip", force=tip_force))
    return m


def spinning_beam(*, length: float = 1.0, EA: float = 1e7, EI: float = 1.0,
                  mass_per_length: float = 1.0, speed: float = 1.0,
                  elements: int = 16, dim: int = 2) -> Mechanism:
    """A beam clamped to a hub spinning at constant `speed` [rad/s] about the origin (the z
    axis). dim = 3: the same beam in space (a spatial revolute about z, EIy = EIz = EI), so
    that it also bends out of the plane of rotation (flapwise); its torsion is made that of a
    solid circle of the same EI/EA with ν = 0.3 (GJ = EI/1.3, ρIp = 2 ρA EI/EA), far above
    the bending frequencies."""
    if dim == 3:
        from ..joints.spatial import SpatialRevoluteJoint
        m = Mechanism("spinning_beam_3d", gravity=(0.0, 0.0, 0.0), dim=3)
        m.add(ElasticLink(name="beam", length=length, elements=elements, EA=EA, EI=EI,
                          mass_per_length=mass_per_length, GJ=EI / 1.3,
                          polar_mass_moment=2 * mass_per_length * EI / EA))
        m.add(SpatialRevoluteJoint(name="hub", parent="ground", child="beam",
                                   axis=(0.0, 0.0, 1.0), drive=ConstantSpeed(speed)))
        return m
    m = Mechanism("spinning_beam")
    m.add(ElasticLink(name="beam", length=length, elements=elements, EA=EA, EI=EI,
                      mass_per_length=mass_per_length))
    m.add(RevoluteJoint(name="hub", parent="ground", child="beam", drive=ConstantSpeed(speed)))
    return m


def pendulum(*, elastic: bool = False, length: float = 1.0, mass: float = 1.0,
             inertia: float = 0.0, angle: float = 0.0, speed: float = 0.0, gravity: float = 9.81,
             EI: float = 1e3, EA: float = 1e7, elements: int = 4) -> Mechanism:
    """A pendulum pinned at the origin, angle measured from +x (gravity along −y).

    Rigid: a body "arm" with a point mass at (length, 0). Elastic: a uniform link "arm" of
    total mass `mass` (ρA = mass/length).
    """
    m = Mechanism("pendulum", gravity=(0.0, -gravity))
    if elastic:
        m.add(ElasticLink(name="arm", length=length, elements=elements, EA=EA, EI=EI,
                          mass_per_length=mass / length))
    else:
        m.add(RigidBody(name="arm", mass=mass, inertia=inertia, com=(length, 0.0),
                        points={"tip": (length, 0.0)}))
    m.add(RevoluteJoint(name="pin", parent="ground", child="arm", angle=angle, speed=speed))
    return m


def double_pendulum(*, l1: float = 1.0, l2: float = 0.8, m1: float = 1.0, m2: float = 0.7,
                    j1: float = 0.05, j2: float = 0.03, gravity: float = 9.81,
                    elastic: bool = False, EI: float = 1e3, EA: float = 1e7,
                    elements: int = 4) -> Mechanism:
    """Two links pinned in series: "upper" pinned at the origin, "lower" pinned at its tip.

    Rigid: uniform-bar-like bodies with mass m_i, centroidal inertia j_i, centre at l_i/2.
    Elastic: uniform elastic links of mass m_i (then j_i is that of the beam).
    """
    m = Mechanism("double_pendulum", gravity=(0.0, -gravity))
    if elastic:
        m.add(ElasticLink(name="upper", length=l1, elements=elements, EA=EA, EI=EI,
                          mass_per_length=m1 / l1))
        m.add(ElasticLink(name="lower", length=l2, elements=elements, EA=EA, EI=EI,
                          mass_per_length=m2 / l2))
        at = "tip"
    else:
        m.add(RigidBody(name="upper", mass=m1, inertia=j1, com=(l1 / 2, 0.0),
                        points={"tip": (l1, 0.0)}))
        m.add(RigidBody(name="lower", mass=m2, inertia=j2, com=(l2 / 2, 0.0),
                        points={"tip": (l2, 0.0)}))
        at = "tip"
    m.add(RevoluteJoint(name="shoulder", parent="ground", child="upper", angle=-0.3))
    m.add(RevoluteJoint(name="elbow", parent="upper", child="lower", parent_at=at, angle=0.4))
    return m


def very_flexible_pendulum(*, length: float = 1.2, area_A: float = 0.0018,
                           second_moment_I: float = 1.215e-8, youngs_modulus_E: float = 0.7e6,
                           density: float = 5540.0, gravity: float = 9.81, elements: int = 32,
                           beam: str = "large_rotation") -> Mechanism:
    """The very flexible pendulum of Berzeri & Shabana (2000): a soft rod "rod" pinned at the
    origin ("pin"), released horizontal (+x) and undeformed under gravity along −y
    (benchmark very_flexible_pendulum.toml). beam: the element family of the rod."""
    m = Mechanism("very_flexible_pendulum", gravity=(0.0, -gravity))
    m.add(ElasticLink(name="rod", length=length, elements=elements, E=youngs_modulus_E,
                      density=density, A=area_A, I=second_moment_I, beam=beam))
    m.add(RevoluteJoint(name="pin", parent="ground", child="rod"))
    return m
