"""The rim of a reduced link's rigid connections under the Green–Lagrange strain (the exact
rigid rotation of a connected node set, `flexlink.model.connections`).

A rigid (RBE2-like) connection moves its set's nodes as u_i = u_P + θ × a_i (a_i = x_i − x_P)
in the reduced basis Φ: linear in the rotation θ, which the Green–Lagrange strain sees as a
stretch of the set by ½ |θ × a_i|² (the link spuriously stiff). The exact rigid motion is
u_i = u_P + (R(θ) − I) a_i (R = exp θ̂, the rotation vector θ; in the plane the rotation by
θ), so the set's nodes carry the excess Δ_i(θ) = (R(θ) − I − θ̂) a_i on top of Φ q.

Δ touches only the ring: the elements with a node in a connected set. Every other element's
strain energy is a quartic polynomial of q, projected once into the reduced link's tensors
(`flexlink.elements.reduced`); the ring's elements are evaluated exactly in the time loop at
u_ring = Φ_ring q + Δ(θ): a cost per ring element, nothing per other mesh node. Its linear
part is in the link's K (the whole mesh's), so the ring adds E_ring(u_ring) − ½ qᵀK_ring q.
The inertia invariants stay linear in θ (the set's mass is misplaced by O(θ²)); the linear
strain model uses K alone (the linearized rotation is exact there).
"""
from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .reduced import ReducedData
from .reduced3d import ReducedData3D


class Rim(eqx.Module):
    """The ring of one reduced link: elements, the base family's Data of its n_r elements;
    Phi (n_r, k·d, m) the basis rows at their DOFs; arms (n_r, k, d) [m] a_i of their nodes
    in a connected set (0 elsewhere); Sel (n_r, k, n_rot, m) the rows of q that are each
    node's connection rotation θ (1 in the plane, 3 in space); K (m, m) the ring's linear
    stiffness in the basis; dofs (n_r, k·d) the ring's DOFs in the full nodal vector (as
    floats; for recovering the displacement field)."""

    elements: object
    Phi: jax.Array
    arms: jax.Array
    Sel: jax.Array
    K: jax.Array
    dofs: jax.Array


class ReducedRimData(ReducedData):
    """A planar `ReducedData` with the `Rim` of its rigid connections."""

    rim: Rim


class ReducedRimData3D(ReducedData3D):
    """A spatial `ReducedData3D` with the `Rim` of its rigid connections."""

    rim: Rim


def rotation_excess(theta, arm):
    """Δ = (R(θ) − I − θ̂) a (…, d) [m]: the exact rigid motion of an arm a (…, d) beyond
    its linearization, for the rotation θ (…, 1) in the plane or the rotation vector θ
    (…, 3) in space (smooth at θ = 0, so its derivatives are exact there too)."""
    if arm.shape[-1] == 2:
        t = theta[..., 0]
        c, s = jnp.cos(t) - 1.0, jnp.sin(t) - t
        x, y = arm[..., 0], arm[..., 1]
        return jnp.stack([c * x - s * y, s * x + c * y], axis=-1)
    t2 = jnp.sum(theta * theta, axis=-1)
    small = t2 < 1e-6
    ts = jnp.sqrt(jnp.where(small, 1.0, t2))
    # (sin t)/t − 1 and (1 − cos t)/t², their series below t = 1e-3
    f1 = jnp.where(small, -t2 / 6.0 + t2 * t2 / 120.0, jnp.sin(ts) / ts - 1.0)
    f2 = jnp.where(small, 0.5 - t2 / 24.0 + t2 * t2 / 720.0,
                   (1.0 - jnp.cos(ts)) / jnp.where(small, 1.0, t2))
    ta = jnp.cross(theta, arm)
    return f1[..., None] * ta + f2[..., None] * jnp.cross(theta, ta)


def rim_displacements(rim: Rim, q):
    """u_ring (n_r, k·d) [m]: the ring elements' nodal displacements Φ_ring q + Δ(θ)."""
    theta = jnp.einsum("rkjm,m->rkj", rim.Sel, q)
    delta = rotation_excess(theta, rim.arms)
    return jnp.einsum("rim,m->ri", rim.Phi, q) + delta.reshape(delta.shape[0], -1)


def rim_energy(energy_of, const, rim: Rim, q):
    """E_ring(u_ring) − ½ qᵀK_ring q [J]: the ring's strain energy beyond its linear part in
    K; energy_of(const_e, u_e) one element's Green–Lagrange strain energy from its constants
    const (the ring's, leading axis n_r)."""
    u = rim_displacements(rim, q)
    return jnp.sum(jax.vmap(energy_of)(const, u)) - 0.5 * q @ rim.K @ q


def recovered(data, q, geometric: bool):
    """The full link's nodal vector u = Φ q (n_full,) [m] of a reduced link, with its rigid
    connections' sets at their exact rigid motion under the Green–Lagrange strain."""
    u = data.Phi @ q
    rim = getattr(data, "rim", None)
    if rim is None or not geometric:
        return u
    dofs = rim.dofs.astype(jnp.int32).reshape(-1)
    return u.at[dofs].set(rim_displacements(rim, q).reshape(-1))
