"""Where a transient run starts: undeformed, or from an equilibrium (`simulate(..., initial=)`).

* ``"undeformed"`` (the default): the elastic coordinates as given (zero: straight, unstressed
  links), the loops closed by the joint coordinates (`assembly.assemble`). Under gravity or a
  load the links then ring at their first frequencies about the equilibrium.
* ``"static"``: the elastic coordinates, and the loops' dependent joint coordinates, in static
  equilibrium under gravity and the loads at t0, every speed zero in the equilibrium equations
  (eq 25 with F* of the rest state: r(q, 0, 0, t0) + Γᵀλ = 0, g(q) = 0). The mechanism's
  independent joint coordinates (its degrees of freedom that are not prescribed) are held at
  their assembled initial values, as if held before release: their equilibrium rows are
  dropped (a holding force). With loops the dependent joint coordinates are the first
  rank(Γ_J) columns that a column-pivoted QR (`scipy.linalg.qr`, pivoting) picks from the
  free-joint-coordinate block Γ_J of the constraint Jacobian; they are unknowns with their own
  equilibrium rows. Unknowns: elastic coordinates + dependent joint coordinates + λ; equations:
  their rows of r + Γᵀλ = 0 and g = 0. Open chains: every free joint coordinate is held, the
  elastic coordinates are solved.
* ``"steady"``: the relative equilibrium of a system moving at its initial speeds: the elastic
  coordinates solve their rows of r(q, q̇, q̈, t0) = 0 with the joint coordinates and speeds
  held (drives at their position, speed and acceleration at t0; free joints at their initial
  speeds with zero accelerations), elastic speeds and accelerations zero. A beam spun by a
  drive at constant speed at t0 starts in its centrifugally stiffened state. Open chains only:
  a closed loop has no relative equilibrium in general.
* ``"quasi_static"``: the running state of a driven mechanism, loops included
  (`running_state.quasi_static`): the joint coordinates, speeds and accelerations from the
  drives through the loops' kinematics, the elastic coordinates in equilibrium with the inertia
  loads of that motion, and the elastic rates of that quasi-static motion (its time derivative),
  so a driven run starts without the ringing of straight links suddenly loaded by inertia.
  Undriven degrees of freedom are held at their initial values and speeds while it is solved.

The run then starts from that q with the given joint speeds (elastic speeds zero; loops'
speeds made consistent again, Γ q̇ = 0) and consistent accelerations, as from an undeformed
start; "quasi_static" starts with the speeds of the quasi-static path. The equilibria are
solved by `static.solve_static` (``hold=``, ``speeds=``), i.e. the one
Newton of `flexlink.integrators.newton`.
"""
from __future__ import annotations

import numpy as np

from ..errors import ModelError, Problem, Remedy, SimulationError
from ..model.model import Model
from .assembly import _g_and_jac, assemble, joint_block
from .static import solve_static

__all__ = ["INITIAL_STATES", "check_initial", "dependent_coordinates", "elastic_coordinates",
           "equilibrium_start"]

#: the values of `simulate(..., initial=)` and of the [[analysis]] key ``initial``
INITIAL_STATES = ("undeformed", "static", "steady", "quasi_static")


def check_initial(model: Model, initial: str) -> None:
    """Raise `ModelError` if `initial` is not one of `INITIAL_STATES`, or is "steady" for a
    model with closed loops."""
    if initial not in INITIAL_STATES:
        raise ModelError([Problem("analysis.initial", f"initial must be one of "
                                  f"{', '.join(repr(s) for s in INITIAL_STATES)}, got "
                                  f"{initial!r}", 'write initial = "undeformed", "static", '
                                  '"steady" or "quasi_static"')])
    if initial == "steady" and model.top.n_constraints:
        cuts = ", ".join(repr(model.top.joints[j].name) for j in model.top.cut_joints)
        raise ModelError([Problem("analysis.initial", f'initial = "steady" needs an open '
                                  f"chain; this model has closed loops (cut joints {cuts}), "
                                  "which have no relative equilibrium in general",
                                  'choose initial = "quasi_static" (the running state of a '
                                  'driven loop), "static" (elastic links and the loop in static '
                                  'equilibrium) or "undeformed"')])


def elastic_coordinates(model: Model) -> list[int]:
    """Indices (into q_full) of the elastic coordinates: the free ones that belong to no
    joint."""
    joint = {c for jt in model.top.joints for c in jt.coords}
    return [c for c in model.top.free if c not in joint]


def dependent_coordinates(model: Model, q) -> tuple[list[int], list[int]]:
    """(dependent, independent) free joint coordinates (indices into q_full) at q: the
    dependent ones are the first rank(Γ_J) pivots of a column-pivoted QR of the free-joint-
    coordinate block Γ_J of the constraint Jacobian; all are independent without loops."""
    import scipy.linalg

    jb = [int(c) for c in joint_block(model)]
    if not model.top.n_constraints or not jb:
        return [], jb
    _, gam = _g_and_jac(model, np.asarray(q, dtype=float))
    gj = np.asarray(gam)[:, jb]
    rank = int(np.linalg.matrix_rank(gj))
    _, piv = scipy.linalg.qr(gj, mode="r", pivoting=True)
    dep = sorted(jb[k] for k in piv[:rank])
    return dep, [c for c in jb if c not in dep]


def equilibrium_start(model: Model, t0: float, q0, qd0, initial: str = "undeformed", *,
                      max_iter: int = 50, tol: float = 1e-12):
    """The start (q, q̇) (numpy, (n_full,) each) of a run from an assembled (q0, q̇0) for the
    `initial` state "undeformed" (q0, q̇0 unchanged), "static", "steady" or "quasi_static"
    (module doc).

    Raises:
        ModelError for an unknown `initial` or "steady" with loops (`check_initial`);
        SimulationError (with remedies naming ``analysis.initial``) if the equilibrium is not
        found.
    """
    check_initial(model, initial)
    q0, qd0 = np.array(q0, dtype=float), np.array(qd0, dtype=float)
    if initial == "undeformed":
        return q0, qd0
    if initial == "quasi_static":
        from .running_state import quasi_static

        st = quasi_static(model, t0, q0, qd0, max_iter=max_iter, tol=tol)
        if model.top.n_constraints:
            return assemble(model, t0, st.q, st.qd)
        return st.q, st.qd
    elastic = elastic_coordinates(model)
    dep, indep = dependent_coordinates(model, q0)
    if not elastic and not dep:
        return q0, qd0                 # a rigid open chain: nothing to solve
    qd = qd0.copy()
    qd[elastic] = 0.0
    speeds = "zero" if initial == "static" else qd
    try:
        st = solve_static(model, t0, q_guess=q0, hold=indep, speeds=speeds,
                          max_iter=max_iter, tol=tol)
    except SimulationError as exc:
        what = ("static equilibrium under gravity and the loads" if initial == "static" else
                "relative (steady) equilibrium at the initial speeds")
        raise SimulationError(
            f'initial = "{initial}": the {what} at t0 was not found', time=t0,
            residual=exc.residual, iterations=exc.iterations,
            remedies=[Remedy('start from initial = "undeformed"', "analysis.initial"),
                      Remedy("lower the loads or the speeds (a link that buckles or yields "
                             "under them has no nearby equilibrium)"),
                      Remedy("stiffen the links or mesh them finer")]) from None
    q = np.asarray(st.q, dtype=float)
    if model.top.n_constraints:
        q, qd = assemble(model, t0, q, qd)      # Γ(q) q̇ = 0 at the deformed configuration
    return np.asarray(q), np.asarray(qd)
