"""Planar Euler–Bernoulli beam element in a floating link frame (the paper's eqs 9–12, 17, 22–24).

Nodal elastic coordinates (per node, in the link frame): u_x, u_y [m] and the rotation θ [rad].
Axial displacement is linear, transverse is cubic Hermite (isoparametric in the element frame).
A material point of the centre line sits, in the link frame, at

    s(ξ) = p_a + R^e ([ξ ℓ, 0] + N^e(ξ) u^e)           (eqs 10–12; R^e constant)

and in the ground frame at R = r_0 + A(α) s (T_0i applied). Velocities and accelerations are
computed by forward-mode autodiff of R (what eqs 13–15 expand by hand).

Strain: full Green–Lagrange strain of the centre line ε = u' + ½(u'² + v'²) (eq 22, fibre
terms in y² dropped) and curvature κ = v''. **Locking-free membrane term:** the membrane strain
is averaged over the element, ε̄ = (1/ℓ)∫ε dx; a pointwise ε with linear u and cubic v locks
(it forces v'² to be constant). K_e and K_G (eq 24) are the Hessian of this energy, by autodiff.
The `linear` strain model drops ½(u'² + v'²) (no geometric stiffening).
"""
from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..kane.frames import rotation

# 4-point Gauss–Legendre on [0, 1]: exact for the degree-6 inertia integrands.
_GX, _GW = np.polynomial.legendre.leggauss(4)
GAUSS_XI = jnp.asarray((_GX + 1) / 2)
GAUSS_W = jnp.asarray(_GW / 2)


class BeamElements2D(eqx.Module):
    """Data of all 2D beam elements of a model, stacked (one row per element).

    Attributes (shapes (n_e, ...)):
        origin: p_a, link-frame position of node a [m] (n_e, 2).
        length: ℓ [m]; angle: orientation of the element axis in the link frame [rad] (R^e).
        EA [N], EI [N m²], rhoA [kg/m]: section properties.
        alpha_m [1/s], beta_k [s]: Rayleigh damping of the elastic motion.
    """

    origin: jax.Array
    length: jax.Array
    angle: jax.Array
    EA: jax.Array
    EI: jax.Array
    rhoA: jax.Array
    alpha_m: jax.Array
    beta_k: jax.Array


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


def _strain_measures(length, le, xi):
    """u', v', v'' at ξ for element-frame nodal coordinates le."""
    du = (le[3] - le[0]) / length
    dv = (le[1] * (-6 * xi + 6 * xi**2) + le[2] * length * (1 - 4 * xi + 3 * xi**2)
          + le[4] * (6 * xi - 6 * xi**2) + le[5] * length * (-2 * xi + 3 * xi**2)) / length
    d2v = (le[1] * (-6 + 12 * xi) + le[2] * length * (-4 + 6 * xi)
           + le[4] * (6 - 12 * xi) + le[5] * length * (-2 + 6 * xi)) / length**2
    return du, dv, d2v


def membrane_strain(length, le, *, geometric: bool = True):
    """Element-averaged Green–Lagrange membrane strain ε̄ = u' + ½u'² + ½⟨v'²⟩ (eq 22) [-]."""
    _, bu, bv, _ = _gauss_shape(length)
    du = bu @ le
    if not geometric:
        return du
    return du + 0.5 * du**2 + 0.5 * jnp.sum(GAUSS_W * (bv @ le) ** 2)


def curvatures(length, le, xi):
    """Curvature κ = v'' [1/m] at ξ."""
    return _strain_measures(length, le, xi)[2]


def strain_energy(length, EA, EI, ue_link, angle, *, geometric: bool = True):
    """Strain energy U of one element [J] from link-frame nodal coordinates (eqs 22–24)."""
    le = to_element_frame(angle, ue_link)
    _, _, _, cv = _gauss_shape(length)
    eps = membrane_strain(length, le, geometric=geometric)
    kappa = cv @ le
    return 0.5 * EA * length * eps**2 + 0.5 * EI * length * jnp.sum(GAUSS_W * kappa**2)


def ground_position(pose, elem_origin, length, angle, ue, xi):
    """R = r_0 + A(α) s(ξ): ground position of the centre-line point ξ (eq 12)."""
    return pose[:2] + rotation(pose[2]) @ centerline(elem_origin, length, angle, ue, xi)


def _second_rate(fn, z, zd, zdd):
    """(ḟ, f̈) of f(z(t)) by nested forward-mode autodiff (what eqs 13–15 write out)."""
    def rate(z_, zd_):
        return jax.jvp(fn, (z_,), (zd_,))[1]

    fd, fdd = jax.jvp(rate, (z, zd), (zd, zdd))
    return fd, fdd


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


def inertia_force(elem, z, zd, zdd, gravity):
    """−(F* + F_gravity) of one element, conjugate to z = (pose (3), u^e (6)) (eqs 13–17).

    With s = X + R^e N^e u^e the link-frame position of a centre-line point and Ω the planar
    cross-product matrix, eq 14 reads  R̈ = r̈₀ + α̈ AΩs − α̇² A s + 2α̇ AΩṡ + A s̈; the partial
    velocities (eq 16) are ∂Ṙ/∂ṙ₀ = I, ∂Ṙ/∂α̇ = AΩs, ∂Ṙ/∂u̇ = A R^e N^e. Returns (9,):
    ∫ρA (∂Ṙ/∂ż)ᵀ (R̈ − g) dx by 4-point Gauss quadrature.
    """
    nl, x0 = _link_shape(elem)
    s = x0 + nl @ z[3:]
    sd = nl @ zd[3:]
    sdd = nl @ zdd[3:]
    a = rotation(z[2])
    om = jnp.array([[0.0, -1.0], [1.0, 0.0]])
    aom = a @ om
    acc = (zdd[:2] + zdd[2] * s @ aom.T - zd[2] ** 2 * s @ a.T + 2 * zd[2] * sd @ aom.T
           + sdd @ a.T)                                                      # eq 14
    w = elem.rhoA * elem.length * GAUSS_W[:, None] * (acc - gravity)         # (4, 2)
    f_r = jnp.sum(w, axis=0)
    f_a = jnp.sum(w * (s @ aom.T))
    f_u = jnp.einsum("gi,gik->k", w @ a, nl)
    return jnp.concatenate([f_r, f_a[None], f_u])


def inertia_force_autodiff(elem, z, zd, zdd, gravity):
    """Reference implementation of `inertia_force` by nested autodiff of R (eq 12): used by
    the tests to check the hand-written eq 14."""
    def at_gauss(xi, w):
        def pos(zz):
            return ground_position(zz[:3], elem.origin, elem.length, elem.angle, zz[3:], xi)

        _, acc = _second_rate(pos, z, zd, zdd)
        _, vjp = jax.vjp(pos, z)
        return vjp(elem.rhoA * elem.length * w * (acc - gravity))[0]

    return jnp.sum(jax.vmap(at_gauss)(GAUSS_XI, GAUSS_W), axis=0)


def inertia_force_simplified(elem, z, zd, zdd, gravity):
    """The paper's simplified inertia (eq 19): first order in the elastic coordinates (u, u̇, ü).

    Taylor expansion of `inertia_force` about u = u̇ = ü = 0 by one jvp.
    """
    def f(ue, ued, uedd):
        zz = jnp.concatenate([z[:3], ue])
        zzd = jnp.concatenate([zd[:3], ued])
        zzdd = jnp.concatenate([zdd[:3], uedd])
        return inertia_force(elem, zz, zzd, zzdd, gravity)

    zero = jnp.zeros(6)
    f0, df = jax.jvp(f, (zero, zero, zero), (z[3:], zd[3:], zdd[3:]))
    return f0 + df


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


def element_residual(elem, z, zd, zdd, gravity, *, formulation: str):
    """−(F* + F) of one element (9,): conjugate to (pose, u^e) (eq 25 contribution).

    formulation: 'coupled' | 'simplified' | 'linear' | 'rigid'.
    """
    if formulation == "simplified":
        r = inertia_force_simplified(elem, z, zd, zdd, gravity)
    else:
        r = inertia_force(elem, z, zd, zdd, gravity)
    fe = elastic_force(elem, z[3:], zd[3:], geometric=formulation != "linear")
    return r + jnp.concatenate([jnp.zeros(3), fe])


def kinetic_energy(elem, z, zd):
    """Kinetic energy of one element [J]."""
    def at_gauss(xi, w):
        def pos(zz):
            return ground_position(zz[:3], elem.origin, elem.length, elem.angle, zz[3:], xi)
        v = jax.jvp(pos, (z,), (zd,))[1]
        return 0.5 * elem.rhoA * elem.length * w * v @ v

    return jnp.sum(jax.vmap(at_gauss)(GAUSS_XI, GAUSS_W))


def gravity_potential(elem, z, gravity):
    """Potential energy of gravity of one element [J]: −∫ρA gᵀR dx."""
    def at_gauss(xi, w):
        r = ground_position(z[:3], elem.origin, elem.length, elem.angle, z[3:], xi)
        return -elem.rhoA * elem.length * w * gravity @ r

    return jnp.sum(jax.vmap(at_gauss)(GAUSS_XI, GAUSS_W))


def section_resultants(elem, ue, xi, *, geometric: bool = True):
    """Axial force N [N], bending moment M [N m], membrane strain ε̄ [-], curvature κ [1/m] at ξ."""
    le = to_element_frame(elem.angle, ue)
    eps = membrane_strain(elem.length, le, geometric=geometric)
    kappa = curvatures(elem.length, le, xi)
    return elem.EA * eps, elem.EI * kappa, eps, kappa
