"""Spatial joints with a free rotation: spherical (3 rotational degrees of freedom) and free
(6), their rotation as a quaternion.

**Rotation parametrization (spherical and free joints).** The relative rotation is a
quaternion (w, x, y, z): four coordinates, with the unit norm ½(|q|² − 1) = 0 as an algebraic
constraint row (`n_coord_rows`, `coordinate_constraint`) handled by the same constraint
machinery as loop closures: the index-3 generalized-α core, assembly and consistent speeds
take it as they are. Why: it has no singular orientation (Euler or Cardan angles lock at
±90°), the rotation is polynomial in the coordinates, and it needs no Lie-group integrator or
reparametrization in the stepping core. The rotation is R(q/|q|), a rotation also away from
the unit sphere (Newton iterates and the kinematics' twists stay exact); the radial direction
then carries no inertia and is fixed by the norm row alone, so the mass matrix of a model with
quaternions is singular in that direction and the saddle system [[M, Γᵀ], [Γ, 0]] is not.
Run such models with numerical damping, ρ∞ < 1 (the default 0.9): at ρ∞ = 1 that massless
direction and its multiplier are undamped and a fast heavy top's run diverged after half a
precession (tests/unit/test_spatial_simulation.py); at 0.9 it converges at second order.
"""
from __future__ import annotations

from typing import ClassVar, Literal

import jax.numpy as jnp

from ..frames import quaternion_rate, quaternion_rotation, spatial
from ..keys import key
from . import register_joint
from .spatial import Point3, SpatialJoint, unit

Quaternion = tuple[float, float, float, float]
_QUAT = (("qw", "-"), ("qx", "-"), ("qy", "-"), ("qz", "-"))


class SphericalJoint(SpatialJoint):
    """A ball joint: the child turns freely about the joint point. Coordinates: the quaternion
    (w, x, y, z) of the child frame in the parent frame, with the unit norm as a constraint row
    (module doc)."""

    type: Literal["spherical"] = key("spherical", unit="", doc="the joint type",
                                     default_text="required")
    n_coords: ClassVar[int] = 4
    n_rows: ClassVar[int] = 3
    n_coord_rows: ClassVar[int] = 1
    coordinates: ClassVar[tuple] = _QUAT
    orientation: Quaternion = key((1.0, 0.0, 0.0, 0.0), unit="-", doc="initial orientation "
                                  "of the child as a quaternion [w, x, y, z] (normalized)")
    angular_velocity: Point3 = key((0.0, 0.0, 0.0), unit="rad/s", doc="initial angular "
                                   "velocity of the child relative to the parent, in the "
                                   "child's joint frame")

    def initial(self):
        q = unit(self.orientation)
        return tuple(q), tuple(quaternion_rate(q, self.angular_velocity))

    @staticmethod
    def transform(prm, c):
        return spatial(jnp.zeros(3), quaternion_rotation(c))

    @staticmethod
    def constraint(a, b, prm):
        return b.p - a.p

    @staticmethod
    def coordinate_constraint(c):
        return 0.5 * (jnp.sum(c * c) - 1.0)[None]


class FreeJoint(SpatialJoint):
    """Six degrees of freedom: the child's position (x, y, z) [m] in the joint frame on the
    parent and its orientation quaternion (w, x, y, z) with its unit-norm row (module doc).
    A tree joint only (as a cut joint it constrains nothing)."""

    type: Literal["free"] = key("free", unit="", doc="the joint type", default_text="required")
    n_coords: ClassVar[int] = 7
    n_coord_rows: ClassVar[int] = 1
    coordinates: ClassVar[tuple] = (("x", "m"), ("y", "m"), ("z", "m")) + _QUAT
    position: Point3 = key((0.0, 0.0, 0.0), unit="m", doc="initial position of the child's "
                           "joint frame in the parent's")
    orientation: Quaternion = key((1.0, 0.0, 0.0, 0.0), unit="-", doc="initial orientation "
                                  "[w, x, y, z] (normalized)")
    velocity: Point3 = key((0.0, 0.0, 0.0), unit="m/s", doc="initial velocity of the child's "
                           "joint-frame origin, in the parent's joint frame")
    angular_velocity: Point3 = key((0.0, 0.0, 0.0), unit="rad/s", doc="initial angular "
                                   "velocity, in the child's joint frame")

    def initial(self):
        q = unit(self.orientation)
        return (tuple(self.position) + tuple(q),
                tuple(self.velocity) + tuple(quaternion_rate(q, self.angular_velocity)))

    @staticmethod
    def transform(prm, c):
        return spatial(c[:3], quaternion_rotation(c[3:7]))

    @staticmethod
    def constraint(a, b, prm):
        return jnp.zeros(0)

    @staticmethod
    def coordinate_constraint(c):
        return 0.5 * (jnp.sum(c[3:7] * c[3:7]) - 1.0)[None]


for _cls in (SphericalJoint, FreeJoint):
    register_joint(_cls)
