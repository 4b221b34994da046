"""Can the elastic links of a loop carry the strain that closing it needs?

A loop that the joint angles cannot close is closed by deforming its elastic links
(`loop_gap.close_elastically`). `flexlink.analyses.closure` estimates the strain that needs as
the closure gap over the elastic length of the loop (ε = gap / Σ L of its links: the mean
axial strain of links stretched or compressed in line to take up the gap). This module says
whether the links can carry it:

* a link with a `yield_strength` Y and a Young's modulus E (given, or EA / A) carries at most
  the strain ε_y = Y / E: the stress E·ε of the closing strain must stay below Y;
* any other link carries at most the strain range of its element family
  (`LinkFamily.max_axial_strain`: 1 % for 'moderate_rotation', the small-strain range of its
  Euler–Bernoulli strain measure; 20 % for 'large_rotation' and 'reissner', whose Green–Lagrange
  strain with a linear law is meant for moderate strains); a family that declares no range
  sets no limit.

The loop's limit is the smallest of its links' (the same strain in every link of the loop).
"""
from __future__ import annotations

from dataclasses import dataclass

from ..elements.family import family_for
from ..spec import ElasticLink

__all__ = ["StrainLimit", "loop_strain_limit", "strain_limit"]


@dataclass(frozen=True)
class StrainLimit:
    """The largest strain one elastic link carries (module doc).

    Attributes:
        link: the link's name; strain: the limit [-]; E: Young's modulus [Pa] (None where the
        link gives no E, nor EA and A); yield_strength: [Pa] where the limit is the yield
        strain Y / E (else None); family: the link's element family (`beam`).
    """

    link: str
    strain: float
    E: float | None = None
    yield_strength: float | None = None
    family: str = ""

    def exceeded(self, strain: float) -> str:
        """Why `strain` [-] is beyond this limit, as a clause: the stress E·ε against the
        yield strength, or the strain against the family's range."""
        if self.yield_strength is not None:
            return (f"a stress E·ε of about {_pa(self.E * strain)} in link {self.link!r} "
                    f"(E = {self.E:.4g} Pa), above its yield_strength "
                    f"{_pa(self.yield_strength)} (a strain of {self.strain:.3g})")
        return (f"above the strain range of the element family of link {self.link!r}, beam "
                f"= {self.family!r} (|ε| ≤ {self.strain:.3g}, {100 * self.strain:.3g} %)")


def _pa(x: float) -> str:
    """A stress [Pa] in MPa, or GPa from 1 GPa on."""
    return f"{x / 1e9:.3g} GPa" if abs(x) >= 1e9 else f"{x / 1e6:.4g} MPa"


def _modulus(link: ElasticLink) -> float | None:
    if link.E is not None:
        return float(link.E)
    if link.EA is not None and link.A is not None:
        return float(link.EA) / float(link.A)
    return None


def strain_limit(link: ElasticLink, dim: int) -> StrainLimit | None:
    """The `StrainLimit` of `link` (an `ElasticLink`) in a mechanism of dimension `dim`
    (module doc), or None where it has none (no yield strength and E, and a family without a
    declared strain range)."""
    fam = family_for(link.beam, dim)
    name = fam.name if fam is not None else link.beam
    e = _modulus(link)
    if link.yield_strength is not None and e:
        return StrainLimit(link.name, float(link.yield_strength) / e, e,
                           float(link.yield_strength), name)
    lim = None if fam is None else fam.max_axial_strain
    return None if lim is None else StrainLimit(link.name, float(lim), e, None, name)


def loop_strain_limit(mech, links, dim: int) -> StrainLimit | None:
    """The smallest `StrainLimit` of the elastic links named `links` of `mech` (a
    `Mechanism`), None where none of them has one."""
    items = {it.name: it for it in mech.items if isinstance(it, ElasticLink)}
    lims = [strain_limit(items[n], dim) for n in links if n in items]
    lims = [x for x in lims if x is not None]
    return min(lims, key=lambda x: x.strain) if lims else None
