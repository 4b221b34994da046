"""`flexlink check` on loops that cannot close without a strain beyond what the links carry
(issue 23): the crank-rocker of examples/crank_rocker.toml with a rocker of 0.05 m (open at the
start: |coupler − rocker| = 0.23 m > 0.22 m) and of 0.08 m (not Grashof: it locks at crank
angle 133.8°) are errors (exit 2) naming the loop, the link, the stress reached, the yield
strength and the lengths to change; the shipped crank-rocker passes."""
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flexlink.cli import app

EXAMPLE = Path(__file__).parents[2] / "examples" / "crank_rocker.toml"
runner = CliRunner()


def _rocker(tmp_path, length):
    text = EXAMPLE.read_text()
    text, n = re.subn(r"^length = 0\.20\b", f"length = {length}", text, flags=re.M)
    assert n == 1
    p = tmp_path / f"rocker_{length}.toml"
    p.write_text(text)
    return p


def test_rocker_too_short_to_close_at_the_start_is_an_error(tmp_path):
    r = runner.invoke(app, ["check", str(_rocker(tmp_path, 0.05))])
    assert r.exit_code == 2, r.output
    assert ": OK" not in r.output and "1 problem(s)" in r.output
    assert "Traceback" not in r.output
    for words in ("- loop: the loop closed by 'loop' (crank, coupler, rocker) cannot close as a "
                  "rigid mechanism at the start",
                  "|coupler − rocker| = |0.28 − 0.05| = 0.23 m > distance from the crank pin to "
                  "the rocker pivot = 0.22 m", "strain of about 0.03",
                  "in link 'rocker' (E = 2e+11 Pa), above its yield_strength 350 MPa",
                  "the links cannot carry it",
                  "fix: change the lengths of the loop (rocker 0.05 m, ground 0.3 m, crank "
                  "0.08 m, coupler 0.28 m)"):
        assert words in r.output, r.output


def test_non_grashof_rocker_that_locks_is_an_error_at_the_crank_angle(tmp_path):
    r = runner.invoke(app, ["check", str(_rocker(tmp_path, 0.08))])
    assert r.exit_code == 2, r.output
    assert ": OK" not in r.output
    for words in ("cannot close as a rigid mechanism from t = 0.019455 s (crank_joint at "
                  "133.76 deg) on", "not Grashof: s + l = 0.08 + 0.3 = 0.38 m > p + q = 0.36 m",
                  "strain of about 0.056", "above its yield_strength 350 MPa",
                  "the links cannot carry it", "make the four-bar Grashof"):
        assert words in r.output, r.output


@pytest.mark.parametrize("length", [0.05, 0.08])
def test_run_refuses_the_impossible_rockers_before_stepping(tmp_path, length):
    out = tmp_path / "never.nc"
    r = runner.invoke(app, ["run", str(_rocker(tmp_path, length)), "-o", str(out), "--quiet"])
    assert r.exit_code == 2, r.output
    assert "the links cannot carry it" in r.output and "steps:" not in r.output
    assert not out.exists()


def test_shipped_crank_rocker_passes_check():
    r = runner.invoke(app, ["check", str(EXAMPLE)])
    assert r.exit_code == 0, r.output
    assert "loop 'loop' closes at t = 0 and at every position of the drives" in r.output
