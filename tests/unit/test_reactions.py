"""Joint reactions (`flexlink.results.reactions`) against hand calculations: a rigid slider-crank
under gravity (Newton–Euler of its three bodies with the closed-form kinematics), at tree joints
and at the cut joint; a gravity-loaded elastic cantilever's clamp."""
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.results.reactions import reaction_histories

R, L, W = 0.1, 0.35, 20.0              # crank, rod [m], crank speed [rad/s]
M1, I1, M2, I2, M3 = 0.8, 1.2e-3, 1.5, 0.016, 2.0
G = 9.81


def rigid_slider_crank(theta0: float = 0.4):
    phi0 = math.asin(-R * math.sin(theta0) / L)
    m = fl.Mechanism("rigid_slider_crank", gravity=(0.0, -G))
    m.add(fl.RigidBody(name="crank", mass=M1, inertia=I1, com=(R / 2, 0.0),
                       points={"pin": (R, 0.0)}),
          fl.RigidBody(name="rod", mass=M2, inertia=I2, com=(L / 2, 0.0),
                       points={"tip": (L, 0.0)}),
          fl.RigidBody(name="slider", mass=M3),
          fl.RevoluteJoint(name="crank_joint", parent="ground", child="crank",
                           drive=fl.drives.ConstantSpeed(W, initial=theta0)),
          fl.RevoluteJoint(name="crank_pin", parent="crank", child="rod", parent_at="pin",
                           angle=phi0 - theta0),
          fl.PrismaticJoint(name="guide", parent="ground", child="slider",
                            position=R * math.cos(theta0) + L * math.cos(phi0)),
          fl.RevoluteJoint(name="slider_pin", parent="rod", child="slider", parent_at="tip",
                           cut=True))
    return m


def closed_form(t, theta0):
    """Reactions of the rigid slider-crank from Newton–Euler with the exact kinematics:
    O (ground on crank), τ (drive torque), A (crank on rod), B (rod on slider), N (guide)."""
    def pos(t_):
        th = theta0 + W * t_
        phi = jnp.arcsin(-R * jnp.sin(th) / L)
        a = R * jnp.array([jnp.cos(th), jnp.sin(th)])
        return th, phi, a, a + L * jnp.array([jnp.cos(phi), jnp.sin(phi)])

    def coms(t_):
        th, phi, a, b = pos(t_)
        return jnp.concatenate([a / 2, a + (b - a) / 2, b, jnp.array([th, phi])])

    out = []
    for ti in t:
        c = coms(ti)
        acc = jax.jacfwd(jax.jacfwd(coms))(ti)
        a1, a2, a3, al1, al2 = acc[0:2], acc[2:4], acc[4:6], acc[6], acc[7]
        th, phi, pa, pb = pos(ti)
        c1, c2 = c[0:2], c[2:4]

        # unknowns x = (Ox, Oy, tau, Ax, Ay, Bx, By, N)
        A = np.zeros((8, 8))
        rhs = np.zeros(8)
        g = np.array([0.0, -G])
        # crank: m1 a1 = O − A + m1 g;  I1 α1 = τ + (0 − c1) × O + (pa − c1) × (−A)
        A[0, [0, 3]] = [1, -1]
        A[1, [1, 4]] = [1, -1]
        rhs[0:2] = M1 * (np.asarray(a1) - g)
        r_o, r_a = -np.asarray(c1), np.asarray(pa - c1)
        A[2, :] = [-r_o[1], r_o[0], 1, r_a[1], -r_a[0], 0, 0, 0]
        rhs[2] = I1 * float(al1)
        # rod: m2 a2 = A − B + m2 g;  I2 α2 = (pa − c2) × A + (pb − c2) × (−B)
        A[3, [3, 5]] = [1, -1]
        A[4, [4, 6]] = [1, -1]
        rhs[3:5] = M2 * (np.asarray(a2) - g)
        s_a, s_b = np.asarray(pa - c2), np.asarray(pb - c2)
        A[5, :] = [0, 0, 0, -s_a[1], s_a[0], s_b[1], -s_b[0], 0]
        rhs[5] = I2 * float(al2)
        # slider: m3 a3 = B + (0, N) + m3 g   (its x acceleration is the guide's)
        A[6, 5] = 1
        A[7, [6, 7]] = [1, 1]
        rhs[6:8] = M3 * (np.asarray(a3) - g)
        out.append(np.linalg.solve(A, rhs))
    return np.asarray(out)


@pytest.fixture(scope="module")
def run():
    theta0 = 0.4
    model = rigid_slider_crank(theta0).compile(formulation="rigid")
    # ρ∞ = 0.5 damps the start-up oscillation of the index-3 accelerations and multipliers;
    # what is left is the integrator's O(h²) error (3e-6 of the peak here, 7.7e-7 at dt/2)
    integ = fl.GeneralizedAlpha(rho_inf=0.5, rtol=1e-12, atol=1e-14)
    sol = fl.simulate(model, 0.2, 2e-4, integrator=integ, save_every=25, monitors=None)
    out = reaction_histories(model, sol.t, sol.q, sol.qd, sol.qdd, sol.lam)
    return sol, out, closed_form(sol.t, theta0)


def _close(got, want, scale, tol=1e-5):
    np.testing.assert_allclose(got, want, rtol=0, atol=tol * scale)


def test_tree_joint_reactions_are_the_newton_euler_hand_calculation(run):
    sol, out, ref = run
    scale = float(np.max(np.abs(ref[:, :7])))
    _close(out["crank_joint_reaction_force_x"][0], ref[:, 0], scale)
    _close(out["crank_joint_reaction_force_y"][0], ref[:, 1], scale)
    # the moment at the driven pivot is the drive torque
    _close(out["crank_joint_reaction_moment"][0], ref[:, 2], float(np.max(np.abs(ref[:, 2]))))
    _close(out["crank_pin_reaction_force_x"][0], ref[:, 3], scale)
    _close(out["crank_pin_reaction_force_y"][0], ref[:, 4], scale)
    np.testing.assert_allclose(out["crank_pin_reaction_moment"][0], 0.0, atol=1e-8 * scale)
    # the guide: its normal force, no axial force (a free slider) and no moment at its point
    _close(out["guide_reaction_force_normal"][0], ref[:, 7], scale)
    _close(out["guide_reaction_force_y"][0], ref[:, 7], scale)
    np.testing.assert_allclose(out["guide_reaction_force_axial"][0], 0.0, atol=1e-7 * scale)
    np.testing.assert_allclose(out["guide_reaction_moment"][0], 0.0, atol=1e-7 * scale)
    assert out["guide_reaction_force_axial"][1] == "N"
    assert scale > 10.0      # inertia loads dominate gravity: the test sees the dynamics


def test_cut_joint_reaction_is_the_hand_calculation_and_minus_the_multiplier(run):
    sol, out, ref = run
    scale = float(np.max(np.abs(ref[:, :7])))
    _close(out["slider_pin_reaction_force_x"][0], ref[:, 5], scale)
    _close(out["slider_pin_reaction_force_y"][0], ref[:, 6], scale)
    # g = b − a in ground: the force on the child (slider) is −λ
    np.testing.assert_allclose(out["slider_pin_reaction_force_x"][0], -sol.lam[:, 0],
                               rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out["slider_pin_reaction_moment"][0], 0.0, atol=1e-12)


def test_clamp_of_a_gravity_loaded_cantilever_carries_its_weight_and_moment():
    L_b, mu = 0.8, 3.0
    m = fl.Mechanism("cantilever", gravity=(0.0, -G))
    m.add(fl.ElasticLink(name="beam", length=L_b, elements=4, EA=1e7, EI=500.0,
                         mass_per_length=mu),
          fl.ClampJoint(name="wall", parent="ground", child="beam"))
    model = m.compile()
    st = fl.solve_static(model).as_solution()
    out = reaction_histories(model, st.t, st.q, st.qd, st.qdd, st.lam)
    w = mu * L_b * G
    assert out["wall_reaction_force_x"][0][0] == pytest.approx(0.0, abs=1e-9 * w)
    assert out["wall_reaction_force_y"][0][0] == pytest.approx(w, rel=1e-9)
    # about the root; the deflected beam's weight acts slightly nearer the wall than L/2
    assert out["wall_reaction_moment"][0][0] == pytest.approx(w * L_b / 2, rel=1e-3)
    assert out["wall_reaction_moment"][0][0] < w * L_b / 2


def test_results_file_carries_reactions_and_energy_terms(run, tmp_path):
    from dataclasses import replace

    from flexlink.results.dataset import to_dataset
    from flexlink.results.energy_balance import energy_balance

    sol, out, _ = run
    sol = replace(sol, energy_balance=energy_balance(sol))
    ds = to_dataset(sol, stresses=False)
    for joint in ("crank_joint", "crank_pin", "guide", "slider_pin"):
        for comp in ("force_x", "force_y", "moment"):
            v = ds[f"{joint}_reaction_{comp}"]
            assert v.attrs["units"] == ("N m" if comp == "moment" else "N")
            np.testing.assert_array_equal(v.values, out[f"{joint}_reaction_{comp}"][0])
    assert "ground frame" in ds["guide_reaction_force_x"].attrs["long_name"]
    e = ds["energy_kinetic"] + ds["energy_strain"] + ds["energy_potential"]
    rhs = (ds["work_drives"] + ds["work_loads"] - ds["energy_damping"]
           - ds["energy_numerical_dissipation"] + ds["energy_balance_error"])
    np.testing.assert_allclose((e - e[0]).values, rhs.values, atol=1e-12 * float(e.max()))
    assert ds["energy_kinetic"].attrs["units"] == "J"
    # the drive does work on a mechanism lifted and accelerated against gravity
    assert float(np.max(np.abs(ds["work_drives"].values))) > 0.1
    # ρ∞ = 0.5 damps: what the integrator removed is its own term, not an error
    assert float(ds["energy_numerical_dissipation"].max()) >= 0.0
