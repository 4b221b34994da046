"""Stress fields of solid meshed links (`flexlink.elements.solid`), full or reduced, in spatial
results, and their cells for the VTU files (`flexlink.io.vtk`).

Per solid meshed link and saved time, next to the family's per-node positions and
displacements (``<link>_x``, ``<link>_displacement_x``, ... over ``<link>_node``, node 0 the
link frame's origin) and per-element outputs:

- ``<link>_mesh_cells`` (``<link>_element``, ``<link>_element_node``): the elements' nodes as
  0-based mesh node numbers (local node − 1) in meshio's (VTK's) node order, attribute
  ``kind`` (hex8, hex20, tet4, tet10);
- ``<link>_nodal_sigma_xx`` … ``_sigma_xy`` (the six Cauchy stress components, link frame) and
  ``<link>_nodal_von_mises`` (time, ``<link>_mesh_node``) [Pa]: the Gauss-point stresses
  (`flexlink.elements.solid.gauss_stresses`) extrapolated to each element's nodes by the
  least-squares fit of its linear space (`isoparametric3d.node_extrapolation`) and averaged
  over the elements sharing a node; the von Mises stress of the averaged components;
- ``<link>_von_mises_envelope`` and ``_envelope_time`` (``<link>_element``): the largest von
  Mises stress at an element's Gauss points over the run, and when.
"""
from __future__ import annotations

import numpy as np

from .mesh_fields import _gauss_stresses, _recovered, nodal_average, reduced_meshed_links

#: the six stress components, Voigt order of `flexlink.elements.solid`
SOLID_STRESSES = ("sigma_xx", "sigma_yy", "sigma_zz", "sigma_yz", "sigma_zx", "sigma_xy")
#: meshio's cell types of the solid kinds (their node order is flexlink's)
SOLID_MESHIO_TYPES = {"hex8": "hexahedron", "hex20": "hexahedron20", "tet4": "tetra",
                      "tet10": "tetra10"}


def solid_links(model) -> list:
    """The `LinkTop`s of the model's full solid meshed links."""
    from ..elements.solid import SolidFamily
    return [lt for lt in model.top.links if getattr(lt, "meshed", False)
            and not getattr(lt, "full_nodes", 0)
            and isinstance(model.top.families[lt.family].kernel, SolidFamily)]


def _von_mises(sig) -> np.ndarray:
    sx, sy, sz = sig[..., 0], sig[..., 1], sig[..., 2]
    j2 = 0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2) + 3.0 * (
        sig[..., 3] ** 2 + sig[..., 4] ** 2 + sig[..., 5] ** 2)
    return np.sqrt(np.maximum(j2, 0.0))


def nodal_average3d(kind: str, cells, n_nodes: int, gauss) -> np.ndarray:
    """Nodal values (n_t, n_nodes, c) from Gauss-point values (n_t, n_e, g, c): extrapolated
    per element (`isoparametric3d.node_extrapolation`; element means for another rule than
    the default), averaged over the elements sharing a node (NaN at a node no element
    uses; `flexlink.results.mesh_fields.nodal_average`)."""
    from ..elements.isoparametric3d import node_extrapolation
    E = node_extrapolation(kind)
    if E.shape[1] != gauss.shape[2]:
        E = np.full((E.shape[0], gauss.shape[2]), 1.0 / gauss.shape[2])
    return nodal_average(kind, cells, n_nodes, gauss, E)


def _full_links(model, q_hist, stresses: bool):
    """(name, kind, cells (n_e, k), n mesh nodes, Gauss stresses (n_s, n_e, g, 6) or None,
    None) of every full solid meshed link."""
    cache = {}
    for lt in solid_links(model):
        ft = model.top.families[lt.family]
        el = slice(lt.elem0, lt.elem0 + lt.n_elem)
        cells = np.asarray(ft.elem_nodes, dtype=np.int64)[el] - lt.node0 - 1
        g = None
        if stresses:
            if lt.family not in cache:
                cache[lt.family] = np.asarray(_gauss_stresses(model, q_hist, lt.family))
            g = cache[lt.family][:, el]
        yield lt.name, ft.kernel.kind, cells, lt.n_nodes - 1, g, None


def _reduced_links(model, q_hist, stresses: bool, mechanism):
    """As `_full_links` for the reduced solid meshed links (their mesh from `mechanism`), the
    fields recovered on the full mesh (u = Φ q, `flexlink.results.mesh_fields`); the last
    item (x0 (n, 3) [m] undeformed mesh nodes, u (n_s, n, 3) [m] their displacements, both
    in the link frame)."""
    from ..elements.family import FAMILIES
    from ..model.meshed_plan import meshed_layout, meshed_positions
    for lt, link in reduced_meshed_links(model, mechanism, dim=3):
        base = FAMILIES[link.family_name()]
        _, conn, _ = meshed_layout(link)
        x = np.asarray(meshed_positions(np, link))
        data = base.element_data(link, x, conn) if stresses else None
        u, g = _recovered(model, q_hist, lt.family, lt.elem0, lt.node0, lt.n_nodes, data,
                          np.asarray(conn), stresses)
        n = x.shape[0] - 1
        yield (lt.name, base.kind, np.asarray(conn) - 1, n,
               np.asarray(g) if stresses else None, (x[1:], np.asarray(u)[:, 1:n + 1]))


def solid_variables(model, q_hist, t, stresses: bool = True,
                    mechanism=None) -> tuple[dict, dict]:
    """(coordinates, data variables) of the solid meshed links (module doc) for the saved
    coordinates q_hist (n_s, n_full) at times t (n_s,) [s]; ({}, {}) without them. Reduced
    solid links (their mesh from `mechanism`, else left out) get the same fields recovered
    on their full mesh, over ``<link>_mesh_element``, and ``<link>_mesh_x0`` … ``_z0``
    (undeformed mesh nodes) and ``<link>_mesh_displacement_x`` … ``_z`` (time, mesh node)
    [m], link frame."""
    import xarray as xr

    q_hist = np.atleast_2d(np.asarray(q_hist, dtype=float))
    coords, dv = {}, {}
    for name, kind, cells, n, g, rec in [*_full_links(model, q_hist, stresses),
                                         *_reduced_links(model, q_hist, stresses, mechanism)]:
        node = f"{name}_mesh_node"
        elem = f"{name}_element" if rec is None else f"{name}_mesh_element"
        coords[node] = (node, np.arange(n), {"long_name": f"mesh node of {name} (link node "
                                                          "- 1)"})
        dv[f"{name}_mesh_cells"] = xr.DataArray(
            cells.astype(np.int32), dims=(elem, f"{name}_element_node"),
            attrs={"units": "1", "kind": kind, "long_name": f"mesh nodes of the {name} "
                   "elements (0-based, meshio's / VTK's node order)"})
        if rec is not None:
            for k, a in enumerate("xyz"):
                coords[f"{name}_mesh_{a}0"] = (node, rec[0][:, k], {
                    "units": "m", "long_name": f"undeformed {a} of the {name} mesh nodes, "
                    "link frame"})
                dv[f"{name}_mesh_displacement_{a}"] = xr.DataArray(
                    rec[1][..., k], dims=("time", node), attrs={
                        "units": "m", "long_name": f"elastic displacement {a} of the {name} "
                        "mesh nodes (recovered u = Φ q), link frame"})
        if g is None:
            continue
        nodal = nodal_average3d(kind, cells, n, g)
        how = ("at the mesh nodes (Gauss points extrapolated, averaged over the elements "
               "sharing a node), link frame")
        for k, s in enumerate(SOLID_STRESSES):
            dv[f"{name}_nodal_{s}"] = xr.DataArray(nodal[..., k], dims=("time", node), attrs={
                "units": "Pa", "long_name": f"Cauchy stress {s[6:]} of {name} {how}"})
        dv[f"{name}_nodal_von_mises"] = xr.DataArray(
            _von_mises(nodal), dims=("time", node),
            attrs={"units": "Pa", "long_name": f"von Mises stress of {name} {how}"})
        vm = _von_mises(g).max(axis=-1)                          # (n_t, n_e)
        it = np.argmax(vm, axis=0)
        env = vm[it, np.arange(vm.shape[1])]
        e = int(np.argmax(env))
        dv[f"{name}_von_mises_envelope"] = xr.DataArray(
            env, dims=(elem,),
            attrs={"units": "Pa", "long_name": f"largest von Mises stress over the run at "
                   f"the Gauss points of each {name} element", "peak": float(env[e]),
                   "peak_element": e, "peak_time": float(np.asarray(t, dtype=float)[it[e]])})
        dv[f"{name}_von_mises_envelope_time"] = xr.DataArray(
            np.asarray(t, dtype=float)[it], dims=(elem,),
            attrs={"units": "s", "long_name": f"when each {name} element's envelope occurs"})
    return coords, dv
