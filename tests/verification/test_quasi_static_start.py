"""The running state of a driven loop (`flexlink.analyses.running_state`, initial =
"quasi_static") on the crank-rocker of the design study (ground 0.30 m, rigid crank 0.08 m at
120 rad/s, steel coupler 0.28 m and rocker 0.20 m of 8 mm):

* the rigid model's state has the joint speeds of the closed-form vector loop (−163.6 and
  −43.6 rad/s at crank angle 0) to 1e-8, the elastic model's satisfy the loop's kinematics at
  its deformed configuration (Γ q̇ = 0);
* the elastic rates are the time derivative of the quasi-static path (central differences);
* a run started quasi-static follows the quasi-static response over the first crank turn to
  10 % of its peak (an undeformed start rings at the coupler's first frequency far beyond that);
* `modes` at speed linearizes about that state; at zero speed it gives the rest frequencies.
"""
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import flexlink as fl
from flexlink.cli import app
from flexlink.io.model_file import load_model
from flexlink.analyses.assembly import _g_and_jac
from flexlink.analyses.initial_state import elastic_coordinates, equilibrium_start
from flexlink.analyses.modes import modes
from flexlink.analyses.running_state import quasi_static, quasi_static_path
from flexlink.analyses.static import solve_static
from flexlink.library import crank_rocker

A, B, C, D = 0.08, 0.28, 0.20, 0.30           # crank, coupler, rocker, ground [m]
OMEGA = 120.0                                 # crank speed [rad/s]
EXAMPLE = Path(__file__).parents[2] / "examples" / "crank_rocker.toml"


def loop_speeds(theta: float, omega: float):
    """Closed-form (vector loop) coupler and rocker joint speeds [rad/s] of the crank-rocker
    (elbow of the library's branch: the coupler above the ground line) at crank angle θ."""
    pa = A * np.array([math.cos(theta), math.sin(theta)])
    pd = np.array([D, 0.0])
    e = pd - pa
    dist = np.linalg.norm(e)
    # the coupler-rocker pin P: |P − pa| = B, |P − pd| = C, above the line pa → pd
    x = (B**2 - C**2 + dist**2) / (2 * dist)
    h = math.sqrt(B**2 - x**2)
    u = e / dist
    p = pa + x * u + h * np.array([-u[1], u[0]])
    phi3 = math.atan2(*(p - pa)[::-1])
    phi4 = math.atan2(*(p - pd)[::-1])
    # a ω2 (−sin θ, cos θ) + b ω3 (−sin φ3, cos φ3) = c ω4 (−sin φ4, cos φ4)
    m = np.array([[-B * math.sin(phi3), C * math.sin(phi4)],
                  [B * math.cos(phi3), -C * math.cos(phi4)]])
    rhs = -A * omega * np.array([-math.sin(theta), math.cos(theta)])
    w3, w4 = np.linalg.solve(m, rhs)
    return w3 - omega, w4                     # relative coupler joint, absolute rocker joint


def coords(model, joint):
    return model.top.coord_names.index(next(c for c in model.top.coord_names
                                            if c.startswith(joint)))


@pytest.mark.slow
def test_rigid_running_state_has_the_closed_form_loop_speeds():
    model = crank_rocker().compile("rigid")
    st = quasi_static(model, 0.0)
    w3, w4 = loop_speeds(0.0, OMEGA)
    assert (w3, w4) == pytest.approx((-163.6364, -43.6364), abs=1e-4)
    assert st.qd[coords(model, "coupler_joint")] == pytest.approx(w3, rel=1e-8)
    assert st.qd[coords(model, "rocker_joint")] == pytest.approx(w4, rel=1e-8)
    # a quarter turn on: still the loop's speeds
    st = quasi_static(model, 0.25 * math.pi / OMEGA, st.q, st.qd)
    w3, w4 = loop_speeds(0.25 * math.pi, OMEGA)
    assert st.qd[coords(model, "coupler_joint")] == pytest.approx(w3, rel=1e-8)
    assert st.qd[coords(model, "rocker_joint")] == pytest.approx(w4, rel=1e-8)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_running_state_of_the_crank_rocker_and_its_rates():
    model = crank_rocker(coupler_elements=4, rocker_elements=2).compile()
    period = 2 * math.pi / OMEGA
    st = quasi_static(model, 0.0)
    g, gam = (np.asarray(v) for v in _g_and_jac(model, st.q))
    assert np.max(np.abs(g)) <= 1e-12
    assert np.max(np.abs(gam @ st.qd)) <= 1e-9 * np.max(np.abs(st.qd))
    w3, w4 = loop_speeds(0.0, OMEGA)              # deformed loop: near the rigid speeds
    assert st.qd[coords(model, "coupler_joint")] == pytest.approx(w3, rel=1e-3)
    assert st.qd[coords(model, "rocker_joint")] == pytest.approx(w4, rel=1e-3)
    # the rates are the path's time derivative
    h = 1e-6
    t1 = 0.1 * period
    s0 = quasi_static(model, t1, st.q, st.qd)
    sp = quasi_static(model, t1 + h, s0.q, s0.qd)
    sm = quasi_static(model, t1 - h, s0.q, s0.qd)
    fd = (sp.q - sm.q) / (2 * h)
    np.testing.assert_allclose(s0.qd, fd, atol=1e-6 * np.max(np.abs(s0.qd)))
    elastic = elastic_coordinates(model)
    assert np.max(np.abs(s0.qd[elastic])) > 1e-3        # the elastic rates are not zero


@pytest.mark.slow
def test_example_started_quasi_static_follows_its_running_state_over_the_first_turn():
    mech, analyses = load_model(EXAMPLE)[:2]
    a = analyses["transient"]
    assert a.initial == "quasi_static"
    model = mech.compile()
    period = 2 * math.pi / OMEGA
    path = quasi_static_path(model, np.linspace(0.0, period, 49))
    w_qs = path.node_displacement("coupler", "mid")[:, 1]
    peak = np.max(np.abs(w_qs))
    assert 3e-4 < peak < 1e-3
    t_end = math.ceil(period / a.dt) * a.dt             # one turn in whole steps
    dev = {}
    for initial in ("quasi_static", "undeformed"):
        sol = fl.simulate(model, t_end, a.dt, integrator=a.integrator(), initial=initial)
        assert sol.initial == initial
        w = sol.node_displacement("coupler", "mid")[:, 1]
        dev[initial] = np.max(np.abs(np.interp(path.t, sol.t, w) - w_qs)) / peak
    assert dev["quasi_static"] <= 0.10, dev
    assert dev["undeformed"] >= 0.5, dev             # the start-up ringing it removes


@pytest.mark.slow
def test_modes_file_of_the_example_records_the_running_state(tmp_path):
    out = tmp_path / "modes.nc"
    r = CliRunner().invoke(app, ["modes", str(EXAMPLE), "-n", "4", "-o", str(out)])
    assert r.exit_code == 0, r.output
    import xarray as xr

    with xr.open_dataset(out) as ds:
        q, qd = ds["q_equilibrium"].values, ds["qd_equilibrium"].values
        names = [str(n) for n in ds["coordinate"].values]
        assert "quasi-static running state" in ds.attrs["equilibrium"]
    model = load_model(EXAMPLE)[0].compile()
    assert names == list(model.top.coord_names)
    _, gam = (np.asarray(v) for v in _g_and_jac(model, q))
    assert np.max(np.abs(gam @ qd)) <= 1e-8 * OMEGA       # the loop's speeds at that state
    w3, w4 = loop_speeds(0.0, OMEGA)
    assert qd[coords(model, "coupler_joint")] == pytest.approx(w3, rel=1e-3)
    assert qd[coords(model, "rocker_joint")] == pytest.approx(w4, rel=1e-3)
    assert qd[coords(model, "crank_joint")] == OMEGA


def test_modes_at_speed_are_taken_about_the_running_state_and_at_rest_are_the_rest_ones():
    model = crank_rocker(coupler_elements=4, rocker_elements=2).compile()
    res = modes(model, 0.0, n_modes=3)
    assert "quasi-static running state" in res.equilibrium
    ic, ir = coords(model, "coupler_joint"), coords(model, "rocker_joint")
    # the state's speeds are the loop's at its (deformed) configuration: Γ q̇ = 0 …
    _, gam = (np.asarray(v) for v in _g_and_jac(model, res.q))
    assert np.max(np.abs(gam @ res.qd)) <= 1e-9 * OMEGA
    # … and the rigid loop's to the deformation
    w3, w4 = loop_speeds(0.0, OMEGA)
    assert res.qd[ic] == pytest.approx(w3, rel=1e-3) and res.qd[ir] == pytest.approx(w4,
                                                                                   rel=1e-3)
    # at rest: the static equilibrium's modes, the coupler's first the pinned-pinned bar's
    rest = crank_rocker(coupler_elements=4, rocker_elements=2, crank_speed=0.0).compile()
    r0 = modes(rest, 0.0, n_modes=3)
    assert "static equilibrium" in r0.equilibrium
    st = solve_static(rest, 0.0)
    r_static = modes(rest, 0.0, q=st.q, n_modes=3)
    np.testing.assert_allclose(r0.frequencies, r_static.frequencies, rtol=1e-10)
    ei = 2.0e11 * math.pi * 0.008**4 / 64
    mu = 7850.0 * math.pi * 0.008**2 / 4
    pinned = math.pi**2 / B**2 * math.sqrt(ei / mu)
    assert r0.frequencies[0] == pytest.approx(pinned, rel=0.01)
    # at speed the coupler's first mode is stiffened by the running state (a few per cent)
    assert 1.0 < res.frequencies[0] / r0.frequencies[0] < 1.05


@pytest.mark.slow
def test_open_chain_at_constant_speed_quasi_static_is_its_steady_state():
    from flexlink.library import spinning_beam

    model = spinning_beam(EA=1e7, EI=1.0, mass_per_length=1.0, speed=2.0, elements=2).compile()
    q_s, _ = equilibrium_start(model, 0.0, model.p.q0, model.p.qd0, "steady")
    st = quasi_static(model, 0.0)
    np.testing.assert_allclose(st.q, q_s, atol=1e-12 * max(1.0, np.max(np.abs(q_s))))
    assert np.max(np.abs(st.qd[elastic_coordinates(model)])) <= 1e-12   # steady: no rates
    assert np.max(np.abs(q_s[elastic_coordinates(model)])) > 0           # but stretched
