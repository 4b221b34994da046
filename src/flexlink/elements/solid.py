"""Isoparametric solid elements of a meshed link in a floating link frame (the paper's
∫ dV over N^e, eqs 9–17 and 22–24 with a three-dimensional ξ), for spatial mechanisms
(``dim = 3``). Families ``solid_<kind>`` for kind hex8 (Wilson–Taylor incompatible modes),
hex20, tet4, tet10, and ``solid_hex8_full`` (hex8 without a locking remedy, for comparison).

Nodal elastic coordinates (per node, in the link frame): u_x, u_y, u_z [m]. A material point of
an element sits at s(ξ) = Σ N_i(ξ) (X_i + u_i) in the link frame and at r₀ + R s in the ground
frame.

Inertia (eqs 13–17): F* = −∫ρ (∂Ṙ/∂ż)ᵀ R̈ dV by the element's Gauss rule (consistent mass, exact
for straight-sided tetrahedra and parallelepipeds), R̈ of eq 14 from the body twist (v, ω) and
its rate: `flexlink.elements.plane_stress.inertia_forces`, which is generic in the dimension.

Elasticity (eq 22, total Lagrangian): F = I + H, the full Green–Lagrange strain
E = ½(H + Hᵀ + HᵀH) in Voigt form e = (E_xx, E_yy, E_zz, 2E_yz, 2E_zx, 2E_xy), the second
Piola–Kirchhoff stress S = D e (isotropic), the internal force ∫ (∂e/∂u)ᵀ S dV in closed form;
its Jacobian is K_e + K_G. The `linear` strain model keeps e = L H. Stresses reported: the
Cauchy stress σ = F S Fᵀ / det F in the link frame and its von Mises value.
"""
from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp
import numpy as np

from ..frames import Frame, mv
from . import isoparametric3d as iso
from .family import LinkFamily, formulated_forces, register_family, rigid_motion_velocity
from .plane_stress import inertia_forces
from .solid_constants import (STRAIN_OF_GRADIENT, SolidConstants, SolidElements,
                              element_constants)

_PAIRS = [(0, 0), (1, 1), (2, 2), (1, 2), (2, 0), (0, 1)]
# de[s, k, l] = Σ_m F[k, m] T[s, m, l]: ∂E_ab/∂H_kl = ½ (F_ka δ_bl + F_kb δ_al), Voigt rows
_T = np.zeros((6, 3, 3))
for _s, (_a, _b) in enumerate(_PAIRS):
    if _a == _b:
        _T[_s, _a, _a] = 1.0
    else:
        _T[_s, _a, _b] += 1.0
        _T[_s, _b, _a] += 1.0


def green_lagrange(H, geometric: bool = True):
    """(e (…, 6), ∂e/∂H (…, 6, 9)): Green–Lagrange strain (E_xx, E_yy, E_zz, 2E_yz, 2E_zx,
    2E_xy) of displacement gradients H (…, 9) (H_{3i+j} = ∂u_i/∂X_j; eq 22); the linear
    strain when not geometric."""
    lin = jnp.einsum("sh,...h->...s", STRAIN_OF_GRADIENT, H)
    if not geometric:
        return lin, jnp.broadcast_to(STRAIN_OF_GRADIENT, H.shape[:-1] + (6, 9))
    Hm = H.reshape(H.shape[:-1] + (3, 3))
    C = jnp.einsum("...ka,...kb->...ab", Hm, Hm)           # HᵀH
    q = jnp.stack([C[..., a, b] * (0.5 if a == b else 1.0) for a, b in _PAIRS], -1)
    F = Hm + jnp.eye(3)
    de = jnp.einsum("...km,sml->...skl", F, _T).reshape(H.shape[:-1] + (6, 9))
    return lin + q, de


def elastic_forces(k: SolidConstants, u, ud, *, geometric: bool = True):
    """∫ (∂e/∂u)ᵀ S dV + D_r u̇ (3k,): internal force of the Green–Lagrange strain (eqs 22–24)
    plus the Rayleigh damping force."""
    H = jnp.einsum("ghi,i->gh", k.G, u)
    e, de = green_lagrange(H, geometric)
    S = jnp.einsum("st,gt->gs", k.Dm, e)
    f = jnp.einsum("g,ghi,gsh,gs->i", k.V, k.G, de, S)
    return f + k.Dr @ ud


def strain_energy(k: SolidConstants, u, *, geometric: bool = True):
    """Strain energy ½ ∫ eᵀ D e dV of one element [J]."""
    e, _ = green_lagrange(jnp.einsum("ghi,i->gh", k.G, u), geometric)
    return 0.5 * jnp.sum(k.V * jnp.einsum("gs,st,gt->g", e, k.Dm, e))


def gauss_stresses(k: SolidConstants, u, *, geometric: bool = True):
    """Cauchy stresses (σ_xx, σ_yy, σ_zz, σ_yz, σ_zx, σ_xy) [Pa] (g, 6) at the Gauss points,
    link frame (the second Piola–Kirchhoff stress of the linear strain when not geometric)."""
    H = jnp.einsum("ghi,i->gh", k.G, u)
    e, _ = green_lagrange(H, geometric)
    S = jnp.einsum("st,gt->gs", k.Dm, e)
    if not geometric:
        return S
    F = H.reshape(-1, 3, 3) + jnp.eye(3)
    Sm = jnp.stack([jnp.stack([S[:, 0], S[:, 5], S[:, 4]], -1),
                    jnp.stack([S[:, 5], S[:, 1], S[:, 3]], -1),
                    jnp.stack([S[:, 4], S[:, 3], S[:, 2]], -1)], -2)
    sig = jnp.einsum("gab,gbc,gdc->gad", F, Sm, F) / jnp.linalg.det(F)[:, None, None]
    return jnp.stack([sig[:, a, b] for a, b in _PAIRS], -1)


def von_mises(sig):
    """Von Mises stress [Pa] of stress states (…, 6) in Voigt order (xx, yy, zz, yz, zx, xy)."""
    sx, sy, sz = sig[..., 0], sig[..., 1], sig[..., 2]
    shear = sig[..., 3] ** 2 + sig[..., 4] ** 2 + sig[..., 5] ** 2
    j2 = 0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) + 3.0 * shear
    return jnp.sqrt(jnp.maximum(j2, 0.0))


def shape_at(kind: str, p):
    """N (k,) of `kind` at one (possibly traced) natural point p (3,)."""
    m = jnp.stack([p[0] ** a * p[1] ** b * p[2] ** c for a, b, c in iso._MONOMIALS[kind]])
    return jnp.asarray(iso._coefficients(kind)) @ m


class SolidFamily(LinkFamily):
    """Solid elements of one kind for meshed links of spatial mechanisms (module doc)."""

    nodes_per_element: ClassVar[int]
    dim: ClassVar[int] = 3
    dofs_per_node: ClassVar[int] = 3
    dof_names: ClassVar[tuple] = ("ux", "uy", "uz")
    dof_units: ClassVar[tuple] = ("m", "m", "m")
    dof_long_names: ClassVar[tuple] = ("elastic displacement x", "elastic displacement y",
                                       "elastic displacement z")
    dof_outputs: ClassVar[tuple] = ("displacement_x", "displacement_y", "displacement_z")
    section_info: ClassVar[dict] = {
        **{f"sigma_{a}": ("element", "Pa", f"Cauchy stress {a} (link frame), element mean")
           for a in ("xx", "yy", "zz", "yz", "zx", "xy")},
        "von_mises": ("element", "Pa", "largest von Mises stress at the Gauss points")}
    rotation_dof: ClassVar[None] = None
    large_rotation: ClassVar[bool] = False
    max_elastic_rotation: ClassVar[float] = 0.3
    max_axial_strain: ClassVar[float] = 0.01
    Data: ClassVar[type] = SolidElements
    #: a meshed family: its links are meshed from a `SolidMesh`, not by `mesh(n_elem)`
    meshed: ClassVar[bool] = True

    def __init__(self, kind: str, remedy: str = "none"):
        self.kind, self.remedy = kind, remedy
        self.nodes_per_element = iso.N_NODES[kind]
        self.name = f"solid_{kind}" + ("_full" if kind == "hex8" and remedy == "none" else "")
        self.description = (f"isoparametric solid {kind}" + (
            " with Wilson–Taylor incompatible modes" if remedy == "incompatible" else "")
            + ", full Green–Lagrange strain, consistent mass")

    def mesh(self, n_elem):
        raise TypeError(f"{self.name} links are meshed from a solid mesh (SolidMesh)")

    def element_data(self, link, x_nodes, conn):
        """`SolidElements` of the link's elements: x_nodes (n, 3) [m], conn (n_e, k); the
        link gives E, nu, density, rayleigh_alpha, rayleigh_beta, yield_strength."""
        from ..arrays import namespace
        xp = namespace(x_nodes, link.E, link.nu, link.density, link.rayleigh_alpha,
                       link.rayleigh_beta)
        n_e = conn.shape[0]

        def f(v):
            return xp.full(n_e, np.nan if v is None else v, dtype=float)

        return SolidElements(X=x_nodes[np.asarray(conn)], E=f(link.E), nu=f(link.nu),
                             density=f(link.density), alpha_m=f(link.rayleigh_alpha),
                             beta_k=f(link.rayleigh_beta),
                             yield_strength=f(getattr(link, "yield_strength", None)))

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
        """The translated node: Frame(I, x + u) (solid nodes carry no rotation)."""
        return Frame(jnp.eye(3), x + u_node[:3], None)

    def section_outputs(self, data, u, formulation):
        k = self.constants(data)
        sig = gauss_stresses(k, u, geometric=formulation != "linear")
        mean = jnp.sum(k.V[:, None] * sig, 0) / jnp.sum(k.V)
        out = {f"sigma_{a}": mean[i:i + 1]
               for i, a in enumerate(("xx", "yy", "zz", "yz", "zx", "xy"))}
        out["von_mises"] = jnp.max(von_mises(sig))[None]
        return out

    def centerline(self, data, u, xi):
        """A point of the deformed element's wire frame at ξ ∈ [0, 1] along a walk over its
        edges (`isoparametric3d.EDGE_WALK`: each of them once or more), for drawing."""
        walk = iso.EDGE_WALK[self.kind]
        c = jnp.asarray(np.asarray(iso.NATURAL_NODES[self.kind], dtype=float)[walk])
        n = c.shape[0] - 1
        s = jnp.clip(xi, 0.0, 1.0) * n
        i = jnp.minimum(jnp.floor(s), n - 1).astype(int)
        p = c[i] + (s - i) * (c[i + 1] - c[i])
        return shape_at(self.kind, p) @ (data.X + u.reshape(-1, 3))


FAMILIES_BY_KIND = {kind: register_family(SolidFamily(
    kind, "incompatible" if kind == "hex8" else "none")) for kind in iso.KINDS}
HEX8_FULL = register_family(SolidFamily("hex8", "none"))
