"""Import of a link's mass and stiffness matrices (and optionally its fixed-interface normal
modes) from an FE code, for a reduced meshed link (`MeshedLink.mass_matrix`, docs/reduction.md
"Imported bodies").

The documented format: the link's mesh file (read by meshio, as for any meshed link: its
nodes, elements and node sets) and the assembled matrices in

- Matrix Market (``.mtx``, ``.mm``; written by Code_Aster through `scipy.io.mmwrite` of its
  ``EXTR_MATR``, by MATLAB/Octave's ``mmwrite``, by Abaqus ``*MATRIX GENERATE`` through a
  converter, by scikit-fem / FEniCS / deal.II), read by `scipy.io.mmread`;
- Harwell–Boeing (``.rb``, ``.rua``, ``.rsa``, ``.hb``; ANSYS ``HBMAT``), read by
  `scipy.io.hb_read`;
- SciPy's sparse ``.npz`` (`scipy.sparse.save_npz`).

The matrices have 2 DOFs per node for a plane mesh, (u_x, u_y) node after node, 3 for a solid
mesh (u_x, u_y, u_z), in the node order of the mesh
file (all its nodes, or only those the elements use), in SI units (kg, N/m) or, with
``matrix_units = "mm-t-s"``, in the millimetre–tonne–second system (mass in t, stiffness in
N/mm). The modes file, when given, is a dense (n_dofs, n_modes) array in the same DOF order
(Matrix Market array, ``.npy`` or ``.csv``), the link's normal modes with its interface held
(the root and every place a joint or load attaches, e.g. Nastran SOL 103 with those grids
SPC'd); flexlink computes the constraint modes from K.

The reduced link's inertia invariants come from M and the node positions (for isoparametric
elements with a consistent mass they equal the integrals over the elements: ∫ρ uᵀv dV =
ûᵀ M v̂ for any interpolated fields). An imported body is linear-elastic in its floating frame
(K q): its element energies are not known, so it has no geometric stiffening; a fast-spinning
imported link is refused by `reduce_link` when its derivatives are asked for.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.io as sio
import scipy.sparse as sp

from ..errors import ModelError, Problem

#: factor from a matrix file's mass and stiffness units to kg and N/m
MATRIX_UNITS = {"SI": (1.0, 1.0), "mm-t-s": (1e3, 1e3)}

_MATRIX_FORMATS = ".mtx, .mm (Matrix Market), .rb, .rua, .rsa, .hb (Harwell–Boeing), .npz"


def _fail(item: str, message: str, fix: str):
    raise ModelError([Problem(item, message, fix)])


def read_matrix(path, item: str, what: str) -> sp.csr_matrix:
    """A square, finite, symmetric sparse matrix read from `path` (module doc for the formats);
    ModelError naming `item` and `what` ('mass_matrix', ...) otherwise."""
    p = Path(path)
    if not p.is_file():
        _fail(item, f"{what} file {str(path)!r} does not exist",
              f"give the path of the matrix file ({_MATRIX_FORMATS})")
    ext = p.suffix.lower()
    try:
        if ext in (".mtx", ".mm"):
            A = sio.mmread(str(p))
        elif ext in (".rb", ".rua", ".rsa", ".hb"):
            A = sio.hb_read(str(p))
        elif ext == ".npz":
            A = sp.load_npz(str(p))
        else:
            _fail(item, f"{what} {str(path)!r}: unknown matrix format {ext!r}",
                  f"write it as one of {_MATRIX_FORMATS}")
    except ModelError:
        raise
    except Exception as exc:
        _fail(item, f"{what} {str(path)!r} cannot be read: {exc}",
              f"write it as one of {_MATRIX_FORMATS}")
    A = sp.csr_matrix(A, dtype=float)
    if A.shape[0] != A.shape[1]:
        _fail(item, f"{what} {str(path)!r} is {A.shape[0]} × {A.shape[1]}, not square",
              "export the assembled square matrix")
    if not np.all(np.isfinite(A.data)):
        _fail(item, f"{what} {str(path)!r} has NaN or infinite entries", "re-export it")
    scale = abs(A).max() if A.nnz else 0.0
    if not scale > 0:
        _fail(item, f"{what} {str(path)!r} is zero", "export the assembled matrix")
    asym = abs(A - A.T).max() if A.nnz else 0.0
    if asym > 1e-8 * scale:
        _fail(item, f"{what} {str(path)!r} is not symmetric (|A − Aᵀ| up to "
              f"{asym / scale:.2g} of its largest entry)",
              "export the full symmetric matrix (a Matrix Market 'symmetric' file holds "
              "one triangle, which mmread expands)")
    return (0.5 * (A + A.T)).tocsr()


def read_modes(path, n: int, item: str) -> np.ndarray:
    """The dense (n, m) modes of `path` (Matrix Market array, .npy, .csv)."""
    p = Path(path)
    if not p.is_file():
        _fail(item, f"modes file {str(path)!r} does not exist",
              "give the path of a (DOFs × modes) array (.mtx, .npy, .csv)")
    ext = p.suffix.lower()
    try:
        if ext in (".mtx", ".mm"):
            A = sio.mmread(str(p))
            A = A.toarray() if sp.issparse(A) else np.asarray(A)
        elif ext == ".npy":
            A = np.load(str(p))
        elif ext == ".csv":
            A = np.loadtxt(str(p), delimiter=",", ndmin=2)
        else:
            _fail(item, f"modes {str(path)!r}: unknown format {ext!r}",
                  "write the modes as .mtx, .npy or .csv")
    except ModelError:
        raise
    except Exception as exc:
        _fail(item, f"modes {str(path)!r} cannot be read: {exc}",
              "write the modes as a (DOFs × modes) .mtx, .npy or .csv array")
    A = np.asarray(A, dtype=float)
    if A.ndim == 1:
        A = A[:, None]
    if A.ndim != 2 or A.shape[0] != n or not np.all(np.isfinite(A)):
        _fail(item, f"modes {str(path)!r} is {A.shape}; the matrices have {n} DOFs",
              f"give a finite ({n}, n_modes) array, one column per mode")
    return A


def _file_node_map(link, mesh) -> tuple[int, np.ndarray]:
    """(the mesh file's node count, the file index of each used mesh node)."""
    import meshio
    from scipy.spatial import cKDTree
    from ..meshing.link_mesh import UNITS
    raw = meshio.read(str(Path(str(link.mesh)).expanduser().resolve())).points
    pts = np.asarray(raw, dtype=float)[:, :mesh.points.shape[1]] * UNITS[link.units or "m"]
    d, idx = cKDTree(pts).query(mesh.points)
    return len(pts), np.asarray(idx, dtype=np.int64)


def imported_matrices(link, n_local: int) -> tuple[sp.csr_matrix, sp.csr_matrix, object]:
    """(K, M, modes or None) of a meshed link with imported matrices, over its local DOFs
    (local node 0 the link frame's origin, mesh node k local node k + 1; d DOFs per node,
    the mesh's dimension: 2 plane, 3 solid), in N/m and kg; ModelError naming the link where
    the files do not fit its mesh."""
    mesh = link.link_mesh()
    d = mesh.points.shape[1]
    comps = "(u_x, u_y)" if d == 2 else "(u_x, u_y, u_z)"
    k_mass, k_stiff = MATRIX_UNITS[link.matrix_units]
    M = read_matrix(link.mass_matrix, link.name, "mass_matrix") * k_mass
    K = read_matrix(link.stiffness_matrix, link.name, "stiffness_matrix") * k_stiff
    if M.shape != K.shape:
        _fail(link.name, f"mass_matrix is {M.shape[0]} × {M.shape[0]} and stiffness_matrix "
              f"{K.shape[0]} × {K.shape[0]}", "export both over the same DOFs")
    n_used = mesh.n_nodes
    if not isinstance(link.mesh, (str, Path)):            # a mesh object given in Python
        n_file, file_of = n_used, np.arange(n_used)
    else:
        n_file, file_of = _file_node_map(link, mesh)
    n = K.shape[0]
    if n == d * n_used:
        file_of, n_file = np.arange(n_used), n_used
    elif n != d * n_file:
        _fail(link.name, f"the matrices have {n} DOFs; the mesh has {n_used} nodes in its "
              f"elements ({n_file} in the file), {d} DOFs each",
              f"export the matrices with {d} DOFs {comps} per node, in the mesh file's node "
              "order")
    dofs = (d * file_of[:, None] + np.arange(d)).ravel()
    modes = (read_modes(link.modes, n, link.name)[dofs] if link.modes is not None else None)
    K, M = K[dofs][:, dofs], M[dofs][:, dofs]
    pad = sp.csr_matrix((d, d))
    K, M = sp.block_diag([pad, K], format="csr"), sp.block_diag([pad, M], format="csr")
    if modes is not None:
        modes = np.vstack([np.zeros((d, modes.shape[1])), modes])
    _check_rigid(link, K, M, np.concatenate([np.zeros((1, d)), mesh.points]))
    return K, M, modes


def rigid_fields(x_nodes) -> np.ndarray:
    """The rigid motions as nodal fields of a link with only translation DOFs: in the plane
    (2 DOFs per node) (n_dofs, 3) the translations along x, y and the rotation about the
    origin; in space (3 per node) (n_dofs, 6) the translations and rotations about x, y, z."""
    x = np.asarray(x_nodes, dtype=float)
    if x.shape[1] == 3:
        from .guidance import spatial_rigid_directions
        return spatial_rigid_directions(x, rotation_dofs=False)
    R = np.zeros((2 * len(x), 3))
    R[0::2, 0], R[1::2, 1] = 1.0, 1.0
    R[0::2, 2], R[1::2, 2] = -x[:, 1], x[:, 0]
    return R


def _check_rigid(link, K, M, x_nodes):
    """Refuse matrices that do not belong to the mesh: K must not resist the plane rigid
    motions of its nodes, M must be positive on them (a DOF order, unit or file mix-up shows
    here)."""
    d = np.asarray(x_nodes).shape[1]
    R = rigid_fields(x_nodes)[d:]
    Kc, Mc = K[d:, d:], M[d:, d:]
    scale = abs(Kc).max() * np.abs(R).max(0)
    leak = np.abs(Kc @ R).max(0)
    if np.any(leak > 1e-6 * scale * np.sqrt(Kc.shape[0])):
        _fail(link.name, "stiffness_matrix resists a rigid motion of the mesh's nodes "
              f"(|K r| up to {leak.max() / scale.max():.2g} of |K| |r|): it does not belong "
              f"to this mesh, its DOF order is not {d} displacements per node, or it is "
              "constrained", f"export the unconstrained stiffness of the same mesh, {d} DOFs "
              "per node in the mesh file's node order")
    mass = np.einsum("ij,ij->j", R, Mc @ R)
    if not np.all(mass > 0) or not np.all(M.diagonal()[2:] >= 0):
        _fail(link.name, "mass_matrix is not positive on the rigid motions of the mesh",
              "export the consistent (or lumped) mass matrix of the same mesh")


def invariants_from_mass(M, x_nodes, phi) -> dict:
    """The reduced link's inertia invariants (`flexlink.elements.reduced`) from a mass matrix
    M (n, n) over 2 DOFs per node, the link-frame node positions x_nodes (n/2, 2) [m] and the
    basis phi (n, m): ∫ρ uᵀv = ûᵀ M v̂ for the fields of nodal vectors û, v̂."""
    x = np.asarray(x_nodes, dtype=float)
    n = 2 * len(x)
    e = np.zeros((n, 2))
    e[0::2, 0], e[1::2, 1] = 1.0, 1.0
    r = np.zeros(n)
    r[0::2], r[1::2] = x[:, 0], x[:, 1]
    jr = rigid_fields(x)[:, 2]                         # the field J x
    Mphi = M @ phi
    jphi = np.empty_like(phi)                          # J applied at each node
    jphi[0::2], jphi[1::2] = -phi[1::2], phi[0::2]
    st = phi.T @ (M @ jphi)
    return dict(mass=float(e[:, 0] @ (M @ e[:, 0])), Sbar=e.T @ (M @ r), S=e.T @ Mphi,
                J0=float(r @ (M @ r)), I1=r @ Mphi, Itf=jr @ Mphi, Mff=phi.T @ Mphi,
                St=0.5 * (st - st.T))


def invariants_from_mass_3d(M, x_nodes, phi) -> dict:
    """The spatial reduced link's invariants (`flexlink.elements.reduced3d`) from a mass
    matrix M (n, n) over 3 DOFs per node, the node positions x_nodes (n/3, 3) [m] and the basis
    phi (n, m). With the augmented fields Ψ̂ = [x, Φ] as nodal vectors, G_abIJ = ∫ρ Ψ̂_aI Ψ̂_bJ
    is the mass product of the field carrying Ψ̂_I's a-component in direction b with Ψ̂_J's
    b-component (exact for a mass whose elements interpolate the three components alike: any
    isoparametric consistent or lumped mass)."""
    x = np.asarray(x_nodes, dtype=float)
    n = 3 * len(x)
    aug = np.hstack([x.reshape(n, 1), phi])                  # (n, 1 + m): x then Φ
    e = np.zeros((n, 3))
    for a in range(3):
        e[a::3, a] = 1.0
    G = np.zeros((3, 3) + (aug.shape[1],) * 2)
    for b in range(3):
        Mb = M[:, b::3][b::3, :]                             # the b–b block over the nodes
        for a in range(3):
            G[a, b] = aug[a::3].T @ (Mb @ aug[b::3])
    m = phi.shape[1]
    return dict(mass=float(e[:, 0] @ (M @ e[:, 0])), H=e.T @ (M @ aug), G=G,
                Mff=phi.T @ (M @ phi), Jr=np.zeros((3, 3)), Jrq=np.zeros((3, m)),
                Mr=np.zeros((m, m)))


def given_modes_basis(K, M, boundary, fixed, modes, n_keep: int | None, item: str):
    """A `ReducedBasis` of imported normal modes: the Craig–Bampton constraint modes of the
    `boundary` DOFs computed from K (none for an empty boundary: a free-interface basis), then
    the lowest `n_keep` (all: None) of the given modes (n, r), which must vanish at the
    boundary and `fixed` DOFs (held interface), re-orthonormalized in their span (the
    eigenvectors of the projected pencil, so the frequencies are the FE code's up to its
    round-off). ModelError naming `item` otherwise."""
    import scipy.linalg as sla
    from .craig_bampton import ReducedBasis, _hz, _reduce, craig_bampton
    b = np.asarray(boundary, dtype=int)
    fx = np.asarray(fixed, dtype=int)
    held = np.union1d(b, fx)
    G = np.array(modes, dtype=float)
    big = np.abs(G).max(0)
    moved = np.abs(G[held]).max(0) if held.size else np.zeros(G.shape[1])
    if np.any(moved > 1e-6 * np.maximum(big, 1e-300)):
        j = int(np.argmax(moved / np.maximum(big, 1e-300)))
        _fail(item, f"imported mode {j} moves the link's interface (its root or a place a "
              "joint or load attaches) by " f"{moved[j] / big[j]:.2g} of its largest value",
              "export the normal modes with the root and every interface node held (SPC), "
              "or leave modes out and let flexlink compute them")
    G[held] = 0.0
    Kg, Mg = G.T @ (K @ G), G.T @ (M @ G)
    try:
        lam, V = sla.eigh(0.5 * (Kg + Kg.T), 0.5 * (Mg + Mg.T))
    except np.linalg.LinAlgError:
        _fail(item, "the imported modes are linearly dependent (or zero)",
              "export independent normal modes")
    if n_keep is not None:
        if n_keep > len(lam):
            _fail(item, f"reduction asks for {n_keep} modes; the modes file has {len(lam)}",
                  f"ask for at most {len(lam)} modes or export more")
        lam, V = lam[:n_keep], V[:, :n_keep]
    if b.size:
        base = craig_bampton(K, M, b, 0, fixed=fx).phi
    else:
        base = np.zeros((K.shape[0], 0))
    phi = np.hstack([base, G @ V])
    K_r, M_r = _reduce(K, M, phi)
    return ReducedBasis(phi=phi, kind="craig_bampton" if b.size else "free_interface",
                        boundary=b, n_constraint=b.size, n_normal=len(lam),
                        frequencies_hz=_hz(lam), K_r=K_r, M_r=M_r, fixed=fx)
