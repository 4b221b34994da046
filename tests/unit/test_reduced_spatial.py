"""The spatial reduced link's inertia (`flexlink.elements.reduced3d`) against its full link: with
the complete basis (every free nodal coordinate a shape) the floating-frame invariants must
reproduce the full elements' inertia forces, kinetic energy and gravity potential exactly at an
arbitrary state (rotated frame, any twist and rate, large elastic coordinates), for a spatial
beam (whose sections carry rotary inertia) and a hex8 solid; and a reduced link's model
compiles in space with its frequencies on the full link's."""
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import flexlink as fl
from flexlink.elements import reduced3d
from flexlink.elements.family import FAMILIES
from flexlink.meshing.box_mesh import box_mesh
from flexlink.model.reduced_links import base_family, full_layout
from flexlink.model.reduced_plan import (ReductionWarning, _element_dofs, _gauss_data, _rotary,
                                         full_matrices)
from flexlink.reduction.settings import Reduction

G = np.array([0.3, -1.2, -9.81])


# a soft material: the elastic forces, subtracted from the elements' forces, stay of the
# inertia forces' size (no cancellation)
def _beam():
    return fl.ElasticLink(name="arm", length=1.2, elements=3, E=1e3, nu=0.33,
                          density=2700.0, diameter=0.04, wall=0.003)


def _solid():
    return fl.MeshedLink(name="bar", mesh=box_mesh(0.5, 0.04, 0.03, 3, 1, 1, "hex8"), E=1e3,
                         nu=0.33, density=2700.0)


def _complete(link):
    """(family, element data, constants, conn, φ = the free columns of I, ReducedData3D)."""
    x, conn, fixed = full_layout(link, 3)
    fam = FAMILIES[base_family(link, 3)]
    data = fam.element_data(link, x, conn)
    const = fam.constants(data)
    d = fam.dofs_per_node
    n = len(x) * d
    phi = np.eye(n)[:, sorted(set(range(n)) - set(fixed))]
    N, X, W = _gauss_data(const)
    inv = reduced3d.invariants(N, X, W, phi[_element_dofs(conn, d)], *(_rotary(const) or ()))
    m = phi.shape[1]
    k = reduced3d.ReducedData3D(K=np.zeros((m, m)), T3=np.zeros((m,) * 3),
                                T4=np.zeros((m,) * 4), Dr=np.zeros((m, m)), Phi=phi,
                                frequencies=np.zeros(0), **inv)
    return fam, data, const, np.asarray(conn), phi, jax.tree_util.tree_map(jnp.asarray, k)


def _state(m, seed):
    rng = np.random.default_rng(seed)
    R = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    tw, twr = rng.normal(size=6) * [1, 1, 1, 3, 3, 3], rng.normal(size=6) * 5
    q, qd, qdd = (rng.normal(size=m) * s for s in (0.02, 0.3, 10.0))
    return R, tw, twr, q, qd, qdd


@pytest.mark.parametrize("make", [_beam, _solid], ids=["beam3d", "hex8"])
def test_complete_basis_reproduces_the_full_inertia(make):
    fam, data, const, conn, phi, k = _complete(make())
    edofs = _element_dofs(conn, fam.dofs_per_node)
    R, tw, twr, q, qd, qdd = _state(phi.shape[1], 3)
    u, ud, udd = phi @ q, phi @ qd, phi @ qdd
    args = (R, tw, twr)

    def inertia(el, c, ue, ude, udde):           # the element's forces less its elastic ones
        f_tw, f_u = fam.forces(el, c, *args, ue, ude, udde, G, "coupled")
        z6, z = jnp.zeros(6), jnp.zeros_like(ue)
        return f_tw, f_u - fam.forces(el, c, R, z6, z6, ue, z, z, 0 * G, "coupled")[1]

    f_tw, f_e = jax.vmap(inertia)(data, const, u[edofs], ud[edofs], udd[edofs])
    f_u = np.zeros(len(u))
    np.add.at(f_u, edofs, np.asarray(f_e))
    r_tw, r_q = reduced3d.inertia_forces(k, *args, q, qd, qdd, G)
    np.testing.assert_allclose(r_tw, np.sum(f_tw, 0), rtol=1e-10,
                               atol=1e-10 * np.abs(f_tw).sum())
    np.testing.assert_allclose(r_q, phi.T @ f_u, rtol=1e-9, atol=1e-10 * np.abs(f_u).max())
    T = np.sum(jax.vmap(lambda el, a, b: fam.kinetic_energy(el, R, tw, a, b))(
        data, u[edofs], ud[edofs]))
    assert float(reduced3d.kinetic_energy(k, R, tw, q, qd)) == pytest.approx(float(T),
                                                                            rel=1e-11)
    p = np.array([0.2, -0.1, 0.4])
    V = np.sum(jax.vmap(lambda el, a: fam.gravity_potential(el, R, p, a, G))(data, u[edofs]))
    assert float(reduced3d.gravity_potential(k, R, p, q, G)) == pytest.approx(float(V),
                                                                             rel=1e-11)


def test_the_residual_is_the_kinetic_energys_lagrange_form():
    """A second, independent check of the signs: with zero gravity the reduced forces
    conjugate to q are d/dt ∂T/∂q̇ − ∂T/∂q of the invariants' own kinetic energy (the
    link frame held fixed: tw = twr = 0, R any), and the translation force is m a for a rigid
    translation (q̇ = q̈ = 0)."""
    _, _, _, _, phi, k = _complete(_solid())
    R, _, _, q, qd, qdd = _state(phi.shape[1], 5)
    zero = np.zeros(6)

    def T(qq, qqd):
        return reduced3d.kinetic_energy(k, R, zero, qq, qqd)

    dTdqd = jax.grad(T, 1)
    lhs = (jax.jvp(lambda a, b: dTdqd(a, b), (q, qd), (qd, qdd))[1]
           - jax.grad(T, 0)(q, qd))
    _, f_q = reduced3d.inertia_forces(k, R, zero, zero, q, qd, qdd, np.zeros(3))
    np.testing.assert_allclose(f_q, lhs, rtol=1e-10, atol=1e-12 * np.abs(lhs).max())
    a = np.array([1.0, -2.0, 0.5, 0.0, 0.0, 0.0])
    f_tw, _ = reduced3d.inertia_forces(k, R, zero, a, q, 0 * qd, 0 * qdd, np.zeros(3))
    np.testing.assert_allclose(f_tw[:3], float(k.mass) * a[:3], rtol=1e-12)


def _loaded_bar(mesh, **kw):
    """A hex8 bar welded to ground under gravity and a 20 N tip load (its MeshedLink keys kw)."""
    m = fl.Mechanism("solid_hub", gravity=(0.0, 0.0, -9.81))
    m.add(fl.MeshedLink(name="bar", mesh=mesh, E=7e10, nu=0.33, density=2700.0, **kw),
          fl.WeldJoint(name="root", parent="ground", child="bar"),
          fl.PointLoad(name="tip", body="bar", at=(1.0, 0.0, 0.0), force=(0, 0, -20.0)))
    return m


def _tip(mesh):
    """The link node (mesh node + 1) at the tip face's centre."""
    return int(np.argmin(np.linalg.norm(mesh.points - [1.0, 0.0, 0.0], axis=1))) + 1


def test_a_reduced_solid_link_runs_in_a_spatial_model():
    """A hex8 bar welded to ground in space, reduced (Craig–Bampton with its tip load's node):
    its lowest frequencies about the loaded equilibrium equal the full mesh's to 1e-5, its tip
    node's displacements and shape amplitudes are named coordinates."""
    mesh = box_mesh(1.0, 0.04, 0.04, 8, 2, 2, "hex8")

    def model(**kw):
        return _loaded_bar(mesh, **kw)

    full = model().compile()
    red = model(reduction=Reduction(modes=4, derivatives=3)).compile()
    names = red.top.coord_names
    assert names[:3] == tuple(f"bar.node{_tip(mesh)}.{c}" for c in ("ux", "uy", "uz"))
    assert red.top.n_full < 40 and names[-1] == f"bar.shape{red.top.n_full - 4}"
    f_full = fl.modes(full, n_modes=3).undamped_frequencies
    f_red = fl.modes(red, n_modes=3).undamped_frequencies
    np.testing.assert_allclose(f_red, f_full, rtol=1e-5)        # measured 6e-7


@pytest.mark.slow
def test_without_modal_derivatives_the_loaded_solid_is_too_stiff():
    """The bar of the test above with 16 modes and no modal derivatives: the basis cannot
    foreshorten, the loaded bar's first frequency is > 0.1 % too high (measured 0.25 %; the
    same 0.5 % in the plane; docs/reduction.md)."""
    mesh = box_mesh(1.0, 0.04, 0.04, 8, 2, 2, "hex8")

    def model(**kw):
        return _loaded_bar(mesh, **kw)

    f_full = fl.modes(model().compile(), n_modes=1).undamped_frequencies
    with pytest.warns(ReductionWarning, match="misses"):     # no inertia load shapes either
        bare = model(reduction=Reduction(modes=16, derivatives=0, static_loads=())).compile()
    assert fl.modes(bare, n_modes=1).undamped_frequencies[0] > 1.001 * f_full[0]


def _export(tmp_path, mesh, order=None):
    """The full hex8 mesh's K and M (flexlink's own elements) written as Matrix Market over
    the mesh's nodes (3 DOFs each), as an FE code would; `order` permutes the DOFs."""
    import scipy.io
    link = fl.MeshedLink(name="bar", mesh=mesh, E=7e10, nu=0.33, density=2700.0)
    x, conn, _ = full_layout(link, 3)
    fam = FAMILIES[base_family(link, 3)]
    K, M = full_matrices(fam, fam.element_data(link, x, conn), conn, len(x))
    K, M = K[3:, 3:], M[3:, 3:]                      # without the link frame's origin node
    if order is not None:
        K, M = K[order][:, order], M[order][:, order]
    for k, A in (("K", K), ("M", M)):
        scipy.io.mmwrite(tmp_path / f"{k}.mtx", A)
    return dict(mass_matrix=str(tmp_path / "M.mtx"), stiffness_matrix=str(tmp_path / "K.mtx"))


def test_an_imported_solid_body_equals_the_native_reduced_link(tmp_path):
    """A solid body's matrices from files (3 DOFs per node): with E and nu its reduced data
    (stiffness tensors, invariants from M, frequencies) equal the native reduced link's to
    1e-9; without them it is linear-elastic (warned); matrices in another DOF order, a
    thickness on a solid and half a material are refused naming the fix."""
    mesh = box_mesh(1.0, 0.04, 0.04, 6, 1, 1, "hex8")
    files = _export(tmp_path, mesh)
    red = Reduction(modes=3, derivatives=1)

    def data(**kw):
        m = fl.Mechanism("imported_solid", gravity=(0.0, 0.0, -9.81))
        m.add(fl.MeshedLink(name="bar", mesh=mesh, density=2700.0, reduction=red, **kw),
              fl.WeldJoint(name="root", parent="ground", child="bar"),
              fl.PointLoad(name="tip", body="bar", at=(1.0, 0.02, 0.02), force=(0, 0, -5.0)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return m.compile().p.elements[0]

    native = data(E=7e10, nu=0.33)
    imported = data(E=7e10, nu=0.33, **files)
    for f in ("K", "T3", "T4", "mass", "H", "G", "Mff", "frequencies"):
        a, b = np.asarray(getattr(imported, f)), np.asarray(getattr(native, f))
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max(), err_msg=f)
    with pytest.warns(ReductionWarning, match="no geometric stiffening"):
        m = fl.Mechanism("linear_solid", gravity=(0.0, 0.0, -9.81))
        m.add(fl.MeshedLink(name="bar", mesh=mesh, reduction=Reduction(modes=3, derivatives=0),
                            **files), fl.WeldJoint(name="root", parent="ground", child="bar"))
        lin = m.compile().p.elements[0]
    assert np.abs(np.asarray(lin.T4)).max() == 0 and float(lin.mass[0]) == pytest.approx(
        2700.0 * 0.04**2, rel=1e-12)
    n = 3 * mesh.n_nodes
    swapped = np.arange(n).reshape(-1, 3)[:, [1, 0, 2]].ravel()   # (u_y, u_x, u_z) per node
    with pytest.raises(fl.ModelError, match="resists a rigid motion"):
        data(**_export(tmp_path, mesh, swapped))
    with pytest.raises(fl.ModelError, match="a solid mesh has no thickness"):
        data(E=7e10, nu=0.33, thickness=0.01, **_export(tmp_path, mesh))
    with pytest.raises(fl.ModelError, match="needs all of E and nu"):
        data(E=7e10, **files)


def test_a_broken_mesh_is_reported_before_it_is_reduced():
    """A reduced solid link whose mesh lacks its root set: one ModelError naming the set and
    the fix, and no reduction attempted on the floating mesh (no warning from it)."""
    from flexlink.meshing.solid_mesh import SolidMesh
    mesh = box_mesh(1.0, 0.04, 0.04, 2, 1, 1, "hex8")
    bare = SolidMesh(mesh.points, mesh.cells, {}, "no sets", "m")
    m = fl.Mechanism("no_root", gravity=(0.0, 0.0, -9.81))
    m.add(fl.MeshedLink(name="bar", mesh=bare, E=7e10, nu=0.33, density=2700.0,
                        reduction=Reduction(modes=2)),
          fl.WeldJoint(name="root", parent="ground", child="bar"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(fl.ModelError, match="no node set 'root'"):
            m.compile()


@pytest.mark.slow
def test_sensitivities_pass_through_a_spatial_reduced_link():
    """The exact derivative of the turret arm's tip sag (a reduced link's interface
    coordinate) with respect to the payload's mass, in reverse and forward mode, equals the
    central finite difference (the stiffening force's custom tangent transposes)."""
    from pathlib import Path
    from flexlink.io.model_file import load_model
    mech, _ = load_model(Path(__file__).resolve().parents[2] / "examples" /
                         "flexible_turret.toml")

    def with_(m, name, **update):
        out = fl.Mechanism(m.name, gravity=m.gravity)
        for it in m.items:
            out.add(it.model_copy(update=update) if it.name == name else it)
        return out

    red = with_(mech, "arm", reduction=Reduction(modes=2))
    k = list(red.compile().top.coord_names).index("arm.node6.uz")

    def response(s):
        return s.q[-1, k]

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rev = fl.sensitivity(red, ["payload.mass"], response, t_end=0.04, dt=2e-3)
        fwd = fl.sensitivity(red, ["payload.mass"], response, t_end=0.04, dt=2e-3,
                             mode="forward")
        ends = [fl.simulate(with_(red, "payload", mass=2.0 + h).compile(), 0.04, 2e-3).q[-1, k]
                for h in (-1e-3, 1e-3)]
    fd = (ends[1] - ends[0]) / 2e-3
    assert rev.value < -1e-4                                   # it sags
    assert rev.gradient["payload.mass"] == pytest.approx(fd, rel=1e-4)
    assert fwd.gradient["payload.mass"] == pytest.approx(rev.gradient["payload.mass"],
                                                         rel=1e-8)
