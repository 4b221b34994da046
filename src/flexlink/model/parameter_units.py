"""The SI unit of a parameter path (`flexlink.parameters`), from the model-file keys' metadata.

    parameter_unit(mech, "crank_joint.drive.speed")   # 'rad/s' (a revolute joint's drive)
    parameter_unit(mech, "rod.diameter")              # 'm'

Every spec field is declared with `flexlink.keys.key(unit=...)`; a path's unit is that of the
last field it names (an index into a vector field keeps the vector's unit). A unit that
depends on the joint type ("rad/s or m/s") is resolved by the joint the path belongs to (its
own item, or the joint a `JointDrive` names): rad on a revolute joint, m on a prismatic one.
"""
from __future__ import annotations

from pydantic import BaseModel

from ..parameters import _child, _tokens


def _field_unit(obj, name: str) -> str | None:
    f = type(obj).model_fields.get(name) if isinstance(obj, BaseModel) else None
    extra = getattr(f, "json_schema_extra", None) if f is not None else None
    return extra.get("unit") if isinstance(extra, dict) else None


def _joint_type(mech, item) -> str | None:
    name = getattr(item, "joint", None)
    if isinstance(name, str):
        try:
            item = mech.item(name)
        except KeyError:
            return None
    t = getattr(item, "type", None)
    return t if isinstance(t, str) else None


def parameter_unit(mech, path: str) -> str:
    """The unit text of parameter `path` of Mechanism `mech` (module doc); '' when unknown
    (a bad path, or a field without unit metadata)."""
    try:
        toks = _tokens(path)
        if toks[0] == "gravity":
            return "m/s²"
        obj = item = mech.item(toks[0])
        unit = None
        for tok in toks[1:]:
            if isinstance(tok, str):
                unit = _field_unit(obj, tok) or unit
            obj = _child(obj, tok)
    except (KeyError, ValueError, TypeError, IndexError):
        return ""
    unit = unit or ""
    if " or " in unit:
        parts = [u.strip() for u in unit.split(" or ")]
        kind = _joint_type(mech, item)
        pick = ([u for u in parts if "rad" in u] if kind == "revolute" else
                [u for u in parts if "rad" not in u] if kind == "prismatic" else [])
        unit = pick[0] if pick else unit
    return unit
