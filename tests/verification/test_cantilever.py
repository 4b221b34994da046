"""Cantilever: static tip deflection and clamped-free frequencies."""
import numpy as np
import pytest

import flexlink as fl
from flexlink.library import cantilever

L, EI, EA, RHOA = 2.0, 1.5e3, 3e8, 2.5


def test_linear_static_tip_deflection_is_exact_with_four_elements():
    p = 12.0
    model = cantilever(length=L, EI=EI, EA=EA, elements=4, tip_force=(0.0, -p)).compile()
    st = fl.solve_static(model, linear=True)
    tip = st.node_displacement("beam", "tip")
    assert tip[1] == pytest.approx(-p * L**3 / (3 * EI), rel=1e-10)
    assert tip[2] == pytest.approx(-p * L**2 / (2 * EI), rel=1e-10)


def test_nonlinear_static_approaches_linear_as_load_vanishes():
    """An inclined tip load (axial compression + transverse): the axial force changes the bending
    through K_G (beam-column effect), an effect of first order in the load."""
    devs = []
    for p in (100.0, 10.0, 1.0):
        force = (-0.5 * p, -p)
        model = cantilever(length=L, EI=EI, EA=EA, elements=4, tip_force=force).compile()
        tip = fl.solve_static(model).node_displacement("beam", "tip")
        lin = fl.solve_static(model, linear=True).node_displacement("beam", "tip")
        assert lin[1] == pytest.approx(-p * L**3 / (3 * EI), rel=1e-10)
        devs.append(abs(tip[1] / lin[1] - 1.0))
    assert devs[0] > devs[1] > devs[2] > 0
    assert devs[2] < 1e-3
    assert devs[1] / devs[2] == pytest.approx(10.0, rel=0.05)


BETA = np.array([1.8751040687, 4.6940911330, 7.8547574382])


def _frequency_errors(n_el):
    model = cantilever(length=L, EI=EI, EA=EA, mass_per_length=RHOA, elements=n_el).compile()
    res = fl.modes(model)
    bending = [w for w in res.frequencies if w < 0.5 * np.sqrt(EA / RHOA) / L]
    exact = BETA**2 * np.sqrt(EI / (RHOA * L**4))
    return np.abs(np.asarray(bending[:3]) - exact) / exact


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_clamped_free_frequencies_with_eight_elements():
    assert np.all(_frequency_errors(8) < 1e-3)


@pytest.mark.slow
def test_frequency_convergence_rate_with_mesh_refinement():
    e4, e8, e16 = (_frequency_errors(n)[1] for n in (4, 8, 16))
    order = np.log2(e8 / e16)
    assert e4 > e8 > e16
    assert order > 3.5      # Hermite cubic elements: frequency error O(h^4)
