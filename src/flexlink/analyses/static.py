"""Static (or steady, relative) equilibrium: r(q, q̇, q̈, t) + Γᵀλ = 0, g(q) = 0.

Prescribed joints take their position *and speed* at t (``speeds="drives"``, the default), so a
beam spinning at constant speed gives its steady centrifugally stretched state in the rotating
frame. ``speeds="zero"`` takes every speed zero (drives at rest at their position at t); an
array of speeds (n_full,) takes those speeds with the drives' speeds and accelerations at t and
every other acceleration zero (the relative equilibrium of a motion at these speeds).
``hold`` keeps coordinates at their given values: their rows of the equations are dropped (a
holding force does the work), the other free coordinates and λ are the unknowns.

Solved by the one Newton (`flexlink.integrators.newton`): full Newton on the exact tangent,
optionally with a backtracking line search on the residual norm (off by default: with stiff
axial rows the norm of the first Newton residuals often grows while Newton converges, and the
search would then only slow it down; it helps where plain Newton diverges from a far guess).
"""
from __future__ import annotations

from typing import Sequence

import jax.numpy as jnp
import numpy as np

from ..programs import stored
from ..errors import SimulationError
from ..integrators.codes import OK
from ..integrators.newton import Tolerance, lu_factor, lu_solve, newton
from ..kane.equations import constrained_residual, iteration_matrix, with_prescribed
from ..model.model import Model
from ..results.solution import StaticSolution
from ..runtime import release_programs_if_needed

__all__ = ["StaticSolution", "equilibrium_motion", "solve_static"]


@stored("static_equilibrium")
def _equilibrium(model: Model, q0, qd, qdd, lam0, t, unknowns: tuple, max_iter: int, tol,
                 line_search: bool):
    """Newton on the rows of `unknowns` (indices into q_full, free coordinates) of
    r + Γᵀλ = 0 and on g = 0, the other coordinates as in q0 (prescribed ones set here)."""
    top = model.top
    sel = np.asarray(unknowns, dtype=np.int32)
    pos = {c: i for i, c in enumerate(top.free)}
    rows = np.asarray([pos[c] for c in unknowns]
                      + list(range(top.n_free, top.n_free + top.n_constraints)), dtype=np.int32)
    n = sel.size
    qs, _, _ = with_prescribed(model, t, q0, qd, qdd)

    def full(x):
        return qs.at[sel].set(x[:n])

    def residual(x):
        return constrained_residual(model, full(x), qd, qdd, x[n:], t, 1.0)[rows]

    def factor(x):
        a = iteration_matrix(model, full(x), qd, qdd, x[n:], t, 1.0, 0.0, 0.0)
        return lu_factor(a[rows][:, rows])

    res = newton(residual, factor, lu_solve, jnp.concatenate([qs[sel], lam0]),
                 test=Tolerance(tol, 1e-10, n, first_residual_row=n), max_iter=max_iter,
                 line_search=line_search)
    return (full(res.x), res.x[n:], res.iterations, res.code,
            jnp.linalg.norm(residual(res.x)))


def equilibrium_motion(model: Model, t, speeds="drives"):
    """(q̇, q̈) (n_full,) each at which the equilibrium is taken (module doc): speeds "drives"
    (the drives' speeds at t, all else at rest, q̈ = 0), "zero" (everything at rest), or an array
    (n_full,) of speeds (the drives' speeds and accelerations at t set, other q̈ = 0)."""
    n = model.top.n_full
    zero = jnp.zeros(n)
    if isinstance(speeds, str):
        if speeds not in ("drives", "zero"):
            raise ValueError(f"speeds must be 'drives', 'zero' or an array (n_full,), got "
                             f"{speeds!r}")
        if speeds == "zero":
            return zero, zero
        _, qd, _ = with_prescribed(model, t, zero, zero, zero)
        return qd, zero
    qd = jnp.asarray(speeds, dtype=float)
    if qd.shape != (n,):
        raise ValueError(f"speeds must have shape ({n},), got {qd.shape}")
    _, qd, qdd = with_prescribed(model, t, zero, qd, zero)
    return qd, qdd


def _indices(model: Model, hold) -> set[int]:
    """Indices into q_full of `hold` (ints or coordinate names)."""
    names = model.top.coord_names
    out = set()
    for h in hold:
        if isinstance(h, str):
            if h not in names:
                raise KeyError(f"no coordinate named {h!r}; the coordinates are {list(names)}")
            out.add(names.index(h))
        else:
            out.add(int(h))
    return out


def scaled_loads(model: Model, factor: float) -> Model:
    """The model with its applied loads scaled by `factor`: point forces and moments, joint
    loads' constant torques, actuators' constant forces and gravity (a load step)."""
    import equinox as eqx
    p = model.p
    names = ("pl_force", "pl_moment", "jl_torque", "fe_force", "gravity")
    keep = [n for n in names if getattr(p, n) is not None]
    return eqx.tree_at(lambda m: [getattr(m.p, n) for n in keep], model,
                       [factor * getattr(p, n) for n in keep])


def rescaled_coordinates(model: Model, q):
    """q with every element family's nodal coordinates passed through its
    `LinkFamily.rescaled_nodes` (the same configuration, rotation coordinates in range)."""
    q = jnp.asarray(q)
    for ft in model.top.families:
        slots = np.asarray(ft.node_dof_array()).reshape(ft.n_nodes, -1)
        free = slots >= 0
        qz = jnp.concatenate([q, jnp.zeros(1, q.dtype)])
        nodes = ft.kernel.rescaled_nodes(qz[np.where(free, slots, q.shape[0])])
        q = q.at[slots[free]].set(nodes[free])
    return q


def solve_static(model: Model, t: float = 0.0, *, q_guess=None, linear: bool = False,
                 max_iter: int = 50, tol: float = 1e-12, line_search: bool = False,
                 hold: Sequence[int | str] = (), speeds="drives",
                 load_steps: int = 1) -> StaticSolution:
    """Equilibrium of the model at time t (drives at their position and speed at t).

    Args:
        model: compiled model; t: time [s] at which drives and time-dependent loads are taken.
        q_guess: starting coordinates (n_full,) (default: the model's initial ones); the held
            coordinates keep their values from it.
        linear: a linear static analysis: one Newton step from q_guess with the tangent there
            (K u = f about the undeformed state).
        max_iter, tol: Newton limits; converged when every |Δq_i| ≤ tol + 1e-10 |q_i| and
            every loop constraint |g_j| ≤ tol.
        line_search: damp a Newton step that does not decrease the residual norm (module doc).
        hold: free coordinates (indices into q_full, or coordinate names) kept at their values
            in q_guess; their equilibrium rows are dropped (held by an external force).
        speeds: "drives" (default), "zero" or an array (n_full,) of speeds: the motion at which
            the equilibrium is taken (`equilibrium_motion`, module doc).
        load_steps: for large deflections, reach the loads in this many equal increments
            (point forces and moments, joint torques, gravity scaled by k / load_steps), each
            solved from the last; between steps the element families' rotation coordinates
            are brought back to their range (`LinkFamily.rescaled_nodes`: a spatial section's
            rotation vector past π is replaced by the equivalent one), so a section may turn
            any number of times.
    Returns:
        A `StaticSolution` (qd: the speeds the equilibrium was taken at; residual: the norm of
        the solved rows).
    Raises:
        SimulationError if Newton does not converge (names residual and iterations).
    """
    release_programs_if_needed()
    q0 = model.p.q0 if q_guess is None else jnp.asarray(q_guess, dtype=float)
    held = _indices(model, hold)
    unknowns = tuple(c for c in model.top.free if c not in held)
    lam0 = jnp.zeros(model.top.n_constraints)
    tt = jnp.asarray(t, dtype=float)
    qd, qdd = equilibrium_motion(model, tt, speeds)
    if not isinstance(load_steps, int) or load_steps < 1:
        raise ValueError(f"load_steps must be an integer ≥ 1, got {load_steps!r}")
    q, lam = q0, lam0
    for k in range(1, load_steps + 1):
        stage = model if load_steps == 1 else scaled_loads(model, k / load_steps)
        q, lam, it, code, rn = _equilibrium(stage, q, qd, qdd, lam, tt, unknowns,
                                            1 if linear else max_iter, tol,
                                            line_search and not linear)
        finite = bool(np.all(np.isfinite(np.asarray(q))))
        if not (finite and (linear or int(code) == OK)):
            at = f" (load step {k} of {load_steps})" if load_steps > 1 else ""
            raise SimulationError(f"static equilibrium not found{at}", time=t,
                                  residual=float(rn), iterations=int(it),
                                  remedy="give a better q_guess, more load_steps, lower the "
                                  "loads, or check for a mechanism that is not statically "
                                  "determinate (a free joint with nothing to hold it)")
        q = rescaled_coordinates(model, q)
    return StaticSolution(model, np.asarray(q), np.asarray(qd), np.asarray(lam), int(it),
                          float(rn), t)
