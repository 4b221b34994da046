"""Rigid body kernel: mass m, centroidal inertia J, centre of mass c in the body frame."""
from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from ..kane.frames import transform_point


class RigidBodies(eqx.Module):
    """Stacked rigid-body data (n_b, ...): mass [kg], inertia J [kg m²] about the centre of
    mass, com (n_b, 2) [m] in the body frame."""

    mass: jax.Array
    inertia: jax.Array
    com: jax.Array


def body_residual(mass, inertia, com, p, pd, pdd, gravity):
    """−(F* + F_gravity) conjugate to the pose (x, y, α) (3,): Kane's eq 17 for a rigid body."""
    def pos(pp):
        return transform_point(pp, com)

    def rate(pp, ppd):
        return jax.jvp(pos, (pp,), (ppd,))[1]

    acc = jax.jvp(rate, (p, pd), (pd, pdd))[1]
    _, vjp = jax.vjp(pos, p)
    return vjp(mass * (acc - gravity))[0] + jnp.array([0.0, 0.0, inertia * pdd[2]])


def body_kinetic_energy(mass, inertia, com, p, pd):
    """Kinetic energy [J] of a rigid body."""
    v = jax.jvp(lambda pp: transform_point(pp, com), (p,), (pd,))[1]
    return 0.5 * mass * v @ v + 0.5 * inertia * pd[2] ** 2


def body_gravity_potential(mass, com, p, gravity):
    """Potential of gravity [J] of a rigid body."""
    return -mass * gravity @ transform_point(p, com)
