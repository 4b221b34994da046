"""The stability chart's continuation (issue 25): each point's shooting starts from its
converged neighbour's orbit (the previous value of the first parameter, else of the last),
falls back to the file's guess where that start fails, and `continuation=False` never uses it.
The orbit and Floquet functions are stand-ins that record what they were given."""
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import flexlink as fl
import flexlink.analyses.floquet as floquet_module
from flexlink.io.model_file import load_model

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "slider_crank_periodic.toml"


@pytest.fixture
def recorder(monkeypatch):
    calls = []
    monkeypatch.setattr(floquet_module, "floquet", lambda orb, tol: SimpleNamespace(
        largest=orb.mu, verdict="stable", physical_modulus=np.array([orb.mu]),
        steps_per_period=10))

    def orbit(model, *, period, dt, integrator, **kw):
        calls.append(kw)
        if kw.get("guess") == "given" and kw.get("fail_given"):
            raise fl.SimulationError("the continued start did not converge")
        k = len(calls)
        q = np.full(3, float(k))
        return SimpleNamespace(solution=SimpleNamespace(q=[q], qd=[-q]), iterations=1,
                               mu=0.1 * k)
    return calls, orbit


def chart(orbit, **kw):
    mech, _ = load_model(EXAMPLE)
    return fl.stability_chart(mech, {"crank_joint.drive.speed": [100.0, 110.0, 120.0],
                                     "rod.diameter": [0.005, 0.006]},
                              period=0.05, dt=0.005, orbit=orbit, **kw)


def test_each_point_starts_from_its_converged_neighbour(recorder):
    calls, orbit = recorder
    ch = chart(orbit)
    # grid order (speed, diameter), the last fastest: (0,0) (0,1) (1,0) (1,1) (2,0) (2,1)
    assert "guess" not in calls[0]                         # the first point: the file's guess
    assert calls[1]["guess"] == "given"                    # (0,1) from (0,0): the last axis
    np.testing.assert_array_equal(calls[1]["q_guess"], np.full(3, 1.0))
    np.testing.assert_array_equal(calls[1]["qd_guess"], -np.full(3, 1.0))
    np.testing.assert_array_equal(calls[2]["q_guess"], np.full(3, 1.0))    # (1,0) from (0,0)
    np.testing.assert_array_equal(calls[3]["q_guess"], np.full(3, 2.0))    # (1,1) from (0,1)
    assert all(c["guess"] == "given" for c in calls[1:]) and len(calls) == 6
    assert ch.largest.shape == (3, 2) and np.all(np.isfinite(ch.largest))


def test_a_failed_continued_start_falls_back_to_the_guess(recorder):
    calls, orbit = recorder
    ch = chart(orbit, fail_given=True)
    given = [c for c in calls if c.get("guess") == "given"]
    plain = [c for c in calls if c.get("guess") != "given"]
    assert len(given) == 5 and len(plain) == 6                # each point retried once
    assert not ch.failures and np.all(np.isfinite(ch.largest))


def test_without_continuation_every_point_uses_the_guess(recorder):
    calls, orbit = recorder
    chart(orbit, continuation=False)
    assert len(calls) == 6 and all("guess" not in c for c in calls)
