"""Block-tridiagonal LU (block Thomas algorithm) in JAX: one `lax.scan` over the node blocks.

T has diagonal blocks D_k, sub-diagonal blocks L_k (row k, column k−1; L_0 = 0) and
super-diagonal blocks U_k (row k, column k+1; U_{N−1} = 0), all b × b. The factorization

    D'_0 = D_0,   D'_k = D_k − L_k D'_{k−1}⁻¹ U_{k−1},   G_k = D'_k⁻¹ U_k

pivots only inside the blocks (each D'_k is inverted by LU with partial pivoting). This is
stable when the leading block minors stay well conditioned, as for the matrices it is used on:
M + γ'h C + β'h² K restricted to the elastic coordinates of the links. M is positive definite,
the elastic stiffness is positive semi-definite and the gyroscopic part of C is skew, so the
symmetric part stays positive definite unless β'h² times a softening (compressive geometric or
centrifugal) stiffness outweighs the mass — far beyond the step sizes the integrator converges
with; the initial-state matrix is M itself. Then no D'_k is singular and the growth factor is
bounded. (Static analyses, with K alone, use the dense solver.) Cost O(N b³) to factor, O(N b² r) to
solve for r right-hand sides.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp


class BlockTriFactor(NamedTuple):
    """Factors of a block-tridiagonal matrix: Dinv (N, b, b) = D'_k⁻¹, G (N, b, b) = D'_k⁻¹ U_k,
    L (N, b, b) the sub-diagonal blocks."""

    Dinv: jax.Array
    G: jax.Array
    L: jax.Array


def factor(D, L, U) -> BlockTriFactor:
    """Factor the block-tridiagonal matrix with blocks D, L, U (each (N, b, b); L[0] and U[N−1]
    are ignored). Returns a `BlockTriFactor`."""
    L = L.at[0].set(0.0)
    U = U.at[-1].set(0.0)

    def body(g_prev, blk):
        d, lo, up = blk
        dinv = jnp.linalg.inv(d - lo @ g_prev)
        g = dinv @ up
        return g, (dinv, g)

    _, (dinv, g) = jax.lax.scan(body, jnp.zeros_like(D[0]), (D, L, U))
    return BlockTriFactor(dinv, g, L)


def solve(f: BlockTriFactor, b):
    """Solve T x = b for b (N, b) or (N, b, r); returns x of the same shape."""
    vec = b.ndim == 2
    rhs = b[..., None] if vec else b

    def fwd(y_prev, blk):
        dinv, lo, bk = blk
        y = dinv @ (bk - lo @ y_prev)
        return y, y

    _, y = jax.lax.scan(fwd, jnp.zeros_like(rhs[0]), (f.Dinv, f.L, rhs))

    def back(x_next, blk):
        g, yk = blk
        x = yk - g @ x_next
        return x, x

    _, x = jax.lax.scan(back, jnp.zeros_like(rhs[0]), (f.G, y), reverse=True)
    return x[..., 0] if vec else x


def to_dense(D, L, U):
    """The dense (N b, N b) matrix of the blocks (for tests and small checks)."""
    n, b, _ = D.shape
    k = jnp.arange(n)[:, None, None]
    i = jnp.arange(b)[None, :, None]
    j = jnp.arange(b)[None, None, :]
    out = jnp.zeros((n * b, n * b))
    out = out.at[k * b + i, k * b + j].set(D)
    out = out.at[k[1:] * b + i, (k[1:] - 1) * b + j].set(L[1:])
    return out.at[k[:-1] * b + i, (k[:-1] + 1) * b + j].set(U[:-1])
