"""Names ↔ indices: what the user calls things and where they sit in the numerics."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class NameIndex:
    """Hashable lookup tables built at compile time.

    bodies: (name, pose index); links: (name, link index); rigid: (name, rigid index);
    joints: (name, joint index); points: ((body name, point name), (x, y)).
    """

    bodies: tuple[tuple[str, int], ...]
    links: tuple[tuple[str, int], ...]
    rigid: tuple[tuple[str, int], ...]
    joints: tuple[tuple[str, int], ...]
    points: tuple[tuple[tuple[str, str], tuple[float, float]], ...]

    def body(self, name: str) -> int:
        return _lookup(self.bodies, name, "body or link")

    def link(self, name: str) -> int:
        return _lookup(self.links, name, "elastic link")

    def joint(self, name: str) -> int:
        return _lookup(self.joints, name, "joint")

    def point(self, body: str, point: str) -> tuple[float, float]:
        for key, xy in self.points:
            if key == (body, point):
                return xy
        raise KeyError(f"body {body!r} has no point {point!r}")

    def is_link(self, name: str) -> bool:
        return any(n == name for n, _ in self.links)


def _lookup(table, name, what):
    for n, i in table:
        if n == name:
            return i
    known = ", ".join(n for n, _ in table) or "none"
    raise KeyError(f"no {what} named {name!r} (known: {known})")


def parse_node(at, n_elements: int) -> int | None:
    """Node index (from 0 at the root) for an `at` on an elastic link, or None if invalid."""
    if not isinstance(at, str):
        return None
    key = at.strip().lower()
    if key == "root":
        return 0
    if key == "tip":
        return n_elements
    if key == "mid":
        return n_elements // 2 if n_elements % 2 == 0 else None
    if key.startswith("node"):
        try:
            k = int(key[4:].strip())
        except ValueError:
            return None
        if k < 0:
            k += n_elements + 1
        return k if 0 <= k <= n_elements else None
    return None
