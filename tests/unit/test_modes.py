"""Modes (`flexlink.analyses.modes`): rows that belong together (checked against K φ = ω² M φ
and the closed-form ζ of Rayleigh damping, overdamped rows included), ζ = 0 where nothing
damps, the equilibrium stated, a model without equilibrium refused, the modes file, picture and
animation of `flexlink modes`, and the MAC."""
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import flexlink as fl
from flexlink.analyses.modes import mac
from flexlink.cli import app
from flexlink.io.model_file import dumps_model
from flexlink.io.netcdf import load_results
from flexlink.library import spinning_beam

L, EI, MU = 1.2, 50.0, 2.0


def cantilever(alpha=0.0, beta=0.0, elements=6):
    m = fl.Mechanism("cantilever")
    m.add(fl.ElasticLink(name="beam", length=L, elements=elements, EA=1e6, EI=EI,
                         mass_per_length=MU, rayleigh_alpha=alpha, rayleigh_beta=beta),
          fl.ClampJoint(name="wall", parent="ground", child="beam"))
    return m


def test_rows_satisfy_the_undamped_problem_and_the_rayleigh_damping_ratio():
    alpha, beta = 3.0, 2e-4
    res = fl.modes(cantilever(alpha, beta).compile())
    K, M = 0.5 * (res.K + res.K.T), 0.5 * (res.M + res.M.T)
    phi = res.shapes           # clamped beam: every coordinate is elastic and free
    for i in range(res.n_modes):
        w0 = res.undamped_frequencies[i]
        r = K @ phi[:, i] - w0**2 * M @ phi[:, i]
        assert np.linalg.norm(r) <= 1e-8 * np.linalg.norm(K @ phi[:, i])
        assert res.omega_squared[i] == pytest.approx(w0**2, rel=1e-12)
        # classical damping: the same mode, ζ = α/(2ω₀) + β ω₀/2 and ω = ω₀
        zeta = alpha / (2 * w0) + beta * w0 / 2
        assert res.damping_ratio[i] == pytest.approx(zeta, rel=1e-6), i
        if zeta < 1:
            assert res.frequencies[i] == pytest.approx(w0, rel=1e-8)
            assert res.damped_frequencies[i] == pytest.approx(w0 * math.sqrt(1 - zeta**2),
                                                              rel=1e-8)
        else:                           # overdamped: two real roots on the same row
            assert res.frequencies[i] == pytest.approx(w0, rel=1e-6)
            assert res.damped_frequencies[i] == 0.0
    assert np.any(res.damping_ratio > 1.0) and np.any(res.damping_ratio < 1.0)
    # the first bending frequency is the clamped-free beam's
    assert res.undamped_frequencies[0] == pytest.approx(1.8751**2 * math.sqrt(EI / (MU * L**4)),
                                                        rel=1e-3)
    assert "static equilibrium at t = 0 s" in res.equilibrium
    # mass-normalized shapes: the MAC of the set with itself is the identity
    np.testing.assert_allclose(mac(phi, phi, M), np.eye(res.n_modes), atol=1e-9)
    np.testing.assert_allclose(phi.T @ M @ phi, np.eye(res.n_modes), atol=1e-9)


def test_undamped_spinning_beam_has_zero_damping_ratio_and_states_its_steady_state():
    res = fl.modes(spinning_beam(EA=1e7, EI=1.0, mass_per_length=1.0, speed=2.0,
                                 elements=4).compile())
    assert res.gyroscopic
    assert np.all(res.damping_ratio == 0.0)             # round-off is not damping
    assert "steady state" in res.equilibrium
    assert np.all(np.isfinite(res.frequencies))
    # the rows come sorted by natural frequency and keep their own ω₀
    assert np.all(np.diff(res.frequencies) >= 0)
    assert res.frequencies[0] == pytest.approx(res.undamped_frequencies[0], rel=0.2)


def test_a_model_without_equilibrium_is_refused_with_the_reason():
    m = fl.Mechanism("pushed_block")
    m.add(fl.RigidBody(name="block", mass=1.0, inertia=0.01),
          fl.PrismaticJoint(name="slide", parent="ground", child="block"),
          fl.PointLoad(name="push", body="block", force=(1.0, 0.0)))
    with pytest.raises(fl.SimulationError, match="modes need an equilibrium") as err:
        fl.modes(m.compile())
    assert "hold it with a drive or a spring" in str(err.value)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_flexlink_modes_writes_the_modes_file_and_draws_a_mode(tmp_path):
    mech = cantilever(0.0, 1e-4, elements=4)
    f = tmp_path / "cantilever.toml"
    f.write_text(dumps_model(mech))
    out, png, gif = tmp_path / "modes.nc", tmp_path / "mode1.png", tmp_path / "mode1.gif"
    r = CliRunner().invoke(app, ["modes", str(f), "-n", "3", "-o", str(out), "--picture",
                                 str(png), "--animate", str(gif)])
    assert r.exit_code == 0, r.output
    assert "linearized about the static equilibrium" in r.output
    ds = load_results(out)
    res = fl.modes(mech.compile(), n_modes=3)
    np.testing.assert_allclose(ds["natural_frequency"].values, res.frequencies, rtol=1e-12)
    assert ds["damping_ratio"].attrs["units"] == "1"
    tip = ds["beam_mode_transverse"].values[0, -1]
    assert abs(tip) > 0 and ds["beam_mode_transverse"].values[0, 0] == 0.0
    assert png.stat().st_size > 1000 and gif.stat().st_size > 1000
    assert Path(out).exists()
