"""Rigid body kernel: mass m, centroidal inertia J, centre of mass c in the body frame.

Arguments as for the element kernels (`flexlink.elements.family`): R (d, d) the body frame's
rotation, tw = (v, ω) its twist and twr = (a, α) the twist rate, in the ground frame. In the
plane J is a scalar (about the normal); in space the 3×3 tensor about the centre of mass in
the body frame, turned to ground as I_0 = R J Rᵀ.
"""
from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from ..frames import cross, mm, moment, mv, tr


class RigidBodies(eqx.Module):
    """Stacked rigid-body data (n_b, ...): mass [kg], inertia J [kg m²] about the centre of
    mass (planar: a scalar per body; spatial: (n_b, 3, 3) in the body frame), com (n_b, d) [m]
    in the body frame."""

    mass: jax.Array
    inertia: jax.Array
    com: jax.Array


def _centre(R, tw, com):
    d = R.shape[0]
    r = mv(R, com)
    return r, tw[:d] + cross(tw[d:], r)


def body_residual(mass, inertia, com, R, tw, twr, gravity):
    """−(F* + F_gravity) conjugate to the body twist (n_tw,): Kane's eq 17 for a rigid body,
    the force m(a_c − g) [N] and the moment about the frame origin [N m], r_c × m(a_c − g) +
    J α in the plane, r_c × m(a_c − g) + I_0 α + ω × (I_0 ω) with I_0 = R J Rᵀ in space
    (eq 17's spatial form: the rate of the angular momentum about the centre of mass)."""
    d = R.shape[0]
    r = mv(R, com)
    w, al = tw[d:], twr[d:]
    acc = twr[:d] + cross(al, r) + cross(w, cross(w, r))
    f = mass * (acc - gravity)
    if d == 2:
        return jnp.concatenate([f, moment(r, f) + inertia * al])
    i0 = mm(mm(R, inertia), tr(R))
    return jnp.concatenate([f, moment(r, f) + mv(i0, al) + cross(w, mv(i0, w))])


def body_kinetic_energy(mass, inertia, com, R, tw):
    """Kinetic energy [J] of a rigid body: ½ m v_c² + ½ J ω² (plane), ½ m v_c² + ½ ωᵀ I_0 ω
    with I_0 = R J Rᵀ (space)."""
    d = R.shape[0]
    _, v = _centre(R, tw, com)
    if d == 2:
        return 0.5 * mass * v @ v + 0.5 * inertia * tw[d:] @ tw[d:]
    w = tw[d:]
    return 0.5 * mass * v @ v + 0.5 * w @ (R @ inertia @ R.T) @ w


def body_gravity_potential(mass, com, R, p, gravity):
    """Potential of gravity [J] of a rigid body (frame origin p)."""
    return -mass * gravity @ (p + R @ com)
