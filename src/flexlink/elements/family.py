"""Element families: the seam between a flexible body and the finite elements it is meshed with.

An element family is one module that defines a `LinkFamily` subclass and registers one instance
of it (`register_family`). It says how a straight link of length L is meshed (nodes per
element, DOFs per node), packs its element data (an `eqx.Module` whose arrays have a leading
element axis) and gives the one-element kernels everything downstream needs:

* `residual` — −(F* + F) of one element conjugate to the twist of its body frame and to its
  nodal coordinates (Kane's eqs 16–17 for the inertia forces, eqs 22–24 for the elastic ones);
* `constants` and `forces` — the same residual in the form the stepping core runs (optional:
  a family that supplies only `residual` works as it is): `constants(data)` computes, once
  per parameter value at pack time, whatever does not depend on the state (shape functions
  and their derivatives at the Gauss points, element rotations, the Rayleigh damping
  matrix), traced like the data so that sweeps vmap it and sensitivities differentiate
  through it; `forces(data, const, ...)` is the residual of one element from them, written
  with small products that fuse (`frames.mm`, `frames.mv`) and internal forces in closed
  form (Bᵀσ) instead of `grad` of the strain energy;
* `strain_energy`, `kinetic_energy`, `gravity_potential` — energies [J];
* `node_frame` — the link-frame pose of a deformed node (where joints attach);
* `section_outputs` — named section results (forces, strains, stresses) for results files;
* `centerline` — link-frame points of the deformed element, for drawing.

The residual, tangent, structured solver, energies, stresses, results, VTU and plots loop over
the families a model holds and import none of them. A model may hold several families (each
link uses one, chosen by `ElasticLink.beam`).

Kernel arguments (one element, planar d = 2, r = 1 rotation components; n_tw = d + r):
``R`` (d, d) rotation of the body frame; ``tw`` (n_tw,) its twist (v, ω) and ``twr`` (n_tw,)
its rate (a, α), in the ground frame; ``u``, ``ud``, ``udd`` (n_e_dof,) the element's nodal
coordinates in the link frame (node after node, `dofs_per_node` each) and their rates;
``gravity`` (d,) [m/s²]; ``formulation`` 'coupled' | 'simplified' | 'linear' | 'rigid'.
"""
from __future__ import annotations

import abc
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from ..frames import Frame, cross, moment, mv
from ..programs import note_code


class LinkFamily(abc.ABC):
    """An element family for straight elastic links (module doc).

    Class attributes: name (the `ElasticLink.beam` value that selects it), nodes_per_element,
    dofs_per_node, dof_names / dof_units / dof_long_names (per node DOF, e.g. ('ux', 'uy',
    'theta')), dof_outputs (their names in results files, e.g. 'axial', 'transverse',
    'rotation'), section_info ({output: (where, units, long name)} of `section_outputs`:
    where = 'element' (one value per element, shape (1,)) or 'ends' (shape (2,): at its first
    and last node)), rotation_dof (the node DOF that turns the node frame, or None), Data (the
    element data class), large_rotation (valid for large elastic rotations), description.

    The range of validity, read by the validity monitors (`flexlink.results.monitors`):
    max_elastic_rotation [rad] (the largest rotation of a deformed node frame relative to the
    link frame the element represents; None: any size), max_axial_strain [-] (the largest
    |axial strain| its strain measure and linear-elastic law are meant for; None: no limit),
    damping_fields (the fields of Data holding physical damping coefficients: zeroing them
    removes the damping; the energy balance measures the dissipation that way).
    """

    name: ClassVar[str]
    nodes_per_element: ClassVar[int]
    dofs_per_node: ClassVar[int]
    dof_names: ClassVar[tuple[str, ...]]
    dof_units: ClassVar[tuple[str, ...]]
    dof_long_names: ClassVar[tuple[str, ...]]
    dof_outputs: ClassVar[tuple[str, ...]] = ()
    section_info: ClassVar[dict] = {}
    rotation_dof: ClassVar[int | None] = None
    large_rotation: ClassVar[bool] = False
    max_elastic_rotation: ClassVar[float | None] = None
    max_axial_strain: ClassVar[float | None] = None
    damping_fields: ClassVar[tuple[str, ...]] = ("alpha_m", "beta_k")
    description: ClassVar[str] = ""
    Data: ClassVar[type]
    #: the dimension of the mechanisms the family meshes links of (2 planar, 3 spatial)
    dim: ClassVar[int] = 2
    #: of a spatial family: the planar family it restricts to exactly in the plane (a link
    #: with `beam = planar_twin` in a spatial model is meshed with this family)
    planar_twin: ClassVar[str | None] = None

    def __repr__(self) -> str:
        # a family is its class (and any instance data): the stable text that keys the
        # programs stored per model structure (`flexlink.programs`)
        cls = type(self)
        return f"{cls.__module__}.{cls.__qualname__}({vars(self)!r})"

    # --- meshing and data ------------------------------------------------------------------
    def mesh(self, n_elem: int) -> tuple[np.ndarray, np.ndarray]:
        """(ξ (n_nodes,) node positions along the link as fractions of its length, ascending;
        connectivity (n_elem, nodes_per_element) local node indices). Default: equal elements,
        `nodes_per_element` equally spaced nodes each, end nodes shared."""
        m = self.nodes_per_element - 1
        n_nodes = n_elem * m + 1
        conn = np.arange(n_elem)[:, None] * m + np.arange(m + 1)[None, :]
        return np.linspace(0.0, 1.0, n_nodes), conn

    @abc.abstractmethod
    def element_data(self, link, x_nodes, conn):
        """The Data of the link's elements (leading axis n_elem), traceable in the link's
        values. link: the `ElasticLink`; x_nodes (n_nodes, d) undeformed link-frame node
        positions (traced when the length is); conn (n_elem, nodes_per_element)."""

    def fixed_dofs(self, n_nodes: int, reference: str) -> set[int]:
        """Local node-DOF slots (node · dofs_per_node + dof) that the link's reference condition
        removes: 'tangent' (the root node fixed in the link frame) or 'chord' (root position and
        the tip's transverse displacement)."""
        d = self.dofs_per_node
        if reference == "tangent":
            return set(range(d))
        return {0, 1, d * (n_nodes - 1) + 1}

    # --- one-element kernels ---------------------------------------------------------------
    @abc.abstractmethod
    def residual(self, data, R, tw, twr, u, ud, udd, gravity, formulation: str):
        """(f_tw (n_tw,), f_u (n_e_dof,)): −(F* + F) of one element conjugate to the body
        twist and to its nodal coordinates."""

    def constants(self, data):
        """The element constants of `forces` (a pytree of arrays with a leading element
        axis, or None), from the family's Data: shape functions and their derivatives at the
        Gauss points, section and inertia integrals. Computed from the traced Data at the
        entry of every stored program, outside its loops (`flexlink.model.derived`), so they
        follow the parameters (sweeps, gradients). Default: None."""
        return None

    def forces(self, data, const, R, tw, twr, u, ud, udd, gravity, formulation: str):
        """`residual` of one element from its data and its `constants` (one element of
        each): (f_tw (n_tw,), f_u (n_e_dof,)). Default: `residual`."""
        return self.residual(data, R, tw, twr, u, ud, udd, gravity, formulation)

    def rescaled_nodes(self, nodes):
        """The nodal coordinates (n_nodes, dofs_per_node) of the same configuration with
        rotation coordinates brought into range (a rotation vector past π replaced by its
        equivalent; between static load steps). Default: unchanged."""
        return nodes

    @abc.abstractmethod
    def strain_energy(self, data, u, formulation: str):
        """Strain energy of one element [J]."""

    @abc.abstractmethod
    def kinetic_energy(self, data, R, tw, u, ud):
        """Kinetic energy of one element [J]."""

    @abc.abstractmethod
    def gravity_potential(self, data, R, p, u, gravity):
        """Potential of gravity of one element [J] (body frame origin p (d,))."""

    @abc.abstractmethod
    def node_frame(self, x, u_node) -> Frame:
        """Link-frame pose of a deformed node: undeformed position x (d,) and its coordinates
        u_node (dofs_per_node,)."""

    @abc.abstractmethod
    def section_outputs(self, data, u, formulation: str) -> dict:
        """{name: values (k,)} of one element, described by `section_info`."""

    @abc.abstractmethod
    def centerline(self, data, u, xi):
        """Link-frame position (d,) of the deformed element's axis at ξ ∈ [0, 1]."""


FAMILIES: dict[str, LinkFamily] = {}


def register_family(family: LinkFamily) -> LinkFamily:
    """Make an element family available to `ElasticLink(beam=family.name)` (one line in the
    family's module). Returns the family."""
    if not isinstance(family, LinkFamily):
        raise TypeError("register an instance of a LinkFamily subclass")
    FAMILIES[family.name] = family
    note_code(type(family))
    return family


def family(name: str) -> LinkFamily:
    """The registered family called `name` (KeyError listing the known ones)."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise KeyError(f"no element family {name!r}; known: {', '.join(FAMILIES)}") from None


def formulated_forces(inertia, elastic, u, ud, udd, formulation: str):
    """−(F* + F) of one element in a formulation: inertia(u, u̇, ü) → (f_tw, f_u), linearized
    in (u, u̇, ü) about zero for 'simplified' (eq 19), plus elastic(u, u̇, geometric) (f_u),
    with the Green–Lagrange terms dropped for 'linear'."""
    if formulation == "simplified":
        zero = jnp.zeros_like(u)
        f0, df = jax.jvp(inertia, (zero, zero, zero), (u, ud, udd))
        f_tw, f_u = f0[0] + df[0], f0[1] + df[1]
    else:
        f_tw, f_u = inertia(u, ud, udd)
    return f_tw, f_u + elastic(u, ud, formulation != "linear")


def family_for(beam: str, dim: int) -> LinkFamily | None:
    """The registered family that meshes a link with `ElasticLink.beam = beam` in a mechanism
    of dimension `dim`: the family of that name if it is of that dimension, in space else the
    spatial family whose `planar_twin` is `beam`; None if there is none."""
    fam = FAMILIES.get(beam)
    if fam is not None and fam.dim == dim:
        return fam
    if dim == 3 and fam is not None:
        return next((f for f in FAMILIES.values() if f.dim == 3 and f.planar_twin == beam),
                    None)
    return None


def families_of(dim: int) -> list[str]:
    """The `beam` names a link in a mechanism of dimension `dim` may give."""
    return [n for n in FAMILIES if family_for(n, dim) is not None]


def rigid_motion_acceleration(R, tw, twr, s, sd, sdd):
    """Ground-frame acceleration of a point at link-frame position s (…, d) moving with link
    velocity sd and acceleration sdd in a body frame with rotation R, twist tw = (v, ω) and its
    rate twr = (a, α) (eq 14):  a + α × Rs + ω × (ω × Rs) + 2 ω × R ṡ + R s̈."""
    d = R.shape[0]
    w, al = tw[d:], twr[d:]
    r, rd = mv(R, s), mv(R, sd)
    return (twr[..., :d] + cross(al, r) + cross(w, cross(w, r)) + 2.0 * cross(w, rd)
            + mv(R, sdd))


def rigid_motion_velocity(R, tw, s, sd):
    """Ground-frame velocity v + ω × Rs + R ṡ of link-frame points s (…, d) moving with link
    velocity sd in a body frame with rotation R and twist tw = (v, ω)."""
    d = R.shape[0]
    return tw[..., :d] + cross(tw[d:], mv(R, s)) + mv(R, sd)


def twist_forces(R, s, weighted):
    """Forces conjugate to the body twist of point loads `weighted` (…, d) acting at link-frame
    points s (…, d): (Σ f, Σ Rs × f) as one (n_tw,) vector (Kane's partial velocities
    ∂Ṙ/∂v = I, ∂Ṙ/∂ω = −hat(Rs))."""
    return jnp.concatenate([jnp.sum(weighted, axis=0),
                            jnp.sum(moment(mv(R, s), weighted), axis=0)])
