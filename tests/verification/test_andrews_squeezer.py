"""Andrews' squeezing mechanism (examples/andrews_squeezer.toml) against the published reference
of the Test Set for IVP Solvers (problem "andrews", Univ. Bari / CWI, `andsoln`: PSIDE at
rtol = atol = 1e-14 on a Cray C90), with the default integrator settings.

Seven rigid bodies, three loops closing at one point, a spring and a motor torque: an index-3
problem whose positions turn ~2.5 revolutions in 0.03 s. The default Newton must give the
accuracy of the method: ≤ 1e-6 relative error on each position at dt = 2e-6, and the
second-order convergence of generalized-α as dt shrinks (observed order ≥ 1.8 from 1e-5 to
1e-6). With the former stopping test (increment ≤ tolerance, without the contraction factor)
the error stalled at 4e-5 and grew to 2.5e-4 at dt = 1e-6.
"""
from pathlib import Path

import numpy as np
import pytest

import flexlink as fl
from flexlink.io.model_file import load_model

MODEL = Path(__file__).resolve().parents[2] / "examples" / "andrews_squeezer.toml"
T_END = 0.03
#: positions at t = 0.03 s, the test set's reference solution (y(1..7) of `andsoln`)
REFERENCE = {"beta": 0.1581077119629904e2, "Theta": -0.1575637105984298e2,
             "gamma": 0.4082224013073101e-1, "Phi": -0.5347301163226948,
             "delta": 0.5244099658805304, "Omega": 0.5347301163226948,
             "epsilon": 0.1048080741042263e1}


@pytest.fixture(scope="module")
def model():
    mech, analyses = load_model(MODEL)
    a = analyses["transient"]
    assert (a.t_end, a.dt, a.formulation) == (T_END, 2e-6, "rigid")
    return mech.compile(formulation="rigid")


def relative_errors(model, dt):
    """Relative error of each of the seven positions at t = 0.03 s, run at default settings."""
    sol = fl.simulate(model, T_END, dt, save_every=int(round(T_END / dt)))
    assert sol.t[-1] == pytest.approx(T_END)
    return np.array([abs(float(sol.joint(k)[0][-1]) - v) / abs(v) for k, v in REFERENCE.items()])


@pytest.mark.slow
def test_default_settings_reach_1e_6_and_second_order(model):
    errors = {dt: relative_errors(model, dt) for dt in (1e-5, 2e-6, 1e-6)}
    assert np.all(errors[2e-6] <= 1e-6), errors[2e-6]
    worst = {dt: e.max() for dt, e in errors.items()}
    order = np.log(worst[1e-5] / worst[1e-6]) / np.log(10.0)
    assert order >= 1.8, (worst, order)
    # it keeps converging below 2e-6 (the former test got worse there)
    assert worst[1e-6] < 0.5 * worst[2e-6]


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_model_file_checks_and_assembles(model):
    """The file loads, its loops close at the test set's consistent initial angles (g ≈ 1e-17),
    and the initial accelerations are the test set's (β'' = 14222.44, Θ'' = −10666.83)."""
    sol = fl.simulate(model, 4e-6, 2e-6)
    qdd = {k: float(sol.joint(k)[2][0]) for k in ("beta", "Theta", "gamma")}
    assert qdd["beta"] == pytest.approx(14222.4439199541, rel=1e-8)
    assert qdd["Theta"] == pytest.approx(-10666.8329399656, rel=1e-8)
    assert abs(qdd["gamma"]) < 1e-6
    assert float(np.max(np.abs(sol.constraint_drift()))) < 1e-12
    # the results name the motor torque and the spring's state: compressed at the start,
    # L = 0.0526725 m < l0 = 0.07785 m, pushing with c0 (l0 − L) = 114.05 N
    from flexlink.results.dataset import to_dataset
    ds = to_dataset(sol)
    np.testing.assert_allclose(ds["motor_torque"].values, 0.033)
    assert float(ds["spring_length"][0]) == pytest.approx(0.0526725, abs=1e-7)
    assert float(ds["spring_tension"][0]) == pytest.approx(
        4530.0 * (float(ds["spring_length"][0]) - 0.07785), rel=1e-12)
    assert float(ds["spring_tension"][0]) == pytest.approx(-114.05, abs=0.01)
