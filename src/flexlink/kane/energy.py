"""Mechanical energy of a state: kinetic, strain and gravity potential (every element family
and the rigid bodies)."""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..elements.rigid import body_gravity_potential, body_kinetic_energy
from ..model.model import Model
from .kinematics import body_velocity, element_states
from .residual import rigid_pose_index


def energies(model: Model, q, qd):
    """(T, U_strain, V_gravity) [J] of the state (q, q̇) (full vectors)."""
    top, prm = model.top, model.p
    kin = strain = grav = jnp.asarray(0.0)
    zero = jnp.zeros_like(q)
    motion = body_velocity(model, q, qd)
    g, form = prm.gravity, top.formulation
    for f, ft in enumerate(top.families):
        fam = ft.kernel
        R, tw, _, u, ud, _ = element_states(model, motion, q, qd, zero, f)
        p = motion.frame.p[np.asarray(ft.elem_body, dtype=np.int32)]
        el = prm.elements[f]
        kin = kin + jnp.sum(jax.vmap(fam.kinetic_energy)(el, R, tw, u, ud))
        strain = strain + jnp.sum(jax.vmap(lambda e, uu: fam.strain_energy(e, uu, form))(el, u))
        grav = grav + jnp.sum(jax.vmap(lambda e, RR, pp, uu: fam.gravity_potential(
            e, RR, pp, uu, g))(el, R, p, u))
    rig = rigid_pose_index(model)
    if rig.size:
        r = prm.rigid
        R, p, tw = motion.frame.R[rig], motion.frame.p[rig], motion.tw[rig]
        kin = kin + jnp.sum(jax.vmap(body_kinetic_energy)(r.mass, r.inertia, r.com, R, tw))
        grav = grav + jnp.sum(jax.vmap(lambda m, c, RR, pp: body_gravity_potential(
            m, c, RR, pp, g))(r.mass, r.com, R, p))
    return kin, strain, grav
