"""The spin-up beam benchmark (Kane, Ryan & Banerjee 1987): a beam clamped to a hub whose
rotation is prescribed by the spin-up law."""
from __future__ import annotations

from ..drives import SpinUp
from ..spec import ElasticLink, Mechanism, RevoluteJoint


def spin_up_beam(*, length: float = 10.0, axial_stiffness_EA: float = 2.8e7,
                 bending_stiffness_EI: float = 1.4e4, mass_per_length: float = 1.2,
                 spin_up_time_Ts: float = 15.0, final_speed_ws: float = 6.0,
                 elements: int = 8, gravity: float = 0.0) -> Mechanism:
    """Mechanism of `spin_up_beam.toml` (keyword names as in the file; SI units).

    The hub is a revolute joint at the origin, driven by `SpinUp`; the beam ("beam") is clamped
    to it (tangent reference frame = the hub frame), so its link-frame tip displacement is the
    benchmark's rotating-frame (u, v).
    """
    m = Mechanism("spin_up_beam", gravity=(0.0, -gravity))
    m.add(ElasticLink(name="beam", length=length, elements=elements, EA=axial_stiffness_EA,
                      EI=bending_stiffness_EI, mass_per_length=mass_per_length,
                      reference="tangent"))
    m.add(RevoluteJoint(name="hub", parent="ground", child="beam",
                        drive=SpinUp(final_speed_ws, spin_up_time_Ts)))
    return m
