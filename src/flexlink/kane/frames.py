"""Planar frames as poses (x, y, α).

A pose P = (x, y, α) is the planar homogeneous transform T = [[1, 0, 0], [x, c, −s], [y, s, c]]
(homogeneous coordinate first, as the paper's R^e): composing poses is the product T_0i = T_0j T_ji
along the chain (the 4×4 matrix method of the paper's eqs 1–8, reduced to the plane).
"""
from __future__ import annotations

import jax.numpy as jnp


def rotation(alpha):
    """2×2 rotation matrix A(α)."""
    c, s = jnp.cos(alpha), jnp.sin(alpha)
    return jnp.array([[c, -s], [s, c]])


def compose(p1, p2):
    """Pose product p1 ∘ p2 (T1 T2). Both (3,) = (x, y, α)."""
    c, s = jnp.cos(p1[2]), jnp.sin(p1[2])
    return jnp.array([p1[0] + c * p2[0] - s * p2[1], p1[1] + s * p2[0] + c * p2[1], p1[2] + p2[2]])


def inverse(p):
    """Inverse pose T⁻¹."""
    c, s = jnp.cos(p[2]), jnp.sin(p[2])
    return jnp.array([-(c * p[0] + s * p[1]), -(-s * p[0] + c * p[1]), -p[2]])


def transform_point(p, r):
    """Ground position of a point with body-frame coordinates r (2,) in frame p (3,)."""
    return p[:2] + rotation(p[2]) @ r


def homogeneous(p):
    """The 3×3 homogeneous matrix of a pose (homogeneous coordinate first)."""
    c, s = jnp.cos(p[2]), jnp.sin(p[2])
    return jnp.array([[1.0, 0.0, 0.0], [p[0], c, -s], [p[1], s, c]])
