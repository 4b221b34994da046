"""Spin-up beam (spin_up_beam.toml): coupled model against the reference series."""
import numpy as np
import pytest

import flexlink as fl
from flexlink.benchmarks import load_case, run_case
from flexlink.library import spin_up_beam

CASE = load_case("spin_up_beam")
TOL = CASE["reference"]["tolerance_relative"]


def test_coupled_model_meets_tolerance_over_whole_series_with_8_elements():
    rec = run_case("spin_up_beam", elements=8, dt=1e-3)
    assert rec["completed"]
    assert rec["tip_transverse_displacement_max_rel_error"] < TOL
    assert rec["tip_axial_displacement_max_rel_error"] < TOL
    ref = CASE["reference"]
    assert rec["tip_transverse_displacement_min"] == pytest.approx(ref["tip_transverse_min"],
                                                                   rel=TOL)
    assert rec["tip_transverse_displacement_argmin_t"] == pytest.approx(
        ref["tip_transverse_min_time"], abs=0.1)
    assert rec["tip_axial_displacement_min"] == pytest.approx(ref["tip_axial_min"], rel=2 * TOL)


def _tip_v(elements, dt, formulation="coupled", t_end=8.0, ws=6.0):
    model = spin_up_beam(elements=elements, final_speed_ws=ws).compile(formulation=formulation)
    sol = fl.simulate(model, t_end, dt, raise_on_failure=False)
    return sol, sol.node_displacement("beam", "tip")[:, 1]


@pytest.mark.slow
def test_mesh_convergence():
    peaks = [np.min(_tip_v(n, 2e-3)[1]) for n in (2, 4, 8, 16)]
    print("spin-up peak v_tip for 2, 4, 8, 16 elements:", peaks)
    d = np.abs(np.diff(peaks))
    assert d[0] > d[1] > d[2]
    assert d[1] / d[2] > 2.0                 # the differences shrink geometrically
    assert d[2] < 0.2 * CASE["reference"]["tolerance_relative"] * abs(peaks[-1])


@pytest.mark.slow
def test_step_convergence():
    peaks = [np.min(_tip_v(8, dt)[1]) for dt in (4e-3, 2e-3, 1e-3)]
    d = np.abs(np.diff(peaks))
    assert d[0] > d[1]
    assert d[1] < 1e-3 * abs(peaks[-1])


@pytest.mark.slow
def test_linear_model_diverges_after_the_critical_speed():
    """Without geometric stiffening the modal stiffness ω1² − θ̇² turns negative at t = 8.51 s
    (θ̇ = 3.798 rad/s). Reading of the file: the quasi-static deflection already grows as the
    stiffness falls towards zero, and after that time the motion is unstable — the deflection
    passes the beam's own length within about a second and then grows exponentially."""
    t_crit = CASE["closed_form"]["linear_model_unstable_after"]
    length = CASE["parameters"]["length"]
    sol, v = _tip_v(8, 2e-3, formulation="linear", t_end=11.0)
    assert sol.failure is None and np.all(np.isfinite(v))
    t_div = sol.t[np.nonzero(np.abs(v) > length)[0][0]]
    assert t_crit < t_div < t_crit + 1.5
    # exponential growth after the critical time: orders of magnitude within two seconds
    k9, k11 = np.searchsorted(sol.t, [t_crit + 0.5, t_crit + 2.4])
    assert abs(v[k11]) > 100 * abs(v[k9])
    # well before the critical speed the linear model is still close to the coupled one
    sol_c, v_c = _tip_v(8, 2e-3, t_end=4.0)
    k = np.searchsorted(sol.t, 3.0)
    assert abs(v[k] - v_c[k]) < 0.1 * abs(v_c[k])


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_simplified_model_equals_coupled_under_prescribed_rotation():
    """With a prescribed rotation the inertia terms of the beam are already linear in the
    elastic coordinates, so the paper's simplified form (eq 19) gives the same deflection."""
    _, v_c = _tip_v(8, 2e-3, t_end=4.0)
    _, v_s = _tip_v(8, 2e-3, formulation="simplified", t_end=4.0)
    assert np.max(np.abs(v_s - v_c)) < 1e-6 * np.max(np.abs(v_c))
