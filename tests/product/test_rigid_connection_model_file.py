"""A rigid connection in a model file, as a user writes it (examples/
slider_crank_connected.toml: the meshed slider-crank rod reduced, the slider pinned at its tip
edge through `connections = {tip = "rigid"}`): `flexlink check` accepts it with the
Green–Lagrange strain, `flexlink run` writes the rod's recovered mesh fields, and the tip edge
in them moves exactly rigidly (its nodes' distances kept to round-off while it turns), as the
connection says."""
from itertools import combinations
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.io.model_file import load_model

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "slider_crank_connected.toml"


def test_a_rigid_tip_edge_runs_and_its_recovered_edge_moves_rigidly(tmp_path):
    import xarray as xr

    path = EXAMPLE
    r = CliRunner().invoke(app, ["check", str(path)])
    assert r.exit_code == 0, r.output
    out = tmp_path / "run.nc"
    r = CliRunner().invoke(app, ["run", str(path), "--t-end", "0.006", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "rod peak von Mises stress" in r.output
    mech, _ = load_model(path)
    tip = np.asarray(mech.item("rod").link_mesh().node_sets["tip"])
    with xr.open_dataset(out) as ds:
        x0 = np.stack([ds["rod_mesh_x0"].values, ds["rod_mesh_y0"].values], -1)[tip]
        u = ds["rod_mesh_displacement"].values[:, tip]
        vm = ds["rod_nodal_von_mises"].values
    assert len(tip) == 3 and np.isfinite(vm).all() and vm.max() > 1e7
    x = x0 + u                                        # the edge's nodes in the rod frame
    for i, j in combinations(range(len(tip)), 2):
        dist = np.linalg.norm(x[:, i] - x[:, j], axis=-1)
        np.testing.assert_allclose(dist, np.linalg.norm(x0[i] - x0[j]), rtol=1e-12)
    edge = x[:, -1] - x[:, 0]
    e0 = x0[-1] - x0[0]
    turn = np.arctan2(edge[:, 1], edge[:, 0]) - np.arctan2(e0[1], e0[0])
    assert np.abs(turn).max() > 1e-3                  # the edge turns with the rod's bending
