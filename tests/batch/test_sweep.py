"""flexlink.sweep: batched variants equal the same variants run one by one, one trace per
structure, per-variant result codes, clear errors for bad sweeps."""
import numpy as np
import pytest

import flexlink as fl
from flexlink.library import cantilever, slider_crank, spin_up_beam
from flexlink.parameters import with_parameters

T_END, DT = 2e-3, 1e-5


@pytest.fixture(scope="module")
def crank():
    return slider_crank(elements=4)


@pytest.fixture(scope="module")
def crank_sweep(crank):
    return fl.sweep(crank, {"rod.diameter": [5e-3, 7e-3], "crank_joint.drive.speed": [100.0, 150.0]},
                    t_end=T_END, dt=DT, save_every=5)


@pytest.mark.slow
def test_sweep_equals_one_by_one(crank, crank_sweep):
    res = crank_sweep
    assert res.n_variants == 4 and np.all(res.code == 0)
    assert res.values(1) == {"rod.diameter": 5e-3, "crank_joint.drive.speed": 150.0}
    for k in range(4):
        sol = fl.simulate(with_parameters(crank, res.values(k)).compile(), T_END, DT,
                          save_every=5)
        np.testing.assert_allclose(res.t, sol.t, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(res.newton_iterations[k], sol.newton_iterations)
        # positions to 1e-12 of their scale. Speeds and multipliers of this stiff rod (h = 1e-5
        # s, axial modes near 1e5 rad/s) are reproducible only to ~1e-11 and ~1e-8: moving one
        # initial elastic coordinate by 1e-18 m changes a single run by 1.0e-11 (q̇) and 1.4e-8
        # (λ) of their scale (measured 2026-12-22), and batched XLA kernels differ from
        # unbatched ones in the last bit; the multipliers of a run at the default Newton
        # tolerance are themselves accurate to 6e-8 .. 3e-7 of their scale (against a run at
        # atol = rtol = 1e-13), so agreement to 5e-8 is agreement to the solver's accuracy.
        np.testing.assert_allclose(res.q[k], sol.q, rtol=0, atol=1e-12 * np.max(np.abs(sol.q)))
        np.testing.assert_allclose(res.qd[k], sol.qd, rtol=0,
                                   atol=1e-10 * np.max(np.abs(sol.qd)))
        np.testing.assert_allclose(res.lam[k], sol.lam, rtol=0,
                                   atol=5e-8 * np.max(np.abs(sol.lam)))
    # the variants really differ (the parameters reached the model)
    assert np.max(np.abs(res.q[0] - res.q[2])) > 1e-6
    assert np.max(np.abs(res.q[0] - res.q[1])) > 1e-3


@pytest.mark.slow
def test_one_trace_per_structure(crank, traces):
    fl.sweep(crank, {"rod.diameter": [5e-3, 7e-3], "crank_joint.drive.speed": [100.0, 150.0]},
             t_end=T_END, dt=DT, save_every=5)
    before = traces["run_chunk"]
    res = fl.sweep(crank, {"rod.E": [1.5e11, 2e11, 2.5e11, 3e11]}, t_end=T_END, dt=DT,
                   save_every=5)
    assert np.all(res.code == 0)
    assert traces["run_chunk"] == before   # values changed: no retrace
    # the solution of a variant is a full Solution, outputs by name work
    sol = res.solution(3)
    assert sol.node_displacement("rod", "mid").shape[0] == res.t.size


@pytest.mark.parametrize("tight", [pytest.param(True, marks=pytest.mark.slow),
                                   pytest.param(False, marks=pytest.mark.slow)])
def test_open_chain_equals_one_by_one(tight):
    """Batched and single runs agree to 1e-12 in q and q̇, with the default (modified) Newton
    and with full Newton converged to round-off."""
    m = spin_up_beam(elements=4)
    integ = fl.GeneralizedAlpha(atol=1e-15, rtol=1e-14, modified=False) if tight else None
    res = fl.sweep(m, {"beam.EI": [1.0e4, 1.4e4, 2.0e4]}, t_end=1.0, dt=1e-2, integrator=integ)
    assert np.all(res.code == 0)
    assert np.max(np.abs(res.q[0] - res.q[2])) > 1e-6
    for k in range(3):
        sol = fl.simulate(with_parameters(m, res.values(k)).compile(), 1.0, 1e-2,
                          integrator=integ)
        for a, b in ((res.q[k], sol.q), (res.qd[k], sol.qd)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.max(np.abs(b)))
        # accelerations of the stiff axial dofs are ω² (≈ 5e7 1/s²) times the round-off of
        # the positions: they agree to ~1e-11 of their scale, the floor of float64 here
        np.testing.assert_allclose(res.qdd[k], sol.qdd, rtol=0,
                                   atol=1e-9 * np.max(np.abs(sol.qdd)))


@pytest.mark.slow
def test_structures_grouped(crank, traces):
    before = traces["run_chunk"]
    m = cantilever(elements=2, tip_force=(0.0, -10.0))
    res = fl.sweep(m, {"beam.elements": [2, 4], "beam.EI": [1e3, 2e3]}, t_end=5e-3, dt=1e-3)
    assert traces["run_chunk"] - before == 2          # two meshes: two programs
    for k in range(4):
        sol = fl.simulate(with_parameters(m, res.values(k)).compile(), 5e-3, 1e-3)
        tip = res.solution(k).node_displacement("beam", "tip")
        np.testing.assert_allclose(tip, sol.node_displacement("beam", "tip"), rtol=1e-12,
                                   atol=1e-15)


@pytest.mark.slow
def test_failed_variant_does_not_spoil_others():
    m = cantilever(elements=4, tip_force=(0.0, -1.0))
    integ = fl.GeneralizedAlpha(max_iter=6, max_halvings=0)
    res = fl.sweep(m, {"tip_load.force[1]": [-1.0, -1e6, -2.0]}, t_end=0.02, dt=1e-3,
                   integrator=integ)
    assert list(res.code) == [0, 1, 0]
    assert res.failure_time[1] == pytest.approx(1e-3) and np.isnan(res.failure_time[0])
    assert np.all(np.isfinite(res.q[[0, 2]]))
    assert np.all(np.isnan(res.q[1, 1:]))     # nothing after the failure pretends to be a state
    sol = res.solution(1)
    assert sol.t.size == 1 and isinstance(sol.failure, fl.SimulationError)
    for k in (0, 2):
        ref = fl.simulate(with_parameters(m, res.values(k)).compile(), 0.02, 1e-3,
                          integrator=integ)
        np.testing.assert_allclose(res.q[k], ref.q, rtol=1e-12, atol=1e-15)


def test_bad_sweeps_raise_clear_errors(crank):
    with pytest.raises(fl.ModelError, match="rod has no 'youngs'"):
        fl.sweep(crank, {"rod.youngs": [1.0]}, t_end=T_END, dt=DT)
    with pytest.raises(fl.ModelError, match=r"variant 1 .*rod.diameter=-0.001"):
        fl.sweep(crank, {"rod.diameter": [5e-3, -1e-3]}, t_end=T_END, dt=DT)
    with pytest.raises(fl.ModelError, match="equal length"):
        fl.sweep(crank, {"rod.diameter": [5e-3, 6e-3], "rod.E": [1e11]}, t_end=T_END, dt=DT,
                 grid="zip")
    with pytest.raises(fl.ModelError, match="not finite"):
        fl.sweep(crank, {"rod.diameter": [float("nan")]}, t_end=T_END, dt=DT)


@pytest.mark.slow
def test_dataset(crank_sweep):
    ds = crank_sweep.to_dataset(outputs={"mid_w": lambda s: s.node_displacement("rod", "mid")[:, 1]})
    assert ds["q"].dims == ("variant", "time", "coordinate")
    np.testing.assert_array_equal(ds["rod.diameter"].values, [5e-3, 5e-3, 7e-3, 7e-3])
    assert ds["mid_w"].shape == (4, crank_sweep.t.size)
    assert list(ds["code"].values) == [0, 0, 0, 0]
