"""Transient simulation: generalized-α over [t0, t_end] in one jitted scan (chunked)."""
from __future__ import annotations

import math
from typing import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..errors import ModelError, Problem, SimulationError
from ..integrators.generalized_alpha import (NON_FINITE, NOT_CONVERGED, OK, GeneralizedAlpha, Matrix,
                                             State, empty_matrix, initial_state,
                                             step_with_retry)
from ..model.model import Model
from ..results.solution import Solution
from ..runtime import release_programs_if_needed


CHUNK_BLOCKS = 512
LOCKED = 3
LOCK_RATIO = 1e-6   # σ_min/σ_max of the joint-coordinate constraint block that counts as lost rank


def _joint_block_ratio(model: Model, q):
    from ..kane.constraints import constraints
    from .assembly import joint_block

    jb = joint_block(model)
    if model.top.n_constraints == 0 or jb.size == 0:
        return jnp.asarray(1.0)
    # only the joint-coordinate columns (a full Jacobian would cost O(n_full²) every step)
    g_j = jax.jacfwd(lambda d: constraints(model, q.at[jb].add(d)))(jnp.zeros(jb.size))
    s = jnp.linalg.svd(g_j, compute_uv=False)
    smin = s[-1] if model.top.n_constraints <= jb.size else 0.0   # more rows than columns
    return smin / jnp.maximum(s[0], 1e-300)


class _Carry(eqx.Module):
    st: State
    mat: Matrix
    code: jax.Array
    fail_t: jax.Array
    fail_res: jax.Array
    fail_it: jax.Array


def _check_settings(t0, t_end, dt, save_every):
    problems = []
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        problems.append(Problem("simulation", f"dt must be a finite number > 0, got {dt!r}",
                                "give the time step in s, e.g. dt=1e-3"))
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > t0):
        problems.append(Problem("simulation", f"t_end must be > t0 = {t0}, got {t_end!r}",
                                "give the end time in s"))
    if not (isinstance(save_every, int) and save_every >= 1):
        problems.append(Problem("simulation", f"save_every must be an integer ≥ 1, got "
                                f"{save_every!r}", "save every k-th step with k ≥ 1"))
    if problems:
        raise ModelError(problems)


@eqx.filter_jit
def _run_chunk(model: Model, integ: GeneralizedAlpha, carry: _Carry, h, n_active,
               n_blocks: int, save_every: int, lock_check: bool = False,
               axis_name: str | None = None):
    """Run n_blocks × save_every steps; steps past n_active (a traced count) are skipped, so
    the compiled chunk does not depend on the run length."""

    def one(c, i):
        def advance(c):
            st, mat, code, it, rn = step_with_retry(model, integ, c.st, h, c.mat, axis_name)
            if lock_check:
                code = jnp.where((code == OK) & (_joint_block_ratio(model, st.q) < LOCK_RATIO),
                                 LOCKED, code)
            bad = code != OK
            st = jax.tree_util.tree_map(lambda a, b: jnp.where(bad, a, b), c.st, st)
            return _Carry(st, mat, code, jnp.where(bad, c.st.t + h, c.fail_t),
                          jnp.where(bad, rn, c.fail_res), jnp.where(bad, it, c.fail_it)), it

        def frozen(c):
            return c, jnp.asarray(0)

        def live(c):
            return jax.lax.cond(c.code == OK, advance, frozen, c)

        # two conds: under vmap (sweeps) the per-variant one becomes a select, while the
        # unbatched step count still skips the steps past n_active
        c2, it = jax.lax.cond(i < n_active, live, frozen, c)
        return c2, it

    def block(c, b):
        c, its = jax.lax.scan(one, c, b * save_every + jnp.arange(save_every))
        s = c.st
        return c, (s.t, s.q, s.qd, s.qdd, s.lam, jnp.sum(its))

    return jax.lax.scan(block, carry, jnp.arange(n_blocks))


def simulate(model: Model, t_end: float, dt: float, *, integrator: GeneralizedAlpha | None = None,
             t0: float = 0.0, q0=None, qd0=None, save_every: int = 1, chunks: int = 1,
             progress: Callable[[float, int], None] | None = None,
             raise_on_failure: bool = True, assemble: bool = True,
             allow_redundant: bool = False) -> Solution:
    """Integrate the equations of motion from t0 to t_end with step dt.

    Args:
        model: a compiled `Model`.
        t_end, dt: end time and time step [s].
        integrator: `GeneralizedAlpha` settings (default ρ∞ = 0.9, modified Newton).
        t0: start time [s]; q0, qd0: full initial coordinates/speeds (default: the model's).
        save_every: keep every k-th step in the results.
        chunks: run the scan in this many pieces (for progress reporting; results identical).
        progress: called after each chunk with (t, steps done).
        raise_on_failure: raise `SimulationError` if a step fails (else the Solution carries the
            failure and the states up to it).
        assemble: close the loops first (positions and velocities of the free joint
            coordinates, from q0/qd0 as a guess; `flexlink.analyses.assembly.assemble`).
        allow_redundant: skip the redundancy and locking checks on the joint-coordinate block
            of the constraint Jacobian (e.g. a beam clamped at both ends, whose loop is closed by
            the elastic coordinates only).
    Returns:
        A `Solution` with the saved states (the initial state first).
    """
    release_programs_if_needed()
    _check_settings(t0, t_end, dt, save_every)
    integ = integrator or GeneralizedAlpha()
    n_steps = int(round((t_end - t0) / dt))
    n_steps -= n_steps % save_every
    q0 = model.p.q0 if q0 is None else jnp.asarray(q0, dtype=float)
    qd0 = model.p.qd0 if qd0 is None else jnp.asarray(qd0, dtype=float)
    lock_check = model.top.n_constraints > 0 and not allow_redundant
    if model.top.n_constraints:
        from .assembly import assemble as _assemble, check_redundancy
        if assemble:
            q0, qd0 = (jnp.asarray(x) for x in _assemble(model, t0, q0, qd0))
        if not allow_redundant:
            check_redundancy(model, q0)
    st = _initial(model, jnp.asarray(t0, dtype=float), q0, qd0, integ)
    mat = empty_matrix(model, integ)
    carry = _Carry(st, mat, jnp.asarray(OK), jnp.asarray(0.0), jnp.asarray(0.0), jnp.asarray(0))
    blocks = n_steps // save_every
    per_chunk = max(1, -(-blocks // max(chunks, 1)))
    # a fixed chunk size keeps one compiled program for every run length
    chunk_blocks = CHUNK_BLOCKS
    outs = []
    done = 0
    h = jnp.asarray(dt, dtype=float)
    while done < n_steps:
        nb = min(per_chunk, chunk_blocks, (n_steps - done) // save_every)
        left = jnp.asarray(nb * save_every)
        carry, out = _run_chunk(model, integ, carry, h, left, chunk_blocks, save_every,
                                lock_check)
        outs.append(tuple(np.asarray(o)[:nb] for o in out))
        done += nb * save_every
        if progress is not None:
            progress(float(carry.st.t), done)
    cat = [np.concatenate([o[k] for o in outs]) if outs else None for k in range(6)]
    t = np.concatenate([[float(st.t)], cat[0]]) if outs else np.asarray([float(st.t)])

    def stack(k, first):
        return np.concatenate([np.asarray(first)[None], cat[k]]) if outs else \
            np.asarray(first)[None]

    sol = Solution(model=model, t=t, q=stack(1, st.q), qd=stack(2, st.qd), qdd=stack(3, st.qdd),
                   lam=stack(4, st.lam), newton_iterations=cat[5] if outs else np.zeros(0),
                   steps=done, dt=dt, code=int(carry.code), integrator=integ)
    if int(carry.code) != OK:
        n_ok = int(np.searchsorted(t, float(carry.fail_t) - 0.5 * dt))
        sol = sol.truncated(n_ok)
        code = int(carry.code)
        what = {NOT_CONVERGED: "the Newton iteration did not converge",
                NON_FINITE: "the iteration produced non-finite values (NaN or inf)",
                LOCKED: "the mechanism locks: the joint-coordinate block of the constraint "
                        "Jacobian lost rank"}[code]
        if model.top.n_constraints and not allow_redundant:
            from .assembly import dependent_joints
            ratio, names = dependent_joints(model, sol.q[-1], threshold=0.05)
            if names:
                what = (f"the mechanism locks or reaches a singular configuration "
                        f"(σ_min/σ_max = {ratio:.1e} of the joint-coordinate constraint block); "
                        f"joints involved: {', '.join(names)}")
        sol.failure = SimulationError(
            what,
            time=float(carry.fail_t), residual=float(carry.fail_res),
            iterations=int(carry.fail_it),
            remedy=f"reduce dt (now {dt:g} s; {integ.max_halvings} halvings were tried), "
                   "raise max_iter, add damping (rho_inf < 1), or check the model for a "
                   "singular configuration")
        if raise_on_failure:
            raise sol.failure
    return sol


@eqx.filter_jit
def _initial(model, t0, q0, qd0, integ):
    return initial_state(model, t0, q0, qd0, integ)


def trajectory(model: Model, dt, n_steps: int, *, integrator: GeneralizedAlpha | None = None,
               t0=0.0, q0=None, qd0=None):
    """Pure, differentiable transient run: (t (n_steps+1,), q (n_steps+1, n_full), code).

    Traceable by `jax.jvp`/`jax.jit`/`jax.vmap` (forward mode: physical parameters inside
    `model` may carry tangents). `code` is 0 when every step converged.
    """
    integ = integrator or GeneralizedAlpha()
    q0 = model.p.q0 if q0 is None else q0
    qd0 = model.p.qd0 if qd0 is None else qd0
    st = initial_state(model, jnp.asarray(t0, dtype=float), q0, qd0, integ)
    mat = empty_matrix(model, integ)
    carry = _Carry(st, mat, jnp.asarray(OK), jnp.asarray(0.0), jnp.asarray(0.0), jnp.asarray(0))
    carry, out = _run_chunk.__wrapped__(model, integ, carry, jnp.asarray(dt, dtype=float),
                                        jnp.asarray(n_steps), n_steps, 1)
    t = jnp.concatenate([st.t[None], out[0]])
    q = jnp.concatenate([st.q[None], out[1]])
    return t, q, carry.code
