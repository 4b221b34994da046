"""A reduced elastic link: its elastic displacement u = Φ q over a few shapes (Craig–Bampton
constraint and fixed-interface modes, free-interface modes, modal derivatives), one "element" per
link whose forces cost O(m²…m⁴) in the basis size m and nothing per mesh node (in space the
same with the spatial invariants of `flexlink.elements.reduced3d`). Families
``reduced_<base>_<nb>_<nm>`` are made per base family and basis shape (`reduced_family`).

Coordinates (the element's nodal vector, node after node with the base family's dofs_per_node
d): node 0, the link frame's origin (fixed); nb interface nodes whose d coordinates are their
physical displacements (the constraint modes); then the amplitudes of the other shapes, d per
"modal node", the last padded with fixed slots. q is the non-padded tail after node 0.

Inertia (eqs 13–17 in the invariant form of the floating frame of reference): with c = S̄ + S q,
the link-frame acceleration a_l = Aᵀ(a − g), ω, α the frame's angular velocity and acceleration,
J = [[0, −1], [1, 0]], the residual −(F* + F_gravity) is

    f_r = m (a − g) + A(α J c − ω² c + 2ω J S q̇ + S q̈)
    f_θ = (J c)ᵀ a_l + α (J₀ + 2 I₁ q + qᵀM q) + 2ω (I₁ + qᵀM) q̇ + (I_θf − qᵀS̃) q̈
    f_q = Sᵀ a_l + α (I_θfᵀ + S̃ q) − ω² (I₁ᵀ + M q) + 2ω S̃ q̇ + M q̈

with the invariants m = ∫ρ, S̄ = ∫ρx, S = ∫ρNΦ, J₀ = ∫ρ xᵀx, I₁ = ∫ρ xᵀNΦ, I_θf = ∫ρ (Jx)ᵀNΦ,
M = ∫ρ ΦᵀNᵀNΦ, S̃ = ∫ρ ΦᵀNᵀJNΦ (the paper's integrals of N^e, summed once over the mesh's Gauss
points; docs/reduction.md).

Elasticity (eq 22): the Green–Lagrange strain energy of a linear-elastic link is a quartic
polynomial in u, so its Galerkin projection on Φ is exact as f(q) = K q + ½ T₃:qq + ⅙ T₄:qqq with
constant tensors (Muravyov & Rizzi, Comput. Struct. 81, 2003); this carries the geometric
stiffening. Static modal derivatives in the basis (Idelsohn & Cardona, CMAME 1985) let it
represent the foreshortening that relaxes the quartic term. The 'linear' strain model keeps
K q only.
"""
from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.custom_derivatives import SymbolicZero

from . import reduced3d
from .family import FAMILIES, LinkFamily, formulated_forces, register_family

_J = np.array([[0.0, -1.0], [1.0, 0.0]])


class ReducedData(eqx.Module):
    """One reduced link (leading axis 1 when stacked): the inertia invariants mass [kg],
    Sbar (2,) [kg m], S (2, m), J0 [kg m²], I1 (m,), Itf (m,), Mff (m, m), St (m, m) (skew);
    the elastic tensors K (m, m), T3 (m, m, m), T4 (m, m, m, m); the damping matrix Dr (m, m);
    Phi (n_full, m), the basis over the link's full nodal vector (for recovering the
    displacement field), frequencies (n_modes,) [rad/s] of the normal modes kept."""

    mass: jax.Array
    Sbar: jax.Array
    S: jax.Array
    J0: jax.Array
    I1: jax.Array
    Itf: jax.Array
    Mff: jax.Array
    St: jax.Array
    K: jax.Array
    T3: jax.Array
    T4: jax.Array
    Dr: jax.Array
    Phi: jax.Array
    frequencies: jax.Array


def inertia_forces(k: ReducedData, R, tw, twr, q, qd, qdd, gravity):
    """−(F* + F_gravity) of a reduced link (module doc): (f_tw (3,), f_q (m,))."""
    J = jnp.asarray(_J)
    w, al = tw[2], twr[2]
    a = twr[:2] - gravity
    al_l = R.T @ a
    c = k.Sbar + k.S @ q
    Sq_d, Sq_dd = k.S @ qd, k.S @ qdd
    f_r = k.mass * a + R @ (al * (J @ c) - w**2 * c + 2.0 * w * (J @ Sq_d) + Sq_dd)
    Mq = k.Mff @ q
    f_th = ((J @ c) @ al_l + al * (k.J0 + 2.0 * k.I1 @ q + q @ Mq)
            + 2.0 * w * (k.I1 + Mq) @ qd + (k.Itf - q @ k.St) @ qdd)
    f_q = (k.S.T @ al_l + al * (k.Itf + k.St @ q) - w**2 * (k.I1 + Mq)
           + 2.0 * w * (k.St @ qd) + k.Mff @ qdd)
    return jnp.concatenate([f_r, f_th[None]]), f_q


@jax.custom_jvp
def stiffening_force(T3, T4, q):
    """½ T₃:qq + ⅙ T₄:qqq (m,): the projected energy's cubic and quartic terms' force (T₃,
    T₄ fully symmetric). Its tangent is the matrix T₃·q + ½ T₄:qq, formed once per
    linearization point (m⁴) and applied to each tangent direction (m²), so the Newton
    matrix's forward-mode columns do not each repeat the m⁴ contraction."""
    T3q = jnp.einsum("ijk,k->ij", T3, q)
    T4qq = jnp.einsum("ijkl,k,l->ij", T4, q, q)
    return (0.5 * T3q + T4qq / 6.0) @ q


def _stiffening_force_jvp(primals, tangents):
    T3, T4, q = primals
    dT3, dT4, dq = tangents
    T3q = jnp.einsum("ijk,k->ij", T3, q)
    T4qq = jnp.einsum("ijkl,k,l->ij", T4, q, q)
    f = (0.5 * T3q + T4qq / 6.0) @ q
    df = jnp.zeros_like(f)
    if not isinstance(dq, SymbolicZero):
        df = df + (T3q + 0.5 * T4qq) @ dq
    if not isinstance(dT3, SymbolicZero):
        df = df + 0.5 * jnp.einsum("ijk,j,k->i", dT3, q, q)
    if not isinstance(dT4, SymbolicZero):
        df = df + jnp.einsum("ijkl,j,k,l->i", dT4, q, q, q) / 6.0
    return f, df


stiffening_force.defjvp(_stiffening_force_jvp, symbolic_zeros=True)


def elastic_forces(k: ReducedData, q, qd, *, geometric: bool = True):
    """K q + ½ T₃:qq + ⅙ T₄:qqq (+ D_r q̇): the projected Green–Lagrange internal force."""
    f = k.K @ q
    if geometric:
        f = f + stiffening_force(k.T3, k.T4, q)
    return f + k.Dr @ qd


def strain_energy(k: ReducedData, q, *, geometric: bool = True):
    """½ qᵀK q + ⅙ T₃:qqq + (1/24) T₄:qqqq [J]."""
    e = 0.5 * q @ k.K @ q
    if geometric:
        e = (e + jnp.einsum("ijk,i,j,k->", k.T3, q, q, q) / 6.0
             + jnp.einsum("ijkl,i,j,k,l->", k.T4, q, q, q, q) / 24.0)
    return e


class ReducedFamily(LinkFamily):
    """Reduced links over a base family (module doc); one element per link."""

    Data: ClassVar[type] = ReducedData
    reduced: ClassVar[bool] = True
    section_info: ClassVar[dict] = {}
    dof_outputs: ClassVar[tuple] = ()

    def __init__(self, base: str, n_boundary: int, n_shapes: int, n_rim: int = 0):
        b = FAMILIES[base]
        self.base, self.n_boundary, self.n_shapes = base, n_boundary, n_shapes
        self.n_rim = n_rim          # ring elements of rigid connections (`reduced_rim`)
        self.dofs_per_node = b.dofs_per_node
        self.dof_names, self.dof_units = b.dof_names, b.dof_units
        self.dof_long_names = b.dof_long_names
        self.rotation_dof = b.rotation_dof
        self.dim = b.dim
        if b.dim == 3:          # the spatial invariants (`flexlink.elements.reduced3d`)
            self.Data = reduced3d.ReducedData3D
        if n_rim:
            from . import reduced_rim
            self.Data = (reduced_rim.ReducedRimData3D if b.dim == 3
                         else reduced_rim.ReducedRimData)
        d = b.dofs_per_node
        self.n_modal_nodes = -(-n_shapes // d)
        self.nodes_per_element = 1 + n_boundary + self.n_modal_nodes
        self.m = n_boundary * d + n_shapes
        self.name = f"reduced_{base}_{n_boundary}_{n_shapes}" + (f"_rim{n_rim}" if n_rim
                                                                  else "")
        self.description = (f"reduced link over {base}: {n_boundary} interface nodes, "
                            f"{n_shapes} mode shapes" + (f", {n_rim} ring elements of rigid "
                                                         "connections" if n_rim else ""))

    def _q(self, u):
        d = self.dofs_per_node
        return u[d:d + self.m]

    def _pad(self, f_q):
        d = self.dofs_per_node
        n = self.nodes_per_element * d
        return jnp.concatenate([jnp.zeros(d), f_q, jnp.zeros(n - d - self.m)])

    def element_data(self, link, x_nodes, conn):
        raise TypeError("reduced link data are made by flexlink.model.reduced_plan")

    def constants(self, data):
        """The base family's constants of the rim's elements (leading axes: links, ring
        elements), None without rigid connections."""
        if not self.n_rim:
            return None
        el = data.rim.elements
        lead = jax.tree_util.tree_leaves(el)[0].shape[:2]
        flat = jax.tree_util.tree_map(lambda a: a.reshape((-1,) + a.shape[2:]), el)
        const = FAMILIES[self.base].constants(flat)
        return jax.tree_util.tree_map(lambda a: a.reshape(lead + a.shape[1:]), const)

    def _rim_energy(self, data, const, q):
        from .reduced_rim import rim_energy
        base = FAMILIES[self.base]
        return rim_energy(lambda k, v: base.constant_strain_energy(k, v), const, data.rim, q)

    def _elastic(self, data, const, q, qd, geo):
        f = elastic_forces(data, q, qd, geometric=geo)
        if self.n_rim and geo:                # the rim's exact rotation (`reduced_rim`)
            f = f + jax.grad(lambda x: self._rim_energy(data, const, x))(q)
        return f

    def forces(self, data, const, R, tw, twr, u, ud, udd, gravity, formulation):
        inertia = reduced3d.inertia_forces if self.dim == 3 else inertia_forces
        f_tw, f_q = formulated_forces(
            lambda a, b, c: inertia(data, R, tw, twr, a, b, c, gravity),
            lambda a, b, geo: self._elastic(data, const, a, b, geo),
            self._q(u), self._q(ud), self._q(udd), formulation)
        return f_tw, self._pad(f_q)

    def residual(self, data, R, tw, twr, u, ud, udd, gravity, formulation):
        const = (FAMILIES[self.base].constants(data.rim.elements) if self.n_rim else None)
        return self.forces(data, const, R, tw, twr, u, ud, udd, gravity, formulation)

    def strain_energy(self, data, u, formulation):
        q, geo = self._q(u), formulation != "linear"
        e = strain_energy(data, q, geometric=geo)
        if self.n_rim and geo:
            e = e + self._rim_energy(data, FAMILIES[self.base].constants(data.rim.elements), q)
        return e

    def kinetic_energy(self, data, R, tw, u, ud):
        J = jnp.asarray(_J)
        q, qd = self._q(u), self._q(ud)
        if self.dim == 3:
            return reduced3d.kinetic_energy(data, R, tw, q, qd)
        v, w = tw[:2], tw[2]
        c = data.Sbar + data.S @ q
        vl = R.T @ v
        return 0.5 * (data.mass * v @ v + 2.0 * vl @ (w * (J @ c) + data.S @ qd)
                      + w**2 * (data.J0 + 2.0 * data.I1 @ q + q @ data.Mff @ q)
                      + 2.0 * w * (data.Itf - q @ data.St) @ qd + qd @ data.Mff @ qd)

    def gravity_potential(self, data, R, p, u, gravity):
        q = self._q(u)
        if self.dim == 3:
            return reduced3d.gravity_potential(data, R, p, q, gravity)
        return -(data.mass * p + R @ (data.Sbar + data.S @ q)) @ gravity

    def node_frame(self, x, u_node):
        return FAMILIES[self.base].node_frame(x, u_node)

    def section_outputs(self, data, u, formulation):
        return {}

    def centerline(self, data, u, xi):
        """The chord from the origin towards the first interface node (drawing only)."""
        return jnp.zeros(self.dim) + 0.0 * xi


def reduced_family(base: str, n_boundary: int, n_shapes: int, n_rim: int = 0) -> ReducedFamily:
    """The registered reduced family of this base family and basis shape, with n_rim ring
    elements of rigid connections (`flexlink.elements.reduced_rim`) (made once)."""
    fam = ReducedFamily(base, n_boundary, n_shapes, n_rim)
    if fam.name not in FAMILIES:
        register_family(fam)
    return FAMILIES[fam.name]
