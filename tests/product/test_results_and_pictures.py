"""Results Dataset, atomic NetCDF, stresses, plots, animations, VTK export."""
import os

import imageio.v3 as iio
import meshio
import numpy as np
import pytest

import flexlink as fl
from flexlink.io.netcdf import load_results, write_results
from flexlink.io.vtk import export_vtu
from flexlink.library import cantilever, spin_up_beam, spinning_beam
from flexlink.results.dataset import to_dataset
from flexlink.results.stresses import link_stresses
from flexlink.viz.animate import animate
from flexlink.viz.plots import plot_series, snapshot


@pytest.fixture(scope="module")
def run():
    mech = spin_up_beam(elements=4).replace("beam", A=4e-4, I=2e-7, fibre_distance=0.01)
    model = mech.compile()
    sol = fl.simulate(model, 0.5, 1e-3, save_every=5)
    return mech, sol, to_dataset(sol, mech, model_sha256="abc")


def test_dataset_variables_units_and_values(run):
    mech, sol, ds = run
    for name, v in ds.data_vars.items():
        assert "units" in v.attrs and "long_name" in v.attrs, name
    for k in ("flexlink_version", "jax_version", "created", "integrator_rho_inf", "dt",
              "model_file_sha256", "formulation"):
        assert k in ds.attrs, k
    assert set(ds.dims) >= {"time", "coordinate", "beam_node", "beam_element", "pose"}
    np.testing.assert_allclose(ds["beam_tip_transverse"], sol.node_displacement("beam")[:, 1])
    np.testing.assert_allclose(ds["beam_transverse"][:, 2], sol.node_displacement("beam",
                                                                                  "node 2")[:, 1])
    np.testing.assert_allclose(ds["hub_drive_force"], sol.drive_force("hub"))
    tip = sol.position("beam", "tip")
    np.testing.assert_allclose(ds["beam_x"][:, -1], tip[:, 0], atol=1e-12)
    np.testing.assert_allclose(ds["beam_y"][:, -1], tip[:, 1], atol=1e-12)
    assert ds["hub_angle"].attrs["units"] == "rad"
    assert ds["newton_iterations"][1:].min() >= 5   # 5 steps per saved state


def test_netcdf_round_trip_is_atomic(run, tmp_path):
    _, _, ds = run
    p = tmp_path / "r.nc"
    write_results(ds, p)
    back = load_results(p)
    np.testing.assert_array_equal(back["beam_tip_axial"], ds["beam_tip_axial"])
    assert back.attrs["model_file_sha256"] == "abc"
    assert back["beam_sigma_top"].attrs["units"] == "Pa"
    # the file gets a plain new file's permissions (0666 less the umask), not mkstemp's 0600
    mask = os.umask(0o022)
    os.umask(mask)
    assert os.stat(p).st_mode & 0o777 == 0o666 & ~mask
    # a failing write leaves the previous file intact and no temp file behind
    bad = ds.copy()
    bad.attrs["oops"] = object()
    with pytest.raises(Exception):
        write_results(bad, p)
    assert load_results(p).attrs["model_file_sha256"] == "abc"
    assert os.listdir(tmp_path) == ["r.nc"]
    with pytest.raises(FileNotFoundError):
        load_results(tmp_path / "missing.nc")


def test_static_solution_as_dataset(tmp_path):
    mech = cantilever(elements=2, tip_force=(0.0, -5.0))
    st = fl.solve_static(mech.compile(formulation="linear"), linear=True)
    ds = to_dataset(st, mech)
    assert ds.sizes["time"] == 1 and ds.attrs["analysis"] == "static"
    assert float(ds["beam_tip_transverse"][0]) == pytest.approx(-5.0 / (3 * 1e3))


def test_cantilever_bending_moment_and_shear_are_exact():
    P, L = 12.0, 2.0
    mech = cantilever(length=L, EI=1.5e3, EA=3e8, elements=4, tip_force=(0.0, -P))
    model = mech.compile(formulation="linear")
    st = fl.solve_static(model, linear=True)
    s = link_stresses(model, st.q[None], mech)["beam"]
    exact = -P * (L - s.x_nodes)
    np.testing.assert_allclose(s.M[0], exact, rtol=1e-8, atol=1e-8 * P * L)
    np.testing.assert_allclose(s.M_ends[0, :, 0], exact[:-1], rtol=1e-8)
    np.testing.assert_allclose(s.V[0], P, rtol=1e-8)
    np.testing.assert_allclose(s.N[0], 0.0, atol=1e-9)


def test_fibre_stress_and_envelope():
    P, L, A, I, c, E = 10.0, 1.0, 1e-4, 1e-9, 0.005, 2e11
    mech = fl.Mechanism("c")
    mech.add(fl.ElasticLink(name="beam", length=L, elements=4, E=E, A=A, I=I, density=7800.0,
                            fibre_distance=c))
    mech.add(fl.ClampJoint(name="clamp", parent="ground", child="beam"))
    mech.add(fl.PointLoad(name="f", body="beam", at="tip", force=(0.0, -P)))
    model = mech.compile(formulation="linear")
    st = fl.solve_static(model, linear=True)
    s = link_stresses(model, st.q[None], mech)["beam"]
    np.testing.assert_allclose(s.sigma_top[0], P * (L - s.x_nodes) * c / I, rtol=1e-8,
                               atol=1e-6)
    np.testing.assert_allclose(s.sigma_bottom, -s.sigma_top, atol=1e-6)
    env = s.envelope(np.asarray([0.0]))
    assert env["node"] == 0 and env["x"] == 0.0
    assert env["sigma_max"] == pytest.approx(P * L * c / I, rel=1e-8)


def test_spinning_beam_axial_force():
    w, L, rho_a = 10.0, 1.0, 1.0
    mech = spinning_beam(elements=32, speed=w, length=L, mass_per_length=rho_a)
    model = mech.compile()
    st = fl.solve_static(model)
    s = link_stresses(model, st.q[None], mech)["beam"]
    exact = rho_a * w**2 * (L**2 - s.x_mid**2) / 2
    assert np.max(np.abs(s.N[0] / exact - 1)) < 5e-3


@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_plot_formats(run, tmp_path, suffix):
    _, _, ds = run
    p = plot_series(ds, ["beam_tip_transverse", "hub_drive_force", "beam_bending_moment[0]"],
                    tmp_path / f"f{suffix}")
    head = p.read_bytes()[:8]
    assert {".png": b"\x89PNG", ".svg": b"<?xml", ".pdf": b"%PDF"}[suffix] in head
    if suffix == ".png":
        assert iio.imread(p).ndim == 3


def test_plot_names_unknown_variable(run, tmp_path):
    with pytest.raises(KeyError, match="beam_tip_transverse"):
        plot_series(run[2], ["nope"], tmp_path / "x.png")
    with pytest.raises(KeyError, match=r"\[-1\]"):
        plot_series(run[2], ["beam_axial"], tmp_path / "x.png")


def test_snapshot_and_animations(run, tmp_path):
    _, _, ds = run
    snapshot(ds, tmp_path / "s.png", scale=20.0)
    assert iio.imread(tmp_path / "s.png").shape[-1] in (3, 4)
    _, n = animate(ds, tmp_path / "a.gif", frames=7, scale=10.0)
    assert n == 7 and iio.imread(tmp_path / "a.gif", index=None).shape[0] == 7
    _, n = animate(ds, tmp_path / "a.mp4", frames=9, fps=10)
    assert n == 9 and iio.imread(tmp_path / "a.mp4", index=None, plugin="FFMPEG").shape[0] == 9
    with pytest.raises(ValueError, match="gif"):
        animate(ds, tmp_path / "a.avi")


def test_vtu_export(run, tmp_path):
    _, _, ds = run
    pvd = export_vtu(ds, tmp_path / "vtu", every=20)
    files = sorted((tmp_path / "vtu").glob("*.vtu"))
    assert len(files) == len(range(0, ds.sizes["time"], 20))
    assert pvd.read_text().count("<DataSet") == len(files)
    m = meshio.read(files[-1])
    assert m.points.shape == (5, 3) and "displacement" in m.point_data
    np.testing.assert_allclose(m.points[-1, :2], [float(ds["beam_x"][-1, -1]),
                                                  float(ds["beam_y"][-1, -1])])
