"""Flexible slider-crank (slider_crank_flexible.toml) and the elastic four-bar."""
import numpy as np
import pytest

import flexlink as fl
from flexlink.benchmarks import load_case, run_case
from flexlink.library import four_bar, midpoint_deflection_over_length, slider_crank

CASE = load_case("slider_crank_flexible")
REF = CASE["reference"]


@pytest.fixture(scope="module")
def coupled():
    return run_case("slider_crank_flexible", elements=8, dt=1e-5, series=True)


def test_coupled_model_meets_tolerance_over_series_and_extremes(coupled):
    tol = REF["tolerance_absolute"]
    assert coupled["completed"]
    assert coupled["rod_midpoint_transverse_over_length_max_abs_error"] < tol
    w = np.asarray(coupled["series"]["rod_midpoint_transverse_over_length"])
    ang = np.asarray(coupled["series"]["crank_angle_deg"])
    rev1 = ang <= 360
    i1, i2 = np.argmax(np.where(rev1, w, -np.inf)), np.argmin(np.where(~rev1, w, np.inf))
    assert abs(w[i1] - REF["rev1_max"]) < tol
    assert abs(w[i2] - REF["rev2_min"]) < tol
    assert abs(ang[i1] - REF["rev1_max_angle_deg"]) < 3.0
    assert abs(ang[i2] - REF["rev2_min_angle_deg"]) < 3.0
    assert coupled["constraint_drift"] < 1e-10


def test_slider_deviation_from_rigid(coupled):
    from flexlink.library import rigid_slider_position
    t = np.asarray(coupled["series"]["t"])
    x = np.asarray(coupled["series"]["slider_position"])
    dev = np.max(np.abs(x - rigid_slider_position(CASE["drive"]["crank_speed"] * t)))
    assert dev == pytest.approx(REF["slider_deviation_from_rigid_max"], rel=0.2)


@pytest.mark.slow
def test_without_geometric_stiffening_the_bending_response_changes():
    """The axial load reaches ~12 % of the buckling load, so K_G changes bending by ~10 %."""
    lin = run_case("slider_crank_flexible", elements=8, dt=1e-5, formulation="linear")
    ref_peak = max(abs(REF["rev1_max"]), abs(REF["rev2_min"]))
    peak = max(abs(lin["rod_midpoint_transverse_over_length_max"]),
               abs(lin["rod_midpoint_transverse_over_length_min"]))
    change = abs(peak - ref_peak) / ref_peak
    assert 0.02 < change < 0.5


@pytest.mark.slow
def test_mesh_and_step_convergence():
    peaks = {}
    for n, dt in ((2, 1e-5), (4, 1e-5), (8, 1e-5), (8, 2e-5), (8, 4e-5)):
        model = slider_crank(elements=n).compile()
        sol = fl.simulate(model, 0.0838 / 2, dt)
        peaks[(n, dt)] = np.max(midpoint_deflection_over_length(sol))
    m = [peaks[(n, 1e-5)] for n in (2, 4, 8)]
    s = [peaks[(8, dt)] for dt in (4e-5, 2e-5, 1e-5)]
    assert abs(m[2] - m[1]) < abs(m[1] - m[0])
    assert abs(s[2] - s[1]) < abs(s[1] - s[0]) + 1e-6
    assert abs(m[2] - REF["rev1_max"]) < REF["tolerance_absolute"]


@pytest.mark.slow
def test_constraint_drift_over_1e5_steps():
    model = slider_crank(elements=8).compile()
    sol = fl.simulate(model, 1.0, 1e-5, save_every=100)
    assert sol.steps == 100000
    assert sol.constraint_drift() < 1e-10


@pytest.mark.slow
def test_elastic_four_bar_converges_with_mesh_and_to_rigid_when_stiff():
    def mid(n, E=7e10, elastic=True):
        mech = four_bar(elastic_coupler=elastic, elements=n, E=E, crank_speed=30.0)
        model = mech.compile(formulation="coupled" if elastic else "rigid")
        sol = fl.simulate(model, 0.2, 2e-4)
        return sol, (midpoint_deflection_over_length(sol, "coupler") if elastic else None)

    peaks = [np.max(np.abs(mid(n)[1])) for n in (2, 4, 8)]
    print("four-bar coupler peak |w_M|/L for 2, 4, 8 elements:", peaks)
    # converged to 1e-3 relative already with 4 elements (the response is first-mode dominated)
    assert abs(peaks[2] - peaks[1]) < 1e-3 * peaks[2]
    assert abs(peaks[1] - peaks[0]) < 1e-2 * peaks[2]
    rigid, _ = mid(4, elastic=False)
    soft, _ = mid(4, E=7e9)
    stiff, _ = mid(4, E=7e12)
    psi_r = rigid.joint("rocker_joint")[0]
    d_soft = np.max(np.abs(soft.joint("rocker_joint")[0] - psi_r))
    d_stiff = np.max(np.abs(stiff.joint("rocker_joint")[0] - psi_r))
    assert d_stiff < 0.02 * d_soft
