"""Chordwise and flapwise frequencies of a spinning cantilever (rotating_cantilever_frequencies.toml)."""
import numpy as np
import pytest

import flexlink as fl
from flexlink.benchmarks import load_case, run_case
from flexlink.library import spinning_beam

CASE = load_case("rotating_cantilever_frequencies")


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_chordwise_and_flapwise_frequencies_within_tolerance_for_all_gamma():
    """Chordwise: the planar spinning beam; flapwise (out of the plane of rotation): the same
    beam in space with the spatial twin family, both to the file's 0.2 % at every gamma."""
    rec = run_case("rotating_cantilever_frequencies", elements=16)
    tol = CASE["reference"]["tolerance_relative"]
    for key in ("chord1", "chord2", "flap1", "flap2"):
        assert rec[f"{key}_max_rel_error"] < tol, key


def test_without_geometric_stiffening_first_chordwise_mode_goes_imaginary():
    omega0 = 3.5160  # gamma at which omega1^2 - Omega^2 crosses zero
    for gamma, stable in ((3.0, True), (3.4, True), (3.7, False), (5.0, False)):
        model = spinning_beam(EA=1e7, EI=1.0, mass_per_length=1.0, speed=gamma,
                              elements=8).compile(formulation="linear")
        res = fl.modes(model, gyroscopic=False)
        assert (res.omega_squared[0] > 0) == stable
        if stable:
            assert res.frequencies[0] == pytest.approx(np.sqrt(omega0**2 - gamma**2), rel=3e-3)
        else:
            assert np.isnan(res.frequencies[0])
