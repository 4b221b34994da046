"""Compile, force elements: range checks of their values and the static `ForceTop` / plan of
their places (`flexlink.forces`, evaluated by `flexlink.kane.force_elements`)."""
from __future__ import annotations

import math

from ..errors import Problem
from ..forces import ForceElement
from .model import ForceTop


def force_element_values(fe: ForceElement, problems: list[Problem]):
    """Range checks of a force element (appended to `problems`): non-negative stiffness,
    damping and rest length, two distinct places."""
    def values(v):
        return v if isinstance(v, tuple) else (v,)

    for field in ("stiffness", "damping", "rest_length"):
        if not hasattr(fe, field):
            continue
        v = values(getattr(fe, field))
        if not all(isinstance(x, (int, float)) and math.isfinite(x) and x >= 0 for x in v):
            problems.append(Problem(fe.name, f"{field} must be ≥ 0, got {getattr(fe, field)!r}",
                                    f"give {field} as non-negative number(s) in SI units"))
    if fe.body_a == fe.body_b and fe.at_a == fe.at_b:
        problems.append(Problem(fe.name, "both ends are the same place",
                                "attach at_b to another place or another body"))


def plan_force_elements(mech, body_index: dict, node_ref, problems: list[Problem]):
    """(ForceTop, plan rows (name, place A, place B)) of the mechanism's force elements, in the
    order they were added; places that do not exist are appended to `problems`.

    body_index: body name → index in tree order; node_ref(body, place) → `NodeRef` or None."""
    from .topology import resolve_place

    items = mech.of_type(ForceElement)
    plan, top = [], {k: [] for k in ("body_a", "node_a", "body_b", "node_b")}
    for fe in items:
        places = []
        for body, at, side in fe.places():
            place = resolve_place(mech, body, at, problems, fe.name, f"body_{side}")
            if place is None:
                continue
            top[f"body_{side}"].append(-1 if body == "ground" else body_index[body])
            top[f"node_{side}"].append(node_ref(body, place))
            places.append(place)
        if len(places) == 2:
            plan.append((fe.name, places[0], places[1]))
    forces = ForceTop(tuple(fe.kind for fe in items), tuple(top["body_a"]),
                      tuple(top["node_a"]), tuple(top["body_b"]), tuple(top["node_b"]),
                      tuple(getattr(fe, "fn", None) for fe in items),
                      tuple(getattr(fe, "curve", None) is not None for fe in items),
                      tuple(getattr(fe, "law", None) is not None for fe in items),
                      tuple(fe.name for fe in items))
    return forces, tuple(plan)
