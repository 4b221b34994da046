"""How far a loop is from closing: the least-squares closure of the loops, and closing them
with the elastic coordinates where the joint coordinates cannot.

`assemble` closes the loops by Newton on g(q) = 0 and stops when it cannot; this module answers
what is left:

* `nearest_closure` minimizes ½‖W g(q)‖² over the free joint coordinates (Levenberg–Marquardt
  from a guess, drives set at t). W is 1 on the constraint rows in m and the loop scale ℓ [m]
  on the rows in rad, so an angle mismatch δφ counts as the displacement ℓ δφ it causes across
  the loop. At the minimum, the **closure gap** of a cut joint is ‖W g‖ over its rows [m]: zero
  where the loop closes, the least distance its two attachment points stay apart where no
  joint angles can close it (no initial guess can help then).
* `close_elastically` closes a loop that the joint coordinates cannot close by also moving the
  elastic coordinates: each Newton step is the one of least strain energy ½ δuᵀ K δu (K the
  stiffness of the elastic coordinates at q) for which the joints move almost freely, i.e. the
  links take the pre-stressed shape an assembler would force them into.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..programs import stored
from ..kane.constraints import constraint_jacobian, constraint_rows, constraints, joint_block
from ..kane.energy import energies
from ..kane.equations import with_prescribed
from ..kane.kinematics import body_frame_list, child_attachment, nodal_vectors
from ..model.model import Model
from ..spec import JOINT_TYPES

__all__ = ["LoopGap", "LoopSolver", "close_elastically", "elastic_block", "loop_scale",
           "nearest_closure", "row_weights"]


def row_weights(model: Model, scale: float) -> np.ndarray:
    """Weights (n_c,) of the constraint rows: 1 on rows in m, `scale` [m] on rows in rad (the
    joint types' `row_units`); 1 on the tree joints' conditions on their own coordinates
    (a quaternion's unit norm), which follow the cut joints' rows."""
    w = []
    for jt in (model.top.joints[j] for j in model.top.cut_joints):
        units = JOINT_TYPES[jt.type].row_units or ("m",) * JOINT_TYPES[jt.type].n_rows
        units = units if jt.keep is None else tuple(units[k] for k in jt.keep)
        w.extend(scale if u == "rad" else 1.0 for u in units)
    n_coord = model.top.n_constraints - len(w)
    return np.asarray(w + [1.0] * n_coord, dtype=float)


def elastic_block(model: Model) -> np.ndarray:
    """Indices (into q_full) of the free elastic coordinates (free and not joint coordinates)."""
    jb = set(joint_block(model).tolist())
    return np.asarray([c for c in model.top.free if c not in jb], dtype=np.int32)


def loop_scale(model: Model) -> float:
    """A length [m] of the loops: the largest distance between two joint places of the model
    (drawn at q0), at least 1e-3 m; weights the angle rows of `nearest_closure`."""
    q = jnp.asarray(model.p.q0, dtype=float)
    nodes = nodal_vectors(model, q)
    frames = body_frame_list(model, q, nodes)
    pts = np.asarray([np.asarray(child_attachment(model, frames, nodes, j).p)
                      for j in range(len(model.top.joints))])
    if pts.shape[0] < 2:
        return 1.0
    span = float(np.max(np.linalg.norm(pts[:, None] - pts[None], axis=-1)))
    return max(span, 1e-3)


def _g_and_joint_jacobian(model: Model, t, q):
    """(q with the drives set at t, g(q), ∂g/∂q on the free joint coordinates)."""
    q, _, _ = with_prescribed(model, t, q, jnp.zeros_like(q), jnp.zeros_like(q))
    jb = joint_block(model)

    def g(x):
        return constraints(model, q.at[jb].set(x))

    return q, g(q[jb]), jax.jacfwd(g)(q[jb])


@dataclass(frozen=True)
class LoopGap:
    """The least-squares closure at one time.

    Attributes:
        q: (n_full,) coordinates at the minimum (drives set at t) [rad, m].
        g: (n_c,) weighted constraint residual W g there [m].
        gaps: closure gap of each cut joint [m] (module doc).
        max_abs: max |g| of the unweighted rows [m or rad] (what `assemble` tests).
        iterations: Levenberg–Marquardt iterations.
    """

    q: np.ndarray
    g: np.ndarray
    gaps: dict = field(default_factory=dict)
    max_abs: float = 0.0
    iterations: int = 0

    @property
    def gap(self) -> float:
        """The largest closure gap of the cut joints [m]."""
        return max(self.gaps.values(), default=0.0)

    @property
    def joint(self) -> str:
        """The cut joint with the largest closure gap."""
        return max(self.gaps, key=self.gaps.get) if self.gaps else ""


def _is_angle(model: Model, c: int) -> bool:
    """Whether coordinate c of q_full is an angle (a joint coordinate of kind "angle")."""
    for jt in model.top.joints:
        if c in jt.coords:
            return JOINT_TYPES[jt.type].coordinates[jt.coords.index(c)][0] == "angle"
    return False


def _joint_gaps(model: Model, r: np.ndarray) -> dict:
    out, k = {}, 0
    for name, n in constraint_rows(model):
        out[name] = float(np.linalg.norm(r[k:k + n]))
        k += n
    return out


class LoopSolver:
    """The least-squares closure of one model's loops (module doc), its evaluation of g and of
    the joint block of Γ compiled once and reused for every time and guess.

    Args:
        model: a compiled `Model`; scale: the loop scale ℓ [m] weighting the rows in rad
            (default `loop_scale(model)`).
    """

    def __init__(self, model: Model, scale: float | None = None):
        self.model = model
        self.scale = loop_scale(model) if scale is None else float(scale)
        self.weights = row_weights(model, self.scale)
        self.jb = joint_block(model)
        self._arrays, static = eqx.partition(model, eqx.is_array)
        self._evaluate = jax.jit(
            lambda arrays, t, q: _g_and_joint_jacobian(eqx.combine(arrays, static), t, q))

    def _eval(self, t, q):
        q_, g_, jac = self._evaluate(self._arrays, t, jnp.asarray(q, dtype=float))
        g_ = np.asarray(g_)
        return np.array(q_), g_, self.weights * g_, self.weights[:, None] * np.asarray(jac)

    def nearest(self, t: float, q_guess, max_iter: int = 200, restarts: int = 0) -> LoopGap:
        """The configuration nearest to closing the loops at time t [s]: the free joint
        coordinates minimizing ½‖W g‖² from `q_guess` (n_full,), by Levenberg–Marquardt (a
        Gauss–Newton step whenever it lowers the cost, so a closable loop converges
        quadratically). Where that does not close the loops, `restarts` more starts from the
        guess perturbed (0.3 rad, 0.05 ℓ on prismatic coordinates; a fixed seed) are tried, so
        a guess on a stationary point of the gap (all links aligned) does not stop it. Returns
        the `LoopGap` of the smallest gap found."""
        best = self._levenberg_marquardt(t, np.asarray(q_guess, dtype=float), max_iter)
        rng = np.random.default_rng(0)
        step = np.where(np.asarray([_is_angle(self.model, c) for c in self.jb], dtype=bool),
                        0.3, 0.05 * self.scale) if self.jb.size else np.zeros(0)
        for _ in range(restarts if self.jb.size else 0):
            if best.max_abs <= 1e-12:
                break
            q = np.array(q_guess, dtype=float)
            q[self.jb] += step * rng.uniform(-1.0, 1.0, self.jb.size)
            other = self._levenberg_marquardt(t, q, max_iter)
            if float(other.g @ other.g) < float(best.g @ best.g):
                best = other
        return self._unwrapped(t, best, np.asarray(q_guess, dtype=float))

    def _unwrapped(self, t, near: LoopGap, q_guess) -> LoopGap:
        """`near` with its joint angles within π of the guess's, where that leaves the
        residual as it is (revolute loops; not where a cut joint holds an accumulated angle)."""
        ang = np.asarray([_is_angle(self.model, c) for c in self.jb], dtype=bool)
        if not ang.any():
            return near
        cols = self.jb[ang]
        d = near.q[cols] - q_guess[cols]
        wrapped = np.round(d / (2 * np.pi)) * 2 * np.pi
        if not np.any(wrapped):
            return near
        q = near.q.copy()
        q[cols] -= wrapped
        _, g, r, _ = self._eval(jnp.asarray(t, dtype=float), q)
        if np.max(np.abs(r - near.g), initial=0.0) > 1e-12 * max(self.scale, 1.0):
            return near
        return LoopGap(q=q, g=r, gaps=_joint_gaps(self.model, r),
                       max_abs=float(np.max(np.abs(g), initial=0.0)),
                       iterations=near.iterations)

    def _levenberg_marquardt(self, t, q_guess, max_iter) -> LoopGap:
        jb, tt = self.jb, jnp.asarray(t, dtype=float)
        q, g, r, a = self._eval(tt, q_guess)
        cost, mu, it, rejects = float(r @ r), 0.0, 0, 0
        tiny = (1e-15 * max(self.scale, 1.0)) ** 2
        while jb.size and it < max_iter and cost > tiny and rejects < 8:
            it += 1
            h, grad = a.T @ a, a.T @ r
            d = np.maximum(np.diag(h), 1e-12 * max(float(np.max(np.diag(h))), 1e-300))
            try:
                step = -np.linalg.solve(h + mu * np.diag(d), grad)
            except np.linalg.LinAlgError:
                step = -np.linalg.lstsq(h + mu * np.diag(d), grad, rcond=None)[0]
            q_new = q.copy()
            q_new[jb] += step
            qn, gn, rn, an = self._eval(tt, q_new)
            cost_new = float(rn @ rn)
            if np.isfinite(cost_new) and cost_new < cost:
                gain = cost - cost_new
                q, g, r, a, cost = qn, gn, rn, an, cost_new
                mu, rejects = (mu / 10.0 if mu > 1e-12 else 0.0), 0
                if gain <= 1e-10 * cost:
                    break        # stalled on a minimum that does not close
            else:
                mu, rejects = max(mu * 10.0, 1e-6), rejects + 1
        return LoopGap(q=q, g=r, gaps=_joint_gaps(self.model, r),
                       max_abs=float(np.max(np.abs(g), initial=0.0)), iterations=it)


def nearest_closure(model: Model, t: float, q_guess, *, scale: float | None = None,
                    max_iter: int = 200, restarts: int = 4) -> LoopGap:
    """The configuration nearest to closing the loops of `model` at time t [s] from `q_guess`
    (n_full,): `LoopSolver(model, scale).nearest(t, q_guess, max_iter, restarts)`. Returns a
    `LoopGap`."""
    return LoopSolver(model, scale).nearest(t, q_guess, max_iter, restarts)


@stored("loop_gap_stiffness")
def _stiffness(model: Model, q):
    """K (n_e, n_e): the Hessian of the strain energy in the free elastic coordinates at q."""
    el = elastic_block(model)

    def strain(x):
        return energies(model, q.at[el].set(x), jnp.zeros_like(q))[1]

    return jax.hessian(strain)(q[el])


@stored("loop_gap_constraints")
def _g_and_jacobian(model: Model, q):
    return constraints(model, q), constraint_jacobian(model, q)


def _least_energy_step(gam, jb, el, chol, eps, rhs):
    """The δ (joint, elastic) with Γ δ = rhs of least ε|δ_j|² + δ_eᵀ K δ_e (K = L Lᵀ)."""
    b_el = np.linalg.solve(chol, gam[:, el].T).T            # Γ_e L⁻ᵀ
    b = np.concatenate([gam[:, jb] / np.sqrt(eps), b_el], axis=1)
    z = np.linalg.lstsq(b, rhs, rcond=None)[0]
    return z[:jb.size] / np.sqrt(eps), np.linalg.solve(chol.T, z[jb.size:])


def close_elastically(model: Model, q, qd, *, tol: float = 1e-12, max_iter: int = 100):
    """Close the loops at q (drives already set) by moving the free joint and elastic
    coordinates (least strain energy steps, module doc), then make the speeds consistent
    (Γ q̇ = 0) the same way. Where the closed loop sits at a dead point of its joints (links
    stretched in line) Newton converges only linearly, hence the iteration allowance. Returns (q, q̇) (numpy, n_full each), or None when the model has
    no elastic coordinates or the iteration does not bring max |g| below `tol` [m, rad]."""
    el, jb = elastic_block(model), joint_block(model)
    if el.size == 0:
        return None
    q, qd = np.array(q, dtype=float), np.array(qd, dtype=float)
    k = np.asarray(_stiffness(model, jnp.asarray(q)))
    k = 0.5 * (k + k.T)
    kmax = max(float(np.max(np.abs(np.diag(k)))), 1e-300)
    try:
        chol = np.linalg.cholesky(k + 1e-12 * kmax * np.eye(el.size))
    except np.linalg.LinAlgError:
        return None
    eps = 1e-9 * kmax                       # joints move almost freely
    for _ in range(max_iter):
        g, gam = (np.asarray(x) for x in _g_and_jacobian(model, jnp.asarray(q)))
        if not np.all(np.isfinite(g)):
            return None
        if np.max(np.abs(g)) <= tol:
            dj, de = _least_energy_step(gam, jb, el, chol, eps, -(gam @ qd))
            qd[jb] += dj
            qd[el] += de
            return q, qd
        dj, de = _least_energy_step(gam, jb, el, chol, eps, -g)
        q[jb] += dj
        q[el] += de
    return None



def geometry_gap(model: Model, t_end: float, q, rel: float = 1e-6, t0: float = 0.0,
                 samples: int = 60):
    """Whether the geometry keeps a loop open somewhere in [t0, t_end] [s] (a run that failed
    at t_end, at q): the least-squares closure of the loops with the links undeformed (the
    free elastic coordinates set to zero) at `samples` + 1 times from t_end back to t0, each
    from the previous one (the first from q's joint coordinates). Returns (cut joint, gap [m],
    gap / elastic length of the loop or None for a rigid loop, time [s]) of the widest gap
    above `rel` × the loop's perimeter, or None where the joint angles close every loop at
    every sampled time (then the failure is not the geometry's)."""
    from .loop_geometry import loops

    if not model.top.cut_joints:
        return None
    guess = np.array(q, dtype=float)
    guess[elastic_block(model)] = 0.0
    solver, lps, worst = LoopSolver(model), loops(model), None
    for t in np.linspace(float(t_end), float(t0), samples + 1):
        near = solver.nearest(float(t), guess, restarts=1)
        guess = near.q
        for lp in lps:
            name = model.top.joints[lp.cut].name
            gap = near.gaps.get(name, 0.0)
            if gap > max(rel * lp.perimeter, 1e-12) and (worst is None or gap > worst[1]):
                worst = (name, gap, gap / lp.link_length if lp.links else None, float(t))
    return worst
