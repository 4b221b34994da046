"""Compile-time reduction of an elastic link (`flexlink.elements.reduced`): the full link's
linear stiffness and consistent mass from its element family, the basis (Craig–Bampton with the
link's interface nodes as boundary, or the reference-constrained normal modes of a link without
other interface), static load shapes and static modal derivatives, and from it the reduced
link's invariants and elastic tensors. NumPy and SciPy outside the time loop, with jax only for
the derivatives of the element energies (each is computed once per model).
"""
from __future__ import annotations

import warnings

import jax
import jax.numpy as jnp
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..elements.family import FAMILIES
from ..elements.reduced import ReducedData, _J
from ..elements.reduced3d import ReducedData3D
from ..elements.reduced3d import invariants as invariants_3d
from ..elements.reduced_rim import ReducedRimData, ReducedRimData3D
from ..errors import ModelError, Problem
from ..reduction.craig_bampton import craig_bampton, free_interface
from ..reduction.fe_import import (given_modes_basis, imported_matrices, invariants_from_mass,
                                   invariants_from_mass_3d)
from ..reduction.guidance import LOAD_ERROR_LIMIT
from ..reduction.projected_energy import projected_tensors
from .rim_plan import build_rim, exact_full_u, rigid_sets, ring_mask


class ReductionWarning(UserWarning):
    """The reduced basis cannot represent a load the link will carry."""


def _gauss_data(const):
    """(N (n_e, g, 2, k·d), X (n_e, g, 2), W (n_e, g)) of a family's constants."""
    for n, x in (("Nm", "Xg"), ("N", "X")):
        if hasattr(const, n) and hasattr(const, x) and hasattr(const, "W"):
            return (np.asarray(getattr(const, n)), np.asarray(getattr(const, x)),
                    np.asarray(const.W))
    raise TypeError("the family's constants give no (N, X, W) at Gauss points")


def _element_dofs(conn, d):
    conn = np.asarray(conn)
    return (d * conn[:, :, None] + np.arange(d)).reshape(len(conn), -1)


def full_matrices(fam, data, conn, n_nodes):
    """(K, M) scipy.sparse (n, n) of a full link (n = n_nodes · d): the linear stiffness (the
    Hessian of the family's linear strain energy) and the consistent mass Σ W NᵀN."""
    d = fam.dofs_per_node
    edofs = _element_dofs(conn, d)
    const = fam.constants(data)
    N, _, W = _gauss_data(const)
    Me = np.einsum("eg,egai,egaj->eij", W, N, N)
    rot = _rotary(const)
    if rot is not None:                      # a spatial beam's section rotary inertia
        Me = Me + np.einsum("egai,egab,egbj->eij", rot[0], rot[1], rot[0])
    zero = jnp.zeros(edofs.shape[1])
    Ke = np.asarray(jax.jit(jax.vmap(jax.hessian(
        lambda el, u: fam.strain_energy(el, u, "linear"), argnums=1), in_axes=(0, None)))(data,
                                                                                     zero))
    n = n_nodes * d
    r = np.repeat(edofs, edofs.shape[1], axis=1).ravel()
    c = np.tile(edofs, (1, edofs.shape[1])).ravel()
    K = sp.csr_matrix((Ke.ravel(), (r, c)), shape=(n, n))
    M = sp.csr_matrix((Me.ravel(), (r, c)), shape=(n, n))
    return 0.5 * (K + K.T), 0.5 * (M + M.T)


def _energy(fam, data, conn, formulation="coupled"):
    """u (n,) ↦ the full link's strain energy [J] (jax, traceable)."""
    edofs = jnp.asarray(_element_dofs(conn, fam.dofs_per_node))
    one = jax.vmap(lambda el, u: fam.strain_energy(el, u, formulation))
    return lambda u: jnp.sum(one(data, u[edofs]))


def _augment(phi, vectors, M, n_c: int, tol=1e-8):
    """phi with the parts of `vectors` (n, s) not already in the span of its interior shapes
    (the columns after the n_c constraint modes), M-orthonormalized against those only: the
    vectors vanish at the boundary DOFs and must stay so, since a boundary DOF's coordinate is
    its displacement."""
    out = [phi]
    basis = phi[:, n_c:]
    for v in vectors.T:
        for _ in range(2):                       # Gram–Schmidt twice (round-off)
            if basis.shape[1]:
                v = v - basis @ np.linalg.solve(basis.T @ (M @ basis), basis.T @ (M @ v))
        nv = float(np.sqrt(max(v @ (M @ v), 0.0)))
        ref = float(np.sqrt(max(vectors.T[0] @ (M @ vectors.T[0]), 1e-300)))
        if nv > tol * max(ref, nv) and nv > 0:
            v = v / nv
            out.append(v[:, None])
            basis = np.hstack(out)[:, n_c:]
    return np.hstack(out)


def _static(K, free, f):
    """K_ff⁻¹ f_f with the other DOFs held (zero)."""
    u = np.zeros((K.shape[0],) + f.shape[1:])
    u[free] = spla.splu(sp.csc_matrix(K[free][:, free])).solve(f[free])
    return u


def reduce_link(link, fam_name, x_nodes, conn, fixed_dofs, boundary_nodes, settings):
    """The `ReducedData` (leading axis 1) of a link: x_nodes (n_nodes, 2) link-frame node
    positions [m], conn (n_e, k) its elements of family `fam_name`, fixed_dofs the slots its
    reference condition fixes, boundary_nodes its interface nodes (sorted; their DOFs become
    physical coordinates), settings its `flexlink.reduction.settings.Reduction`. Warns
    (`ReductionWarning`) when the basis misses more than 1 % of an inertia load."""
    fam = FAMILIES[fam_name]
    d = fam.dofs_per_node
    n_nodes = len(x_nodes)
    imported = getattr(link, "mass_matrix", None) is not None
    stiffening = not imported or link.E is not None      # element energies of the mesh
    if stiffening:                     # (an imported body's mass comes from its file)
        data = fam.element_data(link.model_copy(update={"density": link.density or 1.0})
                                if imported else link, np.asarray(x_nodes, dtype=float),
                                np.asarray(conn))
    if imported:                       # an FE code's matrices (flexlink.reduction.fe_import)
        K, M, given = imported_matrices(link, n_nodes)
    else:
        K, M = full_matrices(fam, data, conn, n_nodes)
        given = None
    n = n_nodes * d
    K, M = _padded(K, n), _padded(M, n)             # virtual nodes (connections) have no mass
    fixed0 = np.array(sorted(fixed_dofs), dtype=int)
    loads = {k: M @ v for k, v in _rigid_fields(x_nodes, n, d).items()}
    # connections over node sets (RBE2/RBE3-like): the reduction runs on ũ, u = T ũ
    T, fixed, extra, used = _connection_space(link, x_nodes, n, d, boundary_nodes, fixed0)
    Kt, Mt = (T.T @ _padded(K, T.shape[0]) @ T).tocsr(), (T.T @ _padded(M, T.shape[0]) @ T)
    Mt = Mt.tocsr()
    loads_t = {k: T.T @ _padded_rows(v, T.shape[0]) for k, v in loads.items()}
    n_t = T.shape[0]
    bdofs = np.array([d * b + c for b in boundary_nodes for c in range(d)] + list(extra),
                     dtype=int)
    held = np.union1d(fixed, bdofs)
    free = np.setdiff1d(np.arange(n_t), held)
    if given is not None:
        if getattr(link, "connections", None):
            raise ModelError([Problem(link.name, "imported modes cannot be combined with "
                                      "connections over node sets", "leave modes out (they "
                                      "are computed from the matrices) or attach at nodes")])
        keep = settings.modes if "modes" in settings.model_fields_set else None
        basis = given_modes_basis(Kt, Mt, bdofs, fixed, given, keep, link.name)
    elif len(bdofs):
        basis = craig_bampton(Kt, Mt, bdofs, settings.modes, fixed=fixed)
    else:
        basis = free_interface(Kt, Mt, settings.modes, fixed=fixed)
    phi = basis.phi
    for name in settings.static_loads:
        phi = _augment(phi, _static(Kt, free, loads_t[name]), Mt, len(bdofs))
    n_derivatives = settings.derivatives if stiffening else imported_derivatives(link,
                                                                                  settings)
    energy = _energy(fam, data, conn) if stiffening else None
    # rigid connections' sets move exactly rigidly (`flexlink.elements.reduced_rim`)
    sets = rigid_sets(used, x_nodes, extra) if stiffening else []
    k_md = len(bdofs) + min(n_derivatives, basis.n_normal)
    if n_derivatives:
        grad = jax.grad(lambda ut: energy(exact_full_u(_full_u(T, n), sets, d)(ut)))
        modes = phi[:, :k_md]               # the constraint modes and the lowest normal modes
        hvv = jax.jit(lambda a, b: jax.jvp(lambda u: jax.jvp(grad, (u,), (a,))[1],
                                           (jnp.zeros(n_t),), (b,))[1])
        md = [np.asarray(hvv(modes[:, i], modes[:, j])) for i in range(k_md)
              for j in range(i, k_md)]
        phi = _augment(phi, -_static(Kt, free, np.stack(md, 1)), Mt, len(bdofs))
    phi[fixed] = 0.0
    _check_loads(link.name, Kt, np.setdiff1d(np.arange(n_t), fixed), phi, loads_t)
    phi = np.asarray((T @ phi)[:n])                  # over the link's own DOFs
    fixed = fixed0
    phi[fixed] = 0.0
    m = phi.shape[1]
    # inertia invariants (the paper's integrals of N^e) and elastic tensors
    if stiffening:                   # the ring of rigid sets is evaluated in the time loop
        ring = ring_mask(conn, sets)
        off = jax.tree_util.tree_map(lambda a: np.asarray(a)[~ring], data)
        conn_off = np.asarray(conn)[~ring]
        if hasattr(fam, "strain_measure"):   # plane stress, solids: over the Gauss points
            Kr, T3, T4 = projected_tensors(fam.constants(off), fam.strain_measure,
                                           phi[_element_dofs(conn_off, d)])
        else:
            Kr, T3, T4 = energy_tensors(lambda q: _energy(fam, off, conn_off)(
                jnp.asarray(phi) @ q), m, 0.01 * np.ptp(x_nodes, axis=0).max()
                / np.abs(phi).max(0))
        rim = build_rim(fam, data, conn, phi, sets, bdofs) if sets else None
        Kr = Kr + rim.K if rim is not None else Kr
    if imported:                  # inertia from M and the node positions, K q from the file
        inv = (invariants_from_mass_3d if fam.dim == 3 else invariants_from_mass)(M, x_nodes,
                                                                                  phi)
        Kf = phi.T @ (K @ phi)
        Kf = 0.5 * (Kf + Kf.T)
        if stiffening:
            _check_material(link, Kf, Kr)
        else:
            T3, T4 = np.zeros((m,) * 3), np.zeros((m,) * 4)
            warnings.warn(f"{link.name}: an imported body without its material (E, nu) is "
                          "linear-elastic in its frame (no geometric stiffening); where axial "
                          "or centrifugal loads matter its deflection can be several times "
                          "wrong (the slider-crank benchmark: 2.7 x): give the material so "
                          "flexlink forms the stiffening from the mesh", ReductionWarning,
                          stacklevel=2)
        Kr = Kf
    elif fam.dim == 3:
        const = fam.constants(data)
        inv = invariants_3d(*_gauss_data(const), phi[_element_dofs(conn, d)],
                            *(_rotary(const) or ()))
    else:
        inv = _invariants(fam, data, conn, phi, d)
    Dr = link.rayleigh_alpha * inv["Mff"] + link.rayleigh_beta * Kr
    zeta = np.broadcast_to(np.asarray(settings.damping, dtype=float), (basis.n_normal,))
    omega = 2 * np.pi * np.asarray(basis.frequencies_hz)
    for j in range(basis.n_normal):
        Dr[len(bdofs) + j, len(bdofs) + j] += 2.0 * zeta[j] * omega[j]
    data_class = ReducedData3D if fam.dim == 3 else ReducedData
    extra_fields = {}
    if stiffening and rim is not None:
        data_class = ReducedRimData3D if fam.dim == 3 else ReducedRimData
        extra_fields = {"rim": rim}
    out = data_class(K=Kr, T3=T3, T4=T4, Dr=Dr, Phi=phi, frequencies=omega, **extra_fields,
                     **{k: np.asarray(v, dtype=float) for k, v in inv.items()})
    return jax.tree_util.tree_map(lambda a: np.asarray(a, dtype=float)[None], out)


def _rigid_fields(x_nodes, n: int, d: int) -> dict:
    """The link-frame fields whose inertia loads the basis must carry, over the nodal vector
    (n, ·): 'acceleration' the uniform translations along each axis; 'spin' the linear
    fields of a centrifugal load (ω × (ω × x) = (ωωᵀ − |ω|²) x): in the plane x itself, in
    space the six symmetric fields x_b e_a + x_a e_b. Translation slots only (the first
    `dim` of each node's d)."""
    dim = x_nodes.shape[1]
    acc = np.zeros((n, dim))
    for a in range(dim):
        acc[a::d, a] = 1.0
    pairs = [None] if dim == 2 else [(a, b) for a in range(3) for b in range(a, 3)]
    spin = np.zeros((n, len(pairs)))
    for j, ab in enumerate(pairs):
        for a, b in ([(0, 0), (1, 1)] if ab is None else {ab, ab[::-1]}):
            spin[a::d, j] = x_nodes[:, b]
    return {"acceleration": acc, "spin": spin}


def _rotary(const):
    """(Θ (n_e, g, 3, k), Jθ (n_e, g, 3, 3)) of a family whose sections carry rotary inertia
    (`flexlink.elements.beam3d`'s Th and JW), else None."""
    if hasattr(const, "Th") and hasattr(const, "JW"):
        return np.asarray(const.Th), np.asarray(const.JW)
    return None


def _padded(A, n: int):
    """A sparse (n0, n0) matrix zero-padded to (n, n)."""
    A = sp.csr_matrix(A)
    return A if A.shape[0] == n else sp.block_diag([A, sp.csr_matrix((n - A.shape[0],) * 2)],
                                                   format="csr")


def _padded_rows(a, n: int):
    """An (n0, s) array zero-padded to (n, s)."""
    return np.vstack([a, np.zeros((n - a.shape[0],) + a.shape[1:])])


def _connection_space(link, x_nodes, n: int, d: int, boundary_nodes, fixed):
    """(T, fixed DOFs of ũ, extra DOFs, the connections used): the transform u = T ũ of the link's connections used
    at its interface (`flexlink.model.connections`; identity without), the DOFs it fixes (the
    dependent ones and those of unused virtual nodes) and the θ_P DOFs it adds."""
    from .connections import connection_transform, connections
    groups = connections(link)
    used = [g for g in groups if g.node in set(boundary_nodes)]
    idle = [d * g.node + c for g in groups if g not in used for c in range(d)]
    if not used:
        return sp.identity(n, format="csr"), np.union1d(fixed, idle).astype(int), [], []
    T, dep, extra = connection_transform(x_nodes, n, used, d)
    return T, np.union1d(np.union1d(fixed, dep), idle).astype(int), list(extra), used


def _full_u(T, n: int):
    """ũ ↦ u = (T ũ)[:n] (jax; `flexlink.model.connections`), the identity without
    connections."""
    if T.shape[0] == n and (T != sp.identity(n)).nnz == 0:
        return lambda ut: ut
    Td = jnp.asarray(T.toarray())
    return lambda ut: (Td @ ut)[:n]


def _invariants(fam, data, conn, phi, d) -> dict:
    """The inertia invariants: sums over the Gauss points (the paper's integrals of N^e)."""
    N, Xg, W = _gauss_data(fam.constants(data))
    P = np.einsum("egak,ekm->egam", N, phi[_element_dofs(conn, d)])
    J = _J
    return dict(mass=W.sum(), Sbar=np.einsum("eg,ega->a", W, Xg),
                S=np.einsum("eg,egam->am", W, P), J0=np.einsum("eg,ega,ega->", W, Xg, Xg),
                I1=np.einsum("eg,ega,egam->m", W, Xg, P),
                Itf=np.einsum("eg,ab,egb,egam->m", W, J, Xg, P),
                Mff=np.einsum("eg,egam,egan->mn", W, P, P),
                St=np.einsum("eg,egam,ab,egbn->mn", W, P, J, P))


def _check_material(link, K_file, K_mesh, limit: float = 0.05):
    """Refuse an imported body whose E, nu (thickness) (used for its geometric stiffening) do
    not reproduce its imported stiffness within `limit` in the basis (a unit or material
    mix-up)."""
    scale = np.abs(K_file).max()
    err = float(np.abs(K_mesh - K_file).max() / scale) if scale > 0 else 0.0
    if err > limit:
        raise ModelError([Problem(link.name, f"its E, nu (and thickness) give a stiffness "
                                  f"{100 * err:.1f} % away from the imported stiffness_matrix "
                                  "(in the reduced basis); the geometric stiffening formed "
                                  "from them would not belong to the imported body",
                                  "give the material (and thickness) the FE code used, or "
                                  "leave them out (a linear-elastic body)")])


def imported_derivatives(link, settings) -> int:
    """0: an imported body has no element energies to differentiate; asking for modal
    derivatives explicitly is refused (ModelError naming the link and the fix)."""
    if "derivatives" in settings.model_fields_set and settings.derivatives:
        from ..errors import ModelError, Problem
        raise ModelError([Problem(link.name, "modal derivatives need the link's element "
                                  "energies, which an imported body (mass_matrix, "
                                  "stiffness_matrix) without E, nu (thickness) does not "
                                  "have: it is linear-elastic (no geometric stiffening)",
                                  "set derivatives = 0 in its reduction, or give E, nu and "
                                  "thickness (flexlink forms the stiffening from the mesh)")])
    return 0


def energy_tensors(energy_q, m: int, scale):
    """(K (m, m), T₃ (m, m, m), T₄ (m, m, m, m)): the derivatives at 0 of a quartic energy
    U(q) = ½ qᵀKq + ⅙ T₃:qqq + (1/24) T₄:qqqq. Its Hessian H(q) = K + T₃·q + ½ T₄:qq is a
    quadratic polynomial, so one batch of Hessians at 0, ±s_k e_k and s_k e_k + s_l e_l gives
    the tensors exactly (up to round-off; `scale` s_k (m,) sets amplitudes whose terms are of
    comparable size). One compiled program (vmapped Hessians) instead of nested jacobians."""
    s = np.asarray(scale, dtype=float) * np.ones(m)
    kl = [(k, l) for k in range(m) for l in range(k + 1, m)]
    pts = [np.zeros(m)] + [sg * s[k] * np.eye(m)[k] for k in range(m) for sg in (1.0, -1.0)]
    pts += [s[k] * np.eye(m)[k] + s[l] * np.eye(m)[l] for k, l in kl]
    H = np.asarray(jax.jit(jax.vmap(jax.hessian(energy_q)))(jnp.asarray(np.stack(pts))))
    K, Hp, Hm = H[0], H[1:2 * m + 1:2], H[2:2 * m + 2:2]
    t3 = (Hp - Hm) / 2.0                                    # (m, ·, ·): T₃·(s_k e_k)
    t4d = Hp + Hm - 2.0 * K                                 # T₄:(s_k e_k)²
    T3 = np.moveaxis(t3 / s[:, None, None], 0, -1)
    T4 = np.zeros((m, m, m, m))
    for k in range(m):
        T4[:, :, k, k] = t4d[k] / s[k] ** 2
    for (k, l), Hkl in zip(kl, H[2 * m + 1:]):
        c = Hkl - K - t3[k] - t3[l] - 0.5 * (t4d[k] + t4d[l])
        T4[:, :, k, l] = T4[:, :, l, k] = c / (s[k] * s[l])
    T3 = (T3 + T3.transpose(1, 2, 0) + T3.transpose(2, 0, 1)) / 3.0
    T4 = (T4 + T4.transpose(0, 2, 1, 3) + T4.transpose(0, 3, 2, 1)
          + T4.transpose(2, 1, 0, 3) + T4.transpose(3, 1, 2, 0) + T4.transpose(2, 3, 0, 1)) / 6
    return 0.5 * (K + K.T), T3, T4


def _check_loads(name, K, free, phi, loads):
    """Warn when the basis represents an inertia load's static response (the link held by
    its reference condition only, `free` the other DOFs) to worse than LOAD_ERROR_LIMIT in the
    energy norm (the Ritz solution in the basis against the full one)."""
    Kf = K[free][:, free]
    pf = phi[free]
    for what, f in loads.items():
        for col in f.T:
            u = spla.spsolve(sp.csc_matrix(Kf), col[free])
            e_full = float(u @ (Kf @ u))
            if e_full <= 0:
                continue
            a = np.linalg.lstsq(pf.T @ (Kf @ pf), pf.T @ col[free], rcond=None)[0]
            ur = pf @ a
            err = float(np.sqrt(max((u - ur) @ (Kf @ (u - ur)), 0.0) / e_full))
            if err > LOAD_ERROR_LIMIT:
                warnings.warn(f"{name}: the reduced basis misses {100 * err:.1f} % of the "
                              f"static response to a link-frame {what} load; add "
                              f"static_loads = [\"{what}\"] or more modes",
                              ReductionWarning, stacklevel=3)
