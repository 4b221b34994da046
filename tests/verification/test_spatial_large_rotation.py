"""The spatial geometrically exact beam (`reissner_3d`, the twin of the planar `reissner`):
its element against the planar one, objectivity under a large rigid rotation, the cantilever
rolled into a full circle by a tip moment (load steps through |ψ| = 2π) and the large-
deflection elastica under a tip force with its convergence order."""
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.elements import beam2d_reissner as r2
from flexlink.elements import beam3d_reissner as r3
from flexlink.frames import rotation_vector

PLANAR = [0, 1, 5, 6, 7, 11]


def _elements():
    nan = np.array(np.nan)
    e2 = r2.LargeRotationBeams(
        origin=np.array([0.1, 0.0]), length=np.array(0.7), angle=np.array(0.0),
        EA=np.array(3e5), GA=np.array(1e5), EI=np.array(20.0), rhoA=np.array(1.3),
        rhoI=np.array(1e-3), alpha_m=np.array(0.1), beta_k=np.array(1e-3), A=nan, I=nan, c=nan)
    e3 = r3.LargeRotationBeams3D(
        origin=np.array([0.1, 0.0, 0.0]), length=np.array(0.7), Re=np.eye(3),
        EA=np.array(3e5), GA=np.array(1e5), GJ=np.array(15.0), EIy=np.array(30.0),
        EIz=np.array(20.0), rhoA=np.array(1.3), rhoJ=np.array([2e-3, 1.5e-3, 1e-3]),
        alpha_m=np.array(0.1), beta_k=np.array(1e-3), A=nan, Iy=nan, Iz=nan, J=nan, cy=nan,
        cz=nan)
    return e2, e3


@pytest.mark.parametrize("formulation", ["coupled", "simplified", "linear"])
def test_element_in_its_plane_is_the_planar_reissner_element(formulation):
    """Large in-plane states (rotations ~0.3 rad and more), a turning body frame: the spatial
    element's forces on (ux, uy, θz) and the body's (vx, vy, ωz) are the planar element's,
    the others zero."""
    e2, e3 = _elements()
    rng = np.random.default_rng(0)
    u, ud, udd = rng.normal(size=(3, 6)) * 0.3

    def lift(x):
        y = np.zeros(12)
        y[PLANAR] = x
        return y

    a = 0.4
    R2 = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    R3 = np.eye(3)
    R3[:2, :2] = R2
    f2 = r2.REISSNER.residual(e2, R2, np.array([0.3, -0.2, 1.7]), np.array([1.0, 2.0, -3.0]),
                              u, ud, udd, np.array([0.0, -9.81]), formulation)
    f3 = r3.REISSNER_3D.residual(e3, R3, np.array([0.3, -0.2, 0, 0, 0, 1.7]),
                                 np.array([1.0, 2.0, 0, 0, 0, -3.0]), lift(u), lift(ud),
                                 lift(udd), np.array([0.0, -9.81, 0.0]), formulation)
    scale = np.abs(np.asarray(f2[1])).max()
    np.testing.assert_allclose(np.asarray(f3[0])[[0, 1, 5]], f2[0], atol=1e-12 * scale)
    np.testing.assert_allclose(np.asarray(f3[1])[PLANAR], f2[1], atol=1e-12 * scale)
    assert np.abs(np.delete(np.asarray(f3[1]), PLANAR)).max() == 0.0


def test_a_large_rigid_rotation_of_the_element_strains_nothing():
    """Both end sections turned by the same large rotation Q (|ψ| = 2.5 rad about a skew
    axis) and the nodes carried with it: zero strains (objectivity); a bent state turned
    rigidly keeps its strain energy."""
    _, e3 = _elements()
    psi = np.array([0.9, -1.6, 1.7])
    Q = np.asarray(rotation_vector(psi))
    xa, xb = np.array([0.1, 0.0, 0.0]), np.array([0.8, 0.0, 0.0])
    u = np.concatenate([Q @ xa - xa, psi, Q @ xb - xb, psi])
    g, k = r3.strains(e3, jnp.asarray(u))
    assert np.abs(np.asarray(g)).max() < 1e-14 and np.abs(np.asarray(k)).max() < 1e-14
    bent = np.concatenate([np.zeros(3), np.zeros(3), np.array([-0.05, 0.1, 0.2]),
                           np.array([0.2, -0.4, 0.3])])
    pa, pb = np.zeros(3), bent[9:]
    qa = np.asarray(r3.log_rotation(Q @ np.asarray(rotation_vector(pa))))
    qb = np.asarray(r3.log_rotation(Q @ np.asarray(rotation_vector(pb))))
    turned = np.concatenate([Q @ xa - xa, qa, Q @ (xb + bent[6:9]) - xb, qb])
    e_bent = float(r3.strain_energy(e3, jnp.asarray(bent)))
    assert float(r3.strain_energy(e3, jnp.asarray(turned))) == pytest.approx(e_bent, rel=1e-12)


def _cantilever(n, *, force=None, moment=None, EI=100.0):
    m = fl.Mechanism("cantilever", gravity=(0.0, 0.0, 0.0), dim=3)
    m.add(fl.ElasticLink(name="beam", length=1.0, elements=n, EA=1e9, EI=EI, GJ=80.0, GA=1e9,
                         mass_per_length=1.0, polar_mass_moment=1e-3, beam="reissner"))
    m.add(fl.WeldJoint(name="clamp", parent="ground", child="beam"))
    load = {k: v for k, v in (("force", force), ("moment", moment)) if v is not None}
    m.add(fl.PointLoad(name="tip", body="beam", at="tip", **load))
    return m.compile()


def _tip(model, sol, comps):
    names, n = list(model.top.coord_names), model.top.links[0].n_nodes - 1
    return [float(np.asarray(sol.q)[names.index(f"beam.node{n}.{c}")]) for c in comps]


@pytest.mark.slow
def test_tip_moment_two_pi_EI_over_L_rolls_the_cantilever_into_a_full_circle():
    """M = 2πEI/L about y in 8 load steps: the section rotations pass |ψ| = π (rescaled) and
    the tip returns to the root (within 1e-12 L: the relative-rotation strains reproduce a
    constant curvature exactly, so every mesh gives the circle; the 1e-3 L of the issue is
    met by 4 elements); one step from the straight beam does not converge."""
    for n in (4, 8):
        model = _cantilever(n, moment=(0.0, 2 * np.pi * 100.0, 0.0))
        sol = fl.solve_static(model, load_steps=8)
        ux, uy, uz = _tip(model, sol, ("ux", "uy", "uz"))
        assert abs(ux + 1.0) < 1e-12 and abs(uy) < 1e-12 and abs(uz) < 1e-12
        assert np.abs(_tip(model, sol, ("thx", "thy", "thz"))).max() < 1e-12   # 2π ≡ 0
    with pytest.raises(fl.SimulationError):
        fl.solve_static(model, load_steps=1)


@pytest.mark.slow
def test_large_deflection_elastica_converges_at_second_order():
    """A tip force PL²/EI = 10 across the axis (the elastica, Mattiasson 1981: v/L = 0.81061,
    shortening u/L = 0.55500): errors fall by ~4 per halving of the element length (order
    2 of the linear element with one-point integration); 16 elements within 5e-4 L
    (measured: 2.1e-4 in v, 4.0e-4 in u; 32 elements 5e-5 and 1.0e-4)."""
    ref = np.array([0.81061, 0.55500])
    errs = []
    for n in (4, 8, 16):
        model = _cantilever(n, force=(0.0, 0.0, -1000.0))
        sol = fl.solve_static(model, load_steps=5)
        ux, uz = _tip(model, sol, ("ux", "uz"))
        errs.append(np.abs(np.array([-uz, -ux]) - ref).max())
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(order > 1.8), (errs, order)
    assert errs[-1] < 5e-4


def test_load_steps_must_be_a_positive_integer():
    from flexlink.library import spinning_beam
    model = spinning_beam(elements=2).compile()
    with pytest.raises(ValueError, match="load_steps"):
        fl.solve_static(model, load_steps=0)
