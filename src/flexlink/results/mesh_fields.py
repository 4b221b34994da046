"""Displacement and stress fields of meshed (plane-stress) links over time, and their envelope.

Per meshed link (`flexlink.meshed_link.MeshedLink`) and saved time:

- the nodal displacement field u (n_t, n_nodes, 2) [m] of the mesh nodes in the link frame
  (the elastic coordinates; mesh node k is the link's local node k + 1, local node 0 being the
  link frame's origin, which no element uses and which is left out here);
- the Cauchy stresses (σ_xx, σ_yy, σ_xy) [Pa] in the link frame at the Gauss points of every
  element (`flexlink.elements.plane_stress.gauss_stresses`), extrapolated to the element's
  nodes by the least-squares fit of the element's polynomial space
  (`flexlink.elements.isoparametric.node_extrapolation`) and averaged over the elements that
  share a node (unweighted); the nodal von Mises stress is that of the averaged components
  (σ_vm = √(σ_xx² − σ_xx σ_yy + σ_yy² + 3 σ_xy²), plane stress);
- per element the largest von Mises stress at its Gauss points (the family's
  ``von_mises`` section output), and its envelope: the maximum over the run per element, with
  the time it occurs.

Results-file variables (`mesh_variables`, dimensions ``<link>_mesh_node``, ``<link>_element``
(``<link>_mesh_element`` for a reduced link), ``<link>_element_node``, ``xy``): ``<link>_mesh_x0``/``_mesh_y0`` (undeformed node positions,
link frame), ``<link>_mesh_cells`` (element, element_node) 0-based mesh node numbers in Gmsh's
node order (attribute ``kind``), ``<link>_mesh_displacement`` (time, mesh_node, xy),
``<link>_nodal_sigma_xx``/``_yy``/``_xy`` and ``<link>_nodal_von_mises`` (time, mesh_node),
``<link>_von_mises_envelope`` and ``<link>_von_mises_envelope_time`` (element).

A reduced meshed link (`flexlink.elements.reduced`) has the same fields, recovered on its full
mesh from its coordinates, u = Φ q (the mesh from the `Mechanism` passed to `to_dataset`).
"""
from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..programs import stored
from ..kane.kinematics import nodal_vectors

STRESSES = ("sigma_xx", "sigma_yy", "sigma_xy")
_LONG = {"sigma_xx": "Cauchy stress xx", "sigma_yy": "Cauchy stress yy",
         "sigma_xy": "Cauchy shear stress xy"}


@dataclass
class MeshField:
    """Fields of one meshed link over n_t saved times (module doc). kind: the element kind
    (tri3, tri6, quad4, quad8, quad9); points (n, 2) undeformed mesh nodes, link frame [m];
    cells (n_e, k) 0-based mesh node numbers (Gmsh order); displacement (n_t, n, 2) [m];
    nodal_stress (n_t, n, 3) [Pa] (σ_xx, σ_yy, σ_xy), link frame; element_von_mises
    (n_t, n_e) [Pa] the largest at the Gauss points (None without stresses)."""

    link: str
    kind: str
    points: np.ndarray
    cells: np.ndarray
    displacement: np.ndarray
    nodal_stress: np.ndarray | None = None
    element_von_mises: np.ndarray | None = None

    @property
    def nodal_von_mises(self) -> np.ndarray | None:
        """Von Mises stress (n_t, n) [Pa] of the averaged nodal stresses."""
        return None if self.nodal_stress is None else von_mises_np(self.nodal_stress)

    def envelope(self, t=None) -> dict | None:
        """Max over time of the element von Mises stress: {'per_element' (n_e,) [Pa],
        'time_index' (n_e,), 'time' (n_e,) [s] (None without t), 'peak' [Pa], 'element',
        'peak_time_index', 'peak_time' [s]} (None without stresses)."""
        v = self.element_von_mises
        if v is None or v.shape[0] == 0:
            return None
        it = np.argmax(v, axis=0)
        per = v[it, np.arange(v.shape[1])]
        e = int(np.argmax(per))
        tt = None if t is None else np.asarray(t, dtype=float)
        return {"per_element": per, "time_index": it,
                "time": None if tt is None else tt[it], "peak": float(per[e]), "element": e,
                "peak_time_index": int(it[e]),
                "peak_time": None if tt is None else float(tt[it[e]])}


def von_mises_np(sig) -> np.ndarray:
    """Von Mises stress [Pa] of plane-stress states (…, 3) = (σ_xx, σ_yy, σ_xy) [Pa]."""
    sx, sy, txy = sig[..., 0], sig[..., 1], sig[..., 2]
    return np.sqrt(np.maximum(sx**2 - sx * sy + sy**2 + 3.0 * txy**2, 0.0))


def is_full_mesh(model, lt) -> bool:
    """True for a meshed link whose elements are the plane-stress family's (not reduced)."""
    return bool(getattr(lt, "meshed", False)) and not getattr(lt, "full_nodes", 0) and \
        getattr(model.top.families[lt.family].kernel, "meshed", False)


def meshed_links(model) -> list:
    """The `LinkTop`s of the model's full (not reduced) meshed links."""
    return [lt for lt in model.top.links if is_full_mesh(model, lt)]


@stored("mesh_gauss_stresses", states=("q_hist",))
def _gauss_stresses(model, q_hist, f: int):
    """(n_s, n_e, g, c) Cauchy stresses at the Gauss points of family f's elements (c = 3
    for plane stress, 6 for a solid family, `flexlink.elements.solid`)."""
    from ..elements.plane_stress import gauss_stresses
    from ..elements.solid import SolidFamily, gauss_stresses as solid_stresses
    ft = model.top.families[f]
    fam, geo = ft.kernel, model.top.formulation != "linear"
    stresses = solid_stresses if isinstance(fam, SolidFamily) else gauss_stresses
    dofs = ft.elem_dof_array()

    def at_q(q):
        ue = nodal_vectors(model, q)[f].reshape(-1)[dofs]
        return jax.vmap(lambda el, u: stresses(fam.constants(el), u, geometric=geo))(
            model.p.elements[f], ue)

    return jax.vmap(at_q)(q_hist)


@stored("mesh_nodal_displacements", states=("q_hist",))
def _nodal(model, q_hist, f: int):
    """(n_s, n_nodes_f, 2) nodal elastic coordinates of family f."""
    return jax.vmap(lambda q: nodal_vectors(model, q)[f])(q_hist)


def nodal_average(kind: str, cells, n_nodes: int, gauss, E=None) -> np.ndarray:
    """Nodal values (n_t, n_nodes, c) from Gauss-point values gauss (n_t, n_e, g, c): each
    element's values extrapolated to its nodes by E (k, g) (default: the plane kind's
    `node_extrapolation`), then averaged over the elements sharing each node (nodes no
    element uses: NaN)."""
    if E is None:
        from ..elements.isoparametric import node_extrapolation
        E = node_extrapolation(kind)                             # (k, g)
    per = np.einsum("kg,tegc->tekc", E, gauss)                   # (n_t, n_e, k, c)
    out = np.zeros((gauss.shape[0], n_nodes, gauss.shape[-1]))
    flat = np.asarray(cells).reshape(-1)
    np.add.at(out, (slice(None), flat), per.reshape(gauss.shape[0], -1, gauss.shape[-1]))
    cnt = np.bincount(flat, minlength=n_nodes).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return out / np.where(cnt > 0, cnt, np.nan)[None, :, None]


def reduced_meshed_links(model, mechanism, dim: int = 2) -> list:
    """(LinkTop, MeshedLink) of the model's reduced meshed links of dimension `dim` (2:
    plane-stress meshes, 3: solid ones; their mesh from the mechanism; [] without one)."""
    from ..meshed_link import MeshedLink
    if mechanism is None:
        return []
    items = {lk.name: lk for lk in mechanism.of_type(MeshedLink)}
    return [(lt, items[lt.name]) for lt in model.top.links
            if getattr(lt, "meshed", False) and getattr(lt, "full_nodes", 0)
            and lt.name in items and model.top.families[lt.family].kernel.dim == dim]


@stored("mesh_reduced_recovery", states=("q_hist",))
def _recovered(model, q_hist, f: int, e: int, node0: int, n_nodes: int, data, conn,
               stresses: bool):
    """Full nodal displacements (n_s, n_full_nodes, d) u = Φ q of reduced element e of family
    f (d the base family's DOFs per node), and (with `stresses`) the Cauchy stresses
    (n_s, n_e, g, c) of the base elements `data` (connectivity conn over the full link's
    local nodes; c = 3 plane stress, 6 solid)."""
    from ..elements.family import FAMILIES
    from ..elements.plane_stress import gauss_stresses
    from ..elements.solid import SolidFamily, gauss_stresses as solid_stresses
    ft = model.top.families[f]
    fam, geo = ft.kernel, model.top.formulation != "linear"
    base = FAMILIES[fam.base]
    fn = solid_stresses if isinstance(base, SolidFamily) else gauss_stresses
    d = base.dofs_per_node
    from ..elements.reduced_rim import recovered
    el = jax.tree_util.tree_map(lambda a: a[e], model.p.elements[f])
    dofs = (d * conn[:, :, None] + np.arange(d)[None, None, :]).reshape(conn.shape[0], -1)

    def at_q(q):
        u = nodal_vectors(model, q)[f][node0:node0 + n_nodes].reshape(-1)
        full = recovered(el, fam._q(u), geo)          # u = Φ q (rigid sets exact)
        if not stresses:
            return full.reshape(-1, d), jnp.zeros((0,))
        sig = jax.vmap(lambda el, ue: fn(base.constants(el), ue, geometric=geo))(
            data, full[dofs])
        return full.reshape(-1, d), sig

    return jax.vmap(at_q)(q_hist)


def _reduced_field(model, q_hist, lt, link, stresses: bool) -> MeshField:
    """The recovered `MeshField` of a reduced meshed link (u = Φ q on its full mesh)."""
    from ..elements.family import FAMILIES
    from ..elements.plane_stress import von_mises
    from ..model.meshed_plan import meshed_layout, meshed_positions
    base = FAMILIES[link.family_name()]
    _, conn, _ = meshed_layout(link)
    x = np.asarray(meshed_positions(np, link))
    stresses = stresses and not link.imported()     # an imported body has no elements' data
    data = base.element_data(link, x, conn) if stresses else None
    u, g = _recovered(model, q_hist, lt.family, lt.elem0, lt.node0, lt.n_nodes, data,
                      np.asarray(conn), stresses)
    mf = MeshField(lt.name, base.kind, x[1:], np.asarray(conn) - 1,
                   np.asarray(u)[:, 1:len(x)])            # the mesh nodes (no virtual P)
    if stresses:
        g = np.asarray(g)
        mf.nodal_stress = nodal_average(mf.kind, mf.cells, x.shape[0] - 1, g)
        mf.element_von_mises = np.asarray(jnp.max(von_mises(jnp.asarray(g)), axis=-1))
    return mf


def mesh_fields(model, q_hist, stresses: bool = True,
                mechanism=None) -> dict[str, MeshField]:
    """{link name: `MeshField`} of every meshed link for the saved coordinates q_hist
    (n_s, n_full); with `stresses`, the nodal and element stresses too. Reduced meshed links
    (their mesh from `mechanism`, else left out) by recovery u = Φ q on the full mesh."""
    from ..elements.plane_stress import von_mises
    q_hist = jnp.atleast_2d(jnp.asarray(q_hist, dtype=float))
    out, cache = {}, {}
    for lt, link in reduced_meshed_links(model, mechanism):
        out[lt.name] = _reduced_field(model, q_hist, lt, link, stresses)
    for lt in meshed_links(model):
        f = lt.family
        ft = model.top.families[f]
        if f not in cache:
            g = np.asarray(_gauss_stresses(model, q_hist, f)) if stresses else None
            cache[f] = (np.asarray(_nodal(model, q_hist, f)), g)
        u, g = cache[f]
        el = slice(lt.elem0, lt.elem0 + lt.n_elem)
        cells = np.asarray(ft.elem_nodes, dtype=np.int64)[el] - lt.node0 - 1
        n = lt.n_nodes - 1
        pts = np.asarray(model.p.node_pos[f])[lt.node0 + 1:lt.node0 + lt.n_nodes, :2]
        disp = u[:, lt.node0 + 1:lt.node0 + lt.n_nodes, :2]
        mf = MeshField(lt.name, ft.kernel.kind, pts, cells, disp)
        if g is not None:
            ge = g[:, el]
            mf.nodal_stress = nodal_average(mf.kind, cells, n, ge)
            mf.element_von_mises = np.asarray(jnp.max(von_mises(jnp.asarray(ge)), axis=-1))
        out[lt.name] = mf
    return out


def mesh_variables(model, q_hist, t, stresses: bool = True,
                   mechanism=None) -> tuple[dict, dict]:
    """(coordinates, data variables) of the meshed links' fields (module doc) for the saved
    coordinates q_hist (n_s, n_full) at times t (n_s,) [s], to merge into the results
    Dataset; ({}, {}) without meshed links. A reduced meshed link (its mesh from `mechanism`)
    also gets ``<link>_von_mises`` (time, element), which its family does not output."""
    import xarray as xr

    fields = (mesh_fields(model, q_hist, stresses, mechanism)
              if meshed_links(model) or reduced_meshed_links(model, mechanism) else {})
    reduced = {lt.name for lt, _ in reduced_meshed_links(model, mechanism)}
    imported = {lt.name for lt, lk in reduced_meshed_links(model, mechanism) if lk.imported()}
    coords, dv = {}, {}
    if fields:
        coords["xy"] = ("xy", np.asarray(["x", "y"]), {"long_name": "in-plane component "
                                                       "(link frame)"})

    def da(v, dims, units, long, **extra):
        return xr.DataArray(np.asarray(v), dims=dims,
                            attrs={"units": units, "long_name": long, **extra})

    for name, mf in fields.items():
        node, en = f"{name}_mesh_node", f"{name}_element_node"
        elem = f"{name}_mesh_element" if name in reduced else f"{name}_element"
        coords[node] = (node, np.arange(mf.points.shape[0]),
                        {"long_name": f"mesh node of {name} (link node - 1)"})
        coords[f"{name}_mesh_x0"] = (node, mf.points[:, 0], {
            "units": "m", "long_name": f"undeformed x of the {name} mesh nodes, link frame"})
        coords[f"{name}_mesh_y0"] = (node, mf.points[:, 1], {
            "units": "m", "long_name": f"undeformed y of the {name} mesh nodes, link frame"})
        dv[f"{name}_mesh_cells"] = da(mf.cells.astype(np.int32), (elem, en), "1",
                                      f"mesh nodes of the {name} elements (0-based, Gmsh "
                                      "order: corners counter-clockwise, mid-side nodes, "
                                      "centre)", kind=mf.kind)
        dv[f"{name}_mesh_displacement"] = da(mf.displacement, ("time", node, "xy"), "m",
                                             f"elastic displacement of the {name} mesh nodes, "
                                             "link frame",
                                             **({"imported": 1} if name in imported else {}))
        if mf.nodal_stress is None:
            continue
        if name in reduced:
            dv[f"{name}_von_mises"] = da(mf.element_von_mises, ("time", elem), "Pa",
                                         "largest von Mises stress at the Gauss points of "
                                         f"each {name} element (recovered u = Φ q)")
        how = ("at the mesh nodes (Gauss points extrapolated, averaged over the elements "
               "sharing a node), link frame")
        for k, s in enumerate(STRESSES):
            dv[f"{name}_nodal_{s}"] = da(mf.nodal_stress[..., k], ("time", node), "Pa",
                                         f"{_LONG[s]} of {name} {how}")
        dv[f"{name}_nodal_von_mises"] = da(mf.nodal_von_mises, ("time", node), "Pa",
                                           f"von Mises stress of {name} {how}")
        env = mf.envelope(t)
        if env is not None:
            dv[f"{name}_von_mises_envelope"] = da(
                env["per_element"], (elem,), "Pa", f"envelope over time of the largest von "
                f"Mises stress at the Gauss points of each {name} element",
                peak=env["peak"], peak_element=env["element"], peak_time=env["peak_time"])
            dv[f"{name}_von_mises_envelope_time"] = da(
                env["time"], (elem,), "s", f"time of the envelope value of each {name} "
                "element")
    return coords, dv
