"""Solid elements (hex8 with incompatible modes, hex8_full, hex20, tet4, tet10): quadrature and
shape functions, patch tests on a distorted cube, the Green–Lagrange kernel (frame
indifference, tangent = K₀ at rest, geometric stiffness, forces = energy gradient), the
consistent mass's integrals, global matrices against scikit-fem's (test-only), the family's
outputs, and solid meshes (box_mesh, read_solid_mesh and its errors)."""
from math import factorial

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink.elements.solid as solid
from flexlink.elements import isoparametric3d as iso
from flexlink.elements.family import FAMILIES
from flexlink.elements.solid_constants import element_constants, linear_matrices
from tests.support_solid import (VARIANTS, assemble, distorted_box, element_data, element_dofs,
                                 face_forces, one, solve, variant_id)

E, NU, RHO = 2.1e11, 0.3, 7850.0
IDS = [variant_id(*v) for v in VARIANTS]
QUADRATIC = ("hex20", "tet10")
BEND = 0.04


def patch(kind, bend=None):
    return distorted_box(kind, bend=(BEND if kind in QUADRATIC else 0.0) if bend is None
                         else bend)


def D_matrix():
    lam, mu = E * NU / ((1 + NU) * (1 - 2 * NU)), E / (2 * (1 + NU))
    D = np.diag([2 * mu] * 3 + [mu] * 3)
    D[:3, :3] += lam
    return D


def on_boundary(pts):
    return np.any((pts < 1e-12) | (pts > 1 - 1e-12), axis=1)


def gauss_stresses(kind, remedy, pts, conn, u):
    k = element_constants(kind, remedy, element_data(pts, conn, E=E, nu=NU))
    ue = u[element_dofs(conn)]
    return np.stack([np.asarray(solid.gauss_stresses(one(k, e), jnp.asarray(ue[e]),
                                                     geometric=False))
                     for e in range(len(conn))])


def test_quadrature_and_shape_functions():
    """The tet rules integrate every monomial r^a s^b t^c of their degree exactly (a! b! c! /
    (a+b+c+3)!); shape functions interpolate nodally, sum to one and reproduce the complete
    polynomials of their order (linear; quadratic for tet10, and hex20's serendipity space
    holds every quadratic)."""
    for degree in (2, 5):
        p, w = iso.gauss_rule("tet4", degree)
        for a in range(degree + 1):
            for b in range(degree + 1 - a):
                for c in range(degree + 1 - a - b):
                    exact = factorial(a) * factorial(b) * factorial(c) / factorial(a + b + c + 3)
                    got = np.sum(w * p[:, 0] ** a * p[:, 1] ** b * p[:, 2] ** c)
                    assert abs(got / exact - 1) < 1e-13, (degree, a, b, c)
    rng = np.random.default_rng(0)
    for kind in iso.KINDS:
        nodes = np.asarray(iso.NATURAL_NODES[kind], float)
        N, dN = iso.shape_functions(kind, nodes)
        assert np.allclose(N, np.eye(len(nodes)), atol=1e-13)
        q = rng.uniform(0.05, 0.3, (7, 3))
        N, dN = iso.shape_functions(kind, q)
        assert np.allclose(N.sum(1), 1.0, atol=1e-13) and np.allclose(dN.sum(1), 0, atol=1e-12)
        deg = 2 if kind in QUADRATIC else 1
        for f, df in [(lambda x: 1 + 2 * x[:, 0] - x[:, 1] + 0.5 * x[:, 2],
                       lambda x: np.tile([2.0, -1.0, 0.5], (len(x), 1))),
                      (lambda x: x[:, 0] * x[:, 1] + x[:, 2] ** 2,
                       lambda x: np.stack([x[:, 1], x[:, 0], 2 * x[:, 2]], 1))][:deg]:
            assert np.allclose(N @ f(nodes), f(q), atol=1e-13)
            assert np.allclose(np.einsum("gia,i->ga", dN, f(nodes)), df(q), atol=1e-12)


A0 = np.array([1e-3, -2e-3, 0.5e-3])
B0 = np.array([[2e-3, -1e-3, 0.5e-3], [3e-3, 1.5e-3, -1e-3], [0.2e-3, 1e-3, -2.5e-3]])


@pytest.mark.parametrize("kind, remedy", VARIANTS, ids=IDS)
def test_displacement_patch_test(kind, remedy):
    """u = a + B x imposed on the boundary nodes of the distorted 2 × 2 × 2 cube (interior
    corner moved, quadratic kinds' interior edges curved): the interior nodes take it, every
    Gauss point's stress is D ε (to 1e-10 relative)."""
    pts, conn = patch(kind)
    K, _ = assemble(pts, kind, conn, remedy, E=E, nu=NU)
    exact = (A0 + pts @ B0.T).ravel()
    bnd = np.flatnonzero(on_boundary(pts))
    inner = np.setdiff1d(np.arange(len(pts)), bnd)
    assert len(inner) >= 1
    fixed = (3 * bnd[:, None] + np.arange(3)).ravel()
    u = solve(K, np.zeros(3 * len(pts)), fixed, exact[fixed])
    assert np.abs(u - exact).reshape(-1, 3)[inner].max() < 1e-10 * np.abs(exact).max()
    eps = np.array([B0[0, 0], B0[1, 1], B0[2, 2], B0[1, 2] + B0[2, 1], B0[2, 0] + B0[0, 2],
                    B0[0, 1] + B0[1, 0]])
    want = D_matrix() @ eps
    assert np.abs(gauss_stresses(kind, remedy, pts, conn, u) - want).max() < 1e-10 * np.abs(
        want).max()


@pytest.mark.parametrize("kind, remedy", VARIANTS, ids=IDS)
def test_force_patch_test(kind, remedy):
    """A constant stress σ₀ as the traction σ₀ n on the cube's faces (consistent face loads,
    self-equilibrated), the rigid motions removed by six DOFs held at the exact field
    u = D⁻¹σ₀ x: every node takes that field, every Gauss point the stress σ₀."""
    pts, conn = patch(kind)
    K, _ = assemble(pts, kind, conn, remedy, E=E, nu=NU)
    s0 = np.array([3e7, -1e7, 2e7, 0.5e7, -1.5e7, 2e7])
    S = s0[np.array([[0, 5, 4], [5, 1, 3], [4, 3, 2]])]
    f = face_forces(pts, kind, conn, lambda x: np.ones(len(x), bool), lambda x, n: n @ S.T)
    assert np.abs(f.reshape(-1, 3).sum(0)).max() < 1e-9 * np.abs(f).max()
    e = np.linalg.solve(D_matrix(), s0)
    Eps = np.array([[e[0], e[5] / 2, e[4] / 2], [e[5] / 2, e[1], e[3] / 2],
                    [e[4] / 2, e[3] / 2, e[2]]])
    exact = (pts @ Eps.T).ravel()
    corner = [int(np.argmin(np.linalg.norm(pts - c, axis=1)))
              for c in ([0, 0, 0], [1, 0, 0], [0, 1, 0])]
    fixed = [3 * corner[0], 3 * corner[0] + 1, 3 * corner[0] + 2, 3 * corner[1] + 1,
             3 * corner[1] + 2, 3 * corner[2] + 2]
    u = solve(K, f, fixed, exact[fixed])
    assert np.abs(u - exact).max() < 1e-9 * np.abs(exact).max()
    assert np.abs(gauss_stresses(kind, remedy, pts, conn, u) - s0).max() < 1e-9 * np.abs(
        s0).max()


def one_element(kind, remedy, e=0):
    pts, conn = patch(kind)
    data = element_data(pts, conn[e:e + 1], E=E, nu=NU, density=RHO)
    K0, _ = linear_matrices(kind, remedy, data)
    return one(element_constants(kind, remedy, data), 0), np.asarray(K0[0]), pts[conn[e]]


def rotation(axis, th):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


@pytest.mark.parametrize("kind, remedy", VARIANTS, ids=IDS)
def test_green_lagrange_kernel(kind, remedy):
    """Of `elastic_forces`: no force under a rigid rotation of 0.5 rad about a skew axis (frame
    indifference; the linear strain does see it), Jacobian at rest = K₀, at a prestressed state
    a symmetric tangent equal to the closed form ∫ Gᵀ (∂eᵀ D ∂e + I ⊗ S) G dV, and the force
    the gradient of `strain_energy` (geometric and linear)."""
    k, K0, X = one_element(kind, remedy)
    n = X.size
    zero = jnp.zeros(n)

    @jax.jit
    def kernel(u):      # one program per kind: forces, tangent, energy gradients
        out = {}
        for geo in (True, False):
            out[geo] = (solid.elastic_forces(k, u, zero, geometric=geo),
                        jax.grad(lambda v: solid.strain_energy(k, v, geometric=geo))(u))
        return out, jax.jacfwd(lambda v: solid.elastic_forces(k, v, zero))(u)

    R = rotation([1.0, -2.0, 0.5], 0.5)
    u_rot = ((X - X[0]) @ R.T + X[0] - X + [0.01, -0.02, 0.03]).ravel()
    scale = np.abs(K0).max() * np.abs(u_rot).max()
    rot, _ = kernel(jnp.asarray(u_rot))
    assert np.abs(rot[True][0]).max() < 1e-10 * scale
    assert np.abs(rot[False][0]).max() > 1e-2 * scale
    assert np.abs(np.asarray(kernel(zero)[1]) - K0).max() < 1e-12 * np.abs(K0).max()
    u1 = jnp.asarray(0.02 * np.ptp(X) * np.random.default_rng(7).standard_normal(n))
    at_u1, Kt = kernel(u1)
    Kt = np.asarray(Kt)
    KG = Kt - K0
    assert np.abs(KG).max() > 1e-3 * np.abs(K0).max()
    assert np.abs(KG - KG.T).max() < 1e-12 * np.abs(K0).max()
    H = jnp.einsum("ghi,i->gh", k.G, u1)
    e, de = solid.green_lagrange(H)
    S = np.asarray(jnp.einsum("st,gt->gs", k.Dm, e))
    Sm = S[:, np.array([[0, 5, 4], [5, 1, 3], [4, 3, 2]])]
    G, V, de, D = np.asarray(k.G), np.asarray(k.V), np.asarray(de), np.asarray(k.Dm)
    inner = np.einsum("gsh,st,gtj->ghj", de, D, de) + np.stack([np.kron(np.eye(3), s)
                                                                for s in Sm])
    Kt_closed = np.einsum("g,ghi,ghj,gjk->ik", V, G, inner, G)
    assert np.abs(Kt - Kt_closed).max() < 1e-12 * np.abs(K0).max()
    for geo in (True, False):
        f, g = (np.asarray(a) for a in at_u1[geo])
        assert np.abs(g - f).max() < 1e-10 * np.abs(f).max()


def test_cauchy_stress_rotates_and_von_mises():
    """A homogeneous stretch F₀ then a rigid rotation R: the Cauchy stress at every Gauss
    point is R σ₀ Rᵀ (objectivity), von Mises rotation invariant; von Mises of uniaxial σ is
    |σ|, of pure shear τ √3|τ|, of hydrostatic pressure 0."""
    k, _, X = one_element("hex8", "incompatible")
    F0 = np.array([[1.01, 0.004, -0.002], [0.004, 0.995, 0.003], [0.001, 0.0, 1.003]])
    R = rotation([0.3, 1.0, -0.4], 0.7)
    s0 = np.asarray(solid.gauss_stresses(k, jnp.asarray((X @ F0.T - X).ravel())))
    s1 = np.asarray(solid.gauss_stresses(k, jnp.asarray((X @ (R @ F0).T - X).ravel())))
    V = np.array([[0, 5, 4], [5, 1, 3], [4, 3, 2]])
    S1 = np.einsum("ab,gbc,dc->gad", R, s0[:, V], R)
    want = np.stack([S1[:, a, b] for a, b in [(0, 0), (1, 1), (2, 2), (1, 2), (2, 0), (0, 1)]],
                    -1)
    assert np.abs(s1 - want).max() < 1e-9 * np.abs(s0).max()
    assert np.allclose(solid.von_mises(jnp.asarray(s1)), solid.von_mises(jnp.asarray(s0)),
                       rtol=1e-10)
    s = jnp.asarray([[-5.0, 0, 0, 0, 0, 0], [0, 0, 0, 2.0, 0, 0], [3.0, 3.0, 3.0, 0, 0, 0]])
    assert np.allclose(solid.von_mises(s), [5.0, 2.0 * np.sqrt(3.0), 0.0], atol=1e-12)


def reference_moments(kind, pts, conn, n=6):
    """ρ ∫ (1, x, y, z, x², xy, z²) dV over the mesh by an n³ Gauss rule of the isoparametric
    geometry (hexes) or the exact formulas of straight tetrahedra."""
    out = np.zeros(7)
    for c in conn:
        X = pts[c]
        if iso.is_tetrahedron(kind):
            x = X[:4]
            vol = np.linalg.det(x[1:] - x[0]) / 6
            s = x.sum(0)
            M2 = vol / 20 * (x.T @ x + np.outer(s, s))
            out += [vol, *(vol * s / 4), M2[0, 0], M2[0, 1], M2[2, 2]]
            continue
        g, w = np.polynomial.legendre.leggauss(n)
        q = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
        wq = np.einsum("i,j,k->ijk", w, w, w).ravel()
        N, dN = iso.shape_functions(kind, q)
        dV = wq * np.linalg.det(np.einsum("gia,ib->gab", dN, X))
        x = N @ X
        out += [dV.sum(), *(dV @ x), dV @ x[:, 0] ** 2, dV @ (x[:, 0] * x[:, 1]),
                dV @ x[:, 2] ** 2]
    return RHO * out


@pytest.mark.parametrize("kind, remedy", VARIANTS, ids=IDS)
def test_mass_integrals(kind, remedy):
    """Rigid-body fields through the consistent mass on the distorted cube: the mass, first
    and second moments ρ∫(1, x, y, z, x², xy, z²) dV against an independent integration (exact
    for each kind's rule: hex8's 2×2×2 integrates the second moments of a trilinear map only
    approximately, so they are checked to 1 %, the rest to 1e-12); no coupling of the
    translations."""
    pts, conn = patch(kind, bend=0.0)
    _, M = assemble(pts, kind, conn, remedy, E=E, nu=NU, density=RHO)
    M = M.toarray()
    e = [np.tile(v, len(pts)) for v in np.eye(3)]
    vx = np.column_stack([pts[:, 0], 0 * pts[:, :2]]).ravel()
    vy = np.column_stack([pts[:, 1], 0 * pts[:, :2]]).ravel()
    vz = np.column_stack([pts[:, 2], 0 * pts[:, :2]]).ravel()
    got = np.array([e[0] @ M @ e[0], e[0] @ M @ vx, e[0] @ M @ vy, e[0] @ M @ vz,
                    vx @ M @ vx, vx @ M @ vy, vz @ M @ vz])
    ref = reference_moments(kind, pts, conn)
    n_exact = 4 if kind == "hex8" else 7
    assert np.allclose(got[:n_exact], ref[:n_exact], rtol=1e-12, atol=0), (got, ref)
    assert np.allclose(got, ref, rtol=1e-2)
    assert abs(e[0] @ M @ e[1]) < 1e-13 * got[0] and np.isclose(e[2] @ M @ e[2], got[0])


# ---------------------------------------------------------------- scikit-fem

_SKFEM_HEX = [0, 4, 3, 1, 7, 5, 2, 6]        # VTK hex corners in scikit-fem's order


def skfem_matrices(kind, pts, conn):
    """(K, M) of scikit-fem on the same (straight-edged) mesh, in this package's DOF order:
    ElementVector of ElementHex1 / ElementHexS2 / ElementTetP1 / ElementTetP2 on MeshHex1 /
    MeshTet1, linear_elasticity with Lamé's λ, μ, the same rules (intorder 3 -> 2×2×2 Gauss,
    5 -> 3×3×3; tetrahedra: rules exact for the affine elements' polynomial integrands)."""
    skfem = pytest.importorskip("skfem")
    from skfem.helpers import dot
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    tet = iso.is_tetrahedron(kind)
    corners = conn[:, :iso.N_CORNERS[kind]]
    used = np.unique(corners)
    remap = np.full(len(pts), -1)
    remap[used] = np.arange(len(used))
    t = remap[corners] if tet else remap[corners][:, _SKFEM_HEX]
    mesh = (skfem.MeshTet1 if tet else skfem.MeshHex1)(pts[used].T.copy(), t.T.copy())
    element = {"hex8": skfem.ElementHex1, "hex20": skfem.ElementHexS2,
               "tet4": skfem.ElementTetP1, "tet10": skfem.ElementTetP2}[kind]
    order = {"hex8": 3, "hex20": 5, "tet4": 2, "tet10": 4}[kind]
    basis = skfem.Basis(mesh, skfem.ElementVector(element()), intorder=order)

    @skfem.BilinearForm
    def mass(u, v, w):
        return RHO * dot(u, v)

    K = linear_elasticity(*lame_parameters(E, NU)).assemble(basis).toarray()
    M = mass.assemble(basis).toarray()
    ours = np.full(basis.N, -1)
    for dofs in (basis.nodal_dofs, basis.edge_dofs, basis.facet_dofs, basis.interior_dofs):
        for row in range(dofs.shape[0]):                 # rows cycle the components x, y, z
            for d in dofs[row]:
                node = np.flatnonzero(np.linalg.norm(pts - basis.doflocs[:, d], axis=1) < 1e-12)
                assert len(node) == 1
                ours[d] = 3 * node[0] + row % 3
    assert sorted(ours) == list(range(3 * len(pts)))
    P = np.zeros((3 * len(pts), basis.N))
    P[ours, np.arange(basis.N)] = 1.0
    return P @ K @ P.T, P @ M @ P.T


@pytest.mark.parametrize("kind", iso.KINDS)
def test_global_matrices_match_scikit_fem(kind):
    """K₀ and M₀ over the distorted cube (straight edges) equal scikit-fem's to 1e-10 relative
    (hex8: the element without a remedy, solid_hex8_full)."""
    pts, conn = patch(kind, bend=0.0)
    K, M = assemble(pts, kind, conn, "none", E=E, nu=NU, density=RHO)
    Ks, Ms = skfem_matrices(kind, pts, conn)
    assert np.abs(K.toarray() - Ks).max() < 1e-10 * np.abs(Ks).max()
    assert np.abs(M.toarray() - Ms).max() < 1e-10 * np.abs(Ms).max()


def test_incompatible_modes_soften_only_the_stiffness():
    """On the distorted cube the remedy changes K₀ (K_full − K_incompatible positive
    semi-definite and not zero) but not M₀."""
    pts, conn = patch("hex8")
    K1, M1 = assemble(pts, "hex8", conn, "incompatible", E=E, nu=NU, density=RHO)
    K0, M0 = assemble(pts, "hex8", conn, "none", E=E, nu=NU, density=RHO)
    assert np.abs((M1 - M0).toarray()).max() == 0.0
    d = np.linalg.eigvalsh((K0 - K1).toarray())
    assert d.max() > 1e-3 * np.abs(K0.toarray()).max()
    assert d.min() > -1e-10 * np.abs(K0.toarray()).max()


# ---------------------------------------------------------------- family and meshes


def test_families_are_registered_spatial_and_meshed():
    """solid_hex8 (incompatible modes), solid_hex8_full, solid_hex20, solid_tet4, solid_tet10:
    dim 3, three translations per node, meshed; node_frame translates only."""
    names = {"solid_hex8": "incompatible", "solid_hex8_full": "none", "solid_hex20": "none",
             "solid_tet4": "none", "solid_tet10": "none"}
    for name, remedy in names.items():
        fam = FAMILIES[name]
        assert fam.dim == 3 and fam.meshed and fam.dofs_per_node == 3 and fam.remedy == remedy
        assert fam.nodes_per_element == iso.N_NODES[fam.kind]
    f = FAMILIES["solid_hex8"].node_frame(jnp.array([1.0, 2.0, 3.0]), jnp.array([0.1, 0, -0.2]))
    assert np.allclose(f.R, np.eye(3)) and np.allclose(f.p, [1.1, 2.0, 2.8])


class _Link:
    E, nu, density, rayleigh_alpha, rayleigh_beta, yield_strength = 2e11, 0.3, 7800.0, 0, 0, None


@pytest.mark.parametrize("name", ["solid_hex8", "solid_tet10"])
def test_section_outputs_centerline_and_energies(name):
    """A homogeneous stretch: the element means are the stress components of D ε (linear
    strain), von Mises its value; the wire frame passes every corner (deformed); the family's
    strain energy is ½ εᵀDε V and the kinetic energy of a pure translation ½ m v²."""
    fam = FAMILIES[name]
    pts, conn = patch(fam.kind, bend=0.0)
    data = fam.element_data(_Link, jnp.asarray(pts), conn[:1])
    one_data = one(data, 0)
    X = pts[conn[0]]
    B = np.array([[1e-4, 2e-5, 0], [2e-5, -3e-5, 1e-5], [0, 1e-5, 5e-5]])
    u = jnp.asarray((X @ B.T).ravel())
    out = fam.section_outputs(one_data, u, "linear")
    eps = np.array([B[0, 0], B[1, 1], B[2, 2], 2 * B[1, 2], 2 * B[2, 0], 2 * B[0, 1]])
    lam, mu = 2e11 * 0.3 / (1.3 * 0.4), 2e11 / 2.6
    D = np.diag([2 * mu] * 3 + [mu] * 3)
    D[:3, :3] += lam
    sig = D @ eps
    got = np.array([out[f"sigma_{a}"][0] for a in ("xx", "yy", "zz", "yz", "zx", "xy")])
    assert np.allclose(got, sig, rtol=1e-10, atol=1e-6 * np.abs(sig).max())
    assert np.isclose(out["von_mises"][0], float(solid.von_mises(jnp.asarray(sig))), rtol=1e-10)
    walk = iso.EDGE_WALK[fam.kind]
    xs = np.linspace(0.0, 1.0, len(walk))
    line = np.asarray(jax.jit(jax.vmap(lambda x: fam.centerline(one_data, u, x)))(xs))
    assert np.allclose(line, (X + X @ B.T)[walk], atol=1e-12)
    vol = np.asarray(element_constants(fam.kind, fam.remedy, data).V[0]).sum()
    assert np.isclose(fam.strain_energy(one_data, u, "linear"), 0.5 * eps @ D @ eps * vol,
                      rtol=1e-10)
    v = jnp.array([1.0, -2.0, 0.5])
    tw = jnp.concatenate([v, jnp.zeros(3)])
    T = fam.kinetic_energy(one_data, jnp.eye(3), tw, 0 * u, 0 * u)
    assert np.isclose(T, 0.5 * 7800.0 * vol * float(v @ v), rtol=1e-12)


def test_box_mesh_node_sets_and_volume():
    """box_mesh of every kind: positive Jacobians, node sets on their faces, total volume L w h,
    tet kinds conforming (every interior face shared by two tetrahedra)."""
    from flexlink.meshing.box_mesh import box_mesh
    from flexlink.meshing.solid_mesh import jacobian_determinants, solid_mesh_problems
    from tests.support_solid import boundary_faces
    for kind in iso.KINDS:
        m = box_mesh(2.0, 0.4, 0.3, 4, 2, 1, kind)
        assert solid_mesh_problems(m) == []
        assert min(d.min() for d in jacobian_determinants(m)) > 0
        assert np.allclose(m.points[m.node_sets["tip"], 0], 2.0)
        assert np.allclose(m.points[m.node_sets["top"], 2], 0.15)
        (_, conn), = m.cells
        k = element_constants(kind, "none", element_data(m.points, conn))
        assert np.isclose(np.asarray(k.V).sum(), 2.0 * 0.4 * 0.3, rtol=1e-12)
        n_faces = {"hex8": 6, "hex20": 6, "tet4": 4, "tet10": 4}[kind]
        outer = 2 * (4 * 2 + 4 * 1 + 2 * 1) * (2 if iso.is_tetrahedron(kind) else 1)
        assert len(boundary_faces(kind, conn)) == outer, kind
        assert len(conn) * n_faces > outer


def test_read_solid_mesh_round_trip_and_errors(tmp_path):
    """A VTU, .msh or .inp written by write_solid_mesh reads back equal (node sets kept);
    mirrored elements are reported (and fixed by reorient=True), a mesh in mm without units
    gets a hint, an unsupported 3D cell and a surface-only mesh are refused by name."""
    import meshio

    from flexlink.meshing.box_mesh import box_mesh
    from flexlink.meshing.link_mesh import MeshError
    from flexlink.meshing.solid_mesh import read_solid_mesh, write_solid_mesh
    m = box_mesh(1.0, 0.2, 0.2, 3, 1, 1, "tet10")
    for ext in ("vtu", "msh", "inp"):          # .msh: the sets as physical groups of vertices
        write_solid_mesh(m, tmp_path / f"bar.{ext}")
        back = read_solid_mesh(tmp_path / f"bar.{ext}")
        assert back == m and set(back.node_sets) == set(m.node_sets), ext
    for kind, cell in (("hex20", "hexahedron20"), ("tet10", "tetra10")):   # Gmsh's own order
        q = box_mesh(1.0, 0.2, 0.2, 2, 1, 1, kind)
        meshio.write(tmp_path / f"{kind}.msh", meshio.Mesh(q.points, [(cell, q.cells[0][1])]),
                     file_format="gmsh22", binary=False)
        assert read_solid_mesh(tmp_path / f"{kind}.msh").cells[0][1].tolist() \
            == q.cells[0][1].tolist()
    # one tet10 written by hand in Gmsh's order (mid-edge nodes 0–1, 1–2, 2–0, 3–0, 3–2, 3–1)
    c = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    nodes = np.concatenate([c, [(c[a] + c[b]) / 2 for a, b in
                                [(0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1)]]])
    text = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", "10"]
    text += [f"{i + 1} {x} {y} {z}" for i, (x, y, z) in enumerate(nodes)]
    text += ["$EndNodes", "$Elements", "1", "1 11 2 0 1 " + " ".join(map(str, range(1, 11))),
             "$EndElements"]
    (tmp_path / "gmsh_tet10.msh").write_text("\n".join(text) + "\n")
    t10 = read_solid_mesh(tmp_path / "gmsh_tet10.msh")
    (k, cc), = t10.cells
    P = t10.points[cc[0]]
    assert k == "tet10" and all(np.allclose(P[4 + i], (P[a] + P[b]) / 2)
                                for i, (a, b) in enumerate(iso.EDGES["tet10"]))
    (_, conn), = m.cells
    bad = conn.copy()
    bad[2] = bad[2][[0, 2, 1, 3, 6, 5, 4, 7, 9, 8]]
    meshio.write(tmp_path / "mirrored.vtu", meshio.Mesh(m.points, [("tetra10", bad)]))
    with pytest.raises(MeshError, match=r"inverted elements \(mirrored.*\b2 at"):
        read_solid_mesh(tmp_path / "mirrored.vtu")
    assert read_solid_mesh(tmp_path / "mirrored.vtu", reorient=True).cells[0][1].tolist() \
        == conn.tolist()
    meshio.write(tmp_path / "mm.vtu", meshio.Mesh(1000 * m.points, [("tetra10", conn)]))
    with pytest.raises(MeshError, match='units = "mm"'):
        read_solid_mesh(tmp_path / "mm.vtu")
    mm = read_solid_mesh(tmp_path / "mm.vtu", units="mm")
    assert np.allclose(mm.points, m.points) and mm.units == "mm"
    meshio.write(tmp_path / "wedge.vtu", meshio.Mesh(np.eye(6, 3), [("wedge", [[0, 1, 2, 3, 4,
                                                                                5]])]))
    with pytest.raises(MeshError, match="unsupported cells wedge"):
        read_solid_mesh(tmp_path / "wedge.vtu")
    meshio.write(tmp_path / "flat.vtu", meshio.Mesh(np.eye(3), [("triangle", [[0, 1, 2]])]))
    with pytest.raises(MeshError, match="no 3D elements"):
        read_solid_mesh(tmp_path / "flat.vtu")
    flat = np.array(m.points)
    flat[:, 2] = 0.0
    with pytest.raises(MeshError, match="degenerate"):
        from flexlink.meshing.solid_mesh import SolidMesh, solid_mesh_problems
        problems = solid_mesh_problems(SolidMesh(flat, m.cells))
        raise MeshError(problems)


def test_inertia_forces_of_rigid_motions():
    """`forces` with u = 0 (formulation 'coupled'): a body acceleration a against gravity g
    gives the twist force (m (a − g), m c × (a − g)) with c the element's centroid, and the
    elastic force M₀ (a − g) on every node (the consistent mass's rigid field); a spin ω about z
    gives the centrifugal −m ω²c_⊥ and no force along z."""
    fam = FAMILIES["solid_hex20"]
    pts, conn = patch("hex20", bend=0.0)
    data = fam.element_data(_Link, jnp.asarray(pts), conn[:1])
    d1 = one(data, 0)
    const = one(fam.constants(data), 0)
    _, M = assemble(pts, "hex20", conn[:1], "none", E=2e11, nu=0.3, density=7800.0)
    dofs = element_dofs(conn[:1])[0]
    M = M.toarray()[np.ix_(dofs, dofs)]
    a, g = np.array([1.0, -2.0, 0.5]), np.array([0.0, 0.0, -9.81])
    z = jnp.zeros(len(dofs))
    run = jax.jit(lambda tw, twr: fam.forces(d1, const, jnp.eye(3), tw, twr, z, z, z,
                                             jnp.asarray(g), "coupled"))
    f_tw, f_u = run(jnp.zeros(6), jnp.concatenate([jnp.asarray(a), jnp.zeros(3)]))
    m = M.sum() / 3
    W, Xg = np.asarray(const.W), np.asarray(const.Xg)
    c = W @ Xg / W.sum()
    assert np.isclose(m, W.sum(), rtol=1e-12)
    assert np.allclose(f_tw[:3], m * (a - g), rtol=1e-12)
    assert np.allclose(f_tw[3:], m * np.cross(c, a - g), rtol=1e-10)
    assert np.allclose(f_u, M @ np.tile(a - g, 20), rtol=1e-10, atol=1e-12 * m)
    w = 3.0
    f_tw, _ = run(jnp.array([0, 0, 0, 0, 0, w]), jnp.zeros(6))
    want = m * np.cross([0, 0, w], np.cross([0, 0, w], c)) - m * g
    assert np.allclose(f_tw[:3], want, rtol=1e-10)


def test_node_extrapolation_reproduces_linear_fields():
    """`node_extrapolation`: a field linear in ξ sampled at the default Gauss points comes back
    exactly at every node (the least-squares fit in the linear kind's space)."""
    for kind in iso.KINDS:
        pts, _ = iso.default_rule(kind)
        nodes = np.asarray(iso.NATURAL_NODES[kind], float)

        def f(p):
            return 1.0 + 2.0 * p[:, 0] - 0.5 * p[:, 1] + 3.0 * p[:, 2]

        assert np.allclose(iso.node_extrapolation(kind) @ f(pts), f(nodes), atol=1e-12), kind


def test_constants_trace_like_the_data():
    """`element_constants` under jit with traced data (as the stored programs compute them)
    equals the NumPy result, and the strain energy differentiates through it in E (∂U/∂E =
    U/E for a prescribed displacement)."""
    pts, conn = patch("hex8")
    data = element_data(pts, conn, E=E, nu=NU, density=RHO)
    ref = element_constants("hex8", "incompatible", data)
    traced = jax.jit(lambda d: element_constants("hex8", "incompatible", d))(
        jax.tree_util.tree_map(jnp.asarray, data))
    for a, b in zip(jax.tree_util.tree_leaves(ref), jax.tree_util.tree_leaves(traced)):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(a).max())
    u = jnp.asarray(1e-3 * np.random.default_rng(1).standard_normal(24))

    def energy(e_mod):
        d = jax.tree_util.tree_map(jnp.asarray, data)
        d = type(d)(**{**vars(d), "E": e_mod * jnp.ones(len(conn))})
        return solid.strain_energy(one(element_constants("hex8", "incompatible", d), 0), u)

    U, dU = jax.jit(jax.value_and_grad(energy))(E)
    assert np.isclose(dU, U / E, rtol=1e-10)
