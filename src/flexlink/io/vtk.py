"""VTK export of a results Dataset: one VTU file per saved time (meshio) + a PVD time series
(open the .pvd in ParaView)."""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np


def _frame(ds, i: int):
    """(points (n, 3), line cells (m, 2), point data dict) at time index i."""
    pts, cells = [], []
    data = {"displacement": [], "body_id": []}
    stress = {"bending_moment": [], "sigma_top": [], "sigma_bottom": []}
    links = [n for n in ds.attrs.get("links", "").split(", ") if n and f"{n}_x" in ds]
    rigid = [n for n in ds.attrs.get("rigid_bodies", "").split(", ")
             if n and f"{n}_points_x" in ds]
    for b, name in enumerate(links):
        x = ds[f"{name}_x"].values[i]
        y = ds[f"{name}_y"].values[i]
        n0 = len(pts)
        pts.extend(zip(x, y, np.zeros_like(x)))
        cells.extend((n0 + k, n0 + k + 1) for k in range(x.size - 1))
        pose = ds[f"{name}_pose"].values[i]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        ux, uy = ds[f"{name}_axial"].values[i], ds[f"{name}_transverse"].values[i]
        data["displacement"].extend(zip(c * ux - s * uy, s * ux + c * uy, np.zeros_like(ux)))
        data["body_id"].extend([b] * x.size)
        for k in stress:
            v = f"{name}_{k}"
            stress[k].extend(ds[v].values[i] if v in ds else np.full(x.size, np.nan))
    for b, name in enumerate(rigid, start=len(links)):
        x = ds[f"{name}_points_x"].values[i]
        y = ds[f"{name}_points_y"].values[i]
        n0 = len(pts)
        pts.extend(zip(x, y, np.zeros_like(x)))
        cells.extend((n0, n0 + k) for k in range(1, x.size))
        data["displacement"].extend([(0.0, 0.0, 0.0)] * x.size)
        data["body_id"].extend([b] * x.size)
        for k in stress:
            stress[k].extend([np.nan] * x.size)
    pd = {"displacement": np.asarray(data["displacement"], dtype=float).reshape(-1, 3),
          "body_id": np.asarray(data["body_id"], dtype=float)}
    for k, v in stress.items():
        arr = np.asarray(v, dtype=float)
        if arr.size and not np.all(np.isnan(arr)):
            pd[k] = arr
    return (np.asarray(pts, dtype=float).reshape(-1, 3),
            np.asarray(cells, dtype=int).reshape(-1, 2), pd)


def export_vtu(ds, folder, *, every: int = 1, prefix: str = "step") -> Path:
    """Write ``folder/<prefix>_NNNNN.vtu`` for every `every`-th saved time and
    ``folder/<model name>.pvd`` listing them with their times. Returns the PVD path."""
    import meshio

    if every < 1:
        raise ValueError(f"every must be ≥ 1, got {every}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    t = np.asarray(ds["time"].values)
    entries = []
    for n, i in enumerate(range(0, t.size, every)):
        pts, cells, pd = _frame(ds, i)
        name = f"{prefix}_{n:05d}.vtu"
        meshio.write(folder / name, meshio.Mesh(pts, [("line", cells)], point_data=pd),
                     file_format="vtu")
        entries.append((float(t[i]), name))
    model = ds.attrs.get("model_name", "results") or "results"
    pvd = folder / f"{model}.pvd"
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    lines += [f'    <DataSet timestep="{tt:.12g}" group="" part="0" file={quoteattr(f)}/>'
              for tt, f in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    pvd.write_text("\n".join(lines))
    return pvd
