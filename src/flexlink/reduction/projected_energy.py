"""The Green–Lagrange strain energy of a meshed link projected on a reduced basis, u = Φ q, as
the exact tensors of U(q) = ½ qᵀK q + ⅙ T₃:qqq + (1/24) T₄:qqqq (Muravyov & Rizzi, Comput.
Struct. 81, 2003), summed directly over the Gauss points.

At a Gauss point of an isoparametric element (plane stress or solid) the displacement gradient
is H = G u_e (the family's constants), and the Green–Lagrange strain (eq 22, Voigt form) is
quadratic in it, e = e₁ H + ½ e₂:HH. With A = G Φ_e (h, m) the strain in q is

    e(q) = L q + ½ N:qq,    L = e₁ A (s, m),    N = e₂:AA (s, m, m),

and the energy ½ Σ V eᵀD e gives K = Σ V LᵀDL, T₃ = sym₃ Σ V 3 LᵀD N and
T₄ = sym Σ V 3 NᵀD N (the three pairings of ij|kl). Cost: one (m² × s·g) by (s·g × m²)
product over the mesh's g Gauss points (in blocks), instead of 1 + 2m + m(m−1)/2 Hessians of
the full mesh's energy (`flexlink.model.reduced_plan.energy_tensors`, the fallback for the
families without this form: beams).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

#: Gauss points per block of the contraction (bounds the memory at g·s·m² floats)
BLOCK = 512


def strain_coefficients(strain, h: int):
    """(e₁ (s, h), e₂ (s, h, h)): the Green–Lagrange strain e(H) = e₁ H + ½ e₂:HH of a
    family's `strain(H)` → (e, ∂e/∂H) (exact: e is quadratic in H)."""
    f = lambda H: strain(H)[0]                                        # noqa: E731
    zero = jnp.zeros(h)
    return np.asarray(jax.jacfwd(f)(zero)), np.asarray(jax.hessian(f)(zero))


def projected_tensors(const, strain, phi_e):
    """(K (m, m), T₃ (m, m, m), T₄ (m, m, m, m)) of the elements whose constants `const` have
    G (n_e, g, h, k·d), V (n_e, g), Dm (n_e, s, s), with the family's strain measure `strain`
    and the basis at their DOFs phi_e (n_e, k·d, m) (module doc)."""
    G, V, D = (np.asarray(getattr(const, f), dtype=float) for f in ("G", "V", "Dm"))
    phi_e = np.asarray(phi_e, dtype=float)
    n_e, g, h, _ = G.shape
    m = phi_e.shape[-1]
    e1, e2 = strain_coefficients(strain, h)
    s = e1.shape[0]
    A = np.einsum("eghk,ekm->eghm", G, phi_e).reshape(n_e * g, h, m)
    w = V.reshape(-1)
    Dg = np.repeat(D, g, axis=0)                                      # (n_e·g, s, s)
    K, B, P = np.zeros((m, m)), np.zeros((m, m * m)), np.zeros((m * m, m * m))
    for i in range(0, len(w), BLOCK):
        a, wb, db = A[i:i + BLOCK], w[i:i + BLOCK], Dg[i:i + BLOCK]
        L = np.einsum("sh,ghm->gsm", e1, a, optimize=True)
        N = np.einsum("sbc,gbi,gcj->gsij", e2, a, a, optimize=True).reshape(len(a), s, m * m)
        DL = np.einsum("g,gst,gtm->gsm", wb, db, L)
        K += np.einsum("gsi,gsj->ij", L, DL)
        B += np.einsum("gsi,gsj->ij", DL, N, optimize=True)          # Σ V LᵀD N
        DN = np.einsum("g,gst,gtj->gsj", wb, db, N, optimize=True)
        P += N.transpose(2, 0, 1).reshape(m * m, -1) @ DN.reshape(-1, m * m)
    B = B.reshape(m, m, m)
    T3 = B + B.transpose(1, 0, 2) + B.transpose(1, 2, 0)              # B_i,jk + B_j,ik + B_k,ij
    P = P.reshape(m, m, m, m)                                         # Σ V N_ij D N_kl
    T4 = P + P.transpose(0, 2, 1, 3) + P.transpose(0, 3, 2, 1)        # ij|kl + ik|jl + il|jk
    return 0.5 * (K + K.T), T3, T4
