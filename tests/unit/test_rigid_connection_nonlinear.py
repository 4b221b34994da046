"""A rigid (RBE2-like) connection under the Green–Lagrange strain (`flexlink.elements.
reduced_rim`): the reduced link's set moves exactly rigidly, u_i = u_P + (R(θ) − I) a_i, so

- its strain energy and elastic force at any coordinates equal the full mesh's at the same
  displacement field with the set rotated exactly (independent: the full mesh's element
  energies at u = Φ q with the set's nodes placed by a rotation matrix), plane and space;
- a cantilever's static tip response to a large tip load (θ ≈ 0.1 rad) equals the exact full
  mesh's (Newton over every mesh DOF, the set rotated exactly) to 0.1 %, where the linearized
  rotation was 10-30 % too stiff; the recovered stress field is the full mesh's."""
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.elements.family import FAMILIES
from flexlink.elements import plane_stress, solid
from flexlink.elements.reduced_rim import recovered
from flexlink.elements.reduced import reduced_family
from flexlink.meshing import rectangle_mesh
from flexlink.meshing.box_mesh import box_mesh
from flexlink.model.reduced_links import base_family, full_layout, full_node
from flexlink.model.reduced_plan import reduce_link
from flexlink.reduction.settings import Reduction

MESHES = {2: rectangle_mesh(0.3, 0.02, 12, 2, "quad8"),
          3: box_mesh(0.5, 0.04, 0.03, 8, 2, 2, "hex8")}
MATERIAL = {2: dict(thickness=0.005, E=2e11, nu=0.3, density=7870.0),
            3: dict(E=7e10, nu=0.33, density=2700.0)}


def _link(dim, red):
    return fl.MeshedLink(name="bar", mesh=MESHES[dim], reduction=red,
                         connections={"tip": "rigid"}, **MATERIAL[dim])


def _setup(dim, red=Reduction(modes=3, derivatives=2)):
    """The link, its full layout, P, the reduced data (one link, no leading axis), its
    family, the base family and the full mesh's strain energy u ↦ E (jax)."""
    link = _link(dim, red)
    x, conn, fixed = full_layout(link, dim)
    P = full_node(link, "tip", dim, [], "pin", "parent")
    base = base_family(link, dim)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        red = reduce_link(link, base, x, conn, fixed, [P], link.reduction)
    el = jax.tree_util.tree_map(lambda a: jnp.asarray(a[0]), red)
    m = el.K.shape[0]
    fam = reduced_family(base, 1, m - dim, red.rim.Phi.shape[1])
    bfam = FAMILIES[base]
    data = bfam.element_data(link, x, conn)
    edofs = jnp.asarray((dim * np.asarray(conn)[:, :, None] + np.arange(dim)).reshape(
        len(conn), -1))

    def e_full(u):
        return jnp.sum(jax.vmap(lambda e, v: bfam.strain_energy(e, v, "coupled"))(
            data, u[edofs]))

    const = bfam.constants(data)
    kind = solid if dim == 3 else plane_stress

    def von_mises_of(u):                 # (n_e,) the largest at each element's Gauss points
        sig = jax.vmap(lambda k, v: kind.gauss_stresses(k, v, geometric=True))(const,
                                                                                 u[edofs])
        return jnp.max(kind.von_mises(sig), axis=-1)

    e_full.von_mises = von_mises_of
    return link, x, fixed, P, el, fam, e_full


def _rotation(theta):
    """R(θ) (jax): the plane rotation by θ (1,) or the rotation of the rotation vector (3,)."""
    if len(theta) == 1:
        c, s = jnp.cos(theta[0]), jnp.sin(theta[0])
        return jnp.array([[c, -s], [s, c]])
    a, b, c = theta
    return jax.scipy.linalg.expm(jnp.array([[0.0, -c, b], [c, 0.0, -a], [-b, a, 0.0]]))


def _reduced_vector(fam, q):
    d = fam.dofs_per_node
    return jnp.zeros(fam.nodes_per_element * d).at[d:d + len(q)].set(q)


@pytest.mark.parametrize("dim", [2, 3])
def test_energy_and_force_are_the_full_mesh_s_with_the_set_rotated_exactly(dim):
    link, x, _, P, el, fam, e_full = _setup(dim)
    tip = np.array([1 + int(k) for k in MESHES[dim].node_sets["tip"]])
    arms = x[tip] - x[tip].mean(0)
    m, n_rot = el.K.shape[0], 1 if dim == 2 else 3
    phi = jnp.asarray(el.Phi)

    def u_exact(q):                         # the set's nodes by a rotation matrix
        u = (phi @ q).reshape(-1, dim)
        R = _rotation(q[dim:dim + n_rot])
        return u.at[tip].set(q[:dim] + arms @ R.T - arms).reshape(-1)

    rng = np.random.default_rng(4)
    q = rng.normal(size=m) * 1e-3 / np.abs(el.Phi).max(0)
    q[dim:dim + n_rot] = [0.3, -0.2, 0.25][:n_rot]            # large rotations of the set
    q = jnp.asarray(q)
    u = _reduced_vector(fam, q)
    e_red = fam.strain_energy(el, u, "coupled")
    e_ref = e_full(u_exact(q))
    assert abs(float(e_red / e_ref) - 1.0) < 1e-10
    # the linearized rotation would stretch the set: a different energy
    assert abs(float(e_full(phi @ q) / e_ref) - 1.0) > 1e-3
    d = fam.dofs_per_node
    zero = jnp.zeros(3 if dim == 2 else 6)
    _, f_u = fam.residual(el, jnp.eye(dim), zero, zero, u, 0 * u, 0 * u, jnp.zeros(dim),
                          "coupled")
    f_ref = jax.grad(lambda v: e_full(u_exact(v)))(q)
    np.testing.assert_allclose(np.asarray(f_u)[d:d + m], f_ref,
                               atol=1e-9 * float(jnp.abs(f_ref).max()))
    # the linear strain model keeps the linearized rotation (exact there): K q alone
    _, f_lin = fam.residual(el, jnp.eye(dim), zero, zero, u, 0 * u, 0 * u, jnp.zeros(dim),
                            "linear")
    np.testing.assert_allclose(np.asarray(f_lin)[d:d + m], el.K @ q,
                               atol=1e-12 * float(jnp.abs(el.K @ q).max()))


def _newton(energy, force, steps=10):
    """The static equilibrium ∇E(z) = F by Newton under a load ramped in `steps`."""
    g, h = jax.jit(jax.grad(energy)), jax.jit(jax.hessian(energy))
    z = np.zeros(len(force))
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        for _ in range(40):
            dz = np.linalg.solve(h(z), s * force - g(z))
            z = z + dz
            if np.abs(dz).max() <= 1e-12 * max(1.0, np.abs(z).max()):
                break
        else:
            raise AssertionError("Newton did not converge")
    return z


@pytest.mark.parametrize("dim, force", [
    (2, (0.0, 2000.0)), (2, (-5000.0, 1000.0)),
    pytest.param(3, (0.0, 5000.0, 5000.0), marks=pytest.mark.slow)])   # Newton on 400 DOFs
def test_static_tip_response_equals_the_exact_full_mesh(dim, force):
    """A tip force at P (θ ≈ 0.1 rad): the reduced link (3 modes, derivatives of 2) against
    the full mesh with the set rotated exactly, solved over all its DOFs; the linearized
    rotation on the full mesh (the old rigid connection) is shown too stiff."""
    link, x, fixed, P, el, fam, e_full = _setup(dim)
    tip = np.array([1 + int(k) for k in MESHES[dim].node_sets["tip"]])
    arms = x[tip] - x[tip].mean(0)
    n, n_rot = dim * len(x), 1 if dim == 2 else 3
    held = np.concatenate([np.array(sorted(fixed)), (dim * tip[:, None] + np.arange(dim))
                           .ravel(), dim * P + np.arange(dim)])
    free = np.setdiff1d(np.arange(n), held)

    def u_of(z, exact):                  # z = (free DOFs, u_P, θ)
        up, th = z[len(free):len(free) + dim], z[len(free) + dim:]
        if exact:
            rim = up + arms @ _rotation(th).T - arms
        else:
            lever = (th[0] * jnp.stack([-arms[:, 1], arms[:, 0]], 1) if dim == 2
                     else jnp.cross(th, arms))
            rim = up + lever
        u = jnp.zeros(n).at[free].set(z[:len(free)]).reshape(-1, dim)
        return u.at[tip].set(rim).at[P].set(up).reshape(-1)

    F = np.zeros(len(free) + dim + n_rot)
    F[len(free):len(free) + dim] = force
    z = {ex: _newton(lambda v: e_full(u_of(v, ex)), F) for ex in (True, False)}
    ref = {ex: v[len(free):] for ex, v in z.items()}
    m = el.K.shape[0]
    Fq = np.zeros(m)
    Fq[:dim] = force
    q = _newton(lambda v: fam.strain_energy(el, _reduced_vector(fam, v), "coupled"), Fq)
    exact = ref[True]
    big = np.abs(exact[:dim]) > 1e-3 * np.abs(exact[:dim]).max()
    assert 0.05 < np.abs(exact[dim:]).max() < 0.3                    # θ: a large rotation
    err = np.abs(q[:dim] - exact[:dim])[big] / np.abs(exact[:dim])[big]
    assert err.max() < 1e-3, err
    old = np.abs(ref[False][:dim] - exact[:dim])[big] / np.abs(exact[:dim])[big]
    assert old.max() > 0.1, old
    # the recovered stress field (the set at its exact rigid motion) is the full mesh's; the
    # linearized set's rotation would show a spurious membrane stress at the rim
    vm_ref = np.asarray(e_full.von_mises(u_of(jnp.asarray(z[True]), True)))
    vm = np.asarray(e_full.von_mises(recovered(el, jnp.asarray(q), True)))
    vm_lin = np.asarray(e_full.von_mises(el.Phi @ jnp.asarray(q)))
    assert np.abs(vm - vm_ref).max() < 0.03 * vm_ref.max()
    assert np.abs(vm_lin - vm_ref).max() > 0.2 * vm_ref.max()


def test_two_rigid_sets_a_hole_and_the_tip_each_rotate_exactly():
    """The perforated rod of examples/slider_crank_perforated.toml (quad4, 328 nodes) with its
    middle hole's rim (16 nodes) and its tip edge both rigid: the reduced energy equals the
    full mesh's with each set rotated by its own angle."""
    from pathlib import Path

    from flexlink.io.model_file import load_model
    from flexlink.model.connections import connections
    from flexlink.model.reduced_plan import _energy
    ex = Path(__file__).resolve().parents[2] / "examples" / "slider_crank_perforated.toml"
    mech, _ = load_model(ex)
    link = mech.item("rod").model_copy(update={
        "reduction": Reduction(modes=3, derivatives=2),
        "connections": (("hole_2", "rigid"), ("tip", "rigid"))})
    x, conn, fixed = full_layout(link, 2)
    P = sorted(full_node(link, s, 2, [], "a", "parent") for s in ("hole_2", "tip"))
    base = base_family(link, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        red = reduce_link(link, base, x, conn, fixed, P, link.reduction)
    el = jax.tree_util.tree_map(lambda a: jnp.asarray(a[0]), red)
    m = el.K.shape[0]
    fam = reduced_family(base, 2, m - 4, red.rim.Phi.shape[1])
    bfam = FAMILIES[base]
    energy = _energy(bfam, bfam.element_data(link, x, conn), conn)
    q = np.random.default_rng(0).normal(size=m) * 1e-4 / np.abs(el.Phi).max(0)
    q[4:6] = 0.2, -0.15                      # the two sets' rotations (after u_P of both)
    U = (np.asarray(el.Phi) @ q).reshape(-1, 2)
    by_node = {g.node: g for g in connections(link)}
    for k, p in enumerate(P):
        nodes = np.asarray(by_node[p].nodes)
        arms = x[nodes] - np.asarray(by_node[p].point)
        R = np.asarray(_rotation(jnp.asarray(q[4 + k:5 + k])))
        U[nodes] = q[2 * k:2 * k + 2] + arms @ R.T - arms
    e = fam.strain_energy(el, _reduced_vector(fam, jnp.asarray(q)), "coupled")
    assert abs(float(e / energy(jnp.asarray(U.reshape(-1)))) - 1.0) < 1e-10
    assert red.rim.Phi.shape[1] > 16                  # the ring: both sets' elements
