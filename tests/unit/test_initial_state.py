"""A transient run that starts from equilibrium: `simulate(..., initial="static" | "steady")`
and the [[analysis]] key `initial` (flexlink.analyses.initial_state)."""
from pathlib import Path
from typing import get_args

import equinox as eqx
import numpy as np
import pytest
from typer.testing import CliRunner

import flexlink as fl
from flexlink.analyses import initial_state
from flexlink.analyses.initial_state import (INITIAL_STATES, dependent_coordinates,
                                             elastic_coordinates, equilibrium_start)
from flexlink.analyses.simulate import start
from flexlink.cli import app
from flexlink.distributed import plan_sweep
from flexlink.errors import ModelError, SimulationError
from flexlink.io.model_file import dumps_model, load_model
from flexlink.io.netcdf import load_results
from flexlink.io.schema import TransientS
from flexlink.analyses.assembly import _g_and_jac
from flexlink.kane.residual import residual
from flexlink.library import cantilever, four_bar, spinning_beam

EXAMPLES = Path(__file__).parents[2] / "examples"
L, EI, EA, RHO_A, G = 1.0, 1e3, 1e8, 1.0, 9.81
T_END, DT = 0.2, 1e-3           # ~3.5 periods of the first bending mode (17.7 Hz)


def _cantilever():
    return cantilever(length=L, EA=EA, EI=EI, mass_per_length=RHO_A, elements=4, gravity=G)


@pytest.fixture(scope="module")
def cantilever_runs():
    model = _cantilever().compile(formulation="coupled")
    return {init: fl.simulate(model, T_END, DT, initial=init)
            for init in ("static", "undeformed")}


def test_static_start_holds_the_gravity_deflection_without_ringing(cantilever_runs):
    sol = cantilever_runs["static"]
    v = sol.node_displacement("beam", "tip")[:, 1]
    exact = -RHO_A * G * L**4 / (8 * EI)              # Euler–Bernoulli, uniform load
    # cubic Hermite elements with consistent loads are nodally exact: measured 4e-15
    assert v[0] == pytest.approx(exact, rel=1e-9)
    # no ringing: measured max |v − v(0)| = 9e-15 |v(0)|
    assert np.max(np.abs(v - v[0])) <= 1e-9 * abs(v[0])
    assert np.all(sol.qd[0, elastic_coordinates(sol.model)] == 0.0)
    assert sol.initial == "static" and not sol.warnings


def test_undeformed_start_rings_about_the_static_deflection(cantilever_runs):
    v = cantilever_runs["undeformed"].node_displacement("beam", "tip")[:, 1]
    static = cantilever_runs["static"].node_displacement("beam", "tip")[0, 1]
    assert v[0] == 0.0
    # it swings to ≈ twice the static deflection: amplitude ≈ |static| about the static value
    assert np.max(np.abs(v - static)) == pytest.approx(abs(static), rel=0.05)
    assert cantilever_runs["undeformed"].initial == "undeformed"


@pytest.mark.slow
def test_steady_start_of_a_spinning_beam_is_its_centrifugal_stretch():
    w = 10.0
    model = spinning_beam(length=L, EA=1e7, EI=1.0, mass_per_length=RHO_A, speed=w,
                          elements=4).compile()
    exact = RHO_A * w**2 * L**3 / (3 * 1e7)           # u(L) of a uniform rotating bar
    runs = {init: fl.simulate(model, 0.02, 1e-4, initial=init)
            for init in ("steady", "undeformed")}
    u = runs["steady"].node_displacement("beam", "tip")
    # linear axial elements are nodally exact; the rest is the stretch's own softening and
    # the Green–Lagrange strain, O(ρAω²L²/EA) = 1e-5 (measured −2.0e-6)
    assert u[0, 0] == pytest.approx(exact, rel=1e-5)
    assert np.max(np.abs(u[:, 0] - u[0, 0])) <= 1e-9 * u[0, 0]      # measured 4e-15
    assert np.max(np.abs(u[:, 1])) <= 1e-12
    ring = runs["undeformed"].node_displacement("beam", "tip")[:, 0]
    assert np.max(np.abs(ring - u[0, 0])) > 0.5 * u[0, 0]           # rings axially


def _free_four_bar():
    """Four-bar with an elastic coupler, under gravity, its crank free (one DOF)."""
    mech = four_bar(elastic_coupler=True, elements=2, gravity=G)
    return mech.replace("crank_joint", drive=None).compile()


@pytest.mark.slow
def test_static_start_of_a_loop_solves_its_equilibrium_holding_the_dof():
    model = _free_four_bar()
    q0, qd0 = start(model, 0.0, model.p.q0, model.p.qd0, assemble=True,
                    allow_redundant=False)
    dep, held = dependent_coordinates(model, q0)
    assert len(dep) == 2 and len(held) == 1           # 3 free joint coordinates, 2 rows
    q, qd = equilibrium_start(model, 0.0, q0, qd0, "static")
    elastic = elastic_coordinates(model)
    assert np.max(np.abs(q[elastic])) > 1e-6           # the coupler sags
    assert q[held[0]] == pytest.approx(float(q0[held[0]]), abs=1e-12)
    g, gam = (np.asarray(x) for x in _g_and_jac(model, q))
    assert np.max(np.abs(g)) <= 1e-12
    np.testing.assert_allclose(gam @ qd, 0.0, atol=1e-10)
    assert np.all(qd[elastic] == 0.0)
    # r(q, 0, 0) + Γᵀλ = 0 on the rows of the unknowns, for some λ (least squares)
    z = np.zeros_like(q)
    r = np.asarray(eqx.filter_jit(residual)(model, q, z, z, 0.0))
    rows = elastic + dep
    lam = np.linalg.lstsq(gam[:, rows].T, -r[rows], rcond=None)[0]
    left = r[rows] + gam[:, rows].T @ lam
    assert np.max(np.abs(left)) <= 1e-8 * np.max(np.abs(r[rows]))
    # "steady" on a loop: refused, naming the choice
    with pytest.raises(ModelError, match=r'initial = "quasi_static" \(the running state'):
        equilibrium_start(model, 0.0, q0, qd0, "steady")
    with pytest.raises(ModelError, match="closed loops"):
        fl.simulate(model, 0.01, 1e-3, initial="steady")


def test_a_bad_value_and_a_failed_equilibrium_error_clearly(monkeypatch):
    model = _cantilever().compile()
    with pytest.raises(ModelError, match="initial must be one of 'undeformed', 'static', "
                                         "'steady'"):
        fl.simulate(model, 0.01, 1e-3, initial="rest")

    def fail(*a, **k):
        raise SimulationError("static equilibrium not found", residual=1.0, iterations=50)

    monkeypatch.setattr(initial_state, "solve_static", fail)
    with pytest.raises(SimulationError) as info:
        equilibrium_start(model, 0.0, model.p.q0, model.p.qd0, "static")
    assert 'initial = "static"' in str(info.value)
    keys = {r.key for r in info.value.remedies if r.key}
    assert keys == {"analysis.initial"}
    # the file's allowed values are the API's
    assert get_args(TransientS.model_fields["initial"].annotation) == INITIAL_STATES


def test_a_sweep_of_a_loop_refuses_steady_before_anything_runs(tmp_path):
    f = tmp_path / "fb.toml"
    f.write_text((EXAMPLES / "four_bar.toml").read_text().replace(
        'type = "transient"', 'type = "transient"\ninitial = "steady"'))
    with pytest.raises(ModelError, match="closed loops"):
        plan_sweep(f, {"crank_joint.drive.speed": [20.0, 21.0]})


MODEL = f"""schema_version = 1
name = "cantilever"
gravity = [0.0, {-G}]
[[elastic_link]]
name = "beam"
length = {L}
elements = 4
EA = {EA}
EI = {EI}
mass_per_length = {RHO_A}
[[joint]]
name = "clamp"
type = "clamp"
parent = "ground"
child = "beam"
[[analysis]]
type = "transient"
t_end = {T_END}
dt = {DT}
initial = "static"
"""


def test_the_model_file_key_reaches_the_run(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text(MODEL)
    out = tmp_path / "c.nc"
    r = CliRunner().invoke(app, ["run", str(f), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert 'initial = "static"' in r.output
    ds = load_results(out)
    assert ds.attrs["initial"] == "static"
    v = ds["beam_tip_transverse"].values
    assert v[0] == pytest.approx(-RHO_A * G * L**4 / (8 * EI), rel=1e-9)
    assert np.max(np.abs(v - v[0])) <= 1e-9 * abs(v[0])
    # the writer keeps the key; a bad value names the key and the allowed values
    mech, analyses = load_model(f)
    assert 'initial = "static"' in dumps_model(mech, analyses)
    f.write_text(MODEL.replace('initial = "static"', 'initial = "rest"'))
    r = CliRunner().invoke(app, ["check", str(f)])
    assert r.exit_code == 2 and "initial" in r.output and "'steady'" in r.output, r.output
