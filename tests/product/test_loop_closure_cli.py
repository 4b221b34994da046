"""Loops that cannot close, through `flexlink check` and `flexlink run` (issue 11): an error
(exit 2) for a loop of rigid bodies with the geometric reason and the crank angle, a warning
(exit 0) with the strain where an elastic link would have to deform within its range (issue
23: an error beyond it); the shipped examples pass without a warning."""
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

import flexlink as fl
from flexlink.cli import app
from flexlink.io.model_file import TransientS, save_model
from flexlink.library.four_bar import four_bar

EXAMPLES = Path(__file__).parents[2] / "examples"
runner = CliRunner()


def _file(tmp_path, mech, name):
    p = tmp_path / f"{name}.toml"
    save_model(mech, p, analyses={"transient": TransientS(type="transient", t_end=0.32,
                                                          dt=1e-4)})
    return p


def _open_at_start(mech):
    m = mech.replace("crank_joint", drive=fl.ConstantSpeed(20.0, math.pi))
    return (m.replace("coupler_joint", angle=-math.pi, speed=0.0)
            .replace("rocker_joint", angle=0.0, speed=0.0))


def test_rigid_four_bar_that_cannot_turn_is_rejected_by_check_and_run(tmp_path):
    p = _file(tmp_path, four_bar(crank=0.4), "crank_too_long")
    r = runner.invoke(app, ["check", str(p)])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output and "1 problem(s)" in r.output
    for words in ("- loop: the loop closed by 'loop' (crank, coupler, rocker) cannot close from "
                  "t = 0.10364 s (crank_joint at 135.95 deg) on",
                  "coupler + rocker = 0.35 + 0.3 = 0.65 m < distance from the crank pin to the "
                  "rocker pivot = 0.7 m", "not Grashof", "fix: change the lengths"):
        assert words in r.output, r.output
    r = runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "never.nc")])
    assert r.exit_code == 2 and "steps:" not in r.output and "Traceback" not in r.output
    assert not (tmp_path / "never.nc").exists()


def test_four_bar_that_cannot_close_at_the_start_is_rejected_with_the_gap(tmp_path):
    p = _file(tmp_path, _open_at_start(four_bar(crank=0.4)), "open_at_start")
    r = runner.invoke(app, ["check", str(p)])
    assert r.exit_code == 2, r.output
    assert "cannot close at the start, t = 0 s (crank_joint at 180.00 deg), closure gap 0.05 m" \
        in r.output, r.output


def test_elastic_coupler_is_a_warning_and_check_passes(tmp_path):
    # crank 0.352: 2 mm beyond coupler + rocker, a strain of 0.57 %, within the 1 % range
    p = _file(tmp_path, four_bar(crank=0.352, elastic_coupler=True), "elastic")
    r = runner.invoke(app, ["check", str(p)])
    assert r.exit_code == 0, r.output
    assert "warning: loop:" in r.output and "as a rigid mechanism" in r.output
    assert "coupler would have to deform to close it" in r.output
    assert "strain of about 0.0057" in r.output and ": OK" in r.output


def test_elastic_coupler_strained_beyond_its_range_is_rejected(tmp_path):
    p = _file(tmp_path, four_bar(crank=0.4, elastic_coupler=True), "elastic")
    r = runner.invoke(app, ["check", str(p)])
    assert r.exit_code == 2, r.output
    assert "1 problem(s)" in r.output and ": OK" not in r.output
    assert "strain of about 0.14" in r.output and "the links cannot carry it" in r.output


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_examples_pass_check_without_a_warning(path):
    r = runner.invoke(app, ["check", str(path)])
    assert r.exit_code == 0, r.output
    assert "warning" not in r.output and "problem" not in r.output, r.output


@pytest.mark.slow
def test_run_of_an_elastic_loop_warns_and_stores_the_warning(tmp_path):
    from flexlink.io.netcdf import load_results

    p = _file(tmp_path, four_bar(crank=0.352, elastic_coupler=True), "elastic")
    out = tmp_path / "elastic.nc"
    r = runner.invoke(app, ["run", str(p), "--t-end", "0.0005", "--quiet", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "warning: loop:" in r.output and "assembled state at t = 0 s:" in r.output
    assert "coupler_joint angle" in r.output and "rad/s" in r.output
    ds = load_results(out)
    assert "strain of about 0.0057" in ds.attrs["loop_closure_warnings"]
    assert ds.attrs["initial_crank_joint_angle"] == pytest.approx(0.3)
