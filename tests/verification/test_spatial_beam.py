"""The spatial Euler–Bernoulli beam (`moderate_rotation_3d`): closed-form cantilever statics
in every direction, the element against its planar twin and against its energies, and a
spatial spin-up beam that reproduces the planar model (the planar restriction)."""
import jax
import numpy as np
import pytest

import flexlink as fl
from flexlink.elements import beam2d, beam3d
from flexlink.elements.sections import box, circle, rectangle, tube
from flexlink.library.spin_up_beam import spin_up_beam

L, E, G, RHO = 2.0, 2.1e11, 8.0e10, 7800.0


def cantilever(force=(0.0, 0.0, 0.0), moment=None, n=4, formulation="linear", **section):
    section = section or {"diameter": 0.05}
    m = fl.Mechanism("cantilever3d", gravity=(0.0, 0.0, 0.0), dim=3)
    m.add(fl.ElasticLink(name="beam", length=L, elements=n, E=E, G=G, density=RHO, **section))
    m.add(fl.WeldJoint(name="clamp", parent="ground", child="beam"))
    m.add(fl.PointLoad(name="tip", body="beam", at="tip", force=force, moment=moment))
    return m.compile(formulation=formulation)


def tip(model, sol, comp):
    names = list(model.top.coord_names)
    n = model.top.links[0].n_nodes - 1
    return float(np.asarray(sol.q)[names.index(f"beam.node{n}.{comp}")])


# (load, {tip coordinate: closed form}) for a solid circle d = 5 cm and for a 3 × 6 cm
# rectangle (bending stiffer about y than about z), EB: δ = PL³/3EI, θ = PL²/2EI (force),
# θ = ML/EI, δ = ML²/2EI (moment), u = PL/EA, φ = TL/GJ.
def _cases(sec):
    a, iy, iz, j = sec.A, sec.Iy, sec.Iz, sec.J
    P, M = 100.0, 10.0
    return [
        ({"force": (P, 0, 0)}, {"ux": P * L / (E * a)}),
        ({"force": (0, P, 0)}, {"uy": P * L**3 / (3 * E * iz), "thz": P * L**2 / (2 * E * iz)}),
        ({"force": (0, 0, P)}, {"uz": P * L**3 / (3 * E * iy), "thy": -P * L**2 / (2 * E * iy)}),
        ({"moment": (M, 0, 0)}, {"thx": M * L / (G * j)}),
        ({"moment": (0, M, 0)}, {"thy": M * L / (E * iy), "uz": -M * L**2 / (2 * E * iy)}),
        ({"moment": (0, 0, M)}, {"thz": M * L / (E * iz), "uy": M * L**2 / (2 * E * iz)}),
    ]


@pytest.mark.parametrize("shape", ["circle", "rectangle"])
def test_cantilever_tip_under_end_forces_and_moments_is_the_closed_form(shape):
    keys, sec = (({"diameter": 0.05}, circle(0.05)) if shape == "circle" else
                 ({"width": 0.03, "height": 0.06}, rectangle(0.03, 0.06)))
    for load, expect in _cases(sec):
        model = cantilever(**load, **keys)
        sol = fl.solve_static(model, linear=True)
        for comp, ref in expect.items():
            assert tip(model, sol, comp) == pytest.approx(ref, rel=1e-9), (shape, load, comp)


def test_section_shapes_give_their_textbook_properties():
    t = tube(0.1, 0.01)
    assert t.A == pytest.approx(np.pi * (0.1**2 - 0.08**2) / 4)
    assert t.J == pytest.approx(2 * t.Iy) and t.Iy == t.Iz
    r = rectangle(0.02, 0.04)
    assert (r.Iy, r.Iz) == pytest.approx((0.02 * 0.04**3 / 12, 0.04 * 0.02**3 / 12))
    # Saint-Venant: a square's J = 0.1406 a⁴ (Timoshenko & Goodier), a 1:2 rectangle 0.229 a b³
    assert rectangle(0.03, 0.03).J == pytest.approx(0.1406 * 0.03**4, rel=2e-3)
    assert r.J == pytest.approx(0.229 * 0.04 * 0.02**3, rel=3e-3)
    b = box(0.1, 0.1, 0.005)
    assert b.J == pytest.approx(4 * 0.095**4 * 0.005 / (4 * 0.095))


def test_geometric_stiffening_of_a_tensioned_cantilever():
    """An axial tip tension stiffens the transverse response (K_G of eq 24): with the full
    Green–Lagrange strain the lateral tip deflection under (N, P) is below N = 0's and matches
    the beam-column's closed form δ = P (tanh(kL)/k − L)/N·(−1), k² = N/EI, to the mesh
    error."""
    N, P = 2.0e5, 50.0
    model = cantilever(force=(N, 0.0, P), n=16, formulation="coupled")
    sol = fl.solve_static(model)
    ei = E * np.pi * 0.05**4 / 64
    k = np.sqrt(N / ei)
    closed = P / N * (L - np.tanh(k * L) / k)
    assert tip(model, sol, "uz") < P * L**3 / (3 * ei)
    assert tip(model, sol, "uz") == pytest.approx(closed, rel=2e-3)


def _elements():
    d2 = beam2d.BeamElements2D(
        origin=np.array([0.1, 0.0]), length=np.array(0.7), angle=np.array(0.0),
        EA=np.array(3e5), EI=np.array(20.0), rhoA=np.array(1.3), alpha_m=np.array(0.1),
        beta_k=np.array(1e-3), A=np.array(np.nan), I=np.array(np.nan), c=np.array(np.nan))
    d3 = beam3d.BeamElements3D(
        origin=np.array([0.1, 0.0, 0.0]), length=np.array(0.7), Re=np.eye(3),
        EA=np.array(3e5), EIy=np.array(30.0), EIz=np.array(20.0), GJ=np.array(15.0),
        rhoA=np.array(1.3), rhoIp=np.array(1e-3), alpha_m=np.array(0.1),
        beta_k=np.array(1e-3), A=np.array(np.nan), Iy=np.array(np.nan), Iz=np.array(np.nan),
        J=np.array(np.nan), cy=np.array(np.nan), cz=np.array(np.nan))
    return d2, d3


PLANAR = [0, 1, 5, 6, 7, 11]      # (ux, uy, θz) of both nodes


@pytest.mark.parametrize("formulation", ["coupled", "simplified", "linear"])
def test_element_in_its_plane_is_its_planar_twin(formulation):
    d2, d3 = _elements()
    k2, k3 = beam2d.element_constants(d2), beam3d.element_constants(d3)
    rng = np.random.default_rng(1)
    u, ud, udd = rng.normal(size=(3, 6)) * 1e-2

    def lift(x):
        y = np.zeros(12)
        y[PLANAR] = x
        return y

    a = 0.4
    R2 = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    R3 = np.eye(3)
    R3[:2, :2] = R2
    f2 = beam2d.beam_forces(k2, R2, np.array([0.3, -0.2, 1.7]), np.array([1.0, 2.0, -3.0]),
                            u, ud, udd, np.array([0.0, -9.81]), formulation)
    f3 = beam3d.beam_forces(k3, R3, np.array([0.3, -0.2, 0, 0, 0, 1.7]),
                            np.array([1.0, 2.0, 0, 0, 0, -3.0]), lift(u), lift(ud), lift(udd),
                            np.array([0.0, -9.81, 0.0]), formulation)
    scale = np.abs(np.asarray(f2[1])).max()
    np.testing.assert_allclose(np.asarray(f3[0])[[0, 1, 5]], f2[0], atol=1e-13 * scale)
    np.testing.assert_allclose(np.asarray(f3[1])[PLANAR], f2[1], atol=1e-13 * scale)
    out = np.delete(np.asarray(f3[1]), PLANAR)
    assert np.abs(out).max() == 0.0 and np.abs(np.asarray(f3[0])[2:5]).max() == 0.0


def test_element_forces_are_the_gradients_of_its_energies():
    """Internal forces = ∂U/∂u (closed form against autodiff of the strain energy); the
    inertia forces at rest = M ü with M the Hessian of the kinetic energy (translation and
    the twist's rotary inertia)."""
    _, d3 = _elements()
    k = beam3d.element_constants(d3)
    fam = beam3d.MODERATE_ROTATION_3D
    u = np.random.default_rng(2).normal(size=12) * 1e-2
    g = jax.grad(lambda x: beam3d.strain_energy_of(k, x))(u)
    np.testing.assert_allclose(beam3d.elastic_forces(k, u, np.zeros(12)), g, rtol=1e-12,
                               atol=1e-12 * np.abs(g).max())
    z = np.zeros(12)
    M = jax.jacfwd(lambda a: beam3d.inertia_forces(k, np.eye(3), np.zeros(6), np.zeros(6),
                                                   z, z, a, np.zeros(3))[1])(z)
    H = jax.hessian(lambda v: fam.kinetic_energy(d3, np.eye(3), np.zeros(6), z, v))(z)
    np.testing.assert_allclose(M, H, atol=1e-15)
    assert M[3, 3] > 0 and M[9, 9] > 0          # the twist has its rotary inertia


def test_inertia_forces_do_the_power_of_the_kinetic_energy_in_a_general_3d_motion():
    """Along a smooth 3D body motion (R(t) of three turning angles, p(t), u(t)) the inertia
    forces' power f · (tw, u̇) equals dT/dt (Euler's theorem for T quadratic in the speeds):
    the twist's rotary inertia and its gyroscopic body torque are consistent with T."""
    import jax.numpy as jnp

    from flexlink.frames import rot_x, rot_y, rot_z, vee
    _, d3 = _elements()
    k = beam3d.element_constants(d3)
    fam = beam3d.MODERATE_ROTATION_3D
    rng = np.random.default_rng(3)
    a, cu = rng.normal(size=(3, 2)), rng.normal(size=(3, 12)) * 1e-2

    def R_of(t):
        return (rot_z(a[0, 0] * t + a[0, 1] * t**2) @ rot_y(a[1, 0] * t + a[1, 1] * t**2)
                @ rot_x(a[2, 0] * t + a[2, 1] * t**2))

    def p_of(t):
        return jnp.array([0.1 * t, -0.2 * t**2, 0.3 * t**3])

    def u_of(t):
        return cu[0] + cu[1] * t + cu[2] * t**2

    def rate(f, t):
        return jax.jvp(f, (t,), (1.0,))[1]

    def tw_of(t):
        R, Rd = jax.jvp(R_of, (t,), (1.0,))
        return jnp.concatenate([rate(p_of, t), vee(Rd @ R.T)])

    def T_of(t):
        return fam.kinetic_energy(d3, R_of(t), tw_of(t), u_of(t), rate(u_of, t))

    for t in (0.0, 0.37, 1.3):
        tw, twr = tw_of(t), rate(tw_of, t)
        ud, udd = rate(u_of, t), rate(lambda s: rate(u_of, s), t)
        f_tw, f_u = beam3d.inertia_forces(k, R_of(t), tw, twr, u_of(t), ud, udd, np.zeros(3))
        dT = rate(T_of, t)
        assert float(f_tw @ tw + f_u @ ud) == pytest.approx(float(dT), rel=1e-12, abs=1e-14)


def _spatial_spin_up(elements=8):
    m = fl.Mechanism("spin_up_beam_3d", gravity=(0.0, 0.0, 0.0), dim=3)
    m.add(fl.ElasticLink(name="beam", length=10.0, elements=elements, EA=2.8e7, EI=1.4e4,
                         mass_per_length=1.2, GJ=1.0e4, polar_mass_moment=1e-3))
    m.add(fl.SpatialRevoluteJoint(name="hub", parent="ground", child="beam", axis=(0, 0, 1),
                                  drive=fl.SpinUp(6.0, 15.0)))
    return m


TIGHT = fl.GeneralizedAlpha(atol=1e-12, rtol=1e-12, atol_velocity=1e-12,
                            atol_acceleration=1e-12, rtol_acceleration=1e-12, rtol_force=1e-12,
                            atol_force=1e-12, modified=False)


@pytest.mark.slow
@pytest.mark.parametrize("formulation", ["coupled", "simplified"])
def test_spatial_spin_up_beam_is_the_planar_one(formulation):
    """The spin-up beam built in space (a spatial revolute about z) with the planar family's
    spatial twin gives the planar results to 1e-8 of each series' peak, Newton tolerances at
    1e-12 (full Newton); the out-of-plane coordinates stay exactly zero."""
    t_end, dt = 3.0, 1e-2
    p = fl.simulate(spin_up_beam(elements=6).compile(formulation=formulation), t_end, dt,
                    integrator=TIGHT)
    s = fl.simulate(_spatial_spin_up(6).compile(formulation=formulation), t_end, dt,
                    integrator=TIGHT)
    qp, qs = np.asarray(p.q), np.asarray(s.q)
    n_p, n_s = list(p.model.top.coord_names), list(s.model.top.coord_names)
    for a, b in [("beam.node6.ux", "beam.node6.ux"), ("beam.node6.uy", "beam.node6.uy"),
                 ("beam.node6.theta", "beam.node6.thz"), ("beam.node3.uy", "beam.node3.uy")]:
        x, y = qp[:, n_p.index(a)], qs[:, n_s.index(b)]
        assert np.abs(x - y).max() <= 1e-8 * np.abs(x).max(), (a, np.abs(x - y).max())
    out = [i for i, n in enumerate(n_s) if n.endswith((".uz", ".thx", ".thy"))]
    assert np.abs(qs[:, out]).max() == 0.0


@pytest.mark.parametrize("keys, says", [
    ({"diameter": 0.05, "wall": 0.03}, "not less than its radius"),
    ({"diameter": 0.05, "nu": 0.3}, "E, G and nu are all given"),
    ({"diameter": 0.05, "width": 0.02, "height": 0.02}, "both a diameter and width/height"),
    ({"width": 0.02}, "width is given without height"),
    ({"A": 1e-3, "Iy": 1e-8, "Iz": 1e-8}, "GJ of the spatial beam cannot be determined"),
])
def test_bad_spatial_sections_are_named_errors(keys, says):
    m = fl.Mechanism("bad", gravity=(0.0, 0.0, 0.0), dim=3)
    m.add(fl.ElasticLink(name="arm", length=1.0, E=7e10, G=2.6e10, density=2700.0, **keys))
    m.add(fl.WeldJoint(name="clamp", parent="ground", child="arm"))
    with pytest.raises(fl.ModelError) as err:
        m.compile()
    text = str(err.value)
    assert "arm" in text and says in text, text
    assert "must name a node" not in text     # no error about a default not written


def test_spatial_keys_in_a_planar_link_are_an_error():
    m = fl.Mechanism("bad", gravity=(0.0, -9.81))
    m.add(fl.ElasticLink(name="arm", length=1.0, E=7e10, density=2700.0, diameter=0.02,
                         Iy=1e-9))
    m.add(fl.RevoluteJoint(name="hub", parent="ground", child="arm"))
    with pytest.raises(fl.ModelError, match="Iy is a key of spatial links"):
        m.compile()
