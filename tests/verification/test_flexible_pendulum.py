"""Large elastic rotations: the very flexible pendulum (very_flexible_pendulum.toml) with the
large-rotation beam family, and both beam families on the spin-up beam."""
import numpy as np
import pytest

from flexlink.benchmarks import load_case, run_case

CASE = load_case("very_flexible_pendulum")
REF = CASE["reference"]


@pytest.fixture(scope="module")
def corot16():
    return run_case("very_flexible_pendulum", elements=16, dt=1e-3, series=True)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_lowest_tip_point_with_the_large_rotation_beam(corot16):
    rec = corot16
    assert rec["completed"] and rec["beam"] == "large_rotation"
    assert abs(rec["tip_y_min_error"]) < REF["tolerance_y_min"]
    assert abs(rec["tip_y_min_time_error"]) < REF["tolerance_y_min_time"]
    assert rec["tip_x_max_abs_error"] < REF["tolerance_absolute"]
    assert rec["tip_y_max_abs_error"] < REF["tolerance_absolute"]
    # the tip falls freely until the pin is felt (closed form)
    t = np.asarray(rec["series"]["t"])
    y = np.asarray(rec["series"]["tip_y"])
    assert y[np.argmin(np.abs(t - 0.1))] == pytest.approx(
        CASE["closed_form"]["free_fall_tip_y_at_0p1s"], abs=1e-3)
    # validity monitors: elastic rotations of radians are in the large-rotation beam's range;
    # the root reaches a Green-Lagrange strain of 0.35 (30 % stretch) at t = 0.6 s, beyond the
    # moderate strains (20 %) of a law linear in that strain: the strain monitor says so
    warned = rec["validity_warnings"]
    assert not [w for w in warned if "elastic rotation" in w]
    assert [w for w in warned if "axial strain 0.35" in w], warned


@pytest.mark.slow
def test_tip_path_converges_with_the_mesh_and_beats_the_moderate_rotation_beam():
    recs = {n: run_case("very_flexible_pendulum", elements=n, series=True) for n in (16, 32, 64)}
    paths = {n: np.stack([r["series"]["tip_x"], r["series"]["tip_y"]], axis=1)
             for n, r in recs.items()}
    d16 = np.max(np.linalg.norm(paths[16] - paths[32], axis=1))
    d32 = np.max(np.linalg.norm(paths[32] - paths[64], axis=1))
    print("tip path max distance [m]: 16-32 el.", d16, "32-64 el.", d32)
    # the path converges with the mesh (measured 15.9 mm, then 5.8 mm; finer meshes and steps
    # in benchmarks/pendulum_convergence.py) and the 32/64 difference is within the tolerance
    assert d32 < 0.5 * d16
    assert d32 < REF["tolerance_absolute"]
    recs.pop(16)
    for n, r in recs.items():
        assert abs(r["tip_y_min_error"]) < 1e-3, n           # the converged computed value
        assert r["tip_x_max_abs_error"] < REF["tolerance_absolute"]
        assert r["tip_y_max_abs_error"] < REF["tolerance_absolute"]
    assert recs[64]["tip_x_max_abs_error"] < 0.5 * recs[32]["tip_x_max_abs_error"]
    mod = run_case("very_flexible_pendulum", elements=32,
                   overrides={"beam": "moderate_rotation"})
    # the moderate-rotation beam misses the tip path by more than the tolerance
    assert max(mod["tip_x_max_abs_error"], mod["tip_y_max_abs_error"]) > \
        REF["tolerance_absolute"]
    # ... and says so: its elastic rotations leave its range (1.29 rad at 16 elements)
    assert [w for w in mod["validity_warnings"] if "elastic rotation" in w
            and "beam = 'moderate_rotation' (0.3 rad)" in w], mod["validity_warnings"]


@pytest.mark.slow
def test_spin_up_beam_with_both_families_and_their_difference_shrinks():
    tol = load_case("spin_up_beam")["reference"]["tolerance_relative"]
    tips = {}
    for beam in ("moderate_rotation", "large_rotation"):
        for n in (4, 8):
            rec = run_case("spin_up_beam", elements=n, dt=2e-3, series=True,
                           overrides={"beam": beam})
            if n == 8:
                assert rec["tip_transverse_displacement_max_rel_error"] < tol, beam
                assert rec["tip_axial_displacement_max_rel_error"] < tol, beam
            tips[beam, n] = np.asarray(rec["series"]["tip_transverse_displacement"])
    d4 = np.max(np.abs(tips["moderate_rotation", 4] - tips["large_rotation", 4]))
    d8 = np.max(np.abs(tips["moderate_rotation", 8] - tips["large_rotation", 8]))
    print("spin-up |moderate - large| max tip v [m]: 4 el", d4, "8 el", d8)
    assert d8 < d4
