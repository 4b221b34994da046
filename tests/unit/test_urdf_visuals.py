"""URDF visual geometry for drawing (issue 13): <visual> elements become `Visual` items placed
in their body's frame (a merged fixed link's in its parent's), package:// names resolved,
primitives tessellated, meshes read and decimated, a missing mesh a warning; the results file
carries the triangles (and a model without visuals gives the file it gave before); snapshots
and the HTML page draw them; the bundled UR5's visual meshes all resolve and read."""
import warnings
from pathlib import Path

import numpy as np
import pytest

import flexlink as fl
from flexlink.errors import ModelError
from flexlink.io.urdf import load_urdf
from flexlink.io.urdf_visuals import resolve_mesh
from flexlink.frames import rpy as rpy_matrix
from flexlink.results.meshes import box, cylinder, decimate, read_mesh, sphere, visual_mesh

EXAMPLES = Path(__file__).parents[2] / "examples"

URDF = """<?xml version="1.0"?>
<robot name="tiny">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base">
    <visual><geometry><box size="0.2 0.2 0.05"/></geometry></visual>
  </link>
  <link name="arm">
    <inertial><mass value="1.0"/><origin xyz="0.25 0 0"/>
      <inertia ixx="0.001" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.5"/></geometry>
      <material name="red"/></visual>
    <visual><geometry><mesh filename="package://tinypkg/meshes/part.stl" scale="2 2 2"/>
      </geometry><material name="blue"><color rgba="0 0 1 0.5"/></material></visual>
  </link>
  <link name="tip">
    <visual><origin xyz="0.01 0 0" rpy="0 0 0.5"/>
      <geometry><sphere radius="0.03"/></geometry></visual>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <joint name="weld" type="fixed">
    <parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0" rpy="0 0 1.0"/>
  </joint>
</robot>
"""


def _write_stl(path: Path):
    import meshio

    pts = np.array([[0, 0, 0], [0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]], float)
    cells = [("triangle", np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))]
    path.parent.mkdir(parents=True, exist_ok=True)
    meshio.write(path, meshio.Mesh(pts, cells), file_format="stl")


@pytest.fixture
def robot(tmp_path):
    d = tmp_path / "tinypkg"
    _write_stl(d / "meshes" / "part.stl")
    (d / "urdf").mkdir()
    (d / "urdf" / "tiny.urdf").write_text(URDF)
    return d / "urdf" / "tiny.urdf"


def test_visuals_are_placed_in_their_body_frames(robot):
    mech = load_urdf(robot)
    vis = {v.name: v for v in mech.of_type(fl.Visual)}
    assert set(vis) == {"base_visual", "arm_visual_0", "arm_visual_1", "tip_visual"}
    assert vis["base_visual"].body == "ground" and vis["base_visual"].size == (0.2, 0.2, 0.05)
    cyl = vis["arm_visual_0"]
    assert cyl.body == "arm" and cyl.color == (1.0, 0.0, 0.0, 1.0)     # robot-level material
    assert vis["arm_visual_1"].color == (0.0, 0.0, 1.0, 0.5)           # inline material
    assert vis["arm_visual_1"].scale == (2.0, 2.0, 2.0)
    sph = vis["tip_visual"]          # the merged link's visual, in the arm's frame
    assert sph.body == "arm"
    r_weld = np.asarray(rpy_matrix(0, 0, 1.0))
    expect = np.array([0.5, 0, 0]) + r_weld @ np.array([0.01, 0, 0])
    assert np.allclose(sph.at, expect, atol=1e-12)
    assert np.allclose(rpy_matrix(*sph.rpy), r_weld @ np.asarray(rpy_matrix(0, 0, 0.5)))
    # one vertex numerically: the sphere's north pole at the arm-frame origin + R (0, 0, r)
    v, _ = visual_mesh(sph)
    assert np.allclose(v[0], expect + np.array([0, 0, 0.03]), atol=1e-12)
    # the cylinder turned about y: its axis (z) along the arm's x
    v, _ = visual_mesh(cyl)
    assert np.ptp(v[:, 0]) == pytest.approx(0.5) and np.ptp(v[:, 2]) == pytest.approx(0.04)


def test_visuals_do_not_change_the_dynamics(robot):
    mech = load_urdf(robot)
    bare = fl.Mechanism(mech.name, mech.gravity, 3)
    bare.add(*[it for it in mech.items if not isinstance(it, fl.Visual)])
    a, b = mech.compile("rigid"), bare.compile("rigid")
    assert a.top == b.top
    bad = fl.Mechanism("m", (0, 0, -9.81), 3).add(*mech.items, fl.Visual(
        name="stray", body="nowhere", shape="sphere", radius=0.1))
    with pytest.raises(ModelError, match="stray.*nowhere|nowhere"):
        bad.compile("rigid")


def test_visual_validation_names_the_item():
    with pytest.raises(ValueError, match="'b1'.*radius must be > 0"):
        fl.Visual(name="b1", body="a", shape="sphere", radius=0.0)
    with pytest.raises(ValueError, match="'b2'.*a box needs size"):
        fl.Visual(name="b2", body="a", shape="box")
    with pytest.raises(ValueError, match="'b3'.*takes no radius"):
        fl.Visual(name="b3", body="a", shape="box", size=(1, 1, 1), radius=1.0)


def test_mesh_names_are_resolved(robot, tmp_path, monkeypatch):
    part = robot.parents[1] / "meshes" / "part.stl"
    # the URDF's parents hold a folder named after the package
    assert resolve_mesh("package://tinypkg/meshes/part.stl", robot) == str(part)
    assert resolve_mesh("meshes/x.stl", robot) == "meshes/x.stl"          # not found: as is
    assert resolve_mesh("../meshes/part.stl", robot) == str(robot.parent / "../meshes/part.stl")
    assert resolve_mesh(f"file://{part}", robot) == str(part)
    other = tmp_path / "elsewhere" / "urdf.urdf"
    other.parent.mkdir()
    assert resolve_mesh("package://tinypkg/meshes/part.stl", other) == str(part)   # parents
    alt = tmp_path / "dirs" / "tinypkg" / "meshes" / "part.stl"
    _write_stl(alt)
    assert resolve_mesh("package://tinypkg/meshes/part.stl", robot,
                        [tmp_path / "dirs"]) == str(alt)                  # mesh_dirs first
    ros = tmp_path / "ros"
    _write_stl(ros / "rospkg" / "m.stl")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(ros))
    assert resolve_mesh("package://rospkg/m.stl", other) == str(ros / "rospkg" / "m.stl")


def test_primitives_and_decimation():
    for v, t, n in (box((1, 2, 3)) + (12,), cylinder(0.1, 1.0) + (80,), sphere(1.0) + (360,)):
        assert len(t) == n
        a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
        assert np.einsum("ij,ij->i", a, np.cross(b, c)).sum() > 0      # wound outwards
    v, t = sphere(1.0, n=160)
    v2, t2 = decimate(v, t, 1500)
    assert len(t) > 1500 >= len(t2) > 200
    assert np.allclose(v2.min(axis=0), v.min(axis=0), atol=0.05)
    assert np.allclose(v2.max(axis=0), v.max(axis=0), atol=0.05)
    assert t2.max() < len(v2)
    assert decimate(v2, t2, 1500)[1].shape == t2.shape                 # under budget: kept


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_a_missing_mesh_warns_and_the_picture_is_still_drawn(robot, tmp_path):
    mech = load_urdf(robot)
    (robot.parents[1] / "meshes" / "part.stl").unlink()
    with pytest.warns(UserWarning, match="'arm_visual_1' of body 'arm'.*part.stl.*does not "
                      "exist"):
        ds = _results(mech)
    assert "arm_visual_1" not in list(ds["visual"].values)
    assert "arm_visual_0" in list(ds["visual"].values)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from flexlink.viz.plots3d import snapshot3d
    assert Path(snapshot3d(ds, tmp_path / "s.png", 1, plt)).stat().st_size > 1000


def _results(mech):
    model = mech.compile("rigid")
    sol = fl.simulate(model, 0.02, 0.01)
    from flexlink.results.dataset import to_dataset
    return to_dataset(sol, mech)


def test_results_carry_the_visuals_and_the_drawings_use_them(robot, tmp_path):
    mech = load_urdf(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        ds = _results(mech)
    n_t = 12 + 80 + 4 + 360
    assert ds.sizes["visual_triangle"] == n_t and ds.sizes["visual"] == 4
    assert ds["visual_vertices"].attrs["units"] == "m"
    assert set(ds["visual_body"].values.tolist()) == {-1, 0}
    path = fl.write_results(ds, tmp_path / "r.nc")
    back = fl.load_results(path)
    for k in ("visual_vertices", "visual_triangles", "visual_body", "visual_of",
              "visual_color"):
        assert np.array_equal(back[k].values, ds[k].values, equal_nan=True), k
    assert list(back["visual_file"].values)[2].endswith("part.stl")
    # without visuals: no visual variables at all
    bare = fl.Mechanism(mech.name, mech.gravity, 3)
    bare.add(*[it for it in mech.items if not isinstance(it, fl.Visual)])
    plain = _results(bare)
    assert not [k for k in list(plain.variables) + list(plain.dims) if "visual" in k]
    # a snapshot: one Poly3DCollection with every triangle
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from flexlink.viz.geometry3d import scene3d
    from flexlink.viz.plots3d import draw_scene3d, new_axes, snapshot3d

    fig = plt.figure()
    ax = new_axes(fig)
    draw_scene3d(ax, scene3d(back, [1]), 0)
    coll = [c for c in ax.collections if c.get_gid() == "visuals"]
    assert len(coll) == 1 and len(coll[0].get_facecolor()) == n_t
    plt.close(fig)
    png = snapshot3d(back, tmp_path / "s.png", 1, plt)
    assert Path(png).stat().st_size > 1000
    # the HTML page carries the triangles
    from flexlink.viz.html3d import page_data3d
    from flexlink.viz.html import _num
    data = page_data3d(back, [0, 1], _num)
    assert len(data["visuals"]["c"]) == n_t and len(data["visuals"]["b"]) == n_t
    assert data["visuals"]["rgba"][12][:3] == [1.0, 0.0, 0.0]          # the red cylinder


def test_the_bundled_ur5_visual_meshes_resolve_and_read():
    mech = load_urdf(EXAMPLES / "ur5_robot.urdf")
    vis = mech.of_type(fl.Visual)
    assert len(vis) == 7
    for v in vis:
        assert v.shape == "mesh" and Path(v.file).is_file(), v.file
        pts, tri = read_mesh(v.file)
        assert 100 < len(tri) <= 1500 and np.ptp(pts, axis=0).max() < 0.6


def test_collada_triangles_with_node_transforms_and_unit(tmp_path):
    import collada
    from collada import geometry, scene, source

    m = collada.Collada()
    m.assetInfo.unitmeter, m.assetInfo.unitname = 0.001, "millimeter"
    m.assetInfo.save()
    src = source.FloatSource("v-array", np.array([0, 0, 0, 10, 0, 0, 0, 10, 0, 0, 0, 10.0]),
                             ("X", "Y", "Z"))
    g = geometry.Geometry(m, "g0", "tet", [src])
    inputs = source.InputList()
    inputs.addInput(0, "VERTEX", "#v-array")
    g.primitives.append(g.createTriangleSet(np.array([0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]),
                                            inputs, "none"))
    m.geometries.append(g)
    node = scene.Node("n0", children=[scene.GeometryNode(g, [])],
                      transforms=[scene.TranslateTransform(100.0, 0.0, 0.0)])
    m.scenes.append(scene.Scene("s0", [node]))
    m.scene = m.scenes[0]
    m.write(str(tmp_path / "t.dae"))
    v, t = read_mesh(tmp_path / "t.dae")
    assert t.shape == (4, 3)
    assert np.allclose(v[t[0]], [[0.1, 0, 0], [0.1, 0.01, 0], [0.11, 0, 0]])   # mm, moved


def test_vtu_export_carries_the_visual_triangles(robot, tmp_path):
    import meshio
    from flexlink.io.vtk import export_vtu

    ds = _results(load_urdf(robot))
    export_vtu(ds, tmp_path / "v")
    m = meshio.read(sorted((tmp_path / "v").glob("*.vtu"))[-1])
    tri = [c.data for c in m.cells if c.type == "triangle"]
    assert len(tri) == 1 and len(tri[0]) == ds.sizes["visual_triangle"]
    corners = m.points[tri[0]]
    assert np.isfinite(m.point_data["velocity"]).all()
    assert np.ptp(corners.reshape(-1, 3), axis=0).max() > 0.4       # the 0.5 m cylinder
