"""Visuals through the command line: a model file reading a small URDF (a box, a cylinder, a
sphere on a merged fixed link and a package:// STL mesh found through `urdf_mesh_dirs`) plus a
[[visual]] table of its own (an STL file relative to the model file); `flexlink run` writes
the triangles, `plot --snapshot` and `animate` draw them, and the HTML page fills them in
headless Chromium without errors."""
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.io.model_file import check_model, dumps_model, load_model
from flexlink.io.netcdf import load_results

from .test_html_and_kill import _chrome, _chromium, _png_stats

runner = CliRunner()
URDF = (Path(__file__).parents[1] / "unit" / "test_urdf_visuals.py").read_text().split(
    'URDF = """')[1].split('"""')[0]

MODEL = """schema_version = 1
name = "tiny"
gravity = [0.0, 0.0, -9.81]
urdf = "robot/tiny.urdf"
urdf_mesh_dirs = ["meshes_here"]
[urdf_joints]
hinge = {angle = 0.5}

[[visual]]
name = "own_mark"
body = "arm"
shape = "mesh"
file = "parts/mark.stl"
at = [0.5, 0.0, 0.0]
color = [0.1, 0.8, 0.1, 1.0]

[[analysis]]
type = "transient"
t_end = 0.04
dt = 0.01
"""


def _stl(path: Path):
    import meshio

    pts = np.array([[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0], [0, 0, 0.05]], float)
    path.parent.mkdir(parents=True, exist_ok=True)
    meshio.write(path, meshio.Mesh(pts, [("triangle", np.array(
        [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))]), file_format="stl")


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_visuals_from_a_model_file_drawn_by_plot_animate_and_html(tmp_path):
    (tmp_path / "robot").mkdir()
    (tmp_path / "robot" / "tiny.urdf").write_text(URDF)
    _stl(tmp_path / "meshes_here" / "tinypkg" / "meshes" / "part.stl")
    _stl(tmp_path / "parts" / "mark.stl")
    model = tmp_path / "tiny.toml"
    model.write_text(MODEL)
    assert check_model(model) == []
    mech, analyses = load_model(model)
    again, _ = load_model(tmp_path / "copy.toml", dumps_model(mech, analyses))   # written back
    assert {it.name: it for it in again.items} == {it.name: it for it in mech.items}
    files = {it.name: it.file for it in mech.items if getattr(it, "file", None)}
    assert files == {"arm_visual_1": str(tmp_path / "meshes_here/tinypkg/meshes/part.stl"),
                     "own_mark": str(tmp_path / "parts/mark.stl")}
    out = tmp_path / "tiny.nc"
    r = runner.invoke(app, ["run", str(model), "--quiet", "-o", str(out)])
    assert r.exit_code == 0, r.output
    ds = load_results(out)
    assert list(ds["visual"].values) == ["base_visual", "arm_visual_0", "arm_visual_1",
                                         "tip_visual", "own_mark"]
    assert ds.sizes["visual_triangle"] == 12 + 80 + 4 + 360 + 4
    png = tmp_path / "snap.png"
    r = runner.invoke(app, ["plot", str(out), "--snapshot", "-o", str(png)])
    assert r.exit_code == 0, r.output
    assert _png_stats(png)[1] > 50
    r = runner.invoke(app, ["animate", str(out), "-o", str(tmp_path / "a.gif"), "--frames", "2"])
    assert r.exit_code == 0 and "2 frames" in r.output, r.output
    page = tmp_path / "tiny.html"
    r = runner.invoke(app, ["html", str(out), "-o", str(page)])
    assert r.exit_code == 0, r.output
    text = page.read_text()
    assert '"visuals"' in text and "http://" not in text and "<script src" not in text
    exe = _chromium()
    r, errors = _chrome(exe, tmp_path / "profile", "--dump-dom", f"{page.as_uri()}#frame=1")
    assert r.returncode == 0 and not errors, errors
    assert 'data-status="ok"' in r.stdout and 'data-dim="3"' in r.stdout
    shot = tmp_path / "shot.png"
    r, errors = _chrome(exe, tmp_path / "profile", f"--screenshot={shot}", page.as_uri())
    assert shot.exists() and not errors
    im, colours, non_white = _png_stats(shot)
    assert colours > 50 and non_white > 0.02, (colours, non_white)
