"""Spatial joint types (mechanisms with dim = 3): revolute, prismatic, cylindrical, universal,
planar and weld (spherical and free: `flexlink.joints.quaternion`), each one `JointType` subclass registered in `JOINT_TYPES`.

**Joint frames.** A joint sits in a frame on each of its two bodies: on the parent the point
`parent_at` [m] (or a named point) turned by the roll–pitch–yaw angles `parent_rpy` [rad]
(URDF's convention: R = R_z(yaw) R_y(pitch) R_x(roll)), on the child `child_at` and
`child_rpy`. At zero joint coordinates the two frames coincide. Alternatively the
Denavit–Hartenberg parameters `dh = (a, alpha, d, theta)` (the classic convention: the child
frame is R_z(θ + q) T_z(d) T_x(a) R_x(α) of the parent's) give the child side; the joint axis is
then the parent frame's z axis. A joint's axis (`axis`, `normal`, `axis1`/`axis2`, given in the
joint frame) is absorbed into the packed attachment frames: both are turned by the rotation R_a
that takes z (or x, y for a universal joint) to the axis, so every `transform` below is about
the fixed axes of its frame and needs no packed constants (`JOINT_PARAMS` stays 2).

Spherical and free joints (quaternion coordinates): `flexlink.joints.quaternion`.
"""
from __future__ import annotations

from typing import ClassVar, Literal, Union

import jax.numpy as jnp
from pydantic import model_validator

from ..frames import Frame, compose, inverse, mm, rot_x, rot_y, rot_z, rpy, spatial, tr, vee, z_to
from ..items import Drive
from ..keys import key
from . import JointType, register_joint

Point3 = tuple[float, float, float]
At3 = Union[str, Point3]

_ANG = ("angle", "rad")
_POS = ("position", "m")


def unit(q):
    """q / |q| as a float array."""
    q = jnp.asarray(q, dtype=float)
    return q / jnp.sqrt(q @ q)


def dh_frame(a, alpha, d, theta) -> Frame:
    """The classic Denavit–Hartenberg transform R_z(θ) T_z(d) T_x(a) R_x(α) [m, rad] as a
    spatial `Frame` (frame i in frame i−1 at zero joint coordinate)."""
    rz = rot_z(jnp.asarray(theta, dtype=float))
    p = rz @ jnp.stack([jnp.asarray(a, dtype=float), 0.0 * a, jnp.asarray(d, dtype=float)])
    return spatial(p, rz @ rot_x(jnp.asarray(alpha, dtype=float)))


class SpatialJoint(JointType):
    """The base of the spatial joint types (not registered): the joint frames on parent and
    child (module doc); `axis_rotation()` the rotation R_a that aligns the frame with the
    type's axes."""

    dim: ClassVar[int] = 3
    parent_at: At3 = key((0.0, 0.0, 0.0), unit="m", doc="where on the parent: a point [x, "
                         "y, z] in its frame (the ground frame for 'ground') or a point name")
    child_at: At3 = key((0.0, 0.0, 0.0), unit="m", doc="where on the child: a point [x, y, "
                        "z] in its frame or a point name")
    parent_offset: Point3 = key((0.0, 0.0, 0.0), unit="m", doc="on an elastic link: where "
                                "the joint's frame sits in the frame of the node parent_at "
                                "names (a rigid lever turned with the node's section; the "
                                "UR5's elbow 0.12 m off the arm's axis)")
    child_offset: Point3 = key((0.0, 0.0, 0.0), unit="m", doc="on an elastic link: where "
                               "the joint's frame sits in the frame of the node child_at names")
    parent_rpy: Point3 = key((0.0, 0.0, 0.0), unit="rad", doc="roll, pitch, yaw of the "
                             "joint's frame on the parent (URDF's R_z(yaw) R_y(pitch) "
                             "R_x(roll)); the joint's axis is given in this frame")
    child_rpy: Point3 = key((0.0, 0.0, 0.0), unit="rad", doc="roll, pitch, yaw of the "
                            "joint's frame on the child")
    dh: tuple[float, float, float, float] | None = key(
        None, unit="m, rad, m, rad", type_text="array [a, alpha, d, theta] or not set",
        doc="Denavit–Hartenberg parameters (classic convention) instead of child_at and "
        "child_rpy: the child frame is R_z(theta + q) T_z(d) T_x(a) R_x(alpha) of the joint's "
        "frame on the parent; the axis is its z axis")
    parent_angle: float = key(0.0, unit="rad", allowed="0 (planar joints only; use "
                              "parent_rpy in space)", doc="unused by spatial joints")
    limit_lower: float | None = key(None, unit="rad or m", doc="lower limit of the joint "
                                    "coordinate (kept with the joint, e.g. from URDF; not "
                                    "enforced by the dynamics)")
    limit_upper: float | None = key(None, unit="rad or m", doc="upper limit of the joint "
                                    "coordinate (kept, not enforced)")
    effort_limit: float | None = key(None, unit="N m or N", doc="largest joint torque or "
                                     "force (kept, e.g. from URDF; not enforced)")
    velocity_limit: float | None = key(None, unit="rad/s or m/s", doc="largest joint speed "
                                       "(kept, not enforced)")

    @model_validator(mode="after")
    def _frames_given_once(self):
        if self.parent_angle != 0.0:
            raise ValueError(f"joint {self.name!r}: parent_angle is planar; give parent_rpy")
        if self.dh is not None and (tuple(self.child_rpy) != (0.0, 0.0, 0.0) or (
                not isinstance(self.child_at, str) and tuple(self.child_at) != (0.0, 0.0, 0.0))):
            raise ValueError(f"joint {self.name!r}: give dh or child_at/child_rpy, not both")
        return self

    def axis_rotation(self):
        """R_a (3, 3): the rotation from the joint frame to the frame of the type's axes."""
        return jnp.eye(3)

    def attachment_frames(self, parent_point, child_point) -> tuple[Frame, Frame]:
        """(parent attachment frame in the parent body frame, child attachment frame in the
        child body frame), from the resolved points [m] (module doc)."""
        ra = self.axis_rotation()
        a_p = spatial(parent_point, rpy(*self.parent_rpy) @ ra)
        if self.dh is not None:
            return a_p, compose(inverse(dh_frame(*self.dh)), spatial(jnp.zeros(3), ra))
        return a_p, spatial(child_point, rpy(*self.child_rpy) @ ra)


def _dot(a, b):
    """a · b of 3-vectors, as a sum of products (fuses; a `dot` would be a library call)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _z(f: Frame, k: int = 2):
    return f.R[:, k]


def _axis_rows(a: Frame, b: Frame):
    """The child's z axis stays on the parent's: (x_a · z_b, y_a · z_b)."""
    return jnp.stack([_dot(_z(a, 0), _z(b)), _dot(_z(a, 1), _z(b))])


def _lateral(a: Frame, b: Frame):
    """The child origin stays on the parent's z axis: (x_a · d, y_a · d)."""
    d = b.p - a.p
    return jnp.stack([_dot(_z(a, 0), d), _dot(_z(a, 1), d)])


def _same_orientation(a: Frame, b: Frame):
    return vee(mm(tr(a.R), b.R))


class _Axial(SpatialJoint):
    axis: Point3 = key((0.0, 0.0, 1.0), unit="-", doc="direction of the joint's axis in the "
                       "joint's frame on the parent (normalized)")

    def axis_rotation(self):
        return z_to(self.axis)


class SpatialRevoluteJoint(_Axial):
    """A hinge about `axis`; its coordinate is the angle [rad] (right hand about the axis)."""

    type: Literal["spatial_revolute"] = key("spatial_revolute", unit="", doc="the joint type",
                                            default_text="required")
    n_coords: ClassVar[int] = 1
    n_rows: ClassVar[int] = 5
    coordinates: ClassVar[tuple] = (_ANG,)
    row_units: ClassVar[tuple] = ("m", "m", "m", "rad", "rad")
    drive: Drive | None = key(None, unit="", doc="a drive law that prescribes the angle")
    angle: float = key(0.0, unit="rad", doc="initial angle of a free joint")
    speed: float = key(0.0, unit="rad/s", doc="initial angular speed of a free joint")

    def initial(self):
        return (self.angle,), (self.speed,)

    @staticmethod
    def transform(prm, c):
        return spatial(jnp.zeros(3), rot_z(c[0]))

    @staticmethod
    def constraint(a, b, prm):
        return jnp.concatenate([b.p - a.p, _axis_rows(a, b)])


class SpatialPrismaticJoint(_Axial):
    """A slider along `axis`; its coordinate is the displacement [m]."""

    type: Literal["spatial_prismatic"] = key("spatial_prismatic", unit="", doc="the joint "
                                             "type", default_text="required")
    n_coords: ClassVar[int] = 1
    n_rows: ClassVar[int] = 5
    coordinates: ClassVar[tuple] = (_POS,)
    row_units: ClassVar[tuple] = ("m", "m", "rad", "rad", "rad")
    drive: Drive | None = key(None, unit="", doc="a drive law that prescribes the position")
    position: float = key(0.0, unit="m", doc="initial displacement of a free joint")
    speed: float = key(0.0, unit="m/s", doc="initial sliding speed of a free joint")

    def initial(self):
        return (self.position,), (self.speed,)

    @staticmethod
    def transform(prm, c):
        return spatial(jnp.stack([0.0 * c[0], 0.0 * c[0], c[0]]), jnp.eye(3))

    @staticmethod
    def constraint(a, b, prm):
        return jnp.concatenate([_lateral(a, b), _same_orientation(a, b)])


class CylindricalJoint(_Axial):
    """Sliding along and turning about `axis`: coordinates (displacement [m], angle [rad])."""

    type: Literal["cylindrical"] = key("cylindrical", unit="", doc="the joint type",
                                       default_text="required")
    n_coords: ClassVar[int] = 2
    n_rows: ClassVar[int] = 4
    coordinates: ClassVar[tuple] = (_POS, _ANG)
    row_units: ClassVar[tuple] = ("m", "m", "rad", "rad")
    position: float = key(0.0, unit="m", doc="initial displacement along the axis")
    angle: float = key(0.0, unit="rad", doc="initial angle about the axis")
    speed: float = key(0.0, unit="m/s", doc="initial sliding speed")
    angular_speed: float = key(0.0, unit="rad/s", doc="initial angular speed")

    def initial(self):
        return (self.position, self.angle), (self.speed, self.angular_speed)

    @staticmethod
    def transform(prm, c):
        return spatial(jnp.stack([0.0 * c[0], 0.0 * c[0], c[0]]), rot_z(c[1]))

    @staticmethod
    def constraint(a, b, prm):
        return jnp.concatenate([_lateral(a, b), _axis_rows(a, b)])


class UniversalJoint(SpatialJoint):
    """A Cardan (Hooke) joint: a turn about `axis1` (fixed on the parent), then about `axis2`
    (fixed on the child; perpendicular to axis1): coordinates (angle1, angle2) [rad]."""

    type: Literal["universal"] = key("universal", unit="", doc="the joint type",
                                     default_text="required")
    n_coords: ClassVar[int] = 2
    n_rows: ClassVar[int] = 4
    coordinates: ClassVar[tuple] = (("angle1", "rad"), ("angle2", "rad"))
    row_units: ClassVar[tuple] = ("m", "m", "m", "rad")
    axis1: Point3 = key((1.0, 0.0, 0.0), unit="-", doc="first axis, in the joint's frame on "
                        "the parent")
    axis2: Point3 = key((0.0, 1.0, 0.0), unit="-", doc="second axis (perpendicular to "
                        "axis1), in the joint's frame at zero angles")
    angles: tuple[float, float] = key((0.0, 0.0), unit="rad", doc="initial angles")
    speeds: tuple[float, float] = key((0.0, 0.0), unit="rad/s", doc="initial angular speeds")

    @model_validator(mode="after")
    def _perpendicular(self):
        a1, a2 = (jnp.asarray(x, dtype=float) for x in (self.axis1, self.axis2))
        if abs(float(a1 @ a2)) > 1e-9 * float(jnp.sqrt((a1 @ a1) * (a2 @ a2))):
            raise ValueError(f"joint {self.name!r}: axis1 and axis2 must be perpendicular")
        return self

    def axis_rotation(self):
        a1, a2 = unit(self.axis1), unit(self.axis2)
        return jnp.stack([a1, a2, jnp.cross(a1, a2)], axis=1)

    def initial(self):
        return tuple(self.angles), tuple(self.speeds)

    @staticmethod
    def transform(prm, c):
        return spatial(jnp.zeros(3), mm(rot_x(c[0]), rot_y(c[1])))

    @staticmethod
    def constraint(a, b, prm):
        return jnp.concatenate([b.p - a.p, _dot(_z(a, 0), _z(b, 1))[None]])


class PlanarJoint(SpatialJoint):
    """The child slides in the plane normal to `normal` and turns about it: coordinates (x [m],
    y [m], angle [rad]) in the joint frame (turned so its z axis is the normal)."""

    type: Literal["planar"] = key("planar", unit="", doc="the joint type",
                                  default_text="required")
    n_coords: ClassVar[int] = 3
    n_rows: ClassVar[int] = 3
    coordinates: ClassVar[tuple] = (("x", "m"), ("y", "m"), _ANG)
    row_units: ClassVar[tuple] = ("m", "rad", "rad")
    normal: Point3 = key((0.0, 0.0, 1.0), unit="-", doc="normal of the plane, in the joint's "
                         "frame on the parent")
    position: tuple[float, float] = key((0.0, 0.0), unit="m", doc="initial (x, y)")
    angle: float = key(0.0, unit="rad", doc="initial angle about the normal")
    velocity: tuple[float, float] = key((0.0, 0.0), unit="m/s", doc="initial (ẋ, ẏ)")
    angular_speed: float = key(0.0, unit="rad/s", doc="initial angular speed")

    def axis_rotation(self):
        return z_to(self.normal)

    def initial(self):
        return (*self.position, self.angle), (*self.velocity, self.angular_speed)

    @staticmethod
    def transform(prm, c):
        return spatial(jnp.stack([c[0], c[1], 0.0 * c[0]]), rot_z(c[2]))

    @staticmethod
    def constraint(a, b, prm):
        return jnp.concatenate([_dot(_z(a), b.p - a.p)[None], _axis_rows(a, b)])


class WeldJoint(SpatialJoint):
    """A rigid connection: the child's joint frame is the parent's (URDF's fixed joint)."""

    type: Literal["weld"] = key("weld", unit="", doc="the joint type", default_text="required")
    n_rows: ClassVar[int] = 6
    row_units: ClassVar[tuple] = ("m", "m", "m", "rad", "rad", "rad")

    @staticmethod
    def transform(prm, c):
        return spatial(jnp.zeros(3), jnp.eye(3))

    @staticmethod
    def constraint(a, b, prm):
        return jnp.concatenate([b.p - a.p, _same_orientation(a, b)])


SPATIAL_JOINTS = (SpatialRevoluteJoint, SpatialPrismaticJoint, CylindricalJoint, UniversalJoint,
                  PlanarJoint, WeldJoint)
for _cls in SPATIAL_JOINTS:
    register_joint(_cls)
