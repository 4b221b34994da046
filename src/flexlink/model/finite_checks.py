"""Every number of a model must be finite: one problem per item and field that holds NaN or
±inf (a joint's `child_at = [-inf, 0]` otherwise reached the loop assembly's least squares
as "SVD did not converge"). Values that other checks already name are not repeated."""
from __future__ import annotations

import math

from pydantic import BaseModel

from ..errors import Problem
from ..spec import Mechanism


_FINITE = " must be a finite number, got "


def _walk(prefix: str, obj, out: list):
    if isinstance(obj, bool):
        return
    if isinstance(obj, float):
        if not math.isfinite(obj):
            out.append((prefix, obj))
    elif isinstance(obj, (tuple, list)):
        for k, v in enumerate(obj):
            _walk(f"{prefix}[{k}]", v, out)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            _walk(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(obj, BaseModel):
        for k in type(obj).model_fields:
            if k != "name":
                _walk(f"{prefix}.{k}" if prefix else k, getattr(obj, k), out)


def finite_values(mech: Mechanism, problems: list[Problem]) -> None:
    """Append a problem for every non-finite number of the mechanism's items and gravity;
    one that `problems` names already (item and field: "mass must be ≥ 0, got inf") is
    replaced by it, so that the message says what is wrong with the value."""
    named = {(p.item, p.message.split(" ", 1)[0]) for p in problems}
    said = {(p.item, p.message.split(" ", 1)[0]) for p in problems if _FINITE in p.message}
    bad = set()
    found: list = []
    _walk("", tuple(mech.gravity), found)
    for path, v in found:
        problems.append(Problem("gravity", f"gravity{path} must be a finite number, got {v}",
                                "give gravity in m/s² as finite numbers"))
    for it in mech.items:
        found = []
        _walk("", it, found)
        for path, v in found:
            field = path.split("[", 1)[0].split(".", 1)[0]
            keys = {(it.name, field), (it.name, path)}
            if keys & said:
                continue
            bad |= keys & named
            problems.append(Problem(it.name, f"{path}{_FINITE}{v}",
                                    f"give {path} a finite value (SI units)"))
    problems[:] = [p for p in problems if (p.item, p.message.split(" ", 1)[0]) not in bad
                   or _FINITE in p.message]
