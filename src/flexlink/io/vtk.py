"""VTK export of a results Dataset: one VTU file per saved time (meshio) + a PVD time series
(open the .pvd in ParaView), each file written atomically. Positions as in the pictures
(`flexlink.viz.geometry`). Beams are polylines through their nodes; a meshed link is its mesh
(triangle, triangle6, quad, quad8, quad9 cells, Gmsh's node order = VTK's) in the ground frame,
with point data ``displacement`` (ground frame), the nodal stresses ``sigma_xx``,
``sigma_yy``, ``sigma_xy`` and ``von_mises`` [Pa] (link frame; `flexlink.results.mesh_fields`)
and cell data ``von_mises`` (the largest at each element's Gauss points; NaN on beam lines)."""
from __future__ import annotations

import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..runtime import write_atomic
from ..viz.geometry import (apply, body_frames, check_drawable, magnified_nodes,
                            resolve_scale)


def _frames(ds, idx, scale: float):
    """Per saved time in idx: (points (n, 3), cells {"line": (m, 2), "vertex": (k, 1)}, point
    data). Points: the link nodes and the rigid-body outline points, placed as the pictures
    place them (`flexlink.viz.geometry`, deformation magnified by `scale`; 1: true positions);
    point data: the true elastic displacement in ground, the body index and, where the
    results carry them, the section results at the nodes."""
    check_drawable(ds)
    if "body_rotation" in ds:
        yield from _frames3d(ds, idx)
        return
    scale = resolve_scale(ds, scale)
    idx = np.asarray(idx, dtype=int)
    frames = body_frames(ds, idx, scale)
    pts, lines, verts, disp, body, blocks = [], [], [], [], [], []
    stress = {"bending_moment": [], "sigma_top": [], "sigma_bottom": [], "sigma_xx": [],
              "sigma_yy": [], "sigma_xy": [], "von_mises": []}
    n0 = 0
    for b, (name, kind) in enumerate(zip(ds["body"].values, ds["body_kind"].values)):
        name = str(name)
        if str(kind) == "link" and f"{name}_mesh_cells" in ds:
            xy, d, fields, block = _mesh_link(ds, name, idx, scale, frames[:, b], n0)
            n = xy.shape[1]
            disp.append(d)
            blocks.append(block)
            for k in stress:
                stress[k].append(fields.get(k, np.full((idx.size, n), np.nan)))
        elif str(kind) == "link":
            xy = apply(frames[:, b], magnified_nodes(ds, name, idx, scale)[..., :2])
            n = xy.shape[1]
            lines.extend((n0 + k, n0 + k + 1) for k in range(n - 1))
            pose = ds[f"{name}_pose"].values[idx]
            u = ds[f"{name}_node_pose"].values[idx] - ds[f"{name}_node_pose0"].values
            c, s = np.cos(pose[:, 2:3]), np.sin(pose[:, 2:3])
            disp.append(np.stack([c * u[..., 0] - s * u[..., 1], s * u[..., 0] + c * u[..., 1],
                                  np.zeros(u.shape[:2])], -1))
            for k in stress:
                v = f"{name}_{k}"
                ok = v in ds and ds[v].dims == ("time", f"{name}_node")
                stress[k].append(ds[v].values[idx] if ok else np.full((idx.size, n), np.nan))
        else:
            ol = np.stack([ds[f"{name}_outline_x"].values, ds[f"{name}_outline_y"].values], -1)
            xy = apply(frames[:, b], np.broadcast_to(ol, (idx.size,) + ol.shape))
            n = xy.shape[1]
            if n == 1:
                verts.append((n0,))
            lines.extend((n0 + k, n0 + k + 1) for k in range(n - 1))
            disp.append(np.zeros((idx.size, n, 3)))
            for k in stress:
                stress[k].append(np.full((idx.size, n), np.nan))
        pts.append(xy)
        body.extend([b] * n)
        n0 += n
    cells = [("line", np.asarray(lines, dtype=int).reshape(-1, 2), None),
             ("vertex", np.asarray(verts, dtype=int).reshape(-1, 1), None)] + blocks
    cells = [c for c in cells if len(c[1])]
    p = np.concatenate(pts, axis=1) if pts else np.zeros((idx.size, 0, 2))
    p = np.concatenate([p, np.zeros(p.shape[:2] + (1,))], axis=-1)
    d = np.concatenate(disp, axis=1) if disp else np.zeros((idx.size, 0, 3))
    st = {k: np.concatenate(v, axis=1) for k, v in stress.items() if v}
    for f in range(idx.size):
        pd = {"displacement": d[f], "body_id": np.asarray(body, dtype=float)}
        for k, v in st.items():
            if not np.all(np.isnan(v[f])):
                pd[k] = v[f]
        cd = ({"von_mises": [np.full(len(c), np.nan) if v is None else v[f]
                             for _, c, v in cells]} if blocks else {})
        yield p[f], [(k, c) for k, c, _ in cells], pd, cd


#: meshio's cell type of each plane element kind (Gmsh's node order is meshio's and VTK's)
MESHIO_TYPES = {"tri3": "triangle", "tri6": "triangle6", "quad4": "quad", "quad8": "quad8",
                "quad9": "quad9"}


def _mesh_link(ds, name, idx, scale, frame, n0):
    """A meshed link in the VTU frames: (ground points (n_f, n, 2) of its mesh nodes, placed
    as the pictures place them; their true elastic displacement in ground (n_f, n, 3); point
    fields {name: (n_f, n)} of the nodal stresses [Pa] (link frame); the cell block (meshio
    type, connectivity offset by n0, element von Mises (n_f, n_e) [Pa] or None))."""
    u = ds[f"{name}_mesh_displacement"].values[idx]
    x0 = np.stack([ds[f"{name}_mesh_x0"].values, ds[f"{name}_mesh_y0"].values], -1)
    xy = apply(frame, x0 + scale * u)        # = its magnified node frames (also if reduced)
    pose = ds[f"{name}_pose"].values[idx]
    c, s = np.cos(pose[:, 2:3]), np.sin(pose[:, 2:3])
    d = np.stack([c * u[..., 0] - s * u[..., 1], s * u[..., 0] + c * u[..., 1],
                  np.zeros(u.shape[:2])], -1)
    fields = {k: ds[f"{name}_nodal_{k}"].values[idx]
              for k in ("sigma_xx", "sigma_yy", "sigma_xy", "von_mises")
              if f"{name}_nodal_{k}" in ds}
    cv = ds[f"{name}_mesh_cells"]
    vm = ds[f"{name}_von_mises"].values[idx] if f"{name}_von_mises" in ds else None
    block = (MESHIO_TYPES[str(cv.attrs["kind"])], np.asarray(cv.values, dtype=int) + n0, vm)
    return xy, d, fields, block


def _frames3d(ds, idx):
    """`_frames` of a spatial file (`flexlink.viz.geometry3d`): per body its drawn polyline in
    3D (a line cell per segment, NaN breaks kept out), the joint places as vertices, the
    visuals' triangles as triangle cells (three points each); point data
    ``body_id`` (−1: a joint place), ``velocity`` [m/s] (rigid motion of the body, zero at joint
    places) and a zero ``displacement`` (rigid); a solid meshed link as its deformed cells
    (hexahedron, tetra, ...), its nodes' elastic ``displacement`` in ground and the nodal
    stresses (``sigma_xx`` … ``von_mises`` [Pa], link frame; NaN at the other points)."""
    from ..viz.geometry3d import scene3d

    idx = np.asarray(idx, dtype=int)
    sc = scene3d(ds, idx)
    v = {str(n): b for b, n in enumerate(ds["body"].values)}
    solid = [n for n in v if f"{n}_mesh_cells" in ds
             and (f"{n}_z" in ds or f"{n}_mesh_displacement_z" in ds)]
    vel = np.stack([ds[f"{sh.name}_velocity"].values[idx] if f"{sh.name}_velocity" in ds
                    else np.zeros((idx.size, 3)) for sh in sc.shapes], 1) if sc.shapes else None
    w = np.stack([ds[f"{sh.name}_angular_velocity"].values[idx]
                  if f"{sh.name}_angular_velocity" in ds else np.zeros((idx.size, 3))
                  for sh in sc.shapes], 1) if sc.shapes else None
    for f in range(idx.size):
        pts, lines, body, pv = [], [], [], []
        for s_, sh in enumerate(sc.shapes):
            xyz = np.stack([sh.x[f], sh.y[f], sh.z[f]], -1)
            ok = np.isfinite(xyz).all(axis=1)
            n0 = len(pts)
            keep = np.cumsum(ok) - 1 + n0
            lines += [(keep[k], keep[k + 1]) for k in range(len(xyz) - 1) if ok[k] and ok[k + 1]]
            o = sc.origins[f, v[sh.name]]
            pts += list(xyz[ok])
            pv += list(vel[f, s_] + np.cross(w[f, s_], xyz[ok] - o))
            body += [sh.index] * int(ok.sum())
        verts = [(len(pts) + j,) for j in range(len(sc.marks))]
        pts += [m.p[f] for m in sc.marks]
        pv += [np.zeros(3)] * len(sc.marks)
        body += [-1] * len(sc.marks)
        tris = []
        if sc.visuals is not None:        # the visuals: triangle cells, three points each
            faces, vb = sc.visuals[0][f].reshape(-1, 3), np.repeat(sc.visuals[1], 3)
            tris = np.arange(len(pts), len(pts) + len(faces)).reshape(-1, 3)
            pts += list(faces)
            pv += list(_rigid_velocity(ds, idx[f], vb, faces, sc.origins[f]))
            body += vb.tolist()
        cells = {"line": np.asarray(lines, dtype=int).reshape(-1, 2),
                 "vertex": np.asarray(verts, dtype=int).reshape(-1, 1),
                 "triangle": np.asarray(tris, dtype=int).reshape(-1, 3)}
        disp = [np.zeros(3)] * len(pts)
        blocks, stress = [], {}
        for name in solid:                # solid meshed links: their deformed cells
            xyz, d, fields, block = _solid_link(ds, name, idx[f], len(pts))
            b = v[name]
            pts += list(xyz)
            disp += list(d)
            pv += list(_rigid_velocity(ds, idx[f], np.full(len(xyz), b), xyz,
                                       sc.origins[f]))
            for k, val in fields.items():
                stress.setdefault(k, []).append((len(pts) - len(xyz), val))
            body += [b] * len(xyz)
            blocks.append(block)
        p = np.asarray(pts, dtype=float).reshape(-1, 3)
        pd = {"displacement": np.asarray(disp).reshape(-1, 3),
              "velocity": np.asarray(pv).reshape(-1, 3),
              "body_id": np.asarray(body, dtype=float)}
        for k, parts in stress.items():   # stresses [Pa] on the solid nodes, NaN elsewhere
            arr = np.full(len(p), np.nan)
            for start, val in parts:
                arr[start:start + len(val)] = val
            pd[k] = arr
        yield p, [(k, c) for k, c in cells.items() if len(c)] + blocks, pd, {}


def _solid_link(ds, name, i, n0):
    """A solid meshed link at saved time i: its mesh nodes' ground positions (n, 3), their
    elastic displacement in ground (n, 3), point fields {name: (n,)} of the nodal stresses
    [Pa] (link frame) and its cell block (meshio type, connectivity offset by n0)."""
    from ..results.solid_fields import SOLID_MESHIO_TYPES
    b = int(np.flatnonzero(ds["body"].values == name)[0])
    R = ds["body_rotation"].values[i, b]
    if f"{name}_mesh_displacement_x" in ds:      # reduced: the field recovered on the mesh
        u = np.stack([ds[f"{name}_mesh_displacement_{a}"].values[i] for a in "xyz"], -1)
        x0 = np.stack([ds[f"{name}_mesh_{a}0"].values for a in "xyz"], -1)
        xyz = ds["body_position"].values[i, b] + (x0 + u) @ R.T
    else:
        xyz = np.stack([ds[f"{name}_{a}"].values[i, 1:] for a in "xyz"], -1)
        u = np.stack([ds[f"{name}_displacement_{a}"].values[i, 1:] for a in "xyz"], -1)
    fields = {k: ds[f"{name}_nodal_{k}"].values[i]
              for k in ("sigma_xx", "sigma_yy", "sigma_zz", "sigma_yz", "sigma_zx",
                        "sigma_xy", "von_mises") if f"{name}_nodal_{k}" in ds}
    cv = ds[f"{name}_mesh_cells"]
    return xyz, u @ R.T, fields, (SOLID_MESHIO_TYPES[str(cv.attrs["kind"])],
                                  np.asarray(cv.values, dtype=int) + n0)


def _rigid_velocity(ds, i, body, xyz, origins):
    """(n, 3) velocities [m/s] at saved time i of points xyz (n, 3) moving with the bodies
    `body` (n,) (body index, −1: ground at rest); origins (n_bodies, 3) the body frames."""
    out = np.zeros_like(xyz)
    for b in set(body.tolist()) - {-1}:
        name = str(ds["body"].values[b])
        if f"{name}_velocity" in ds:
            m = body == b
            out[m] = ds[f"{name}_velocity"].values[i] + np.cross(
                ds[f"{name}_angular_velocity"].values[i], xyz[m] - origins[b])
    return out


def export_vtu(ds, folder, *, every: int = 1, prefix: str = "step",
               scale: float = 1.0) -> Path:
    """Write ``folder/<prefix>_NNNNN.vtu`` for every `every`-th saved time and
    ``folder/<model name>.pvd`` listing them with their times. The points sit where the
    pictures draw them with the deformation magnified by `scale` (default 1: the true
    positions; children on their magnified parents, so chains stay connected — ParaView's
    Warp By Vector of ``displacement`` would tear them). Returns the PVD path."""
    import meshio

    if every < 1:
        raise ValueError(f"every must be ≥ 1, got {every}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    t = np.asarray(ds["time"].values)
    entries = []
    idx = np.arange(0, t.size, every)
    for n, (i, (pts, cells, pd, cd)) in enumerate(zip(idx, _frames(ds, idx, scale))):
        name = f"{prefix}_{n:05d}.vtu"
        _write_vtu(meshio.Mesh(pts, cells, point_data=pd, cell_data=cd), folder / name)
        entries.append((float(t[i]), name))
    model = ds.attrs.get("model_name", "results") or "results"
    pvd = folder / f"{model}.pvd"
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    lines += [f'    <DataSet timestep="{tt:.12g}" group="" part="0" file={quoteattr(f)}/>'
              for tt, f in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    write_atomic(pvd, "\n".join(lines).encode())
    return pvd


def _write_vtu(mesh, path: Path) -> None:
    """meshio's VTU of `mesh` at `path`, atomically (a temporary file beside it, renamed)."""
    import meshio

    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
