"""NumPy or jax.numpy for building model data: eager jax operations cost a compilation each.

Outside a trace, every eager `jax.numpy` operation compiles (or reads from the compilation
cache) a small program of its own, 10–30 ms each: building a model's arrays with them cost
start-up about half a second. Model data are therefore built with NumPy when none of their
inputs is a jax value, and with jax.numpy when one is (a sweep vmaps, a sensitivity
differentiates the packing of a model), and moved to the device in one `jax.device_put`.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np


def is_jax(x) -> bool:
    """True when x, or any entry of a (nested) list, tuple or dict x, is a jax array or tracer."""
    if isinstance(x, (jax.Array, jax.core.Tracer)):
        return True
    if isinstance(x, (list, tuple)):
        return any(is_jax(v) for v in x)
    if isinstance(x, dict):
        return any(is_jax(v) for v in x.values())
    return False


def namespace(*values):
    """`jax.numpy` when any of values is a jax value (`is_jax`), else `numpy`."""
    return jnp if any(is_jax(v) for v in values) else np


def to_device(tree):
    """tree with every NumPy array leaf replaced by a jax array (`jax.device_put`: no
    compilation); other leaves unchanged."""
    return jax.tree_util.tree_map(
        lambda x: jax.device_put(x) if isinstance(x, np.ndarray) else x, tree)


def asarray(x, dtype=None):
    """`jnp.asarray(x, dtype)`, without a compilation when x is a plain value (`device_array`)."""
    return jnp.asarray(x, dtype=dtype) if is_jax(x) else device_array(x, dtype)


def device_array(x, dtype=None):
    """`jnp.asarray(x, dtype)` for a plain (non-jax) value x without a compilation: NumPy, then
    `jax.device_put` (a strongly typed array: x64 dtypes as NumPy gives them)."""
    return jax.device_put(np.asarray(x, dtype=dtype))
