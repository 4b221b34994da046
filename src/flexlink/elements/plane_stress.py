"""Isoparametric plane-stress elements of a meshed link in a floating link frame (the paper's
∫ dx₁ dx₂ over N^e, eqs 9–17 and 22–24 with a two-dimensional ξ). Families
``plane_stress_<kind>`` for kind tri3, tri6, quad4 (incompatible modes), quad8, quad9, and
``plane_stress_quad4_full`` (quad4 without a locking remedy, for comparison).

Nodal elastic coordinates (per node, in the link frame): u_x, u_y [m]. A material point of an
element sits at s(ξ) = Σ N_i(ξ) (X_i + u_i) in the link frame and at r₀ + A s in the ground
frame (T_0i applied).

Inertia (eqs 13–17): F* = −∫ρ t (∂Ṙ/∂ż)ᵀ R̈ dA by the element's Gauss rule (consistent mass,
exact for straight-sided elements), R̈ of eq 14 from the body twist and its rate.

Elasticity (eq 22, total Lagrangian): F = I + H, the full Green–Lagrange strain
E = ½(FᵀF − I) in Voigt form e = (E_xx, E_yy, 2E_xy), the second Piola–Kirchhoff stress
S = D e of plane stress, and the internal force ∫ (∂e/∂u)ᵀ S dV in closed form; its Jacobian
is K_e + K_G. The `linear` strain model keeps e = L H (no geometric stiffening).
Stresses reported: the Cauchy stress σ = F S Fᵀ / det F in the link frame.
"""
from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp
import numpy as np

from ..frames import cross, moment, mv, planar, tr
from . import isoparametric as iso
from .family import LinkFamily, formulated_forces, register_family, rigid_motion_velocity
from .plane_stress_constants import (STRAIN_OF_GRADIENT, PlaneStressConstants,
                                     PlaneStressElements, element_constants)


def green_lagrange(H, geometric: bool = True):
    """(e (…, 3), ∂e/∂H (…, 3, 4)): Green–Lagrange strain (E_xx, E_yy, 2E_xy) of displacement
    gradients H (…, 4) = (∂u_x/∂x, ∂u_x/∂y, ∂u_y/∂x, ∂u_y/∂y) (eq 22); the linear strain when
    not geometric."""
    h11, h12, h21, h22 = H[..., 0], H[..., 1], H[..., 2], H[..., 3]
    if not geometric:
        e = jnp.stack([h11, h22, h12 + h21], -1)
        return e, jnp.broadcast_to(STRAIN_OF_GRADIENT, H.shape[:-1] + (3, 4))
    f11, f22 = 1.0 + h11, 1.0 + h22
    e = jnp.stack([h11 + 0.5 * (h11**2 + h21**2), h22 + 0.5 * (h12**2 + h22**2),
                   h12 + h21 + h11 * h12 + h21 * h22], -1)
    z = 0.0 * h11
    de = jnp.stack([jnp.stack([f11, z, h21, z], -1), jnp.stack([z, h12, z, f22], -1),
                    jnp.stack([h12, f11, f22, h21], -1)], -2)
    return e, de


def inertia_forces(k: PlaneStressConstants, R, tw, twr, u, ud, udd, gravity):
    """−(F* + F_gravity) of one element (eqs 13–17): (f_tw (3,), f_u (2k,)), the partial
    velocities ∂Ṙ/∂v = I, ∂Ṙ/∂ω = −hat(As), ∂Ṙ/∂u̇ = A N at the Gauss points."""
    d = R.shape[0]
    s = k.Xg + mv(k.Nm, u)                                  # (g, 2)
    r, rd, rdd = mv(R, s), mv(R, mv(k.Nm, ud)), mv(R, mv(k.Nm, udd))
    w, al = tw[d:], twr[d:]
    acc = twr[None, :d] + cross(al, r) + cross(w, cross(w, r)) + 2.0 * cross(w, rd) + rdd
    F = k.W[:, None] * (acc - gravity)                      # (g, 2)
    f_tw = jnp.concatenate([jnp.sum(F, 0), jnp.sum(moment(r, F), 0)])
    Fl = mv(tr(R), F)
    f_u = jnp.einsum("ga,gai->i", Fl, k.Nm)
    return f_tw, f_u


def elastic_forces(k: PlaneStressConstants, u, ud, *, geometric: bool = True):
    """∫ (∂e/∂u)ᵀ S dV + D_r u̇ (2k,): internal force of the Green–Lagrange strain (eq 22-24)
    plus the Rayleigh damping force."""
    H = jnp.einsum("ghi,i->gh", k.G, u)
    e, de = green_lagrange(H, geometric)
    S = jnp.einsum("st,gt->gs", k.Dm, e)
    f = jnp.einsum("g,ghi,gsh,gs->i", k.V, k.G, de, S)
    return f + k.Dr @ ud


def strain_energy(k: PlaneStressConstants, u, *, geometric: bool = True):
    """Strain energy ½ ∫ eᵀ D e dV of one element [J]."""
    e, _ = green_lagrange(jnp.einsum("ghi,i->gh", k.G, u), geometric)
    return 0.5 * jnp.sum(k.V * jnp.einsum("gs,st,gt->g", e, k.Dm, e))


def gauss_stresses(k: PlaneStressConstants, u, *, geometric: bool = True):
    """Cauchy stresses (σ_xx, σ_yy, σ_xy) [Pa] (g, 3) at the Gauss points, link frame."""
    H = jnp.einsum("ghi,i->gh", k.G, u)
    e, _ = green_lagrange(H, geometric)
    S = jnp.einsum("st,gt->gs", k.Dm, e)
    if not geometric:
        return S
    F = jnp.stack([jnp.stack([1.0 + H[:, 0], H[:, 1]], -1),
                   jnp.stack([H[:, 2], 1.0 + H[:, 3]], -1)], -2)
    Sm = jnp.stack([jnp.stack([S[:, 0], S[:, 2]], -1), jnp.stack([S[:, 2], S[:, 1]], -1)], -2)
    sig = jnp.einsum("gab,gbc,gdc->gad", F, Sm, F) / jnp.linalg.det(F)[:, None, None]
    return jnp.stack([sig[:, 0, 0], sig[:, 1, 1], sig[:, 0, 1]], -1)


def von_mises(sig):
    """Von Mises stress [Pa] of plane-stress states (…, 3) = (σ_xx, σ_yy, σ_xy)."""
    sx, sy, txy = sig[..., 0], sig[..., 1], sig[..., 2]
    return jnp.sqrt(jnp.maximum(sx**2 - sx * sy + sy**2 + 3.0 * txy**2, 0.0))


def shape_at(kind: str, p):
    """N (k,) of `kind` at one (possibly traced) natural point p (2,)."""
    mono = iso._MONOMIALS[kind]
    m = jnp.stack([p[0] ** a * p[1] ** b for a, b in mono])
    return jnp.asarray(iso._coefficients(kind)) @ m


class PlaneStressFamily(LinkFamily):
    """Plane-stress elements of one kind for meshed links (module doc)."""

    nodes_per_element: ClassVar[int]
    dofs_per_node: ClassVar[int] = 2
    dof_names: ClassVar[tuple] = ("ux", "uy")
    dof_units: ClassVar[tuple] = ("m", "m")
    dof_long_names: ClassVar[tuple] = ("elastic displacement x", "elastic displacement y")
    dof_outputs: ClassVar[tuple] = ("displacement_x", "displacement_y")
    section_info: ClassVar[dict] = {
        "sigma_xx": ("element", "Pa", "Cauchy stress xx (link frame), element mean"),
        "sigma_yy": ("element", "Pa", "Cauchy stress yy (link frame), element mean"),
        "sigma_xy": ("element", "Pa", "Cauchy shear stress xy (link frame), element mean"),
        "von_mises": ("element", "Pa", "largest von Mises stress at the Gauss points")}
    rotation_dof: ClassVar[None] = None
    large_rotation: ClassVar[bool] = False
    max_elastic_rotation: ClassVar[float] = 0.3
    max_axial_strain: ClassVar[float] = 0.01
    Data: ClassVar[type] = PlaneStressElements
    #: a meshed family: its links are meshed from a `LinkMesh`, not by `mesh(n_elem)`
    meshed: ClassVar[bool] = True

    def __init__(self, kind: str, remedy: str = "none"):
        self.kind, self.remedy = kind, remedy
        self.nodes_per_element = iso.N_NODES[kind]
        self.name = f"plane_stress_{kind}" + ("_full" if kind == "quad4" and remedy == "none"
                                              else "")
        self.description = (f"isoparametric plane-stress {kind}" + (
            " with incompatible modes (QM6)" if remedy == "incompatible" else "")
            + ", full Green–Lagrange strain, consistent mass")

    def mesh(self, n_elem):
        raise TypeError(f"{self.name} links are meshed from a mesh file (MeshedLink.mesh)")

    def element_data(self, link, x_nodes, conn):
        from ..arrays import namespace
        xp = namespace(x_nodes, link.E, link.nu, link.density, link.thickness,
                       link.rayleigh_alpha, link.rayleigh_beta)
        n_e = conn.shape[0]

        def f(v):
            return xp.full(n_e, np.nan if v is None else v, dtype=float)

        return PlaneStressElements(X=x_nodes[np.asarray(conn)], E=f(link.E), nu=f(link.nu),
                                   density=f(link.density), thickness=f(link.thickness),
                                   alpha_m=f(link.rayleigh_alpha), beta_k=f(link.rayleigh_beta),
                                   yield_strength=f(link.yield_strength))

    def fixed_dofs(self, n_nodes, reference):
        raise TypeError("a meshed link's reference condition is its root interface "
                        "(MeshedLink.root)")

    def constants(self, data):
        return element_constants(self.kind, self.remedy, data)

    def forces(self, data, const, R, tw, twr, u, ud, udd, gravity, formulation):
        return formulated_forces(
            lambda a, b, c: inertia_forces(const, R, tw, twr, a, b, c, gravity),
            lambda a, b, geo: elastic_forces(const, a, b, geometric=geo), u, ud, udd,
            formulation)

    def residual(self, data, R, tw, twr, u, ud, udd, gravity, formulation):
        return self.forces(data, self.constants(data), R, tw, twr, u, ud, udd, gravity,
                           formulation)

    def strain_energy(self, data, u, formulation):
        return strain_energy(self.constants(data), u, geometric=formulation != "linear")

    #: the Green–Lagrange strain of a displacement gradient (the reduced links' projection,
    #: `flexlink.reduction.projected_energy`)
    strain_measure = staticmethod(green_lagrange)

    def constant_strain_energy(self, const, u, geometric: bool = True):
        """One element's strain energy [J] from its constants (the reduced links' rim)."""
        return strain_energy(const, u, geometric=geometric)

    def kinetic_energy(self, data, R, tw, u, ud):
        k = self.constants(data)
        v = rigid_motion_velocity(R, tw, k.Xg + mv(k.Nm, u), mv(k.Nm, ud))
        return 0.5 * jnp.sum(k.W * jnp.sum(v * v, axis=1))

    def gravity_potential(self, data, R, p, u, gravity):
        k = self.constants(data)
        return -jnp.sum(k.W * ((p + mv(R, k.Xg + mv(k.Nm, u))) @ gravity))

    def node_frame(self, x, u_node):
        return planar(x[0] + u_node[0], x[1] + u_node[1], 0.0 * u_node[0])

    def section_outputs(self, data, u, formulation):
        k = self.constants(data)
        sig = gauss_stresses(k, u, geometric=formulation != "linear")
        mean = jnp.sum(k.V[:, None] * sig, 0) / jnp.sum(k.V)
        return {"sigma_xx": mean[0:1], "sigma_yy": mean[1:2], "sigma_xy": mean[2:3],
                "von_mises": jnp.max(von_mises(sig))[None]}

    def centerline(self, data, u, xi):
        """A point of the deformed element's outline at ξ ∈ [0, 1] around it (for drawing)."""
        c = jnp.asarray(np.asarray(iso.NATURAL_NODES[self.kind][:iso.N_CORNERS[self.kind]],
                                   dtype=float))
        n = c.shape[0]
        s = jnp.clip(xi, 0.0, 1.0) * n
        i = jnp.minimum(jnp.floor(s), n - 1).astype(int)
        p = c[i] + (s - i) * (c[(i + 1) % n] - c[i])
        N = shape_at(self.kind, p)
        return N @ (data.X + u.reshape(-1, 2))


FAMILIES_BY_KIND = {kind: register_family(PlaneStressFamily(
    kind, "incompatible" if kind == "quad4" else "none")) for kind in iso.KINDS}
QUAD4_FULL = register_family(PlaneStressFamily("quad4", "none"))
