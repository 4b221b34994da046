"""Results of reduced beam links (`flexlink.results.reduced_beams`): the results file of a model
with a reduced beam holds every variable of the link that the unreduced model's file has
(nodal displacements, section forces, fibre stresses, node positions for drawing), computed
on the full beam at the recovered state u = Φ q; in the plane (the spin-up beam) and in space
(the flexible turret's arm), against the full model's run."""
import warnings
from pathlib import Path

import numpy as np
import pytest

import flexlink as fl
from flexlink.io.model_file import load_model
from flexlink.library import spin_up_beam
from flexlink.reduction.settings import Reduction
from flexlink.results.dataset import to_dataset

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _with(mech, name, **update):
    out = fl.Mechanism(mech.name, gravity=mech.gravity)
    for it in mech.items:
        out.add(it.model_copy(update=update) if it.name == name else it)
    return out


def _pair(full, name, t_end, dt):
    red = _with(full, name, reduction=Reduction(modes=2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        df = to_dataset(fl.simulate(full.compile(), t_end, dt), full)
        sr = fl.simulate(red.compile(), t_end, dt)
        dr = to_dataset(sr, red)
    return df, dr, sr


def _err(df, dr, v):
    a, b = df[v].values, dr[v].values
    return np.nanmax(np.abs(a - b)) / np.nanmax(np.abs(a))


def test_a_reduced_planar_beam_has_the_full_beams_results():
    df, dr, sr = _pair(spin_up_beam(elements=16), "beam", 4.0, 1e-2)
    assert sorted(v for v in df.data_vars if v.startswith("beam_")) == sorted(
        v for v in dr.data_vars if v.startswith("beam_"))
    assert dr["beam_x"].shape == (401, 17)               # drawn as the full beam's 17 nodes
    assert _err(df, dr, "beam_tip_transverse") < 1e-4     # measured 1.6e-5
    assert _err(df, dr, "beam_bending_moment") < 1e-2     # measured 7e-4
    assert _err(df, dr, "beam_y") < 1e-4
    # the shape amplitudes stay in q, by name
    names = list(dr["coordinate"].values)
    assert "beam.shape0" in names and "beam.shape0" in sr.model.top.coord_names


@pytest.mark.slow
def test_a_reduced_spatial_beam_has_the_full_beams_results():
    mech, _ = load_model(EXAMPLES / "flexible_turret.toml")
    mech = _with(mech, "arm", elements=8)
    df, dr, _ = _pair(mech, "arm", 0.4, 4e-3)
    assert sorted(v for v in df.data_vars if v.startswith("arm_")) == sorted(
        v for v in dr.data_vars if v.startswith("arm_"))
    for v in ("arm_tip_transverse_y", "arm_tip_transverse_z", "arm_z"):   # measured ≤ 1e-8
        assert _err(df, dr, v) < 1e-6, v
    assert _err(df, dr, "arm_bending_moment_y") < 1e-3                    # measured 1.2e-5
    assert dr["arm_peak_fibre_stress"].values == pytest.approx(
        df["arm_peak_fibre_stress"].values, rel=1e-5)
