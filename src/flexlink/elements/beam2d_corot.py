"""Planar co-rotational Euler–Bernoulli beam for large elastic rotations. Family
``beam = "large_rotation"``.

Why this element: soft or slender links (the very flexible pendulum: E = 0.7 MPa, elastic
rotations of radians, ~10 % stretch) leave the range of the moderate-rotation beam, whose
nodal rotation is the slope and whose strains are expanded to second order. A co-rotational
element keeps the moderate-rotation beam's cubic accuracy per element but measures its
deformation in a frame that follows the element's chord, so its rigid rotation may be of any
size: no strain under rigid motion, exact large rotations, small strains only within each
element. Among the large-rotation options it converges fastest for Euler–Bernoulli links (the
geometrically exact Reissner beam with linear fields, family "reissner", needs about four
times as many elements for the same tip path) and needs no shear stiffness.

Nodal coordinates (per node, in the link frame): u_x, u_y [m] and the rotation θ [rad] of the
beam's tangent at the node, any size. For an element of length ℓ₀ and axis angle φ₀:

    d = x_b − x_a (the chord, length ℓ, angle β),   α = β − φ₀ (the element's rigid rotation)
    θ̄_a = θ_a − α,  θ̄_b = θ_b − α   (local rotations; wrapped to (−π, π] by atan2)
    ε̄ = (ℓ² − ℓ₀²)/(2ℓ₀²) + (2θ̄_a² − θ̄_aθ̄_b + 2θ̄_b²)/30     (Green–Lagrange axial strain of
                                        the chord plus the shallow-arch term, element-averaged)
    U = ½ EA ℓ₀ ε̄² + (2 EI/ℓ₀)(θ̄_a² + θ̄_aθ̄_b + θ̄_b²)

The centre line is the chord plus the local cubic Hermite deflection v(ξ) = ℓ(θ̄_a h₂ + θ̄_b h₄)
normal to it; the inertia forces integrate that (nonlinear) shape by 4-point Gauss quadrature
with its exact velocities and accelerations (nested autodiff, eqs 13–16) — the consistent
mass of the cubic element, which the nodal rotations need (a chord-only mass would leave them
massless). The `linear` formulation uses ε = (ℓ − ℓ₀)/ℓ₀ without the shallow-arch term (no
element-level geometric stiffening).
"""
from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp

from ..frames import mv, planar, tr
from .beam2d import GAUSS_W, GAUSS_XI, BeamElements2D, beam_section_data
from .family import (LinkFamily, formulated_forces, register_family, rigid_motion_acceleration,
                     rigid_motion_velocity, twist_forces)


def _wrap(x):
    return jnp.arctan2(jnp.sin(x), jnp.cos(x))


def local_deformation(el, u):
    """(d, ℓ, α, θ̄_a, θ̄_b): chord vector, its length, the element's rigid rotation and the
    local end rotations (module doc)."""
    e1 = jnp.stack([jnp.cos(el.angle), jnp.sin(el.angle)])
    xa = el.origin + u[0:2]
    xb = el.origin + el.length * e1 + u[3:5]
    d = xb - xa
    alpha = _wrap(jnp.arctan2(d[1], d[0]) - el.angle)
    return d, jnp.sqrt(d[0] * d[0] + d[1] * d[1]), alpha, _wrap(u[2] - alpha), _wrap(u[5] - alpha)


def strain_energy(el, u, *, geometric: bool = True):
    """Strain energy of one element [J] (module doc)."""
    d, l, _, ta, tb = local_deformation(el, u)
    l0 = el.length
    if geometric:
        eps = (l * l - l0**2) / (2 * l0**2) + (2 * ta**2 - ta * tb + 2 * tb**2) / 30.0
    else:
        eps = (l - l0) / l0
    return 0.5 * el.EA * l0 * eps**2 + 2.0 * el.EI / l0 * (ta**2 + ta * tb + tb**2)


def centerline(el, u, xi):
    """Link-frame position of the centre line at ξ (module doc)."""
    d, l, _, ta, tb = local_deformation(el, u)
    n = jnp.stack([-d[1], d[0]]) / l
    v = l * (ta * (xi - 2 * xi**2 + xi**3) + tb * (-(xi**2) + xi**3))
    return el.origin + u[0:2] + xi * d + v * n


def _points(el, u):
    return jax.vmap(lambda xi: centerline(el, u, xi))(GAUSS_XI)


def inertia_force(el, R, tw, twr, u, ud, udd, gravity):
    """−(F* + F_gravity) of one element (eqs 13–17): (f_tw (3,), f_u (6,)); the centre line
    s(u) is nonlinear in u, so ṡ = J u̇ and s̈ = J ü + J̇ u̇ come from nested jvp and the nodal
    partial velocities from its vjp."""
    def pts(x):
        return _points(el, x)

    s, sd = jax.jvp(pts, (u,), (ud,))
    sdd = jax.jvp(lambda a, b: jax.jvp(pts, (a,), (b,))[1], (u, ud), (ud, udd))[1]
    acc = rigid_motion_acceleration(R, tw, twr, s, sd, sdd)
    w = el.rhoA * el.length * GAUSS_W[:, None] * (acc - gravity)
    return twist_forces(R, s, w), jax.vjp(pts, u)[1](mv(tr(R), w))[0]


def elastic_force(el, u, ud, *, geometric: bool = True):
    """∂U/∂u + Rayleigh damping β K₀ u̇ + α M₀ u̇ (6,) (K₀, M₀ at the undeformed state)."""
    f = jax.grad(lambda x: strain_energy(el, x, geometric=geometric))(u)
    zero = jnp.zeros(6)
    k0 = jax.jvp(jax.grad(lambda x: strain_energy(el, x, geometric=False)), (zero,), (ud,))[1]
    jv = jax.jvp(lambda x: _points(el, x), (zero,), (ud,))[1]
    m0 = jax.vjp(lambda x: _points(el, x), zero)[1](
        el.rhoA * el.length * GAUSS_W[:, None] * jv)[0]
    return f + el.beta_k * k0 + el.alpha_m * m0


class CorotationalBeam(LinkFamily):
    """The co-rotational Euler–Bernoulli beam of this module."""

    name: ClassVar[str] = "large_rotation"
    nodes_per_element: ClassVar[int] = 2
    dofs_per_node: ClassVar[int] = 3
    dof_names: ClassVar[tuple] = ("ux", "uy", "theta")
    dof_units: ClassVar[tuple] = ("m", "m", "rad")
    dof_long_names: ClassVar[tuple] = ("axial elastic displacement",
                                       "transverse elastic displacement",
                                       "elastic rotation of the tangent")
    dof_outputs: ClassVar[tuple] = ("axial", "transverse", "rotation")
    section_info: ClassVar[dict] = {
        "axial_force": ("element", "N", "axial force N = EA eps (Green-Lagrange)"),
        "axial_strain": ("element", "1", "element-averaged Green-Lagrange axial strain"),
        "shear_force": ("element", "N", "shear force dM/dx"),
        "element_rotation": ("element", "rad", "rigid rotation of the element chord"),
        "bending_moment": ("ends", "N m", "bending moment M = EI kappa"),
        "curvature": ("ends", "1/m", "curvature"),
        "sigma_top": ("ends", "Pa", "fibre stress N/A - M c/I at y = +c"),
        "sigma_bottom": ("ends", "Pa", "fibre stress N/A + M c/I at y = -c")}
    rotation_dof: ClassVar[int] = 2
    large_rotation: ClassVar[bool] = True
    # any rotation; Green–Lagrange axial strain with a linear law: moderate strains (at 20 % the
    # law differs from one linear in the engineering strain by 10 %)
    max_elastic_rotation: ClassVar[None] = None
    max_axial_strain: ClassVar[float] = 0.2
    description: ClassVar[str] = ("co-rotational Euler–Bernoulli beam: cubic Hermite "
                                  "deflection in the frame of each element's chord, "
                                  "Green–Lagrange axial strain; elastic rotations of any size")
    Data: ClassVar[type] = BeamElements2D

    def element_data(self, link, x_nodes, conn):
        return beam_section_data(link, x_nodes, conn)

    def residual(self, data, R, tw, twr, u, ud, udd, gravity, formulation):
        return formulated_forces(
            lambda a, b, c: inertia_force(data, R, tw, twr, a, b, c, gravity),
            lambda a, b, geo: elastic_force(data, a, b, geometric=geo), u, ud, udd, formulation)

    def strain_energy(self, data, u, formulation):
        return strain_energy(data, u, geometric=formulation != "linear")

    def kinetic_energy(self, data, R, tw, u, ud):
        s, sd = jax.jvp(lambda x: _points(data, x), (u,), (ud,))
        v = rigid_motion_velocity(R, tw, s, sd)
        return 0.5 * data.rhoA * data.length * jnp.sum(GAUSS_W * jnp.sum(v * v, axis=1))

    def gravity_potential(self, data, R, p, u, gravity):
        s = _points(data, u)
        return -jnp.sum(data.rhoA * data.length * GAUSS_W * ((p + s @ R.T) @ gravity))

    def node_frame(self, x, u_node):
        return planar(x[0] + u_node[0], x[1] + u_node[1], u_node[2])

    def section_outputs(self, data, u, formulation):
        d, l, alpha, ta, tb = local_deformation(data, u)
        l0 = data.length
        if formulation != "linear":
            eps = (d @ d - l0**2) / (2 * l0**2) + (2 * ta**2 - ta * tb + 2 * tb**2) / 30.0
        else:
            eps = (l - l0) / l0
        kappa = jnp.stack([-(4 * ta + 2 * tb), 2 * ta + 4 * tb]) / l0
        m = data.EI * kappa
        n_ax = data.EA * eps
        bend = m * data.c / data.I
        return {"axial_force": n_ax[None], "axial_strain": eps[None],
                "shear_force": ((m[1] - m[0]) / l0)[None], "element_rotation": alpha[None],
                "bending_moment": m, "curvature": kappa, "sigma_top": n_ax / data.A - bend,
                "sigma_bottom": n_ax / data.A + bend}

    def centerline(self, data, u, xi):
        return centerline(data, u, xi)


LARGE_ROTATION = register_family(CorotationalBeam())
