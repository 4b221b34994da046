"""Planar geometrically exact beam for large elastic rotations and shear deformation (Reissner /
Simo–Vu-Quoc kinematics, Green–Lagrange axial strain). Family ``beam = "reissner"``.

A geometrically exact beam keeps the rotation of each cross-section as a coordinate and
measures its strains exactly for any rotation, so it is objective (no strain under rigid
motion of any size), with shear deformation (Timoshenko) included. With linear fields it
converges as h²: for slender Euler–Bernoulli links the co-rotational family "large_rotation"
reaches the same tip path with about a quarter of the elements; use this one for thick or
shear-flexible links.

Nodal coordinates (per node, in the link frame): the displacement u_x, u_y [m] of the centre
line and the rotation θ [rad] of the cross-section, any size. Linear interpolation of both.
At a point ξ of an element of length ℓ and axis e₁ (angle φ₀ in the link frame):

    x(ξ) = X(ξ) + u(ξ),   section angle φ₀ + θ(ξ),   x' = dx/dS = e₁ + (u_b − u_a)/ℓ

strains (evaluated at the element midpoint: one-point reduced integration, which is free of
shear locking and, with three strains for three deformation modes, of spurious modes):

    ε = ½(x'·x' − 1)                 Green–Lagrange axial strain of the centre line (eq 22)
    γ = x' · n(φ₀ + θ)               shear (Reissner), n the section normal
    κ = (θ_b − θ_a)/ℓ                curvature

and U = ℓ(½ EA ε² + ½ GA γ² + ½ EI κ²). GA defaults to k G A with k = 5/6, ν = 0.3 (the
Euler–Bernoulli limit for slender links; `ElasticLink.GA` sets it). Inertia: the mass of the
centre line (2-point Gauss, exact for the linear fields) and the rotary inertia ρI of the
sections (ρI = ρA·I/A, with I/A = EI/EA: the sections' rotations need their mass). The `linear` formulation uses the
small-strain (Timoshenko) measures ε = e₁·Δu/ℓ, γ = e₂·Δu/ℓ − θ, κ.
"""
from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..arrays import namespace
from ..frames import mv, planar, tr
from .beam2d import ModerateRotationBeam
from .family import (LinkFamily, formulated_forces, register_family, rigid_motion_acceleration,
                     rigid_motion_velocity, twist_forces)

_GX, _GW = np.polynomial.legendre.leggauss(2)
GAUSS_XI = jax.device_put((_GX + 1) / 2)        # device_put: no compilation at import
GAUSS_W = jax.device_put(_GW / 2)


class LargeRotationBeams(eqx.Module):
    """Data of large-rotation beam elements (n_e, ...): origin (n_e, 2) [m], length [m], angle
    φ₀ [rad] of the element axis in the link frame, EA [N], GA [N], EI [N m²], rhoA [kg/m],
    rhoI [kg m] (rotary inertia per length, ρA·EI/EA), alpha_m [1/s], beta_k [s] (Rayleigh damping),
    A [m²], I [m⁴], c [m] (fibre stresses; NaN where unknown), yield_strength [Pa] (the stress
    monitor; NaN where unknown)."""

    origin: jax.Array
    length: jax.Array
    angle: jax.Array
    EA: jax.Array
    GA: jax.Array
    EI: jax.Array
    rhoA: jax.Array
    rhoI: jax.Array
    alpha_m: jax.Array
    beta_k: jax.Array
    A: jax.Array
    I: jax.Array
    c: jax.Array
    yield_strength: jax.Array | None = None


def _axes(el):
    c, s = jnp.cos(el.angle), jnp.sin(el.angle)
    return jnp.array([c, s]), jnp.array([-s, c])


def strains(el, u, *, geometric: bool = True):
    """(ε, γ, κ) of one element at its midpoint (module doc)."""
    e1, e2 = _axes(el)
    du = (u[3:5] - u[0:2]) / el.length
    th = 0.5 * (u[2] + u[5])
    kappa = (u[5] - u[2]) / el.length
    if not geometric:
        return _d2(e1, du), _d2(e2, du) - th, kappa
    xp = e1 + du
    phi = el.angle + th
    return 0.5 * (_d2(xp, xp) - 1.0), _d2(xp, jnp.stack([-jnp.sin(phi), jnp.cos(phi)])), kappa


def _d2(a, b):
    """a · b of 2-vectors as a sum of products (fuses, where a `dot` is a library call)."""
    return a[0] * b[0] + a[1] * b[1]


def strain_energy(el, u, *, geometric: bool = True):
    """Strain energy of one element [J] (module doc)."""
    eps, gam, kap = strains(el, u, geometric=geometric)
    return 0.5 * el.length * (el.EA * eps**2 + el.GA * gam**2 + el.EI * kap**2)


def _shape(xi):
    """(2, 6) map from the nodal vector to the centre-line displacement at ξ; (6,) the
    section rotation row."""
    n = jnp.array([[1 - xi, 0.0, 0.0, xi, 0.0, 0.0], [0.0, 1 - xi, 0.0, 0.0, xi, 0.0]])
    return n, jnp.array([0.0, 0.0, 1 - xi, 0.0, 0.0, xi])


def _gauss(el):
    """Shape maps at the Gauss points: N (g, 2, 6), rotation rows (g, 6), undeformed points
    (g, 2)."""
    n, nt = jax.vmap(_shape)(GAUSS_XI)
    e1, _ = _axes(el)
    return n, nt, el.origin + GAUSS_XI[:, None] * el.length * e1


def inertia_force(el, R, tw, twr, u, ud, udd, gravity):
    """−(F* + F_gravity) of one element: (f_tw (3,), f_u (6,)), the centre line's mass and the
    sections' rotary inertia (eqs 13–17)."""
    n, nt, x0 = _gauss(el)
    s = x0 + mv(n, u)
    acc = rigid_motion_acceleration(R, tw, twr, s, mv(n, ud), mv(n, udd))
    w = el.rhoA * el.length * GAUSS_W[:, None] * (acc - gravity)
    f_tw = twist_forces(R, s, w)
    f_u = jnp.sum(mv(tr(R), w)[:, :, None] * n, axis=(0, 1))
    ang = twr[2] + mv(nt, udd)                              # section angular accelerations
    wr = el.rhoI * el.length * GAUSS_W * ang
    return f_tw.at[2].add(jnp.sum(wr)), f_u + jnp.sum(wr[:, None] * nt, axis=0)


def elastic_force(el, u, ud, *, geometric: bool = True):
    """∂U/∂u + Rayleigh damping β K₀ u̇ + α M₀ u̇ (6,)."""
    f = jax.grad(lambda x: strain_energy(el, x, geometric=geometric))(u)
    k0 = jax.jvp(jax.grad(lambda x: strain_energy(el, x, geometric=False)),
                 (jnp.zeros(6),), (ud,))[1]
    n, nt, _ = _gauss(el)
    m0 = el.length * (el.rhoA * jnp.sum((GAUSS_W[:, None] * mv(n, ud))[:, :, None] * n,
                                        axis=(0, 1))
                      + el.rhoI * jnp.sum((GAUSS_W * mv(nt, ud))[:, None] * nt, axis=0))
    return f + el.beta_k * k0 + el.alpha_m * m0


class ReissnerBeam(LinkFamily):
    """The geometrically exact planar beam of this module."""

    name: ClassVar[str] = "reissner"
    nodes_per_element: ClassVar[int] = 2
    dofs_per_node: ClassVar[int] = 3
    dof_names: ClassVar[tuple] = ("ux", "uy", "theta")
    dof_units: ClassVar[tuple] = ("m", "m", "rad")
    dof_long_names: ClassVar[tuple] = ("axial elastic displacement",
                                       "transverse elastic displacement",
                                       "elastic rotation of the section")
    dof_outputs: ClassVar[tuple] = ("axial", "transverse", "rotation")
    section_info: ClassVar[dict] = {
        "axial_force": ("element", "N", "axial force N = EA eps (Green-Lagrange)"),
        "axial_strain": ("element", "1", "Green-Lagrange axial strain of the centre line"),
        "stretch": ("element", "1", "stretch |dx/dS| of the centre line"),
        "shear_force": ("element", "N", "shear force GA gamma"),
        "bending_moment": ("ends", "N m", "bending moment M = EI kappa"),
        "curvature": ("ends", "1/m", "curvature"),
        "sigma_top": ("ends", "Pa", "fibre stress N/A - M c/I at y = +c"),
        "sigma_bottom": ("ends", "Pa", "fibre stress N/A + M c/I at y = -c")}
    rotation_dof: ClassVar[int] = 2
    large_rotation: ClassVar[bool] = True
    # any rotation; Green–Lagrange axial strain with a linear law: moderate strains
    max_elastic_rotation: ClassVar[None] = None
    max_axial_strain: ClassVar[float] = 0.2
    description: ClassVar[str] = ("geometrically exact (Reissner) beam, linear fields, "
                                  "one-point reduced integration, Green–Lagrange axial "
                                  "strain; nodal rotation = section rotation (any size)")
    Data: ClassVar[type] = LargeRotationBeams

    def mesh(self, n_elem):
        return ModerateRotationBeam.mesh(self, n_elem)

    def element_data(self, link, x_nodes, conn):
        b = ModerateRotationBeam().element_data(link, x_nodes, conn)
        n_e = conn.shape[0]
        if getattr(link, "GA", None) is not None:
            ga = namespace(b.EA, link.GA).full(n_e, link.GA, dtype=float)
        else:
            ga = b.EA * (5.0 / 6.0) / (2.0 * 1.3)       # k G A, k = 5/6, ν = 0.3
        rho_i = b.rhoA * b.EI / b.EA      # ρI = ρA r², r² = I/A = EI/EA (homogeneous section)
        return LargeRotationBeams(b.origin, b.length, b.angle, b.EA, ga, b.EI, b.rhoA, rho_i,
                                  b.alpha_m, b.beta_k, b.A, b.I, b.c, b.yield_strength)

    def residual(self, data, R, tw, twr, u, ud, udd, gravity, formulation):
        return formulated_forces(
            lambda a, b, c: inertia_force(data, R, tw, twr, a, b, c, gravity),
            lambda a, b, geo: elastic_force(data, a, b, geometric=geo), u, ud, udd, formulation)

    def strain_energy(self, data, u, formulation):
        return strain_energy(data, u, geometric=formulation != "linear")

    def kinetic_energy(self, data, R, tw, u, ud):
        n, nt, x0 = _gauss(data)
        v = rigid_motion_velocity(R, tw, x0 + n @ u, n @ ud)
        om = tw[2] + nt @ ud
        return 0.5 * data.length * jnp.sum(GAUSS_W * (data.rhoA * jnp.sum(v * v, axis=1)
                                                      + data.rhoI * om**2))

    def gravity_potential(self, data, R, p, u, gravity):
        n, _, x0 = _gauss(data)
        s = x0 + n @ u
        return -jnp.sum(data.rhoA * data.length * GAUSS_W * ((p + s @ R.T) @ gravity))

    def node_frame(self, x, u_node):
        return planar(x[0] + u_node[0], x[1] + u_node[1], u_node[2])

    def section_outputs(self, data, u, formulation):
        geo = formulation != "linear"
        eps, gam, kap = strains(data, u, geometric=geo)
        e1, _ = _axes(data)
        xp = e1 + (u[3:5] - u[0:2]) / data.length
        n_ax = data.EA * eps
        m = jnp.full(2, data.EI * kap)
        bend = m * data.c / data.I
        return {"axial_force": n_ax[None], "axial_strain": eps[None],
                "stretch": jnp.sqrt(xp @ xp)[None], "shear_force": (data.GA * gam)[None],
                "bending_moment": m, "curvature": jnp.full(2, kap),
                "sigma_top": n_ax / data.A - bend, "sigma_bottom": n_ax / data.A + bend}

    def centerline(self, data, u, xi):
        n, _ = _shape(xi)
        e1, _ = _axes(data)
        return data.origin + xi * data.length * e1 + n @ u


REISSNER = register_family(ReissnerBeam())
