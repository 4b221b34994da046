"""A design study as an engineer runs it (issue #23): a sweep of the crank-rocker over crank
speed with `--periods 3` gives every variant three turns, and its peak coupler stress over
all nodes and both fibres is plotted against the speed with units (a coarse copy of
examples/crank_rocker.toml: 2 elements per link, dt = 5e-4 s, each variant started in its own
quasi-static running state, as the example)."""
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.io.netcdf import load_results
from flexlink.io.results_command import one_variant
from flexlink.viz.plots import against_parameter

EXAMPLE = Path(__file__).parents[2] / "examples" / "crank_rocker.toml"
DT = 5e-4


def _coarse(tmp_path) -> Path:
    text = EXAMPLE.read_text()
    for a, b in ((r"elements = \d+", "elements = 2"), (r"\ndt = [^\n]*", f"\ndt = {DT}"),
                 (r"save_every = \d+", "save_every = 1"), (r"t_end = [^\n]*", "t_end = 0.05")):
        text = re.sub(a, b, text)
    p = tmp_path / "crank_rocker_coarse.toml"
    p.write_text(text)
    return p


def test_bad_periods_are_input_errors(tmp_path):
    model, runner = _coarse(tmp_path), CliRunner()
    r = runner.invoke(app, ["sweep", str(model), "--values", "crank_joint.drive.speed=240,360",
                            "--periods", "3", "--t-end", "0.1", "-o", str(tmp_path / "x.nc")])
    assert r.exit_code == 2 and "--periods/--t-end" in r.output, r.output
    r = runner.invoke(app, ["sweep", str(model), "--values", "crank_joint.drive.speed=240,360",
                            "--periods", "0", "-o", str(tmp_path / "x.nc")])
    assert r.exit_code == 2 and "whole number ≥ 1" in r.output, r.output
    assert not (tmp_path / "x.nc").exists()


@pytest.mark.slow
def test_sweep_over_crank_speed_three_turns_each_and_peak_stress_against_speed(tmp_path):
    model, runner = _coarse(tmp_path), CliRunner()
    out = tmp_path / "speeds.nc"
    speeds = [240.0, 360.0]
    r = runner.invoke(app, ["sweep", str(model), "--values",
                            "crank_joint.drive.speed=" + ",".join(map(str, speeds)),
                            "--periods", "3", "-o", str(out), "--quiet", "--workers", "1"])
    assert r.exit_code == 0, r.output
    assert "coupler_peak_fibre_stress:" in r.output            # the summary's headline
    ds = load_results(out)
    assert ds.attrs["periods"] == 3 and "periods_method" in ds.attrs
    assert ds["crank_joint.drive.speed"].attrs["units"] == "rad/s"
    for k, w in enumerate(speeds):
        period = 2 * np.pi / w
        assert float(ds["drive_period"].values[k]) == pytest.approx(period, rel=1e-12)
        angle = ds["crank_joint_angle"].values[k]
        last = angle[np.isfinite(angle)][-1]
        assert abs(last - angle[0] - 3 * 2 * np.pi) <= w * DT * (1 + 1e-9), (k, last)
        # the drawing view of the variant stops at its own end
        view = one_variant(ds, k)
        assert np.all(np.isfinite(view["crank_joint_angle"].values))
        assert float(view["time"].values[-1]) == pytest.approx(3 * period, abs=0.5 * DT + 1e-12)
    # the faster variant stops earlier: NaN after its three turns, the slower runs on
    assert np.isnan(ds["crank_joint_angle"].values[1, -1])
    assert np.isfinite(ds["crank_joint_angle"].values[0, -1])
    # the HTML page shows each variant up to its own end
    from flexlink.viz.html import sweep_page_data

    page = sweep_page_data(ds)["variants"]
    assert [v["t_all"][-1] for v in page] == pytest.approx([3 * 2 * np.pi / w for w in speeds],
                                                            abs=0.5 * DT + 1e-9)

    png = tmp_path / "peak.png"
    r = runner.invoke(app, ["plot", str(out), "coupler_fibre_stress", "--against",
                            "crank_joint.drive.speed", "-o", str(png)])
    assert r.exit_code == 0 and png.stat().st_size > 1000, r.output
    x, y, label, units, xlabel = against_parameter(ds, "coupler_fibre_stress",
                                                   "crank_joint.drive.speed")
    sig = np.stack([ds["coupler_sigma_top"].values, ds["coupler_sigma_bottom"].values])
    np.testing.assert_allclose(y, np.nanmax(np.abs(sig), axis=(0, 2, 3)), rtol=1e-12)
    assert list(x) == speeds and units == "Pa" and xlabel == "crank_joint.drive.speed [rad/s]"
    # the headline scalars of every variant are the same peaks, where and when
    np.testing.assert_allclose(ds["coupler_peak_fibre_stress"].values, y, rtol=1e-12)
    wmax = np.nanmax(np.abs(ds["coupler_transverse"].values), axis=(1, 2))
    np.testing.assert_allclose(ds["coupler_peak_deflection"].values, wmax, rtol=1e-12)
    for k in range(2):
        s = np.abs(sig[:, k])
        it = np.unravel_index(np.nanargmax(s), s.shape)[1]
        assert float(ds["coupler_peak_fibre_stress_time"].values[k]) == ds["time"].values[it]
    # a reduction that leaves a dimension is refused with the fix
    r = runner.invoke(app, ["plot", str(out), "coupler_fibre_stress", "--against",
                            "crank_joint.drive.speed", "--reduce", "max:time",
                            "-o", str(tmp_path / "bad.png")])
    assert r.exit_code == 2 and "leaves" in r.output, r.output
