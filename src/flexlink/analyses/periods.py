"""Sweeps over a number of drive periods (`flexlink sweep --periods N`, `sweep(periods=N)`).

The period T of a variant is that of its periodic drives: 2π/|speed| of a constant-speed drive
on a revolute joint, 2π/frequency of a harmonic drive; with several, the longest (every drive
then runs at least N periods). Every variant runs N of its own periods.

How the batch does it: a vmapped batch steps its variants in lockstep with one step dt (the
file's), so the batch runs N·max T (the slowest variant's length) and each variant's states
are kept up to its own end N·T_i (the saved time nearest it), NaN after; its result code
stays 0. Its results say so: ``end_time`` and ``drive_period`` per variant, attribute
``periods``. Why not a dt per variant with equal steps per period: to keep every dt at or
below the file's, the steps per period would have to come from the slowest variant, N·max T /
dt steps for every variant, the same count as here (the batch's cost is its longest variant's
either way), and each variant would have its own time axis; here they share one in seconds.
"""
from __future__ import annotations

import math

from ..drives import ConstantSpeed, Harmonic
from ..errors import ModelError, Problem


def drive_period(model, item: str = "--periods") -> float:
    """The drive period T [s] of a compiled `Model` (module doc). Raises `ModelError` (naming
    `item`) when no drive is periodic."""
    periods, seen = [], []
    for c, d in zip(model.top.prescribed, model.p.drives):
        n = {k: float(v) for k, v in d.numbers.items()}
        joint = next((jt for jt in model.top.joints if c in jt.coords), None)
        revolute = joint is not None and joint.type == "revolute"
        seen.append(f"{getattr(joint, 'name', '?')} ({d.law.__name__})")
        if d.law is ConstantSpeed and revolute and n["speed"]:
            periods.append(2 * math.pi / abs(n["speed"]))
        elif d.law is Harmonic and n["frequency"] > 0:
            periods.append(2 * math.pi / n["frequency"])
    if not periods:
        raise ModelError([Problem(item, "needs a periodic drive (constant_speed on a revolute "
                                  "joint, or harmonic); drives of this model: "
                                  f"{', '.join(seen) or 'none'}", "give --t-end instead")])
    return max(periods)


def check_periods(periods) -> int:
    """`periods` as a whole number ≥ 1; raises `ModelError` naming --periods otherwise."""
    if isinstance(periods, bool) or not float(periods) == int(periods) or int(periods) < 1:
        raise ModelError([Problem("--periods", f"must be a whole number ≥ 1, got {periods!r}",
                                  "give the number of drive periods to run, e.g. --periods 3")])
    return int(periods)


def with_periods(plan, periods: int, t_end_given: bool = False):
    """The `flexlink.distributed.SweepPlan` `plan` set to run every variant `periods` drive
    periods (module doc): its settings' t_end becomes periods · the longest period of its
    variants, and ``periods`` is passed to every chunk. Raises `ModelError` (--periods with
    --t-end, a bad count, a variant without a periodic drive)."""
    if t_end_given:
        raise ModelError([Problem("--periods/--t-end", "give only one of them",
                                  "--periods N runs every variant N periods of its drives; "
                                  "--t-end one end time for all")])
    n = check_periods(periods)
    st = plan.settings
    longest = max(drive_period(m) for m in plan.models)
    plan.settings = dict(st, t_end=run_length(0.0, n * longest, st["dt"] * st["save_every"]),
                         periods=n)
    return plan


def run_length(t0: float, end: float, step: float) -> float:
    """The saved time t0 + k·step nearest `end` [s] (`step` = dt · save_every): the run's end,
    so that its longest variant keeps every saved state."""
    return t0 + max(1, round((end - t0) / step)) * step


def variant_ends(models, periods, t0: float, t_end: float | None, step: float):
    """((n_var,) periods T_i [s], (n_var,) end times t0 + N·T_i [s], the run's end time: t_end,
    default the saved time nearest the latest end, in saved steps of `step` = dt · save_every [s]) of
    the variants' compiled `models` for N = `periods`. Raises `ModelError` if t_end is before
    a variant's end."""
    import numpy as np

    n = check_periods(periods)
    period = np.asarray([drive_period(m) for m in models])
    ends = t0 + n * period
    if t_end is None:
        t_end = run_length(t0, float(np.max(ends)), step)
    elif t_end < np.max(ends) - 0.5 * step:
        raise ModelError([Problem("sweep", f"t_end = {t_end:g} s ends before the last "
                                  f"variant's {n} periods ({np.max(ends):g} s)",
                                  "leave t_end out with periods=")])
    return period, ends, t_end

