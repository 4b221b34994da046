"""Drawings coloured by stress show a rigid body (the crank) in a neutral grey that is not on
the stress colormap, and the colour bar says so (issue 23)."""
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import pytest  # noqa: E402

import flexlink as fl  # noqa: E402
from flexlink.results.dataset import to_dataset  # noqa: E402
from flexlink.viz.geometry import NO_STRESS_GREY, body_colors, drawn_colors, scene  # noqa: E402
from flexlink.viz.plots import _colorbar, _colouring, draw_scene  # noqa: E402


def _crank_and_rod():
    """A driven rigid crank carrying an elastic steel rod (open chain, 2 elements)."""
    m = fl.Mechanism("crank_rod", gravity=(0.0, 0.0))
    m.add(fl.RigidBody(name="crank", mass=0.1, inertia=1e-4, com=(0.04, 0.0),
                       points={"tip": (0.08, 0.0)}),
          fl.ElasticLink(name="rod", length=0.2, elements=2, E=2e11, density=7850.0,
                         diameter=0.008),
          fl.RevoluteJoint(name="crank_joint", parent="ground", child="crank",
                           drive=fl.ConstantSpeed(50.0, 0.0)),
          fl.RevoluteJoint(name="rod_joint", parent="crank", child="rod", parent_at="tip"))
    return m


def test_bodies_without_stress_are_grey_only_when_coloured_by_stress():
    shapes = [SimpleNamespace(name="crank", index=0), SimpleNamespace(name="rod", index=1)]
    assert drawn_colors(shapes, None) == dict(zip(["crank", "rod"], body_colors(2)))
    assert drawn_colors(shapes, {"rod": np.zeros((1, 3))}) == {"crank": NO_STRESS_GREY}
    rgb = np.asarray(matplotlib.colors.to_rgb(NO_STRESS_GREY))
    plasma = matplotlib.colormaps["plasma"](np.linspace(0.0, 1.0, 256))[:, :3]
    assert np.min(np.linalg.norm(plasma - rgb, axis=1)) > 0.15         # not a stress colour


@pytest.mark.slow
def test_rigid_body_is_neutral_grey_off_the_stress_map():
    """Drawn: the crank's artist in grey beside the rod on the colormap (about a minute:
    an elastic model's compile)."""
    mech = _crank_and_rod()
    sol = fl.simulate(mech.compile(), 0.004, 1e-3, monitors=None)
    ds = to_dataset(sol, mech)
    idx = [ds.sizes["time"] - 1]
    sc = scene(ds, idx)
    stress, norm = _colouring(ds, sc, idx, "stress")
    assert set(stress) == {"rod"}
    fig, ax = plt.subplots()
    try:
        draw_scene(ax, sc, 0, stress=stress, norm=norm)
        _colorbar(fig, ax, norm)
        crank, = [a for a in ax.get_children() if a.get_gid() == "body:crank"]
        rgb = np.asarray(matplotlib.colors.to_rgb(crank.get_color()))
        assert np.allclose(rgb, matplotlib.colors.to_rgb(NO_STRESS_GREY))
        plasma = matplotlib.colormaps["plasma"](np.linspace(0.0, 1.0, 256))[:, :3]
        assert np.min(np.linalg.norm(plasma - rgb, axis=1)) > 0.15     # not a stress colour
        bar = fig.axes[-1]
        assert "grey: rigid, no stress" in bar.get_ylabel()
        draw_scene(ax, sc, 0)                                 # coloured by body: not grey
        crank, = [a for a in ax.get_children() if a.get_gid() == "body:crank"]
        assert not np.allclose(matplotlib.colors.to_rgb(crank.get_color()),
                               matplotlib.colors.to_rgb(NO_STRESS_GREY))
    finally:
        plt.close(fig)
