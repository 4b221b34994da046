"""The energy line says when the check is blind (issue 23: "unexplained 0 %" beside a ±42 %
quadrature error): work done between saved states (save_every > 1), or a quadrature
uncertainty of the work terms not below the share the check is to see, gives "energy check
blind: …" with what to change; a resolved balance gives its figures."""
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.library import crank_rocker, pendulum
from flexlink.results.energy_balance import BLIND_LIMIT, EnergyBalance, quadrature_uncertainty

RHO1 = fl.GeneralizedAlpha(rho_inf=1.0)


def _pushed_pendulum():
    mech = pendulum()
    mech.add(fl.PointLoad(name="push", body="arm", at="tip",
                          fn=lambda t: (0.0, 2 * jnp.sin(3 * t))))
    return mech.compile(formulation="rigid")


def test_work_between_saved_states_is_blind_and_every_step_gives_a_number():
    model = _pushed_pendulum()
    coarse = fl.simulate(model, 1.0, 0.01, integrator=RHO1, save_every=2).energy_balance
    assert coarse.blind() and coarse.save_every == 2
    line = coarse.line()
    assert line.startswith("energy check blind: ") and "save_every = 2" in line
    assert "save every step (save_every = 1)" in line and "unexplained" not in line
    fine = fl.simulate(model, 1.0, 0.01, integrator=RHO1).energy_balance
    assert not fine.blind() and fine.quadrature < BLIND_LIMIT
    assert fine.line().startswith("energy balance: scale ")
    assert f"unexplained {100 * fine.unexplained:.2g} %" in fine.line()


def test_a_quadrature_error_above_the_limit_is_blind_not_unexplained_0():
    t = np.linspace(0.0, 1.0, 11)
    z = np.zeros_like(t)
    bal = EnergyBalance(t, z + 1.0, z, z, z, z, z, -1e-3 * t, 1.0, 0.9, 0.42)
    assert bal.unexplained == 0.0 and bal.blind()
    line = bal.line()
    assert line.startswith("energy check blind: quadrature error of the work terms ±42 % of "
                           "the energy scale 1 J") and "use a smaller dt" in line
    assert not bal.blind(limit=0.5) and "unexplained 0 % (±42 %" in bal.line(limit=0.5)
    saved = EnergyBalance(t, z + 1.0, z, z, z, z, z, -1e-3 * t, 1.0, 0.9, 0.42, save_every=4)
    assert "save more often (save_every = 1)" in saved.line()


def test_quadrature_estimate_does_not_grow_with_the_run_for_a_resolved_power():
    """The trapezoid of a resolved p = sin(40 t) over 100 periods: its real error is tiny, and
    so is the estimate (a sum of the intervals' error bounds would grow with the run)."""
    t = np.linspace(0.0, 100 * 2 * np.pi / 40, 20001)
    p = np.sin(40 * t)
    trap = np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t))
    exact = (1 - np.cos(40 * t[-1])) / 40
    est = quadrature_uncertainty(t, p)
    assert abs(trap - exact) <= est < 1e-4          # a sum of the bounds: 8e-4, and growing


@pytest.mark.slow
def test_crank_rocker_coarse_saving_is_blind_and_every_step_gives_a_number():
    """The issue's model (coarse mesh, 0.02 s): saved every 4th step, blind; every step, its
    balance figures (it closes to 1e-4 of the scale)."""
    model = crank_rocker(coupler_elements=4, rocker_elements=3).compile()
    lines = {}
    for every in (4, 1):
        sol = fl.simulate(model, 0.02, 5e-5, save_every=every, initial="static")
        lines[every] = sol.energy_balance.line()
    print(lines)
    assert lines[4].startswith("energy check blind: ") and "save_every = 4" in lines[4]
    assert lines[1].startswith("energy balance: scale ") and "unexplained" in lines[1]
