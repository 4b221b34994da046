"""Envelopes of results variables (`flexlink.results.reduce`), the headline scalars of a run
file (`flexlink.results.headline`) and the units of parameter paths, on small hand-made
Datasets (no simulation): every number checked against numpy."""
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from flexlink.io.model_file import load_model
from flexlink.model.parameter_units import parameter_unit
from flexlink.results.headline import headline_variables
from flexlink.results.reduce import link_variable, parse_reduce, reduce_variable
from flexlink.viz.plots import against_parameter

CRANK_ROCKER = Path(__file__).parents[2] / "examples" / "crank_rocker.toml"


def _sweep_like(seed=0, n_var=3, n_t=7, n_node=4):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 0.06, n_t)
    top = rng.normal(size=(n_var, n_t, n_node)) * 1e8
    bot = rng.normal(size=(n_var, n_t, n_node)) * 1e8
    top[2, 5:] = np.nan                       # variant 2 ended early (NaN after)
    bot[2, 5:] = np.nan
    w = rng.normal(size=(n_var, n_t, n_node)) * 1e-3
    dims = ("variant", "time", "coupler_node")
    ds = xr.Dataset(
        {"coupler_sigma_top": (dims, top, {"units": "Pa", "long_name": "top"}),
         "coupler_sigma_bottom": (dims, bot, {"units": "Pa", "long_name": "bottom"}),
         "coupler_transverse": (dims, w, {"units": "m", "long_name": "w"}),
         "code": ("variant", np.zeros(n_var, np.int32))},
        coords={"time": ("time", t, {"units": "s"}),
                "coupler_node": np.arange(n_node),
                "coupler_x0": ("coupler_node", np.linspace(0, 0.28, n_node), {"units": "m"}),
                "crank_joint.drive.speed": ("variant", [180.0, 60.0, 120.0],
                                            {"units": "rad/s"})},
        attrs={"links": "coupler"})
    return ds, top, bot, w, t


def test_peak_over_nodes_fibres_and_time_with_where_and_when():
    ds, top, bot, _, t = _sweep_like()
    red = reduce_variable(ds, "coupler_fibre_stress", "peak")
    assert red.over == ("time", "coupler_node", "fibre") and red.units == "Pa"
    both = np.stack([top, bot], axis=-1)                       # (variant, time, node, fibre)
    np.testing.assert_allclose(red.value.values, np.nanmax(np.abs(both), axis=(1, 2, 3)))
    for k in range(3):
        it, node, side = np.unravel_index(np.nanargmax(np.abs(both[k])), both[k].shape)
        assert float(red.where["time"].values[k]) == t[it]
        assert int(red.where["coupler_node"].values[k]) == node
        assert float(red.where["coupler_x0"].values[k]) == np.linspace(0, 0.28, 4)[node]
        assert str(red.where["fibre"].values[k]) == ("top (+c)", "bottom (-c)")[side]


def test_max_min_mean_final_over_named_dimensions():
    ds, top, _, _, _ = _sweep_like(seed=1)
    mx = reduce_variable(ds, "coupler_sigma_top", "max", over=["time"])
    assert mx.value.dims == ("variant", "coupler_node")
    np.testing.assert_allclose(mx.value.values, np.nanmax(top, axis=1))
    mn = reduce_variable(ds, "coupler_sigma_top", "min", over=["node", "time"])
    np.testing.assert_allclose(mn.value.values, np.nanmin(top, axis=(1, 2)))
    mean = reduce_variable(ds, "coupler_sigma_top", "mean")
    np.testing.assert_allclose(mean.value.values, np.nanmean(top, axis=(1, 2)))
    fin = reduce_variable(ds, "coupler_sigma_top", "final", over=["time"])
    np.testing.assert_allclose(fin.value.values[:2], top[:2, -1])
    np.testing.assert_allclose(fin.value.values[2], top[2, 4])   # its last finite time
    with pytest.raises(ValueError, match="final"):
        reduce_variable(ds, "coupler_sigma_top", "final")        # time and nodes
    with pytest.raises(ValueError, match="no dimension 'fibre'"):
        reduce_variable(ds, "coupler_sigma_top", "peak", over=["fibre"])
    with pytest.raises(KeyError, match="coupler_fibre_stress"):
        link_variable(ds, "rocker_fibre_stress")


def test_parse_reduce():
    assert parse_reduce("peak") == ("peak", None)
    assert parse_reduce("max:time,node") == ("max", ["time", "node"])
    for bad in ("largest", "peak:", "sum:time"):
        with pytest.raises(ValueError, match="--reduce"):
            parse_reduce(bad)


def test_against_parameter_reduces_a_link_variable_and_labels_units():
    ds, top, bot, _, _ = _sweep_like(seed=2)
    x, y, label, units, xlabel = against_parameter(ds, "coupler_fibre_stress",
                                                   "crank_joint.drive.speed")
    assert list(x) == [60.0, 120.0, 180.0]
    peak = np.nanmax(np.maximum(np.abs(top), np.abs(bot)), axis=(1, 2))
    np.testing.assert_allclose(y, peak[[1, 2, 0]])
    assert units == "Pa" and xlabel == "crank_joint.drive.speed [rad/s]"
    assert label.startswith("peak of coupler_fibre_stress")
    with pytest.raises(ValueError, match="leaves"):
        against_parameter(ds, "coupler_fibre_stress", "crank_joint.drive.speed", "max:time")


def test_headline_scalars_equal_numpys_max_over_the_run():
    ds, top, bot, w, t = _sweep_like(seed=3)
    run = ds.isel(variant=0)
    h = headline_variables(run)
    both = np.stack([top[0], bot[0]], axis=-1)
    assert float(h["coupler_peak_fibre_stress"]) == np.max(np.abs(both))
    it, node, side = np.unravel_index(np.argmax(np.abs(both)), both.shape)
    assert float(h["coupler_peak_fibre_stress_time"]) == t[it]
    assert float(h["coupler_peak_fibre_stress_x"]) == np.linspace(0, 0.28, 4)[node]
    assert h["coupler_peak_fibre_stress"].attrs["side"] == ("top (+c)", "bottom (-c)")[side]
    assert h["coupler_peak_fibre_stress"].attrs["units"] == "Pa"
    assert float(h["coupler_peak_deflection"]) == np.max(np.abs(w[0]))
    assert h["coupler_peak_deflection"].attrs["units"] == "m"
    assert all(v.ndim == 0 for v in h.values())


def test_parameter_units_from_the_key_metadata():
    mech, _ = load_model(CRANK_ROCKER)
    assert parameter_unit(mech, "crank_joint.drive.speed") == "rad/s"     # revolute: rad
    assert parameter_unit(mech, "coupler.diameter") == "m"
    assert parameter_unit(mech, "coupler.E") == "Pa"
    assert parameter_unit(mech, "crank.points.tip[0]") == "m"
    assert parameter_unit(mech, "gravity[1]") == "m/s²"
    assert parameter_unit(mech, "nothing.here") == ""
