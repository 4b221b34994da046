"""The shipped spatial example with a reduced solid link (examples/solid_turret.toml: a hex8 bar
from an Abaqus .inp on a spun-up hub) as a user runs it: `flexlink run` writes the recovered
displacement and stress fields on the mesh and prints the link's peaks, `flexlink export` writes
its deformed hexahedra where the hub carries them, and the static sag equals the full mesh's."""
import warnings
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

import flexlink as fl
from flexlink.cli import app
from flexlink.io.model_file import load_model
from flexlink.results.reduced_outputs import recovered_displacements

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "solid_turret.toml"


def test_the_reduced_solid_turret_runs_and_exports_its_deformed_mesh(tmp_path):
    import meshio
    import xarray as xr

    out = tmp_path / "run.nc"
    r = CliRunner().invoke(app, ["run", str(EXAMPLE), "--t-end", "0.2", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "bar peak |displacement|" in r.output and "bar peak von Mises stress" in r.output
    with xr.open_dataset(out) as ds:
        n_t = ds.sizes["time"]
        assert ds["bar_mesh_displacement_z"].shape == (n_t, 117)
        assert ds["bar_mesh_cells"].shape == (48, 8)
        vm = ds["bar_nodal_von_mises"].values
        assert np.isfinite(vm).all() and vm[-1].max() > 1e6          # bending at the root
        env = ds["bar_von_mises_envelope"]
        assert env.attrs["peak"] == float(env.max()) and env.dims == ("bar_mesh_element",)
        x0 = np.stack([ds[f"bar_mesh_{a}0"].values for a in "xyz"], -1)
        u = np.stack([ds[f"bar_mesh_displacement_{a}"].values[-1] for a in "xyz"], -1)
        b = int(np.flatnonzero(ds["body"].values == "bar")[0])
        R, p = ds["body_rotation"].values[-1, b], ds["body_position"].values[-1, b]
    assert u[np.argmax(x0[:, 0]), 2] < -1e-4                           # the tip sags
    r = CliRunner().invoke(app, ["export", str(out), "--vtu", str(tmp_path / "vtu")])
    assert r.exit_code == 0, r.output
    last = sorted((tmp_path / "vtu").glob("*.vtu"))[-1]
    m = meshio.read(last)
    hexa = m.cells_dict["hexahedron"]
    assert hexa.shape == (48, 8)
    nodes = np.unique(hexa)
    np.testing.assert_allclose(m.points[nodes], p + (x0 + u) @ R.T, atol=1e-12)
    assert np.nanmax(m.point_data["von_mises"]) == np.nanmax(vm[-1])


def test_the_reduced_static_sag_is_the_full_meshs():
    mech, _ = load_model(EXAMPLE)
    full = fl.Mechanism(mech.name, gravity=mech.gravity)
    for it in mech.items:
        full.add(it.model_copy(update={"reduction": None}) if it.name == "bar" else it)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mr = mech.compile()
        a = fl.solve_static(full.compile()).node_displacement("bar", (1.0, 0.0, 0.0))
        b = recovered_displacements(mr, fl.solve_static(mr).q[None], "bar")[0]
    pts = mech.item("bar").link_mesh().points
    tip = b[int(np.argmin(np.linalg.norm(pts - [1.0, 0.0, 0.0], axis=1))) + 1]
    assert a[2] < -5e-4
    np.testing.assert_allclose(tip, a, atol=1e-8 * abs(a[2]))


def test_a_full_solid_link_model_file_runs_and_reports_its_peaks(tmp_path):
    """The example without its reduction (the full 325-coordinate mesh) runs a few steps from
    the command line and prints the bar's peak displacement and von Mises stress (the summary
    used to fail on a full solid's envelope)."""
    text = EXAMPLE.read_text().replace('reduction = {method = "craig_bampton", modes = 4}\n', "")
    text = text.replace('"meshes/solid_bar.inp"', repr(str(EXAMPLE.parent / "meshes" /
                                                            "solid_bar.inp")).replace("'", '"'))
    assert "reduction = " not in text
    path = tmp_path / "solid_full.toml"
    path.write_text(text)
    r = CliRunner().invoke(app, ["run", str(path), "--t-end", "0.01", "-o",
                                 str(tmp_path / "full.nc")])
    assert r.exit_code == 0, r.output
    assert "bar peak |displacement|" in r.output and "bar peak von Mises stress" in r.output
