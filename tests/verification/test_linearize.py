"""Linearized state-space models (`flexlink.linearize`, issue 25) against closed forms,
`flexlink.modes`, the nonlinear transient and Pinocchio.

The cantilever: L = 1.2 m, EI = 50 N m², μ = 2 kg/m, EA = 1e6 N, no damping, no gravity,
clamped at the root, 10 elements; input the tip point load's y force, output the tip
transverse displacement. Euler–Bernoulli closed forms (x = βL, β⁴ = μω²/EI):

* tip receptance G(ω) = (sin x cosh x − cos x sinh x) / (EI β³ (1 + cos x cosh x)),
  G(0) = L³/(3 EI);
* resonances 1 + cos x cosh x = 0 (x = 1.8751, 4.6941, 7.8548), antiresonances
  tan x = tanh x (the clamped-pinned beam: x = 3.9266, 7.0686).

The UR5 (example-robot-data, skipped without pinocchio): B's velocity rows for the six joint
torques are M⁻¹ (`pin.crba`), A's are the derivatives of the forward dynamics
(`pin.computeABADerivatives`) and C of the TCP position is the frame Jacobian.
"""
import math

import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from typer.testing import CliRunner

import flexlink as fl

L, EI, MU, EA = 1.2, 50.0, 2.0, 1e6
ELEMENTS = 10
RESONANCES = (1.8751040687, 4.6940911330, 7.8547574382)      # 1 + cos x cosh x = 0
ANTIRESONANCES = (3.9266023120, 7.0685827500)                # tan x = tanh x
SCALE = math.sqrt(EI / (MU * L**4))                          # ω = x² SCALE


def cantilever(elements=ELEMENTS, fn=None):
    """The clamped beam with a tip point load (constant zero, or fn(t) → force)."""
    m = fl.Mechanism("cantilever")
    load = (fl.PointLoad(name="tip_load", body="beam", at="tip", force=(0.0, 0.0))
            if fn is None else fl.PointLoad(name="tip_load", body="beam", at="tip", fn=fn))
    m.add(fl.ElasticLink(name="beam", length=L, elements=elements, EA=EA, EI=EI,
                         mass_per_length=MU),
          fl.ClampJoint(name="wall", parent="ground", child="beam"), load)
    return m


def receptance(w):
    """The Euler–Bernoulli cantilever's tip force → tip displacement response [m/N]."""
    b = (MU * np.asarray(w, dtype=float) ** 2 / EI) ** 0.25
    x = b * L
    return ((np.sin(x) * np.cosh(x) - np.cos(x) * np.sinh(x))
            / (EI * b**3 * (1 + np.cos(x) * np.cosh(x))))


@pytest.fixture(scope="module")
def beam():
    """(mechanism, model, linear model) of the 10-element cantilever."""
    mech = cantilever()
    model = mech.compile()
    lm = fl.linearize(model, inputs=["tip_load.y"],
                      outputs=["beam_tip_transverse", "beam@tip.y"], mechanism=mech)
    return mech, model, lm


def test_cantilever_eigenvalues_of_A_are_the_modes(beam):
    _, model, lm = beam
    res = fl.modes(model)
    assert "static equilibrium" in lm.about
    n = model.top.n_free                 # clamped: every elastic coordinate is independent
    assert lm.A.shape == (2 * n, 2 * n) and lm.B.shape == (2 * n, 1)
    assert lm.state_names[0] == "beam.node1.ux" and lm.state_names[n] == "d/dt beam.node1.ux"
    assert lm.input_units == ("N",) and lm.output_units == ("m", "m")
    s = lm.eigenvalues()
    w = np.sort(res.frequencies)
    assert w.size == n
    upper, lower = s[s.imag > 0], np.conj(s[s.imag < 0])
    for half in (upper, lower):          # ±iω of every mode, nothing else
        assert half.size == n
        half = half[np.argsort(half.imag)]
        np.testing.assert_array_less(np.abs(half - 1j * w) / w, 1e-8)   # measured 2.3e-13
    # undamped: A's lower-left block is −M⁻¹K, its lower-right zero
    np.testing.assert_allclose(lm.A[n:, n:], 0.0, atol=1e-12 * np.abs(lm.A).max())


def test_model_round_trips_through_its_file_and_to_scipy_and_control(beam, tmp_path):
    import control
    import scipy.signal
    _, _, lm = beam
    back = fl.read_linear_model(lm.write(tmp_path / "lin.nc"))
    for k in ("A", "B", "C", "D", "y0"):
        np.testing.assert_array_equal(getattr(back, k), getattr(lm, k))
    assert back.state_names == lm.state_names and back.output_names == lm.output_names
    assert back.input_units == ("N",)
    w = np.array([3.0, 30.0, 300.0])
    g = lm.frequency_response(w)
    sys = back.to_control()
    assert list(sys.input_labels) == ["tip_load_y"]           # no "." in python-control
    assert list(sys.output_labels) == ["beam_tip_transverse", "beam@tip_y"]
    gc = np.asarray(control.frequency_response(sys, w).complex).reshape(g.shape)
    np.testing.assert_allclose(gc, g, rtol=1e-10)
    ss = back.to_scipy()
    assert isinstance(ss, scipy.signal.StateSpace)
    for k in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(ss, k), getattr(lm, k))
    # scipy's freqresp goes through a transfer function (polynomials of degree 60): 1e-6
    with pytest.warns(scipy.signal.BadCoefficients):
        _, gs = scipy.signal.freqresp(scipy.signal.StateSpace(ss.A, ss.B, ss.C[:1],
                                                              ss.D[:1]), w)
    np.testing.assert_allclose(gs, g[0, 0], rtol=1e-6)
    np.testing.assert_allclose(g[0, 0], g[1, 0], rtol=1e-12)  # transverse = y at the tip
    from flexlink.viz.bode import bode_plot
    bode_plot(back, omega=np.geomspace(1.0, 1e3, 100), path=tmp_path / "bode.png")
    assert (tmp_path / "bode.png").stat().st_size > 10_000


def test_tip_receptance_is_euler_bernoulli_below_the_third_mode(beam):
    _, _, lm = beam
    wn = np.asarray(RESONANCES) ** 2 * SCALE
    wz = np.asarray(ANTIRESONANCES) ** 2 * SCALE
    w = np.linspace(0.01 * wn[0], 0.95 * wn[2], 4000)
    keep = np.ones(w.size, bool)
    for r in np.r_[wn, wz]:              # ±5 % of each resonance and antiresonance
        keep &= np.abs(w / r - 1) > 0.05
    g = lm.frequency_response(w)[0, 0]
    exact = receptance(w)
    assert np.abs(g.imag).max() <= 1e-12 * np.abs(g).max()      # undamped: real
    err = np.abs(g - exact) / np.abs(exact)
    assert err[keep].max() < 0.01, err[keep].max()                # measured 0.53 %
    # the static compliance is exact for cubic elements, to the round-off of the solve with
    # the stiff axial rows (measured 3.9e-10)
    assert lm.frequency_response([0.0])[0, 0, 0].real == pytest.approx(L**3 / (3 * EI),
                                                                       rel=1e-8)
    # the resonances and the antiresonances themselves (the zeros of G between them)
    s = lm.eigenvalues()
    fe = np.sort(s.imag[s.imag > 0])[:3]
    assert np.all(fe > wn)                   # Rayleigh–Ritz: the elements are too stiff
    np.testing.assert_array_less(fe / wn - 1, 5e-4)    # measured 9e-7, 3.3e-5, 2.5e-4
    g_real = (lambda x: lm.frequency_response([x])[0, 0, 0].real)
    for k, z in enumerate(wz):
        zero = scipy.optimize.brentq(g_real, wn[k] * 1.01, wn[k + 1] * 0.99, xtol=1e-12)
        assert zero == pytest.approx(z, rel=5e-4), (k, zero, z)   # measured 1.6e-5, 1.7e-4


@pytest.mark.slow
def test_impulse_response_is_the_small_amplitude_transient(beam):
    """A smooth tip pulse F(t) = F0 sin²(πt/τ) (τ = T1, the first period; F0 = 0.05 N, tip
    peak ≈ 1 mm = L/1250), three periods at dt = T1/1000, ρ∞ = 1: the nonlinear run against
    the exact response of the linear model (matrix exponential with the pulse generated by a
    linear exosystem)."""
    _, _, lm = beam
    f0 = 0.05
    w1 = RESONANCES[0] ** 2 * SCALE
    t1 = 2 * math.pi / w1
    tau, om = t1, 2 * math.pi / t1

    def pulse(t):
        return 0.0, jnp.where(t < tau, f0 * jnp.sin(jnp.pi * t / tau) ** 2, 0.0)

    sol = fl.simulate(cantilever(fn=pulse).compile(), 3 * t1, t1 / 1000,
                      integrator=fl.GeneralizedAlpha(rho_inf=1.0), save_every=10)
    i = list(sol.model.top.coord_names).index(f"beam.node{ELEMENTS}.uy")
    y_nl = np.asarray(sol.q)[:, i]
    # u = F0/2 (z1 − z2), ż = S z with z = (1, cos Ωt, sin Ωt)
    n = lm.n_states
    s = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -om], [0.0, om, 0.0]])
    aa = np.block([[lm.A, lm.B @ (0.5 * f0 * np.array([[1.0, -1.0, 0.0]]))],
                   [np.zeros((3, n)), s]])
    xa0 = np.r_[np.zeros(n), 1.0, 1.0, 0.0]
    x_tau = (scipy.linalg.expm(aa * tau) @ xa0)[:n]
    y_lin = np.array([lm.C[0] @ ((scipy.linalg.expm(aa * tk) @ xa0)[:n] if tk <= tau else
                                 scipy.linalg.expm(lm.A * (tk - tau)) @ x_tau)
                      for tk in np.asarray(sol.t)])
    peak = np.abs(y_lin).max()
    assert 5e-4 < peak < 2e-3
    err = np.abs(y_nl - y_lin).max() / peak
    assert err < 1e-4, err                                        # measured 4.6e-5


@pytest.mark.slow
def test_ur5_B_A_and_C_agree_with_pinocchio():
    from flexlink.analyses.rigid_dynamics import coordinate_index
    from flexlink.io.urdf import load_urdf
    from tests.unit.spatial_pin import pinocchio_or_skip, ur5_urdf
    pin = pinocchio_or_skip()
    path = ur5_urdf()
    mech = load_urdf(path)
    model = mech.compile(formulation="rigid")
    pm = pin.buildModelFromUrdf(str(path))
    pd = pm.createData()
    joints = [pm.names[i] for i in range(1, pm.njoints)]
    idx = np.asarray(coordinate_index(model, joints))
    rng = np.random.default_rng(20261224)
    qp, vp = rng.uniform(-np.pi, np.pi, 6), rng.normal(size=6)
    ap = pin.aba(pm, pd, qp, vp, np.zeros(6))        # a state of motion under gravity

    def to_f(x):
        out = np.zeros(6)
        out[idx] = x
        return out

    lm = fl.linearize(model, about=(to_f(qp), to_f(vp), to_f(ap)), inputs=joints,
                      outputs=["tool0.x", "tool0.y", "tool0.z"], mechanism=mech)
    assert lm.input_names == tuple(joints) and lm.input_units == ("N m",) * 6
    names = [model.top.coord_names[i] for i in idx]      # Pinocchio's order
    st = np.array([lm.state_names.index(nm) for nm in names])
    inv_m = np.linalg.inv(np.triu(m := pin.crba(pm, pd, qp)) + np.triu(m, 1).T)

    def rel(a, b):
        return np.abs(a - b).max() / np.abs(b).max()

    assert not lm.B[:6].any()                         # positions: no direct input
    assert rel(lm.B[6:][st], inv_m) < 1e-10                       # measured 1.3e-16
    pin.computeABADerivatives(pm, pd, qp, vp, np.zeros(6))
    assert rel(lm.A[6:, :6][np.ix_(st, st)], pd.ddq_dq) < 1e-10   # ∂q̈/∂q: 1.6e-15
    assert rel(lm.A[6:, 6:][np.ix_(st, st)], pd.ddq_dv) < 1e-10   # ∂q̈/∂q̇: 1.5e-15
    pin.forwardKinematics(pm, pd, qp)
    pin.updateFramePlacements(pm, pd)
    fid = pm.getFrameId("tool0")
    jac = pin.computeFrameJacobian(pm, pd, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    assert rel(lm.C[:, :6][:, st], jac) < 1e-10                   # measured 1.4e-16
    assert not lm.C[:, 6:].any() and not lm.D.any()
    np.testing.assert_allclose(lm.y0, pd.oMf[fid].translation, atol=1e-12)


def test_bad_input_is_one_clear_error_each(tmp_path):
    from flexlink.cli import app
    from flexlink.io.model_file import dumps_model
    from flexlink.library import four_bar
    mech = cantilever(elements=2)
    model = mech.compile()
    ok = dict(inputs=["tip_load.y"], outputs=["beam_tip_transverse"])
    for kw, words in (
            (dict(ok, inputs=["tip_lod.y"]), ("input 'tip_lod.y'", "does not exist",
                                              "did you mean", "beam@tip.y")),
            (dict(ok, outputs=["beam_tip_transvers"]),
             ("output 'beam_tip_transvers'", "did you mean 'beam_tip_transverse'")),
            (dict(ok, about="steady"), ("linearize about", "'steady' is not a state",
                                        "about = 'equilibrium'"))):
        with pytest.raises(fl.ModelError) as err:
            fl.linearize(model, mechanism=mech, **kw)
        assert len(err.value.problems) == 1
        for w in words:
            assert w in str(err.value), (w, str(err.value))
    with pytest.raises(fl.ModelError) as err:     # the compiled model has no load names
        fl.linearize(model, **ok)
    assert "pass mechanism=the Mechanism" in str(err.value)
    # a rigid four-bar whose crank is driven: 2 free coordinates, 2 loop constraints
    rigid = four_bar()
    with pytest.raises(fl.ModelError) as err:
        fl.linearize(rigid, inputs=["rocker_joint"], outputs=["rocker_joint_angle"],
                     formulation="rigid")
    (p,) = err.value.problems
    assert "2 constraint rows fix all 2 free coordinates" in p.message
    assert "remove a drive" in p.fix
    # the same from the model file: `flexlink check` names the analysis, the key and the fix
    text = dumps_model(rigid) + ('\n[[analysis]]\ntype = "linearize"\ninputs = '
                                 '["rocker_joint"]\noutputs = ["rocker_joint_angle"]\n')
    (tmp_path / "fb.toml").write_text(text)
    r = CliRunner().invoke(app, ["check", str(tmp_path / "fb.toml")])
    assert r.exit_code == 2 and "1 problem(s)" in r.output, r.output
    assert "no independent coordinate" in r.output and "remove a drive" in r.output
    (tmp_path / "fb.toml").write_text(text.replace('type = "linearize"\n', 'type = '
                                                   '"linearize"\nabout = "steady"\n'))
    r = CliRunner().invoke(app, ["check", str(tmp_path / "fb.toml")])
    assert r.exit_code == 2 and "about must be one of 'equilibrium'" in r.output, r.output
