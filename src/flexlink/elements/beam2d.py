"""Planar Euler–Bernoulli beam element in a floating link frame, moderate elastic rotations
(the paper's eqs 9–12, 17, 22–24). Family ``beam = "moderate_rotation"`` (the default).

Nodal elastic coordinates (per node, in the link frame): u_x, u_y [m] and the rotation θ [rad]
(the slope of the centre line: valid while elastic rotations stay moderate). Axial
displacement is linear, transverse is cubic Hermite (isoparametric in the element frame).
A material point of the centre line sits, in the link frame, at

    s(ξ) = p_a + R^e ([ξ ℓ, 0] + N^e(ξ) u^e)           (eqs 10–12; R^e constant)

and in the ground frame at R = r_0 + A s (T_0i applied).

Strain: full Green–Lagrange strain of the centre line ε = u' + ½(u'² + v'²) (eq 22, fibre
terms in y² dropped) and curvature κ = v''. **Locking-free membrane term:** the membrane strain
is averaged over the element, ε̄ = (1/ℓ)∫ε dx; a pointwise ε with linear u and cubic v locks
(it forces v'² to be constant). K_e and K_G (eq 24) are the Hessian of this energy, by autodiff.
The `linear` strain model drops ½(u'² + v'²) (no geometric stiffening).
"""
from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..arrays import namespace
from ..frames import planar, rotation
from .family import (LinkFamily, register_family, rigid_motion_acceleration,
                     rigid_motion_velocity, twist_forces)

# 4-point Gauss–Legendre on [0, 1]: exact for the degree-6 inertia integrands.
_GX, _GW = np.polynomial.legendre.leggauss(4)
GAUSS_XI = jax.device_put((_GX + 1) / 2)        # device_put: no compilation at import
GAUSS_W = jax.device_put(_GW / 2)


class BeamElements2D(eqx.Module):
    """Data of 2D beam elements, stacked (one row per element).

    Attributes (shapes (n_e, ...)):
        origin: p_a, link-frame position of node a [m] (n_e, 2).
        length: ℓ [m]; angle: orientation of the element axis in the link frame [rad] (R^e).
        EA [N], EI [N m²], rhoA [kg/m]: section properties.
        alpha_m [1/s], beta_k [s]: Rayleigh damping of the elastic motion.
        A [m²], I [m⁴], c [m]: area, second moment and extreme fibre distance for fibre
            stresses (NaN where unknown).
        yield_strength [Pa]: of the material, for the stress monitor (NaN where unknown; None
            in element data built by hand).
    """

    origin: jax.Array
    length: jax.Array
    angle: jax.Array
    EA: jax.Array
    EI: jax.Array
    rhoA: jax.Array
    alpha_m: jax.Array
    beta_k: jax.Array
    A: jax.Array
    I: jax.Array
    c: jax.Array
    yield_strength: jax.Array | None = None


def to_element_frame(angle, ue):
    """Nodal coordinates (u_x, u_y, θ)×2 in the link frame → (u, v, θ)×2 in the element frame."""
    c, s = jnp.cos(angle), jnp.sin(angle)
    rot = jnp.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return jnp.concatenate([rot @ ue[:3], rot @ ue[3:]])


def shape_functions(xi, length):
    """N^e(ξ): rows (axial u, transverse v) over the element-frame nodal vector (u1 v1 θ1 u2 v2 θ2)."""
    h1 = 1 - 3 * xi**2 + 2 * xi**3
    h2 = length * (xi - 2 * xi**2 + xi**3)
    h3 = 3 * xi**2 - 2 * xi**3
    h4 = length * (-(xi**2) + xi**3)
    zero = jnp.zeros_like(xi)
    return jnp.array([[1 - xi, zero, zero, xi, zero, zero], [zero, h1, h2, zero, h3, h4]])


def centerline(elem_origin, length, angle, ue, xi):
    """Link-frame position s(ξ) of the centre line (eq 12 without T_0i)."""
    le = to_element_frame(angle, ue)
    d = shape_functions(xi, length) @ le
    return elem_origin + rotation(angle) @ (jnp.array([xi * length, 0.0]) + d)


def _gauss_shape(length):
    """Shape matrices at the Gauss points: N (4, 2, 6), axial strain row b_u (6,), slope rows
    B_v (4, 6) and curvature rows C (4, 6) (element frame)."""
    n = jax.vmap(lambda x: shape_functions(x, length))(GAUSS_XI)
    xi = GAUSS_XI
    zero = jnp.zeros_like(xi)
    bv = jnp.stack([zero, -6 * xi + 6 * xi**2, length * (1 - 4 * xi + 3 * xi**2), zero,
                    6 * xi - 6 * xi**2, length * (-2 * xi + 3 * xi**2)], axis=1) / length
    cv = jnp.stack([zero, -6 + 12 * xi, length * (-4 + 6 * xi), zero, 6 - 12 * xi,
                    length * (-2 + 6 * xi)], axis=1) / length**2
    bu = jnp.array([-1.0, 0, 0, 1.0, 0, 0]) / length
    return n, bu, bv, cv


def membrane_strain(length, le, *, geometric: bool = True):
    """Element-averaged Green–Lagrange membrane strain ε̄ = u' + ½u'² + ½⟨v'²⟩ (eq 22) [-]."""
    _, bu, bv, _ = _gauss_shape(length)
    du = bu @ le
    if not geometric:
        return du
    return du + 0.5 * du**2 + 0.5 * jnp.sum(GAUSS_W * (bv @ le) ** 2)


def curvatures(length, le, xi):
    """Curvature κ = v'' [1/m] at ξ."""
    d2v = (le[1] * (-6 + 12 * xi) + le[2] * length * (-4 + 6 * xi)
           + le[4] * (6 - 12 * xi) + le[5] * length * (-2 + 6 * xi)) / length**2
    return d2v


def strain_energy(length, EA, EI, ue_link, angle, *, geometric: bool = True):
    """Strain energy U of one element [J] from link-frame nodal coordinates (eqs 22–24)."""
    le = to_element_frame(angle, ue_link)
    _, _, _, cv = _gauss_shape(length)
    eps = membrane_strain(length, le, geometric=geometric)
    kappa = cv @ le
    return 0.5 * EA * length * eps**2 + 0.5 * EI * length * jnp.sum(GAUSS_W * kappa**2)


def _link_shape(elem):
    """(4, 2, 6) map from link-frame nodal coordinates to the link-frame displacement of the
    centre line at the Gauss points (R^e N^e T^e), and the undeformed points (4, 2)."""
    n, _, _, _ = _gauss_shape(elem.length)
    c, s = jnp.cos(elem.angle), jnp.sin(elem.angle)
    rot = jnp.array([[c, -s], [s, c]])
    t3 = jnp.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    t6 = jnp.zeros((6, 6)).at[:3, :3].set(t3).at[3:, 3:].set(t3)
    nl = jnp.einsum("ij,gjk,kl->gil", rot, n, t6)
    x0 = elem.origin + GAUSS_XI[:, None] * elem.length * jnp.array([c, s])
    return nl, x0


def inertia_force(elem, R, tw, twr, u, ud, udd, gravity):
    """−(F* + F_gravity) of one element (eqs 13–17): (f_tw (3,), f_u (6,)).

    With s = X + R^e N^e u^e the link-frame position of a centre-line point, eq 14 reads
    R̈ = a + α × As + ω × (ω × As) + 2ω × Aṡ + A s̈; the partial velocities (eq 16) are
    ∂Ṙ/∂v = I, ∂Ṙ/∂ω = −hat(As), ∂Ṙ/∂u̇ = A R^e N^e. Integrated ∫ρA (∂Ṙ/∂ż)ᵀ (R̈ − g) dx by
    4-point Gauss quadrature.
    """
    nl, x0 = _link_shape(elem)
    s = x0 + nl @ u
    acc = rigid_motion_acceleration(R, tw, twr, s, nl @ ud, nl @ udd)          # eq 14
    w = elem.rhoA * elem.length * GAUSS_W[:, None] * (acc - gravity)         # (4, 2)
    f_u = jnp.einsum("gi,gik->k", w @ R, nl)
    return twist_forces(R, s, w), f_u


def inertia_force_simplified(elem, R, tw, twr, u, ud, udd, gravity):
    """The paper's simplified inertia (eq 19): first order in the elastic coordinates (u, u̇, ü),
    the Taylor expansion of `inertia_force` about u = u̇ = ü = 0 by one jvp."""
    zero = jnp.zeros_like(u)
    f0, df = jax.jvp(lambda a, b, c: inertia_force(elem, R, tw, twr, a, b, c, gravity),
                     (zero, zero, zero), (u, ud, udd))
    return f0[0] + df[0], f0[1] + df[1]


def elastic_force(elem, ue, ued, *, geometric: bool = True):
    """∂U/∂u^e + Rayleigh damping force (6,) in link-frame nodal coordinates (−F of eq 24).

    K_e and K_G are the Hessian of U (the tangent differentiates this force)."""
    f = jax.grad(lambda u: strain_energy(elem.length, elem.EA, elem.EI, u, elem.angle,
                                         geometric=geometric))(ue)
    # Rayleigh damping β K₀ u̇ + α M₀ u̇ (linear stiffness, mass of the elastic motion)
    _, bu, _, cv = _gauss_shape(elem.length)
    c, s = jnp.cos(elem.angle), jnp.sin(elem.angle)
    t3 = jnp.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    led = jnp.concatenate([t3 @ ued[:3], t3 @ ued[3:]])
    k0 = elem.EA * elem.length * bu * (bu @ led) + elem.EI * elem.length * (
        (GAUSS_W * (cv @ led)) @ cv)
    k0 = jnp.concatenate([t3.T @ k0[:3], t3.T @ k0[3:]])
    nl, _ = _link_shape(elem)
    m0 = elem.rhoA * elem.length * jnp.einsum("g,gik,gi->k", GAUSS_W, nl, nl @ ued)
    return f + elem.beta_k * k0 + elem.alpha_m * m0


def section_resultants(elem, ue, xi, *, geometric: bool = True):
    """Axial force N [N], bending moment M [N m], membrane strain ε̄ [-], curvature κ [1/m] at ξ."""
    le = to_element_frame(elem.angle, ue)
    eps = membrane_strain(elem.length, le, geometric=geometric)
    kappa = curvatures(elem.length, le, xi)
    return elem.EA * eps, elem.EI * kappa, eps, kappa


def _points(elem, R, u):
    """Link-frame Gauss points s (4, 2) and their weights ρAℓw (4,)."""
    nl, x0 = _link_shape(elem)
    return x0 + nl @ u, elem.rhoA * elem.length * GAUSS_W


class ModerateRotationBeam(LinkFamily):
    """The planar Euler–Bernoulli beam of this module (moderate elastic rotations)."""

    name: ClassVar[str] = "moderate_rotation"
    nodes_per_element: ClassVar[int] = 2
    dofs_per_node: ClassVar[int] = 3
    dof_names: ClassVar[tuple] = ("ux", "uy", "theta")
    dof_units: ClassVar[tuple] = ("m", "m", "rad")
    dof_long_names: ClassVar[tuple] = ("axial elastic displacement",
                                       "transverse elastic displacement", "elastic rotation")
    dof_outputs: ClassVar[tuple] = ("axial", "transverse", "rotation")
    section_info: ClassVar[dict] = {
        "axial_force": ("element", "N", "axial force N"),
        "axial_strain": ("element", "1", "membrane (axial) strain"),
        "shear_force": ("element", "N", "shear force dM/dx"),
        "bending_moment": ("ends", "N m", "bending moment M = EI kappa"),
        "curvature": ("ends", "1/m", "curvature"),
        "sigma_top": ("ends", "Pa", "fibre stress N/A - M c/I at y = +c"),
        "sigma_bottom": ("ends", "Pa", "fibre stress N/A + M c/I at y = -c")}
    rotation_dof: ClassVar[int] = 2
    # nodal rotation = slope: moderate rotations; κ = v'' of the undeformed length and a linear
    # axial field: small strains
    max_elastic_rotation: ClassVar[float] = 0.3
    max_axial_strain: ClassVar[float] = 0.01
    description: ClassVar[str] = ("Euler–Bernoulli beam, linear axial and cubic Hermite "
                                  "transverse fields, element-averaged Green–Lagrange "
                                  "membrane strain; nodal rotation = slope (moderate "
                                  "elastic rotations)")
    Data: ClassVar[type] = BeamElements2D

    def mesh(self, n_elem):
        return np.arange(n_elem + 1) / n_elem, np.stack([np.arange(n_elem),
                                                         np.arange(1, n_elem + 1)], axis=1)

    def element_data(self, link, x_nodes, conn):
        return beam_section_data(link, x_nodes, conn)

    def residual(self, data, R, tw, twr, u, ud, udd, gravity, formulation):
        kern = inertia_force_simplified if formulation == "simplified" else inertia_force
        f_tw, f_u = kern(data, R, tw, twr, u, ud, udd, gravity)
        return f_tw, f_u + elastic_force(data, u, ud, geometric=formulation != "linear")

    def strain_energy(self, data, u, formulation):
        return strain_energy(data.length, data.EA, data.EI, u, data.angle,
                             geometric=formulation != "linear")

    def kinetic_energy(self, data, R, tw, u, ud):
        s, w = _points(data, R, u)
        nl, _ = _link_shape(data)
        v = rigid_motion_velocity(R, tw, s, nl @ ud)
        return 0.5 * jnp.sum(w * jnp.sum(v * v, axis=1))

    def gravity_potential(self, data, R, p, u, gravity):
        s, w = _points(data, R, u)
        return -jnp.sum(w * ((p + s @ R.T) @ gravity))

    def node_frame(self, x, u_node):
        return planar(x[0] + u_node[0], x[1] + u_node[1], u_node[2])

    def section_outputs(self, data, u, formulation):
        return beam_section_outputs(data, u, formulation)

    def centerline(self, data, u, xi):
        return centerline(data.origin, data.length, data.angle, u, xi)


def beam_section_data(link, x_nodes, conn):
    """`BeamElements2D` of a straight link along x from its section (`ElasticLink.section`),
    damping, fibre data and yield strength."""
    sec = link.section()
    area = link.area() if link.area() is not None else (
        link.EA / link.E if link.EA is not None and link.E is not None else None)
    inertia = link.second_moment() if link.second_moment() is not None else (
        link.EI / link.E if link.EI is not None and link.E is not None else None)
    fibre = link.fibre()
    n_e = conn.shape[0]
    xp = namespace(x_nodes, list(sec.values()), area, inertia, fibre, link.rayleigh_alpha,
                   link.rayleigh_beta, getattr(link, "yield_strength", None))  # NumPy unless traced

    def f(v):
        return xp.full(n_e, np.nan if v is None else v, dtype=float)

    xa, xb = x_nodes[conn[:, 0]], x_nodes[conn[:, -1]]
    return BeamElements2D(origin=xa, length=xb[:, 0] - xa[:, 0], angle=xp.zeros(n_e),
                          EA=f(sec["EA"]), EI=f(sec["EI"]), rhoA=f(sec["rhoA"]),
                          alpha_m=f(link.rayleigh_alpha), beta_k=f(link.rayleigh_beta),
                          A=f(area), I=f(inertia), c=f(fibre),
                          yield_strength=f(getattr(link, "yield_strength", None)))


def beam_section_outputs(data, u, formulation):
    """Section results of one beam element: axial force, membrane strain, shear force dM/dx
    (per element), bending moment, curvature and fibre stresses σ = N/A ∓ M c/I (at its
    ends; NaN without A, I, c)."""
    geo = formulation != "linear"
    n0, m0, e0, k0 = section_resultants(data, u, 0.0, geometric=geo)
    _, m1, _, k1 = section_resultants(data, u, 1.0, geometric=geo)
    m = jnp.stack([m0, m1])
    bend = m * data.c / data.I
    return {"axial_force": n0[None], "axial_strain": e0[None],
            "shear_force": ((m1 - m0) / data.length)[None], "bending_moment": m,
            "curvature": jnp.stack([k0, k1]), "sigma_top": n0 / data.A - bend,
            "sigma_bottom": n0 / data.A + bend}


MODERATE_ROTATION = register_family(ModerateRotationBeam())
