"""Linearized state-space models of a mechanism: ẋ = A x + B u, y = C x + D u.

About a state (q, q̇, q̈, λ) the equations of motion (eq 25, r + Γᵀλ = 0 on the free
coordinates) give to first order

    M δq̈ + (C + G) δq̇ + K δq + Γᵀ δλ + R_u u = 0,   Γ δq = 0,

with M, C + G, K the exact tangents of Kane's residual over the free coordinates (those of
`flexlink.modes`: K with the joint forces' stiffness ∂(Γᵀλ)/∂q) and R_u = ∂r/∂u the forward
derivative of the residual with respect to the named inputs (`analyses.linear_io`). The loops'
constraints are reduced to independent coordinates η: the columns of Γ over the free
coordinates are split by a pivoted QR into dependent and independent ones, δq = N δη with N =
[I; −Γ_d⁻¹ Γ_i] (the change of N along the motion is left out, as in `modes`); then

    x = (δη, δη̇),  A = [[0, I], [−M_r⁻¹ K_r, −M_r⁻¹ C_r]],  B = [[0], [−M_r⁻¹ Nᵀ R_u]],

M_r = Nᵀ M N etc. — the eigenvalues of A are the modes' roots s. The multipliers follow from
the full equations, δλ = −(Γᵀ)⁺ (M N δη̈ + C N δη̇ + K N δη + R_u u), and an output y(q, q̇,
q̈, λ, u) is differentiated forward (∂y/∂q, ∂y/∂q̇, ∂y/∂q̈, ∂y/∂λ, ∂y/∂u): outputs that depend on
the accelerations or the inputs (a drive's reaction) have D terms.

The state: ``about = "equilibrium"`` the state of `modes` (static equilibrium, steady rotation
at the drives' speed, or the quasi-static running state of a driven loop); a tuple (q, q̇, q̈)
(λ from the equations by least squares); or a `Solution`: one model per saved time along the
trajectory.
"""
from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from ..errors import ModelError, Problem
from ..model.model import Model
from ..results.linear_model import LinearModel
from .linear_io import io_jacobians, resolve_inputs, resolve_outputs

__all__ = ["linearize", "independent_basis", "coordinate_units"]


def coordinate_units(model: Model) -> list[str]:
    """The unit of each coordinate (n_full,): rad or m for joint coordinates, the element
    family's unit for the elastic nodal coordinates."""
    from ..spec import JOINT_TYPES
    top = model.top
    units = [""] * top.n_full
    for jt in top.joints:
        for c, (_, u) in zip(jt.coords, JOINT_TYPES[jt.type].coordinates):
            units[c] = u
    for lk in top.links:
        fam = top.families[lk.family]
        per = fam.kernel.dofs_per_node
        dofs = fam.node_dof_array()
        for k in range(lk.n_nodes):
            for j, u in enumerate(fam.kernel.dof_units):
                c = int(dofs[(lk.node0 + k) * per + j])
                if c < top.n_full:
                    units[c] = u
    return units


def _no_independent(n_c: int, n_free: int, what: str) -> ModelError:
    """The error of a loop whose n_c constraint rows leave none of its n_free free
    coordinates independent."""
    if n_c == 0:
        return ModelError([Problem(what, "every coordinate is driven or fixed: there is no "
                                   "free coordinate to linearize over",
                                   "remove a drive, or make a link elastic")])
    return ModelError([Problem(what, f"the loops' {n_c} constraint rows fix all {n_free} free "
                               "coordinates: no independent coordinate is left to linearize "
                               "over (a structure, not a mechanism)",
                               "free a joint of the loop (remove a drive or a cut joint's "
                               "constraint), or make a link elastic")])


def independent_basis(gamma_f: np.ndarray, what: str = "linearize"):
    """(N (n_free, n_η), independent (n_η,) positions among the free coordinates) with
    δq_free = N δη for Γ_f δq_free = 0: pivoted QR picks the dependent columns. Raises
    `ModelError` where the constraints leave no independent coordinate."""
    import scipy.linalg
    n_free = gamma_f.shape[1]
    if gamma_f.shape[0] == 0:
        return np.eye(n_free), np.arange(n_free)
    _, r, piv = scipy.linalg.qr(gamma_f, pivoting=True, mode="economic")
    diag = np.abs(np.diag(r))
    rank = int(np.sum(diag > 1e-10 * max(diag[0], 1e-300))) if diag.size else 0
    dep, ind = np.sort(piv[:rank]), np.sort(piv[rank:])
    if ind.size == 0:
        raise _no_independent(gamma_f.shape[0], n_free, what)
    n = np.zeros((n_free, ind.size))
    n[ind, np.arange(ind.size)] = 1.0
    n[dep] = -np.linalg.lstsq(gamma_f[:, dep], gamma_f[:, ind], rcond=None)[0]
    return n, ind


def _state(model: Model, about, t: float):
    """[(q, q̇, q̈, λ, t)] and what it is (module doc)."""
    from ..results.solution import Solution
    from .modes import _equilibrium
    if isinstance(about, str):
        if about != "equilibrium":
            raise ModelError([Problem("linearize about", f"{about!r} is not a state",
                                      "about = 'equilibrium', a tuple (q, qd, qdd) or a "
                                      "Solution (one model per saved time)")])
        q, qd, qdd, lam, what = _equilibrium(model, t)
        return [(q, qd, qdd, lam, t)], what
    if isinstance(about, Solution):
        states = [(about.q[k], about.qd[k], about.qdd[k], about.lam[k], about.t[k])
                  for k in range(len(about.t))]
        return states, f"along the trajectory ({len(states)} saved times, t = " \
            f"{about.t[0]:g} … {about.t[-1]:g} s)"
    try:
        q, qd, qdd = (np.asarray(x, dtype=float).reshape(model.top.n_full) for x in about)
    except (TypeError, ValueError):
        raise ModelError([Problem("linearize about", "is not a state (q, qd, qdd) of "
                                  f"{model.top.n_full} coordinates each", "give three "
                                  "arrays of the model's coordinates, 'equilibrium' or a "
                                  "Solution")]) from None
    return [(q, qd, qdd, None, t)], f"the given state (q, q̇, q̈) at t = {t:g} s"


def _one(model, ins, outs, q, qd, qdd, lam, t):
    """(A, B, C, D, y0, λ, independent coordinates) at one state (module doc)."""
    from .modes import _matrices
    top = model.top
    free = np.asarray(top.free)
    nc = top.n_constraints
    args = lambda lam_: (model, ins, outs, jnp.asarray(q), jnp.asarray(qd),  # noqa: E731
                         jnp.asarray(qdd), jnp.asarray(lam_), jnp.asarray(t, dtype=float))
    if lam is None:
        lam = np.zeros(nc)
        if nc:                 # λ of the equations at the given state (least squares)
            from .modes import _gamma
            gam = np.asarray(_gamma(model, jnp.asarray(q)))
            r0 = np.asarray(io_jacobians(*args(lam))[0])
            lam = np.linalg.lstsq(gam[:, free].T, -r0[free], rcond=None)[0]
    res = [np.asarray(x) for x in io_jacobians(*args(lam))]
    r, ru, y0, hq, hqd, hqdd, hl, hu = res
    m, c, k, gam = _matrices(model, q, qd, qdd, lam, t)
    for name, x in (("M", m), ("C", c), ("K", k), ("B", ru)):
        if not np.all(np.isfinite(x)):
            from ..errors import SimulationError
            raise SimulationError(f"linearize: the tangent {name} is not finite at t = {t:g} s "
                                  "(the state is not a valid configuration)")
    nsp, ind = independent_basis(gam[:, free] if nc else np.zeros((0, free.size)))
    mr, cr, kr = (nsp.T @ x @ nsp for x in (m, c, k))
    ruf = ru[free]
    n = nsp.shape[1]
    a21, a22 = -np.linalg.solve(mr, kr), -np.linalg.solve(mr, cr)
    b2 = -np.linalg.solve(mr, nsp.T @ ruf)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [a21, a22]])
    B = np.vstack([np.zeros((n, len(ins))), b2])
    T = np.zeros((top.n_full, n))
    T[free] = nsp
    if nc:
        gp = np.linalg.pinv(gam[:, free].T)
        l_eta = -gp @ (m @ nsp @ a21 + k @ nsp)
        l_etad = -gp @ (m @ nsp @ a22 + c @ nsp)
        l_u = -gp @ (m @ nsp @ b2 + ruf)
    else:
        l_eta = l_etad = np.zeros((0, n))
        l_u = np.zeros((0, len(ins)))
    C = np.hstack([hq @ T + hqdd @ T @ a21 + hl @ l_eta, hqd @ T + hqdd @ T @ a22 + hl @ l_etad])
    D = hqdd @ T @ b2 + hl @ l_u + hu
    return A, B, C, D, y0, lam, free[ind]


def linearize(model, *, t: float = 0.0, about="equilibrium", inputs=(), outputs=(),
              mechanism=None, formulation: str = "coupled") -> LinearModel:
    """The linear model ẋ = A x + B u, y = C x + D u of a mechanism (module doc).

    Args:
        model: compiled `Model` (or a `Mechanism`, compiled with `formulation`; it also gives
            the point loads' names).
        t: time [s] of the state (drives, loads) for about = "equilibrium" or a given state.
        about: "equilibrium" (the state of `flexlink.modes`), a tuple (q, q̇, q̈) of full
            vectors, or a `Solution` (one model per saved time).
        inputs: input names (`flexlink.analyses.linear_io`: "<joint>", "<point load>.y",
            "<body>@<place>.y", "<actuator>", "<controller>.<joint>").
        outputs: output names (results-file variables such as "beam_tip_transverse",
            "<joint>_drive_force", "<tool frame>.x", "<body>@<place>.y").
        mechanism: the spec of `model`, for point-load input names.
    Returns:
        `LinearModel` (along a trajectory with a leading time axis). Unknown names raise
        `ModelError` (did you mean ...); a loop with no independent coordinate too.
    """
    from ..spec import Mechanism
    from ..runtime import release_programs_if_needed
    if isinstance(model, Mechanism):
        mechanism, model = model, model.compile(formulation)
    if isinstance(inputs, str) or isinstance(outputs, str):
        raise ModelError([Problem("linearize", "inputs and outputs are lists of names",
                                  "write inputs=['tip_load.y'], outputs=['beam_tip_transverse']")])
    release_programs_if_needed()
    try:
        ins = resolve_inputs(model, inputs, mechanism)
    except ModelError as exc:
        if mechanism is None and model.top.loads.point_body:   # the spec names point loads
            raise ModelError([Problem(p.item, p.message, p.fix + "; a point load's input "
                                      "needs its name: pass mechanism=the Mechanism, or "
                                      "linearize(mechanism)") if "." in p.item else p
                              for p in exc.problems]) from None
        raise
    outs = resolve_outputs(model, outputs)
    if model.top.n_free <= model.top.n_constraints:      # before the state's solve (cheap)
        raise _no_independent(model.top.n_constraints, model.top.n_free, "linearize")
    states, what = _state(model, about, t)
    parts = [_one(model, ins, outs, *s) for s in states]
    names = model.top.coord_names
    units = coordinate_units(model)
    ind = parts[0][6]
    if any(not np.array_equal(p[6], ind) for p in parts):
        what += " (the independent coordinates change along it: see extra['independent'])"
    st_names = tuple(names[i] for i in ind) + tuple(f"d/dt {names[i]}" for i in ind)
    st_units = tuple(units[i] for i in ind) + tuple(f"{units[i]}/s" for i in ind)
    single = len(parts) == 1 and not hasattr(about, "t")
    pick = (lambda j: parts[0][j] if single else np.stack([p[j] for p in parts]))
    q = [np.stack([np.asarray(s[k], dtype=float) for s in states]) for k in range(3)]
    if single:
        q = [x[0] for x in q]
    return LinearModel(pick(0), pick(1), pick(2), pick(3), st_names, st_units,
                       tuple(s.name for s in ins), tuple(s.unit for s in ins),
                       tuple(o.name for o in outs), tuple(o.unit for o in outs), pick(4),
                       t=float(t) if single else np.asarray([s[4] for s in states]),
                       q=q[0], qd=q[1], qdd=q[2], coordinate_names=tuple(names), about=what,
                       extra={"independent": [names[i] for i in ind]})
