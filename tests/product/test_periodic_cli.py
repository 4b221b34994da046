"""[[analysis]] type = "periodic" from a model file (issue 25): `flexlink check` gives one clear
error for each bad periodic key (naming the item and the fix), `flexlink periodic` writes the
orbit with its Floquet multipliers, and `flexlink stability --param` writes the chart and its
plot. The model is the flexible slider-crank of examples/slider_crank_periodic.toml with the
rod as one element and 40 steps per crank period (a small, fast model; the docs' chart is
computed by docs/make_figures.py, not here)."""
import math
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.io.netcdf import load_results

EXAMPLE = Path(__file__).parents[2] / "examples" / "slider_crank_periodic.toml"
runner = CliRunner()
SPEED, STEPS = 150.0, 40
DT = 2 * math.pi / SPEED / STEPS


def _model(tmp_path, name="crank.toml", *, drive=None, analysis_extra="", dt=DT):
    """The example with a one-element rod, dt = T/40 and a loose shooting tolerance; `drive`
    replaces the crank's drive, `analysis_extra` adds lines to the periodic analysis."""
    text = EXAMPLE.read_text()
    text = text.replace("elements = 4", "elements = 1")
    text = text.replace("dt = 1.0471975511965976e-4", f"dt = {dt!r}")
    assert f"dt = {dt!r}" in text and "elements = 1" in text
    if drive is not None:
        text = text.replace('drive = {law = "constant_speed", speed = 150.0}', drive)
    text = re.sub(r"(?m)^tol = .*$", "tol = 1e-7", text)
    assert "tol = 1e-7" in text
    text = text.replace("floquet = true", "floquet = true\n" + analysis_extra)
    p = tmp_path / name
    p.write_text(text)
    return p


def test_the_small_model_checks(tmp_path):
    r = runner.invoke(app, ["check", str(_model(tmp_path))])
    assert r.exit_code == 0, r.output


BAD = {
    # drive not periodic, the period from the drives
    "no_periodic_drive": (dict(drive='drive = {law = "smooth_step", end_value = 1.57, '
                               'end_time = 0.2}'),
                          ("period:", "needs a periodic drive", "crank_joint (SmoothStep)",
                           "fix: give period = T [s] or a periodic drive")),
    # drive not periodic, the period given
    "drive_not_periodic": (dict(drive='drive = {law = "smooth_step", end_value = 1.57, '
                                'end_time = 0.2}', analysis_extra="period = 0.04\n", dt=0.001),
                           ("crank_joint.drive:", "SmoothStep drive: not periodic",
                            "fix: drive it with constant_speed (revolute joint) or harmonic")),
    # a period that is not a whole number of crank turns
    "period_not_whole_turns": (dict(analysis_extra="period = 0.05\n", dt=0.05 / 40),
                               ("crank_joint.drive:", "does not repeat over the period",
                                "fix: give a period that is a whole number of every drive's")),
    # T/dt not whole
    "dt_not_whole": (dict(dt=1.0e-4),
                     ("dt:", "is not a whole number of steps", "fix: dt = T/")),
    "unknown_key": (dict(analysis_extra="steps_per_period = 40\n"),
                    ("unknown key 'steps_per_period'", "did you mean 'guess_periods'",
                     "fix: rename it to 'guess_periods', or remove it")),
    "bad_guess": (dict(analysis_extra='guess = "transient_run"\n'),
                  ('guess must be one of', '"transient_run"',
                   "fix: choose one of 'quasi_static' or 'transient'")),
}


@pytest.mark.parametrize("case", list(BAD))
def test_check_gives_one_clear_error_per_bad_key(tmp_path, case):
    kw, words = BAD[case]
    p = _model(tmp_path, **kw)
    r = runner.invoke(app, ["check", str(p)])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert "1 problem(s)" in r.output, r.output
    assert "periodic" in r.output            # the analysis is named
    for w in words:
        assert w in r.output, (w, r.output)


@pytest.fixture(scope="module")
def periodic_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("periodic")
    p = _model(tmp)
    out = tmp / "orbit.nc"
    r = runner.invoke(app, ["periodic", str(p), "-o", str(out)])
    assert r.exit_code == 0, r.output
    return p, out, r.output


@pytest.mark.slow   # one shooting compile
def test_periodic_writes_the_orbit_with_its_multipliers(periodic_run):
    _, out, text = periodic_run
    ds = load_results(out)
    t = np.asarray(ds["time"].values)
    T = 2 * math.pi / SPEED
    assert t.size == STEPS + 1 and t[-1] - t[0] == pytest.approx(T, rel=1e-12)
    mod = np.asarray(ds["floquet_modulus"].values)
    assert mod.size >= 2 and np.all(np.diff(mod) <= 1e-12)          # sorted, largest first
    mu = ds["floquet_multiplier_real"].values + 1j * ds["floquet_multiplier_imag"].values
    np.testing.assert_allclose(np.abs(mu), mod, rtol=1e-12)
    assert ds.attrs["floquet_largest_multiplier"] == pytest.approx(mod[0], rel=1e-12)
    # the rod is damped (rayleigh_beta) and rho_inf = 0.9 damps the rest: the orbit attracts
    assert 0.0 < mod[0] < 1.0 and ds.attrs["floquet_verdict"] == "stable"
    assert ds.attrs["floquet_steps_per_period"] == STEPS
    assert ds.attrs["floquet_rho_inf"] == pytest.approx(0.9)
    alg = np.asarray(ds["floquet_algorithmic"].values)
    assert np.all((alg > 0) & (alg <= 1.0 + 1e-12))
    assert ds.attrs["converged"] == 1 and ds.attrs["shooting_period_runs"] >= 1
    # the orbit is periodic: the state at the end of the period is that at its start (the
    # joint angles modulo a turn: the crank turns once per period)
    q = np.asarray(ds["q"].values)
    gap = np.angle(np.exp(1j * (q[-1] - q[0])))
    np.testing.assert_allclose(gap, 0.0, atol=1e-6)
    for words in ("Newton:", "largest |μ|", "stable", "rho_inf = 0.9", f"{STEPS} steps per "
                  "period", "cost against a transient", "results:"):
        assert words in text, (words, text)


@pytest.mark.slow   # reuses the periodic run's compile (same dt, same structure)
def test_stability_writes_the_chart_and_plot(periodic_run, tmp_path):
    p, out, _ = periodic_run
    chart_nc, png = tmp_path / "chart.nc", tmp_path / "chart.png"
    r = runner.invoke(app, ["stability", str(p), "--param", "rod.diameter=0.006:0.005:2",
                            "--plot", str(png), "-o", str(chart_nc)])
    assert r.exit_code == 0, r.output
    assert "2 points" in r.output and "unstable rod.diameter: none" in r.output, r.output
    ch = load_results(chart_nc)
    lar = np.asarray(ch["largest_multiplier"].values)
    assert lar.shape == (2,) and np.all(np.isfinite(lar))
    np.testing.assert_allclose(ch["rod_diameter"].values, [0.006, 0.005])
    # the chart's first point is the file's own model: the same largest |μ| as `periodic`
    assert lar[0] == pytest.approx(load_results(out).attrs["floquet_largest_multiplier"],
                                   rel=1e-6)
    assert lar[1] != pytest.approx(lar[0], rel=1e-6)     # the thinner rod moves it
    assert int(ch["unstable"].values.sum()) == 0
    assert png.stat().st_size > 10_000
    # a malformed range: one clear error
    r = runner.invoke(app, ["stability", str(p), "--param", "rod.diameter=0.006:0.005"])
    assert r.exit_code == 2 and "PATH=start:stop:count" in r.output, r.output
