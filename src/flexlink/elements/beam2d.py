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
from ..frames import cross, moment, mv, planar, rotation, tr
from .family import LinkFamily, formulated_forces, register_family, rigid_motion_velocity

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


def section_resultants(elem, ue, xi, *, geometric: bool = True):
    """Axial force N [N], bending moment M [N m], membrane strain ε̄ [-], curvature κ [1/m] at ξ."""
    le = to_element_frame(elem.angle, ue)
    eps = membrane_strain(elem.length, le, geometric=geometric)
    kappa = curvatures(elem.length, le, xi)
    return elem.EA * eps, elem.EI * kappa, eps, kappa


class BeamConstants2D(eqx.Module):
    """Per element, what the beam's forces need besides the state, computed once at pack
    time (`element_constants`; leading element axis): the link-frame shape matrix
    R^e N^e T^e at the 4 Gauss points N (…, 4, 2, 6) and the undeformed points X (…, 4, 2);
    the quadrature weights times ρAℓ, W (…, 4) [kg]; the strain rows over the link-frame
    nodal coordinates: axial bu (…, 6) [1/m], slope bv (…, 4, 6) [-, 1/m] and curvature
    cv (…, 4, 6) [1/m², 1/m] at the Gauss points; EAℓ (…,) [N m], EIℓw_g (…, 4) [N m³]; the
    Rayleigh damping matrix D = β K₀ + α M₀ (…, 6, 6) [N s/m …]."""

    N: jax.Array
    X: jax.Array
    W: jax.Array
    bu: jax.Array
    bv: jax.Array
    cv: jax.Array
    EAl: jax.Array
    EIlw: jax.Array
    D: jax.Array


def element_constants(data) -> BeamConstants2D:
    """The `BeamConstants2D` of beam elements (data with any leading shape), with NumPy when
    the data are plain arrays and jax.numpy when traced (`flexlink.arrays`)."""
    xp = namespace(data.origin, data.length, data.angle, data.EA, data.EI, data.rhoA,
                   data.alpha_m, data.beta_k)
    L = xp.asarray(data.length, dtype=float)[..., None]            # (…, 1)
    ang = xp.asarray(data.angle, dtype=float)
    c, s = xp.cos(ang)[..., None, None], xp.sin(ang)[..., None, None]
    xi = np.asarray((_GX + 1) / 2)                                  # (4,)
    wg = np.asarray(_GW / 2)
    z = 0.0 * L + 0.0 * xi                                          # (…, 4)
    one = z + 1.0
    # element-frame rows over (u1 v1 θ1 u2 v2 θ2): N (…, 4, 2, 6), slope, curvature
    h = [1 - 3 * xi**2 + 2 * xi**3, L * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
         L * (-(xi**2) + xi**3)]
    n_u = xp.stack([one * (1 - xi), z, z, one * xi, z, z], -1)
    n_v = xp.stack([z, one * h[0], h[1], z, one * h[2], h[3]], -1)
    bv = xp.stack([z, one * (-6 * xi + 6 * xi**2), L * (1 - 4 * xi + 3 * xi**2), z,
                   one * (6 * xi - 6 * xi**2), L * (-2 * xi + 3 * xi**2)], -1) / L[..., None]
    cv = xp.stack([z, one * (-6 + 12 * xi), L * (-4 + 6 * xi), z, one * (6 - 12 * xi),
                   L * (-2 + 6 * xi)], -1) / L[..., None] ** 2
    bu = xp.stack([-one[..., 0], z[..., 0], z[..., 0], one[..., 0], z[..., 0], z[..., 0]],
                  -1) / L
    # link frame: u_e = T u_link (node by node), point = R^e (…)
    t3 = xp.stack([xp.concatenate([c, s, 0 * c], -1), xp.concatenate([-s, c, 0 * c], -1),
                   xp.concatenate([0 * c, 0 * c, 0 * c + 1], -1)], -2)[..., 0, :, :]
    zz = 0 * t3
    t6 = xp.concatenate([xp.concatenate([t3, zz], -1), xp.concatenate([zz, t3], -1)], -2)
    rot = xp.concatenate([xp.concatenate([c, -s], -1), xp.concatenate([s, c], -1)], -2)
    n_e = xp.stack([n_u, n_v], -2)                                   # (…, 4, 2, 6)
    N = xp.einsum("...ij,...gjk,...kl->...gil", rot, n_e, t6)
    bv = xp.einsum("...gk,...kl->...gl", bv, t6)
    cv = xp.einsum("...gk,...kl->...gl", cv, t6)
    bu = xp.einsum("...k,...kl->...l", bu, t6)
    e1 = xp.concatenate([c, s], -1)[..., 0, :]                       # (…, 2)
    X = xp.asarray(data.origin, dtype=float)[..., None, :] + (xi * L)[..., None] * e1[..., None, :]
    W = (xp.asarray(data.rhoA, dtype=float)[..., None] * L) * wg
    EAl = xp.asarray(data.EA, dtype=float) * L[..., 0]
    EIlw = (xp.asarray(data.EI, dtype=float)[..., None] * L) * wg
    m0 = xp.einsum("...g,...gik,...gil->...kl", W, N, N)
    k0 = EAl[..., None, None] * bu[..., :, None] * bu[..., None, :] + xp.einsum(
        "...g,...gk,...gl->...kl", EIlw, cv, cv)
    D = (xp.asarray(data.beta_k, dtype=float)[..., None, None] * k0
         + xp.asarray(data.alpha_m, dtype=float)[..., None, None] * m0)
    return BeamConstants2D(N, X, W, bu, bv, cv, EAl, EIlw, D)


def _sum4(x):
    """x[0] + x[1] + x[2] + x[3] (the Gauss points), unrolled: no reduction."""
    return x[0] + x[1] + x[2] + x[3]


def _dot(a, b):
    """Σ_k a[…, k] b[…, k] over the last axis (six nodal coordinates), unrolled."""
    out = a[..., 0] * b[..., 0]
    for i in range(1, a.shape[-1]):
        out = out + a[..., i] * b[..., i]
    return out


def inertia_forces(k: BeamConstants2D, R, tw, twr, u, ud, udd, gravity):
    """−(F* + F_gravity) of one element (eqs 13–17) from its constants: (f_tw (3,), f_u (6,)).

    With s = X + N u the link-frame position of a centre-line point at a Gauss point, eq 14
    reads R̈ = a + α × As + ω × (ω × As) + 2ω × Aṡ + A s̈; the partial velocities (eq 16) are
    ∂Ṙ/∂v = I, ∂Ṙ/∂ω = −hat(As), ∂Ṙ/∂u̇ = A N, so F* is ∫ρA (∂Ṙ/∂ż)ᵀ (R̈ − g) dx by the
    4-point Gauss rule (exact for the cubic element's degree-6 integrands)."""
    d = R.shape[0]
    s = k.X + mv(k.N, u)                                   # (4, 2)
    sd, sdd = mv(k.N, ud), mv(k.N, udd)
    r, rd, rdd = mv(R, s), mv(R, sd), mv(R, sdd)
    w, al = tw[d:], twr[d:]
    acc = twr[None, :d] + cross(al, r) + cross(w, cross(w, r)) + 2.0 * cross(w, rd) + rdd
    F = k.W[:, None] * (acc - gravity)                     # (4, 2)
    f_tw = jnp.concatenate([_sum4(F), _sum4(moment(r, F))])
    Fl = mv(tr(R), F)                                      # link frame (4, 2)
    f_u = _sum4(Fl[:, 0, None] * k.N[:, 0, :] + Fl[:, 1, None] * k.N[:, 1, :])
    return f_tw, f_u


def elastic_forces(k: BeamConstants2D, u, ud, *, geometric: bool = True):
    """∂U/∂u (6,) in closed form, Bᵀσ: the axial force EAℓ ε̄ times ∂ε̄/∂u (ε̄ the
    element-averaged Green–Lagrange membrane strain, eq 22) plus the bending moments at the
    Gauss points times the curvature rows; plus the Rayleigh force D u̇."""
    du = _dot(k.bu, u)
    kap = _dot(k.cv, u[None, :])                           # (4,)
    if geometric:
        dv = _dot(k.bv, u[None, :])
        wdv = GAUSS_WEIGHTS * dv
        eps = du + 0.5 * du**2 + 0.5 * _sum4(wdv * dv)
        deps = k.bu * (1.0 + du) + _sum4(wdv[:, None] * k.bv)
    else:
        eps, deps = du, k.bu
    f = k.EAl * eps * deps + _sum4((k.EIlw * kap)[:, None] * k.cv)
    return f + mv(k.D, ud)


GAUSS_WEIGHTS = np.asarray(_GW / 2)


def inertia_force(elem, R, tw, twr, u, ud, udd, gravity):
    """`inertia_forces` of one element from its data (constants computed on the spot)."""
    return inertia_forces(element_constants(elem), R, tw, twr, u, ud, udd, gravity)


def elastic_force(elem, u, ud, *, geometric: bool = True):
    """`elastic_forces` of one element from its data (constants computed on the spot)."""
    return elastic_forces(element_constants(elem), u, ud, geometric=geometric)


def beam_forces(k: BeamConstants2D, R, tw, twr, u, ud, udd, gravity, formulation):
    """−(F* + F) of one moderate-rotation element from its constants (the family's
    `forces`): inertia (linearized in (u, u̇, ü) for 'simplified', eq 19) plus elastic."""
    return formulated_forces(
        lambda a, b, c: inertia_forces(k, R, tw, twr, a, b, c, gravity),
        lambda a, b, geo: elastic_forces(k, a, b, geometric=geo), u, ud, udd, formulation)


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
        return beam_forces(element_constants(data), R, tw, twr, u, ud, udd, gravity,
                           formulation)

    def constants(self, data):
        return element_constants(data)

    def forces(self, data, const, R, tw, twr, u, ud, udd, gravity, formulation):
        return beam_forces(const, R, tw, twr, u, ud, udd, gravity, formulation)

    def strain_energy(self, data, u, formulation):
        return strain_energy(data.length, data.EA, data.EI, u, data.angle,
                             geometric=formulation != "linear")

    def kinetic_energy(self, data, R, tw, u, ud):
        k = element_constants(data)
        v = rigid_motion_velocity(R, tw, k.X + mv(k.N, u), mv(k.N, ud))
        return 0.5 * jnp.sum(k.W * jnp.sum(v * v, axis=1))

    def gravity_potential(self, data, R, p, u, gravity):
        k = element_constants(data)
        return -jnp.sum(k.W * ((p + mv(R, k.X + mv(k.N, u))) @ gravity))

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
    d = xb - xa                                     # chords (along x for a straight link)
    return BeamElements2D(origin=xa, length=xp.sqrt(d[:, 0]**2 + d[:, 1]**2),
                          angle=xp.arctan2(d[:, 1], d[:, 0]),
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
