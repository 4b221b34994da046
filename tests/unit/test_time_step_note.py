"""`run` warns before stepping when dt is above the period of the highest mode the mesh
resolves: the element-level bound (`flexlink.analyses.time_step`) against the assembled model's
highest mode, and the warning through `flexlink run`."""
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from flexlink.analyses.modes import modes
from flexlink.analyses.time_step import highest_mode, time_step_note
from flexlink.cli import app
from flexlink.io.netcdf import load_results
from flexlink.library import cantilever, slider_crank

SPIN = Path(__file__).parents[2] / "examples" / "spin_up_beam.toml"


@pytest.mark.parametrize("make", [lambda: cantilever(elements=6),
                                  lambda: cantilever(elements=3, EA=1e6, EI=5e3),
                                  pytest.param(lambda: slider_crank(elements=4),
                                               marks=pytest.mark.slow)])
def test_element_bound_is_above_the_assembled_highest_mode_and_close_to_it(make):
    model = make().compile()
    hm = highest_mode(model)
    res = modes(model, gyroscopic=False)
    w = np.sqrt(np.max(res.omega_squared))              # the assembled model's highest mode
    assert hm.omega >= w * (1 - 1e-9)                      # Irons-Treharne: an upper bound
    assert hm.omega <= 2.5 * w, (hm.omega, w)              # and a close one
    assert hm.period == pytest.approx(2 * math.pi / hm.omega)
    assert hm.link in {lk.name for lk in model.top.links}


def test_no_note_below_the_period_or_without_elastic_links():
    model = cantilever(elements=4).compile()
    hm = highest_mode(model)
    assert time_step_note(model, 0.9 * hm.period) is None
    note = time_step_note(model, 1.1 * hm.period, rho_inf=1.0)
    assert note and "aliased" in note and repr(hm.link) in note and "rho_inf < 1" in note
    # rho_inf < 1 damps the modes above the step's reach on purpose: nothing to say
    assert time_step_note(model, 1.1 * hm.period, rho_inf=0.8) is None
    assert time_step_note(model, 100 * hm.period, rho_inf=0.99) is None
    assert highest_mode(cantilever(elements=4).compile(formulation="rigid")) is None


def test_run_warns_before_stepping_and_the_results_keep_the_note(tmp_path):
    """At rho_inf = 1 only: the shipped spin-up beam (rho_inf = 0.9, its dt above the mesh's
    shortest period) runs without the note."""
    quiet = tmp_path / "spin_09.nc"
    r = CliRunner().invoke(app, ["run", str(SPIN), "--t-end", "0.004", "-o", str(quiet),
                                 "--quiet"])
    assert r.exit_code == 0 and "highest mode the mesh resolves" not in r.output, r.output
    assert "time_step_note" not in load_results(quiet).attrs
    text = SPIN.read_text()
    assert "rho_inf = 0.9" in text
    model = tmp_path / "spin_rho1.toml"
    model.write_text(text.replace("rho_inf = 0.9", "rho_inf = 1.0"))
    out = tmp_path / "spin.nc"
    r = CliRunner().invoke(app, ["run", str(model), "--t-end", "0.02", "-o", str(out),
                                 "--quiet"])
    assert r.exit_code == 0, r.output
    warn = [ln for ln in r.output.splitlines() if "highest mode the mesh resolves" in ln]
    assert warn and "warning: transient" in warn[0] and "'beam'" in warn[0], r.output
    assert r.output.index(warn[0]) < r.output.index("steps:")     # before the run's summary
    assert "highest mode" in load_results(out).attrs["time_step_note"]
