"""The inertia of a reduced elastic link in space (`flexlink.elements.reduced` for the family):
the floating-frame-of-reference forces of a link whose elastic displacement is u = Φ q, from
invariants computed once over the full link's Gauss points.

With Ψ = NΦ (3, m) at a material point of undeformed link-frame position x, write the point
as s = Ψ̂ ζ with the augmented shape Ψ̂ = [x, Ψ] (3, 1 + m) and ζ = (1, q), ζ̇ = (0, q̇),
ζ̈ = (0, q̈). Every inertia term of the link is then a contraction of three invariants (the
paper's integrals of N^e, eqs 13–17, summed once):

    m = ∫ρ,   H = ∫ρ Ψ̂ (3, 1 + m)  (H = [S̄, S]),   G_abIJ = ∫ρ Ψ̂_aI Ψ̂_bJ (3, 3, 1 + m, 1 + m),

so that c = ∫ρ s = H ζ and the second moments Σ(ζ₁, ζ₂) = ∫ρ s₁ s₂ᵀ = G:ζ₁ζ₂. In the link
frame, with a_l = Rᵀ(a − g), ω, α the frame's angular velocity and acceleration (link frame),
L = ω̂ω̂ + α̂, the acceleration of a point is A = a_l + L s + 2 ω̂ ṡ + s̈, and the residual
−(F* + F_gravity) (Kane's partial velocities: I, −(Rs)^ and RΨ) is

    f_v = R (m a_l + L c + 2 ω̂ S q̇ + S q̈)
    f_ω = R ε:(c a_lᵀ + Σ(ζ, ζ) Lᵀ + 2 Σ(ζ, ζ̇) ω̂ᵀ + Σ(ζ, ζ̈))          (ε: the axial vector)
    f_q = Sᵀ a_l + (L_ac G_ac·J ζ_J + 2 ω̂_ac G_ac·J ζ̇_J + G_aa·J ζ̈_J)[1:]

A beam's sections add a rotary inertia (`flexlink.elements.beam3d`: Jθ the link-frame
rotary inertia at a Gauss point, Θ its section-rotation rows): with the invariants
Jr = ∫Jθ (3, 3), Jrq = ∫Jθ ΘΦ (3, m), Mr = ∫(ΘΦ)ᵀJθ(ΘΦ) (m, m) it adds the torque
R (Jr α + Jrq q̈ + ω × (Jr ω + Jrq q̇)) and Jrqᵀ α + Mr q̈ on q, which is the beam's own
moderate-rotation form projected on Φ exactly.
"""
from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..frames import hat


class ReducedData3D(eqx.Module):
    """One spatial reduced link (leading axis 1 when stacked): mass [kg], H (3, 1 + m) [kg m]
    (its first column S̄ = ∫ρx), G (3, 3, 1 + m, 1 + m) [kg m²], Mff (m, m) [kg] the modal mass
    (translation and rotary), the rotary invariants Jr (3, 3) [kg m²], Jrq (3, m), Mr (m, m)
    (zero for solids); the elastic tensors K (m, m), T3 (m, m, m), T4 (m, m, m, m); the damping
    matrix Dr (m, m); Phi (n_full, m) the basis over the full link's nodal vector;
    frequencies (n_modes,) [rad/s] of the normal modes kept."""

    mass: jax.Array
    H: jax.Array
    G: jax.Array
    Mff: jax.Array
    Jr: jax.Array
    Jrq: jax.Array
    Mr: jax.Array
    K: jax.Array
    T3: jax.Array
    T4: jax.Array
    Dr: jax.Array
    Phi: jax.Array
    frequencies: jax.Array


def _axial(Q):
    """ε:Q, the axial vector (Q₂₃ − Q₃₂, Q₃₁ − Q₁₃, Q₁₂ − Q₂₁) of a (3, 3) matrix."""
    return jnp.stack([Q[1, 2] - Q[2, 1], Q[2, 0] - Q[0, 2], Q[0, 1] - Q[1, 0]])


def _sigma(G, z1, z2):
    """Σ(ζ₁, ζ₂)_ab = G_abIJ ζ₁_I ζ₂_J (3, 3)."""
    return jnp.einsum("abij,i,j->ab", G, z1, z2)


def inertia_forces(k: ReducedData3D, R, tw, twr, q, qd, qdd, gravity):
    """−(F* + F_gravity) of a spatial reduced link (module doc): (f_tw (6,), f_q (m,))."""
    z0 = jnp.zeros(1, q.dtype)
    z, zd, zdd = jnp.concatenate([jnp.ones(1, q.dtype), q]), jnp.concatenate([z0, qd]), \
        jnp.concatenate([z0, qdd])
    a_l = R.T @ (twr[:3] - gravity)
    w, al = R.T @ tw[3:], R.T @ twr[3:]
    W = hat(w)
    L = W @ W + hat(al)
    S = k.H[:, 1:]
    c = k.H @ z
    f_l = k.mass * a_l + L @ c + 2.0 * W @ (S @ qd) + S @ qdd
    Q = (jnp.outer(c, a_l) + _sigma(k.G, z, z) @ L.T + 2.0 * _sigma(k.G, z, zd) @ W.T
         + _sigma(k.G, z, zdd))
    m_l = _axial(Q)
    f_z = (jnp.einsum("ac,acij,j->i", L, k.G, z) + 2.0 * jnp.einsum("ac,acij,j->i", W, k.G, zd)
           + jnp.einsum("aaij,j->i", k.G, zdd))
    f_q = S.T @ a_l + f_z[1:]
    # the sections' rotary inertia (beams)
    m_l = m_l + k.Jr @ al + k.Jrq @ qdd + jnp.cross(w, k.Jr @ w + k.Jrq @ qd)
    f_q = f_q + k.Jrq.T @ al + k.Mr @ qdd
    return jnp.concatenate([R @ f_l, R @ m_l]), f_q


def kinetic_energy(k: ReducedData3D, R, tw, q, qd):
    """½ ∫ρ |v + ω × Rs + RΨq̇|² plus the sections' rotary energy [J]."""
    z = jnp.concatenate([jnp.ones(1, q.dtype), q])
    zd = jnp.concatenate([jnp.zeros(1, q.dtype), qd])
    v, w = R.T @ tw[:3], R.T @ tw[3:]
    S = k.H[:, 1:]
    c = k.H @ z
    Sg = _sigma(k.G, z, z)
    inertia = jnp.trace(Sg) * jnp.eye(3) - Sg
    return (0.5 * k.mass * v @ v + v @ (jnp.cross(w, c) + S @ qd) + 0.5 * w @ inertia @ w
            + w @ _axial(_sigma(k.G, z, zd)) + 0.5 * qd @ k.Mff @ qd
            + 0.5 * w @ k.Jr @ w + w @ k.Jrq @ qd)


def gravity_potential(k: ReducedData3D, R, p, q, gravity):
    """−(m p + R c)·g [J], c = S̄ + S q."""
    return -(k.mass * p + R @ (k.H[:, 0] + k.H[:, 1:] @ q)) @ gravity


def invariants(N, X, W, phi_e, Th=None, JW=None) -> dict:
    """The invariants of `ReducedData3D` (NumPy): N (n_e, g, 3, k) the displacement rows and X
    (n_e, g, 3) the points at the Gauss points, W (n_e, g) their masses [kg], phi_e (n_e, k, m)
    the basis over each element's coordinates; of a beam Th (n_e, g, 3, k) its section
    rotation rows and JW (n_e, g, 3, 3) the rotary inertia there [kg m²]."""
    P = np.einsum("egak,ekm->egam", N, phi_e)
    Ph = np.concatenate([X[..., None], P], axis=-1)                   # (e, g, 3, 1 + m)
    G = np.einsum("eg,egai,egbj->abij", W, Ph, Ph)
    m = P.shape[-1]
    out = dict(mass=W.sum(), H=np.einsum("eg,egai->ai", W, Ph), G=G,
               Jr=np.zeros((3, 3)), Jrq=np.zeros((3, m)), Mr=np.zeros((m, m)))
    if Th is not None:
        T = np.einsum("egak,ekm->egam", Th, phi_e)
        out.update(Jr=JW.sum((0, 1)), Jrq=np.einsum("egab,egbm->am", JW, T),
                   Mr=np.einsum("egam,egab,egbn->mn", T, JW, T))
    out["Mff"] = np.einsum("aaij->ij", G)[1:, 1:] + out["Mr"]
    return out
