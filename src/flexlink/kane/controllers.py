"""Joint controllers (`flexlink.spec.JointController`) evaluated inside the applied forces.

Both laws need the rigid model's dynamics at the current state: with r₀(q, q̇, q̈) the Kane
residual without the applied loads (inertia and gravity, `residual.local_forces` +
`residual.project`; the same function as `analyses.rigid_dynamics.inverse_dynamics`), and
q_r, q̇_r the state with the elastic coordinates set to zero (the rigid model),

    pd_gravity:       τ = kp e + kd ė + r₀(q_r, 0, 0)                 (g(q): holding torques)
    computed_torque:  τ = r₀(q_r, q̇_r, a),  a = θ̈_ref + kd ė + kp e on the controlled
                      coordinates, the drives' accelerations on the prescribed ones, 0 on the
                      other free coordinates,

e = θ_ref − q, ė = θ̇_ref − q̇. r₀ is evaluated once per law for all controllers of that law.
The residual's tangent differentiates these torques in q and q̇ like every applied force.
"""
from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from ..model.model import Model


def _elastic(model: Model) -> np.ndarray:
    joint = {c for jt in model.top.joints for c in jt.coords}
    return np.asarray([i for i in range(model.top.n_full) if i not in joint], dtype=np.int32)


def controlled_coords(model: Model) -> np.ndarray:
    """The controlled coordinates (indices into q_full), controller after controller."""
    return np.asarray([c for ct in model.top.controllers for c in ct.coords], dtype=np.int32)


def controller_values(model: Model, q, qd, t):
    """The controllers' generalized forces (n_cc,) [N m or N], one per controlled coordinate
    in the order of `controlled_coords` (module doc)."""
    from .residual import inertia_residual

    top, prm = model.top, model.p
    cols = controlled_coords(model)
    if not cols.size:
        return jnp.zeros(0)
    ref = [f(t) for f in prm.ctl_targets]
    th, thd, thdd = (jnp.stack([r[k] for r in ref]) for k in range(3))
    e, ed = th - q[cols], thd - qd[cols]
    el = _elastic(model)
    q_r, qd_r = (q.at[el].set(0.0), qd.at[el].set(0.0)) if el.size else (q, qd)
    laws = np.asarray([ct.law for ct in top.controllers for _ in ct.coords])
    out = jnp.zeros(cols.size)
    ct = laws == "computed_torque"
    if ct.any():
        a = jnp.zeros(top.n_full)
        for c, d in zip(top.prescribed, prm.drives):
            a = a.at[c].set(d(t)[2])
        a = a.at[cols[ct]].set((thdd + prm.ctl_kd * ed + prm.ctl_kp * e)[ct])
        tau = inertia_residual(model, q_r, qd_r, a)
        out = jnp.where(ct, tau[cols], out)
    if (~ct).any():
        z = jnp.zeros(top.n_full)
        g = inertia_residual(model, q_r, z, z)
        out = jnp.where(ct, out, prm.ctl_kp * e + prm.ctl_kd * ed + g[cols])
    return out


def controller_force(model: Model, q, qd, t):
    """The controllers' generalized forces as a vector over every coordinate (n_full,)."""
    out = jnp.zeros(model.top.n_full)
    cols = controlled_coords(model)
    if not cols.size:
        return out
    return out.at[cols].add(controller_values(model, q, qd, t))
