"""The 45-degree bend (bend_45_degree.toml, Bathe & Bolourchi 1979) with the spatial
geometrically exact beam: tip displacements at P = 300, 450, 600 converged in the mesh and
within the file's 2 % of the published 8-element values."""
import numpy as np
import pytest

from flexlink.benchmarks import load_case, run_case

CASE = load_case("bend_45_degree")


@pytest.mark.slow
def test_tip_displacement_converges_in_the_mesh_and_matches_the_published_values():
    tol = CASE["reference"]["tolerance_relative"]
    tips = []
    for n in (8, 16, 32):
        rec = run_case("bend_45_degree", elements=n, series=True)
        for c in ("ux", "uy", "uz"):
            assert rec[f"{c}_rel_error"] < tol, (n, c, rec[f"{c}_rel_error"])
        s = rec["series"]
        tips.append(np.array([s["ux"], s["uy"], s["uz"]]))        # (3 components, 3 loads)
    d1, d2 = np.abs(tips[1] - tips[0]).max(), np.abs(tips[2] - tips[1]).max()
    assert d2 < d1 / 3.0, (d1, d2)            # second order in the element length
    # the intermediate loads move the tip monotonically outwards and up
    assert np.all(np.diff(tips[-1][2]) > 0) and np.all(np.diff(tips[-1][0]) < 0)
