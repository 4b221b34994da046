"""The model-file switch of a reduced link: `reduction = {method, modes, ...}` on an elastic or
meshed link (`flexlink.elements.reduced`, docs/reduction.md)."""
from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class Reduction(BaseModel):
    """How a link is reduced to a few shapes.

    method: 'craig_bampton' (the link's interface nodes, where its other joints, loads and
        force elements attach, keep their displacements as coordinates; plus `modes`
        fixed-interface normal modes) or 'free_interface' (`modes` normal modes of the link
        held by its reference condition only; a link with other interface nodes needs
        craig_bampton).
    modes: normal modes kept (≥ 0).
    derivatives: the static modal derivatives of the lowest this-many normal modes are added
        (Idelsohn & Cardona 1985; k (k + 1)/2 shapes), so the projected Green–Lagrange energy
        represents the foreshortening of bending; 0: none.
    static_loads: the static responses of the link-frame inertia loads added to the basis:
        'spin' (the centrifugal load of a rotation about the link frame's origin; in space
        the six linear fields that span it for any axis), 'acceleration' (uniform
        accelerations along x and y, in space also z).
    damping: modal damping ratio ζ of every normal mode, or one per mode [-] (added to the
        link's Rayleigh damping).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")
    method: Literal["craig_bampton", "free_interface"] = "craig_bampton"
    modes: int = Field(6, ge=0)
    derivatives: int = Field(3, ge=0)
    static_loads: tuple[Literal["spin", "acceleration"], ...] = ("spin", "acceleration")
    damping: float | tuple[float, ...] = 0.0
