"""Prescribed motions of joints: differentiable functions of time.

A drive gives the joint coordinate θ(t) [rad or m]; its speed and acceleration come from
forward-mode autodiff, so any law written with `jax.numpy` works. Parameters are traced arrays:
a sweep over a drive speed does not recompile, and gradients with respect to them are exact.
"""
from __future__ import annotations

import abc

from typing import Callable

import equinox as eqx
import jax
import jax.numpy as jnp


class AbstractDrive(eqx.Module):
    """A prescribed joint motion θ(t). Subclasses implement `position(t)`."""

    @abc.abstractmethod
    def position(self, t):
        """θ(t) [rad or m] at time t [s]."""

    def __call__(self, t):
        """Return (θ, θ̇, θ̈) at time t [s], derivatives by forward-mode autodiff."""
        def vel(tt):
            return jax.jvp(self.position, (tt,), (jnp.ones_like(tt),))

        (th, thd), (_, thdd) = jax.jvp(vel, (t,), (jnp.ones_like(t),))
        return th, thd, thdd


class ConstantSpeed(AbstractDrive):
    """θ(t) = initial + speed · t.

    Args:
        speed: [rad/s] (revolute) or [m/s] (prismatic).
        initial: θ(0).
    """

    speed: jax.Array
    initial: jax.Array

    def __init__(self, speed: float, initial: float = 0.0):
        self.speed = jnp.asarray(speed, dtype=float)
        self.initial = jnp.asarray(initial, dtype=float)

    def position(self, t):
        return self.initial + self.speed * t


class SpinUp(AbstractDrive):
    """The spin-up law of Kane, Ryan & Banerjee (1987), smooth from rest to `final_speed`.

    θ(t) = (ω_s/T_s)(t²/2 + (T_s/2π)²(cos(2πt/T_s) − 1)) for t ≤ T_s, ω_s (t − T_s/2) after.

    Args:
        final_speed: ω_s [rad/s].
        spin_up_time: T_s [s].
        initial: θ(0) [rad].
    """

    final_speed: jax.Array
    spin_up_time: jax.Array
    initial: jax.Array

    def __init__(self, final_speed: float, spin_up_time: float, initial: float = 0.0):
        self.final_speed = jnp.asarray(final_speed, dtype=float)
        self.spin_up_time = jnp.asarray(spin_up_time, dtype=float)
        self.initial = jnp.asarray(initial, dtype=float)

    def position(self, t):
        ws, ts = self.final_speed, self.spin_up_time
        tc = jnp.minimum(t, ts)
        k = ts / (2 * jnp.pi)
        during = (ws / ts) * (tc**2 / 2 + k**2 * (jnp.cos(tc / k) - 1.0))
        after = ws * (t - ts / 2)
        return self.initial + jnp.where(t <= ts, during, after)


class SmoothStep(AbstractDrive):
    """A quintic smooth step from `start_value` at `start_time` to `end_value` at `end_time`
    (zero speed and acceleration at both ends).

    Args:
        start_value, end_value: θ before and after [rad or m].
        start_time, end_time: [s], end_time > start_time.
    """

    start_value: jax.Array
    end_value: jax.Array
    start_time: jax.Array
    end_time: jax.Array

    def __init__(self, start_value: float, end_value: float, start_time: float, end_time: float):
        self.start_value = jnp.asarray(start_value, dtype=float)
        self.end_value = jnp.asarray(end_value, dtype=float)
        self.start_time = jnp.asarray(start_time, dtype=float)
        self.end_time = jnp.asarray(end_time, dtype=float)

    def position(self, t):
        s = jnp.clip((t - self.start_time) / (self.end_time - self.start_time), 0.0, 1.0)
        h = s**3 * (10 - 15 * s + 6 * s**2)
        return self.start_value + (self.end_value - self.start_value) * h


class Harmonic(AbstractDrive):
    """θ(t) = mean + amplitude · sin(frequency · t + phase); frequency in [rad/s]."""

    mean: jax.Array
    amplitude: jax.Array
    frequency: jax.Array
    phase: jax.Array

    def __init__(self, amplitude: float, frequency: float, mean: float = 0.0, phase: float = 0.0):
        self.mean = jnp.asarray(mean, dtype=float)
        self.amplitude = jnp.asarray(amplitude, dtype=float)
        self.frequency = jnp.asarray(frequency, dtype=float)
        self.phase = jnp.asarray(phase, dtype=float)

    def position(self, t):
        return self.mean + self.amplitude * jnp.sin(self.frequency * t + self.phase)


class Prescribed(AbstractDrive):
    """Any differentiable function θ = fn(t) written with `jax.numpy` (Python API only: it is
    left out of a model file)."""

    fn: Callable = eqx.field(static=True)

    def __init__(self, fn: Callable):
        self.fn = fn

    def position(self, t):
        return self.fn(t)
