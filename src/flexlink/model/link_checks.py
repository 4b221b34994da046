"""Range and consistency checks of an elastic link's values (`link_values`, called by
`check_values` at compile time): positive lengths and section values, one way of giving each
section quantity, a known element family."""
from __future__ import annotations

import math

from ..elements.family import FAMILIES
from ..errors import Problem
from ..spec import ElasticLink

#: (quantity, the key that gives it directly, the keys that give it together) — a link may
#: give each quantity one way only
SECTION_WAYS = (("the axial stiffness EA", "EA", ("E", "A")),
                ("the bending stiffness EI", "EI", ("E", "I")),
                ("the mass per length ρA", "mass_per_length", ("density", "A")))
#: keys the diameter of a solid circular section replaces
DIAMETER_REPLACES = ("A", "I", "fibre_distance")


def positive(problems, item, field, value, unit):
    """Append a problem unless `value` is a finite number > 0 (a missing value is one too)."""
    if value is None:
        problems.append(Problem(item, f"{field} is missing", f"give {field} [{unit}] > 0"))
    elif not (isinstance(value, (int, float)) and math.isfinite(value)) or value <= 0:
        problems.append(Problem(item, f"{field} must be a finite number > 0, got {value!r}",
                                f"set {field} to a positive value in {unit}"))


def section_conflicts(link: ElasticLink) -> list[Problem]:
    """A problem for every section quantity the link gives two ways (e.g. EA and E with A),
    naming the link and the keys."""
    out = []
    given = {k for k in type(link).model_fields if getattr(link, k, None) is not None}
    for k in DIAMETER_REPLACES:
        if "diameter" in given and k in given:
            out.append(Problem(link.name, f"both diameter and {k} are given (the diameter of "
                               f"a solid circular section sets {k})",
                               f"give either diameter or {k}"))
    for quantity, direct, (factor, size) in SECTION_WAYS:
        if direct not in given or factor not in given:
            continue
        by = size if size in given else "diameter" if "diameter" in given else None
        if by is None:
            continue
        out.append(Problem(link.name, f"{quantity} is given twice: as {direct} = "
                           f"{getattr(link, direct)!r} and by {factor} with {by} (the two "
                           "could disagree)",
                           f"give either {direct}, or {factor} and {by}; remove the other"))
    return out


def link_values(link: ElasticLink, problems: list[Problem]) -> None:
    """Range and consistency problems of one elastic link (appended to `problems`)."""
    positive(problems, link.name, "length", link.length, "m")
    if not isinstance(link.elements, int) or link.elements < 1:
        problems.append(Problem(link.name, f"elements must be an integer ≥ 1, got "
                                f"{link.elements!r}", "mesh the link with 1 or more elements"))
    if link.beam not in FAMILIES:
        problems.append(Problem(link.name, f"beam {link.beam!r} is not an element family",
                                f"choose one of: {', '.join(FAMILIES)}"))
    problems.extend(section_conflicts(link))
    for field, unit in (("E", "Pa"), ("density", "kg/m³"), ("A", "m²"), ("I", "m⁴"),
                        ("diameter", "m"), ("fibre_distance", "m")):
        if getattr(link, field) is not None:
            positive(problems, link.name, field, getattr(link, field), unit)
    sec = link.section()
    for key, unit, how in (("EA", "N", "EA, or E and A"), ("EI", "N m²", "EI, or E and I"),
                           ("rhoA", "kg/m", "mass_per_length, or density and A")):
        if sec[key] is None:
            problems.append(Problem(link.name, f"{key} cannot be determined", f"give {how}"))
        else:
            positive(problems, link.name, key, sec[key], unit)
    for field in ("rayleigh_alpha", "rayleigh_beta"):
        v = getattr(link, field)
        if not math.isfinite(v) or v < 0:
            problems.append(Problem(link.name, f"{field} must be ≥ 0, got {v}",
                                    "use a non-negative damping coefficient"))
    if link.GA is not None:
        positive(problems, link.name, "GA", link.GA, "N")
    if link.yield_strength is not None:
        positive(problems, link.name, "yield_strength", link.yield_strength, "Pa")
