"""What a sweep over drive periods keeps of each variant, and how its results file says so
(`flexlink.analyses.periods` runs it): each variant's states up to the saved time nearest its
own end, and the variables ``drive_period`` and ``end_time`` (variant) [s] with the
attributes ``periods`` and ``periods_method``."""
from __future__ import annotations

import numpy as np


def kept(t, end_time: float):
    """(n_s,) True at the saved times `t` a variant ending at `end_time` keeps: up to the saved
    time nearest its end (all where end_time is NaN)."""
    t = np.asarray(t, dtype=float)
    if not np.isfinite(end_time):
        return np.ones(t.size, bool)
    half = 0.5 * (t[1] - t[0]) if t.size > 1 else 0.0
    return t <= end_time + half


def period_variables(res) -> tuple[dict, dict]:
    """(variables {name: (dims, values, attrs)}, attributes) that say how a sweep ran its
    variants over drive periods (module doc); ({}, {}) for a sweep over one end time."""
    per, end = getattr(res, "period", None), getattr(res, "end_time", None)
    if per is None or not np.any(np.isfinite(per)):
        return {}, {}
    n = int(round(float(np.nanmax((end - res.t[0]) / per))))
    data = {"drive_period": ("variant", np.asarray(per, dtype=float),
                             {"units": "s", "long_name": "period of the variant's drives"}),
            "end_time": ("variant", np.asarray(end, dtype=float),
                         {"units": "s", "long_name": f"end of the variant's {n} drive periods "
                          "(its states are NaN after the saved time nearest it)"})}
    attrs = {"periods": n, "periods_method": "one dt and step count for the batch (the "
             "longest variant's), each variant kept to its own periods (flexlink.analyses."
             "periods)"}
    return data, attrs
