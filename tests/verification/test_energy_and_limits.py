"""Energy conservation of an undamped elastic pendulum; elastic → rigid limit."""
import numpy as np
import pytest

import flexlink as fl
from flexlink.library import double_pendulum, pendulum


def _energy_drift(dt, t_end=0.5):
    model = pendulum(elastic=True, length=1.0, mass=1.0, EI=50.0, EA=1e5, elements=3,
                     angle=0.0, speed=0.0, gravity=9.81).compile()
    integ = fl.GeneralizedAlpha(rho_inf=1.0, atol=1e-13, rtol=1e-12)
    sol = fl.simulate(model, t_end, dt, integrator=integ)
    kin, strain, grav = sol.energy()
    total = kin + strain + grav
    scale = np.max(np.abs(kin))
    return np.max(np.abs(total - total[0])) / scale


@pytest.mark.slow
def test_energy_of_undamped_elastic_pendulum_is_conserved_at_second_order():
    e1, e2, e3 = (_energy_drift(dt) for dt in (4e-3, 2e-3, 1e-3))
    assert e3 < 1e-3
    assert e1 > e2 > e3
    order = np.log2(e2 / e3)
    assert order == pytest.approx(2.0, abs=0.35)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_numerical_damping_removes_energy_when_rho_inf_below_one():
    model = pendulum(elastic=True, length=1.0, mass=1.0, EI=50.0, EA=1e5, elements=3,
                     gravity=9.81).compile()
    sol = fl.simulate(model, 0.5, 4e-3, integrator=fl.GeneralizedAlpha(rho_inf=0.5))
    kin, strain, grav = sol.energy()
    total = kin + strain + grav
    assert total[-1] < total[0]


@pytest.mark.slow
def test_elastic_double_pendulum_converges_to_rigid_with_stiffness():
    rigid = fl.simulate(double_pendulum(elastic=True, elements=2).compile(formulation="rigid"),
                        0.6, 1e-3)
    th_rigid = rigid.joint("elbow")[0]
    diffs = []
    for ei in (2e2, 2e3, 2e4):
        model = double_pendulum(elastic=True, elements=2, EI=ei, EA=1e8).compile()
        sol = fl.simulate(model, 0.6, 1e-3)
        diffs.append(np.max(np.abs(sol.joint("elbow")[0] - th_rigid)))
    assert diffs[0] > diffs[1] > diffs[2]
    assert diffs[2] < 0.05 * diffs[0]
