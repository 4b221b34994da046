"""t_end is never silently rounded to whole steps: a model file whose t_end is not a whole
number of saved blocks (save_every·dt) is refused with the two nearest valid values, the Python
API warns where its run ends; float noise of decimal inputs counts as whole (issue 23)."""
import warnings
from pathlib import Path

import numpy as np
import pytest

import flexlink as fl
from flexlink.integrators.loop import end_mismatch, step_count
from flexlink.io.model_file import check_model
from flexlink.library import pendulum

CRANK_ROCKER = Path(__file__).parents[2] / "examples" / "crank_rocker.toml"


@pytest.mark.parametrize("t_end, dt, every", [(0.32, 1e-4, 1), (0.1572, 5e-5, 4), (0.3, 0.1, 1),
                                              (0.7, 0.1, 7), (0.0838, 1e-5, 1), (12.0, 2e-3, 5)])
def test_whole_numbers_of_steps_with_float_noise_pass(t_end, dt, every):
    assert end_mismatch(0.0, t_end, dt, every) is None
    assert step_count(0.0, t_end, dt, every) * dt == pytest.approx(t_end, rel=1e-12)


def test_a_t_end_between_steps_is_named_with_the_nearest_valid_values():
    note = end_mismatch(0.0, 0.15708, 5e-5, 4)         # three crank turns at 120 rad/s
    assert "t_end = 0.15708 s is not a whole number of steps of 4 × dt" in note
    assert "3141.6 steps" in note and "would end at t = 0.157 s" in note
    assert "give t_end = 0.157 or 0.1572 s" in note
    assert "give t_end = 0.15705 or 0.1571 s" in end_mismatch(0.0, 0.15708, 5e-5, 1)
    assert "give t_end = 0.1 s" in end_mismatch(0.0, 0.04, 0.1 / 3, 3)   # no t_end = 0 offered


def test_the_model_file_refuses_it_naming_t_end():
    text = CRANK_ROCKER.read_text()
    assert end_mismatch(0.0, 0.1572, 5e-5, 4) is None
    assert check_model("cr.toml", text) == []                      # the shipped example is whole
    lines = [ln if not ln.startswith("t_end =") else "t_end = 0.15708" for ln in text.splitlines()]
    p, = check_model("cr.toml", "\n".join(lines))
    assert "transient" in p.item and "t_end = 0.15708 s" in p.message
    assert "give t_end = 0.157 or 0.1572 s" in p.message


def test_the_api_warns_where_the_run_ends():
    model = pendulum().compile(formulation="rigid")
    with pytest.warns(UserWarning, match=r"would end at t = 0\.1 s, not at t_end; give t_end "
                                         r"= 0\.1 or 0\.12 s"):
        sol = fl.simulate(model, 0.105, 0.01, save_every=2, monitors=None)
    assert float(sol.t[-1]) == pytest.approx(0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        sol = fl.simulate(model, 0.12, 0.01, save_every=2, monitors=None)
    assert np.isclose(float(sol.t[-1]), 0.12)
