"""Prescribed motions of joints: drive laws θ(t), differentiable functions of time.

A drive law is a spec item (a frozen pydantic model whose `law` tag names it in model files,
``drive = {law = "spin_up", final_speed = 6.0, spin_up_time = 15.0}``). It gives the joint
coordinate θ(t) [rad or m] by `position(t)`; speed and acceleration come from forward-mode
autodiff, so any law written with `jax.numpy` works (`Prescribed(fn)` in Python). Compiling a
model turns each law into a `DriveFunction`, an equinox module whose numbers are traced arrays:
a sweep over a drive speed does not recompile, and gradients with respect to it are exact.
"""
from __future__ import annotations

from typing import Any, Callable, ClassVar, Literal

import equinox as eqx
import jax
import jax.numpy as jnp
from pydantic import BaseModel, ConfigDict

from .arrays import namespace
from .errors import Problem
from .keys import key


def _rates(position, t):
    """(θ, θ̇, θ̈) of θ = position(t) by nested forward-mode autodiff."""
    def vel(tt):
        return jax.jvp(position, (tt,), (jnp.ones_like(tt),))

    (th, thd), (_, thdd) = jax.jvp(vel, (t,), (jnp.ones_like(t),))
    return th, thd, thdd


class DriveLaw(BaseModel):
    """A prescribed joint motion θ(t). Subclasses give `law` (the model-file tag), their
    parameters as fields, `position(t)` and the range checks `problems(item)`."""

    model_config = ConfigDict(frozen=True, extra="forbid", arbitrary_types_allowed=True,
                              defer_build=True)
    writable: ClassVar[bool] = True

    def position(self, t):
        """θ(t) [rad or m] at time t [s]. Every drive law defines it (this base class is the
        interface only)."""
        raise NotImplementedError(f"drive law {type(self).__name__} must define position(t)")

    def __call__(self, t):
        """(θ, θ̇, θ̈) at time t [s], derivatives by forward-mode autodiff."""
        return _rates(self.position, t)

    def problems(self, item: str) -> list[Problem]:
        """Range problems of the law's values (empty: fine); `item` names its owner."""
        return []

    def function(self) -> "DriveFunction":
        """The law as a `DriveFunction` (traced numbers, for compiled models)."""
        numbers, static = {}, {}
        for k in type(self).model_fields:
            v = getattr(self, k)
            if k == "law":
                continue
            if callable(v) or isinstance(v, str):
                static[k] = v
            else:
                numbers[k] = namespace(v).asarray(v, dtype=float)   # NumPy unless traced
        return DriveFunction(type(self), tuple(sorted(static.items())), numbers)


class DriveFunction(eqx.Module):
    """A drive law with its numbers as jax arrays (a pytree leaf set: vmap, jvp and jit trace
    through them); `__call__(t)` → (θ, θ̇, θ̈)."""

    law: Any = eqx.field(static=True)
    static: tuple = eqx.field(static=True)
    numbers: dict

    def position(self, t):
        return self.law.model_construct(**self.numbers, **dict(self.static)).position(t)

    def __call__(self, t):
        return _rates(self.position, t)


def _positive(item, law, field, v, unit):
    if not isinstance(v, (int, float)) or not v > 0:
        return [Problem(item, f"drive {law}: {field} must be > 0, got {v!r}",
                        f"give {field} in {unit}")]
    return []


class ConstantSpeed(DriveLaw):
    """θ(t) = initial + speed · t.

    Args:
        speed: [rad/s] (revolute) or [m/s] (prismatic).
        initial: θ(0).
    """

    law: Literal["constant_speed"] = key("constant_speed", unit="", default_text="required", doc="the drive law")
    speed: float = key(unit="rad/s or m/s", doc="the constant speed (rad/s on a revolute "
                       "joint, m/s on a prismatic one)")
    initial: float = key(0.0, unit="rad or m", doc="the value θ(0) at t = 0")

    def __init__(self, speed: float | None = None, initial: float = 0.0, **kw):
        super().__init__(**({"speed": speed} if speed is not None else {}), initial=initial,
                         **kw)

    def position(self, t):
        return self.initial + self.speed * t


class SpinUp(DriveLaw):
    """The spin-up law of Kane, Ryan & Banerjee (1987), smooth from rest to `final_speed`.

    θ(t) = (ω_s/T_s)(t²/2 + (T_s/2π)²(cos(2πt/T_s) − 1)) for t ≤ T_s, ω_s (t − T_s/2) after.

    Args:
        final_speed: ω_s [rad/s].
        spin_up_time: T_s [s].
        initial: θ(0) [rad].
    """

    law: Literal["spin_up"] = key("spin_up", unit="", default_text="required", doc="the drive law")
    final_speed: float = key(unit="rad/s or m/s", doc="the speed ω_s reached at "
                             "spin_up_time and kept after it")
    spin_up_time: float = key(unit="s", allowed="> 0", doc="the time T_s of the smooth "
                              "spin-up from rest")
    initial: float = key(0.0, unit="rad or m", doc="the value θ(0) at t = 0")

    def __init__(self, final_speed: float | None = None, spin_up_time: float | None = None,
                 initial: float = 0.0, **kw):
        args = {k: v for k, v in (("final_speed", final_speed),
                                  ("spin_up_time", spin_up_time)) if v is not None}
        super().__init__(**args, initial=initial, **kw)

    def position(self, t):
        ws, ts = self.final_speed, self.spin_up_time
        tc = jnp.where(t <= ts, t, ts)   # not minimum: its derivative at t = T_s is ½
        k = ts / (2 * jnp.pi)
        during = (ws / ts) * (tc**2 / 2 + k**2 * (jnp.cos(tc / k) - 1.0))
        after = ws * (t - ts / 2)
        return self.initial + jnp.where(t <= ts, during, after)

    def problems(self, item):
        return _positive(item, self.law, "spin_up_time", self.spin_up_time, "s")


class SmoothStep(DriveLaw):
    """A quintic smooth step from `start_value` at `start_time` to `end_value` at `end_time`
    (zero speed and acceleration at both ends).

    Args:
        start_value, end_value: θ before and after [rad or m].
        start_time, end_time: [s], end_time > start_time.
    """

    law: Literal["smooth_step"] = key("smooth_step", unit="", default_text="required", doc="the drive law")
    start_value: float = key(0.0, unit="rad or m", doc="θ until start_time")
    end_value: float = key(unit="rad or m", doc="θ from end_time on")
    start_time: float = key(0.0, unit="s", allowed="≥ 0", doc="when the step starts")
    end_time: float = key(unit="s", allowed="> start_time", doc="when the step ends (zero "
                          "speed and acceleration at both ends)")

    def __init__(self, start_value: float = 0.0, end_value: float | None = None,
                 start_time: float = 0.0, end_time: float | None = None, **kw):
        args = {k: v for k, v in (("end_value", end_value), ("end_time", end_time))
                if v is not None}
        super().__init__(start_value=start_value, start_time=start_time, **args, **kw)

    def position(self, t):
        s = jnp.clip((t - self.start_time) / (self.end_time - self.start_time), 0.0, 1.0)
        h = s**3 * (10 - 15 * s + 6 * s**2)
        return self.start_value + (self.end_value - self.start_value) * h

    def problems(self, item):
        if not (isinstance(self.end_time, (int, float)) and isinstance(self.start_time,
                                                                       (int, float))):
            return []
        out = []
        if self.start_time < 0:
            out.append(Problem(item, f"drive smooth_step: start_time must be ≥ 0, got "
                               f"{self.start_time}", "give start_time in s"))
        if self.end_time <= self.start_time:
            out.append(Problem(item, f"drive smooth_step: end_time ({self.end_time}) must be "
                               f"greater than start_time ({self.start_time})",
                               "give end_time > start_time in s"))
        return out


class Harmonic(DriveLaw):
    """θ(t) = mean + amplitude · sin(frequency · t + phase); frequency in [rad/s]."""

    law: Literal["harmonic"] = key("harmonic", unit="", default_text="required", doc="the drive law")
    amplitude: float = key(unit="rad or m", doc="the amplitude of θ about mean")
    frequency: float = key(unit="rad/s", allowed="> 0", doc="the angular frequency (2π "
                           "times the frequency in Hz)")
    mean: float = key(0.0, unit="rad or m", doc="the mean value of θ")
    phase: float = key(0.0, unit="rad", doc="the phase at t = 0")

    def __init__(self, amplitude: float | None = None, frequency: float | None = None,
                 mean: float = 0.0, phase: float = 0.0, **kw):
        args = {k: v for k, v in (("amplitude", amplitude), ("frequency", frequency))
                if v is not None}
        super().__init__(**args, mean=mean, phase=phase, **kw)

    def position(self, t):
        return self.mean + self.amplitude * jnp.sin(self.frequency * t + self.phase)

    def problems(self, item):
        return _positive(item, self.law, "frequency", self.frequency, "rad/s")


class Prescribed(DriveLaw):
    """Any differentiable function θ = fn(t) written with `jax.numpy` (Python API only: it is
    left out of a model file)."""

    law: Literal["prescribed"] = "prescribed"
    writable: ClassVar[bool] = False
    fn: Callable

    def __init__(self, fn: Callable | None = None, **kw):
        super().__init__(**({"fn": fn} if fn is not None else {}), **kw)

    def position(self, t):
        return self.fn(t)


DRIVE_LAWS: dict[str, type] = {c.model_fields["law"].default: c
                               for c in (ConstantSpeed, SpinUp, SmoothStep, Harmonic)}
AbstractDrive = DriveLaw          # the name of earlier versions
