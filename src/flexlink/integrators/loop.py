"""The time loop of every transient run: blocks of steps in one `lax.scan`, chunked on the host.

One scan body (`advance_blocks`) serves three uses, which differ only in strategy:

* a single run (`run_steps`): chunks of CHUNK_BLOCKS blocks, each one call of the jitted
  `run_chunk`; steps past the run's end are skipped inside the chunk, so every run length
  reuses one compiled program;
* a batch of variants (`run_steps(..., batched=True)`): the same chunk `vmap`ped over the
  leading axis of the parameters and the carry;
* a differentiable run (`trajectory`): the whole scan as one pure function, with an
  `adjoint=` strategy (`flexlink.integrators.adjoint`).

A step that fails (after its retries) freezes its run: the state stays at the last completed
step and the carry records the code, time, residual and iterations of the failure.
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..arrays import device_array
from ..kane.constraints import joint_block_ratio
from ..model.derived import with_derived
from ..model.model import Model
from ..programs import batch_options, stored
from .adjoint import NoAdjoint
from .codes import LOCKED, OK
from .linear_solvers import Matrix, empty_matrix
from .state import State, initial_state

CHUNK_BLOCKS = 512
LOCK_RATIO = 1e-6   # σ_min/σ_max of the joint-coordinate constraint block that counts as lost rank


class Carry(eqx.Module):
    """What the scan carries: the state, the Newton matrix, the run's code and, once it failed,
    the time, residual norm and iterations of the failed step."""

    st: State
    mat: Matrix
    code: jax.Array
    fail_t: jax.Array
    fail_res: jax.Array
    fail_it: jax.Array


def step_count(t0: float, t_end: float, dt: float, save_every: int = 1) -> int:
    """Steps of a run from t0 to t_end with step dt: round((t_end − t0)/dt), cut to a multiple
    of save_every (whole saved blocks). The run ends at t0 + steps·dt, which is t_end only
    where `end_mismatch` finds none."""
    n = int(round((t_end - t0) / dt))
    return n - n % save_every


#: relative tolerance on (t_end − t0)/dt being a whole number of saved blocks (float noise
#: of decimal inputs, e.g. 0.32 / 1e-4 = 3200.0000000000005)
WHOLE_RTOL = 1e-9


def end_mismatch(t0: float, t_end: float, dt: float, save_every: int = 1) -> str | None:
    """None when t_end − t0 is a whole number of saved blocks of save_every·dt (to a relative
    `WHOLE_RTOL`), else the sentence that says where the fixed-step run really ends
    (t0 + `step_count`·dt) and the two nearest valid t_end values (a fixed-step scan cannot
    shorten its last step)."""
    blocks = (t_end - t0) / (dt * save_every)
    k = round(blocks)
    if abs(blocks - k) <= WHOLE_RTOL * max(1.0, abs(blocks)):
        return None
    t_last = t0 + step_count(t0, t_end, dt, save_every) * dt
    lo, hi = math.floor(blocks), math.ceil(blocks)
    block = dt * save_every
    ends = [f"{t0 + m * block:.10g}" for m in (lo, hi) if m >= 1]
    steps = (t_end - t0) / dt
    what = f"{save_every} × dt = {save_every} × {dt:g} s" if save_every > 1 else f"dt = {dt:g} s"
    return (f"t_end = {t_end:g} s is not a whole number of steps of {what} ((t_end − t0)/dt = "
            f"{steps:.6g} steps): the fixed-step run would end at t = {t_last:.10g} s, not at "
            f"t_end; give t_end = {' or '.join(ends)} s (or change dt or save_every)")


def start_carry(model: Model, integ, st: State) -> Carry:
    """The carry at the start of a run (an invalid matrix: the first step factors)."""
    return Carry(st, empty_matrix(model, integ.layout(model)), device_array(OK),
                 device_array(0.0), device_array(0.0), device_array(0))


def advance_blocks(model: Model, integ, carry: Carry, h, n_active, n_blocks: int,
                   save_every: int, lock_check: bool = False, adjoint=NoAdjoint(),
                   axis_name: str | None = None):
    """n_blocks × save_every steps of size h in one `lax.scan`; steps past n_active (traced)
    are skipped. Returns (carry, (t, q, q̇, q̈, λ, Newton iterations, steps completed in
    sub-steps) per block)."""

    def advance(c):
        st, mat, code, it, rn, level = adjoint.advance(model, integ, c.st, h, c.mat, axis_name)
        if lock_check:
            ratio = joint_block_ratio(model, jax.lax.stop_gradient(st.q))
            code = jnp.where((code == OK) & (ratio < LOCK_RATIO), LOCKED, code)
        bad = code != OK
        if lock_check:   # a locked step is undone (a failed one already returns c.st)
            st = jax.tree_util.tree_map(lambda a, b: jnp.where(bad, a, b), c.st, st)
        return Carry(st, mat, code, jnp.where(bad, c.st.t + h, c.fail_t),
                     jnp.where(bad, rn, c.fail_res), jnp.where(bad, it, c.fail_it)), \
            (it, (level > 0) & ~bad)

    if isinstance(save_every, (int, np.integer)):
        # static counts (differentiable runs: reverse mode needs scans, not while loops)
        def one(c, i):
            def frozen(c):
                return c, (jnp.asarray(0), jnp.asarray(False))

            def live(c):
                return jax.lax.cond(c.code == OK, advance, frozen, c)

            # two conds: under vmap (batches) the per-variant one becomes a select, while
            # the unbatched step count still skips the steps past n_active
            return jax.lax.cond(i < n_active, live, frozen, c)

        def steps(c, b):
            c, (its, sub) = jax.lax.scan(one, c, b * save_every + jnp.arange(save_every))
            return c, jnp.sum(its), jnp.sum(sub)
    else:
        # a traced save_every (forward runs): one compiled program for every save_every and
        # run length. The steps of a block are a while loop that runs while steps remain
        # and the run has not failed (under vmap, while any variant has not): no
        # conditional per step, whose identity branch copies the whole carry
        def steps(c, b):
            n_here = jnp.clip(n_active - b * save_every, 0, save_every)

            def cond(acc):
                return (acc[0] < n_here) & (acc[1].code == OK)

            def body(acc):
                k, c, its, sub = acc
                c, (i, s) = advance(c)
                return k + 1, c, its + i.astype(its.dtype), sub + s.astype(sub.dtype)

            _, c, its, sub = jax.lax.while_loop(
                cond, body, (jnp.zeros((), jnp.int32), c, jnp.zeros((), jnp.int32),
                             jnp.zeros((), jnp.int32)))
            return c, its, sub

    def block(c, b):
        c, its, sub = steps(c, b)
        s = c.st
        return c, (s.t, s.q, s.qd, s.qdd, s.lam, its, sub)

    return jax.lax.scan(block, carry, jnp.arange(n_blocks))


def _batched_options(arguments: dict):
    """XLA compile options of the step chunk and initial state: `batch_options` when vmapped."""
    return batch_options() if arguments.get("batched") else None


@stored("run_chunk", options=_batched_options)
def run_chunk(model: Model, integ, carry: Carry, h, n_active, n_blocks: int, save_every,
              lock_check: bool, batched: bool):
    """`advance_blocks` compiled; with batched=True vmapped over the leading axis of model.p
    and the carry (one compiled program per model structure and batch shape). h, n_active
    and save_every are traced: a change of dt, run length or save_every reuses the program,
    which is kept on disk per model structure (`flexlink.programs`)."""
    if not batched:
        return advance_blocks(model, integ, carry, h, n_active, n_blocks, save_every,
                              lock_check)

    def one(p, c):
        m = with_derived(Model(top=model.top, p=p, names=model.names))
        return advance_blocks(m, integ, c, h, n_active, n_blocks, save_every, lock_check,
                              axis_name="variant")

    return jax.vmap(one, axis_name="variant")(model.p, carry)


@stored("initial", options=_batched_options)
def initial(model: Model, integ, t0, q0, qd0, batched: bool = False) -> State:
    """`initial_state` compiled (vmapped over model.p, q0, q̇0 when batched)."""
    lay = integ.layout(model)
    if not batched:
        return initial_state(model, t0, q0, qd0, lay)
    return jax.vmap(lambda p, a, b: initial_state(
        with_derived(Model(top=model.top, p=p, names=model.names)), t0, a, b, lay))(
            model.p, q0, qd0)


class Run(NamedTuple):
    """The saved states of a run (numpy, the initial state first; a leading variant axis for
    batches): t (n_s,); q, qd, qdd (…, n_s, n_full); lam (…, n_s, n_c); its (…, n_s − 1)
    Newton iterations per saved block; retried (…, n_s − 1) steps per block that completed
    only in sub-steps; carry: the final `Carry`; steps: steps run."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    lam: np.ndarray
    its: np.ndarray
    retried: np.ndarray
    carry: Carry
    steps: int


def run_steps(model: Model, integ, st0: State, *, dt: float, n_steps: int,
              save_every: int = 1, lock_check: bool = False, batched: bool = False,
              chunks: int = 1, progress: Callable[[float, int], None] | None = None) -> Run:
    """Run n_steps steps of dt from st0 on the host, chunk by chunk (module doc).

    chunks: split the run into at least this many chunks (progress reports); progress:
    called after each chunk with (time, steps done). A batch stops early when every variant
    has failed (the remaining saved states repeat the last ones)."""
    carry = start_carry(model, integ, st0)
    if batched:
        b = np.shape(st0.t)[0]
        carry = jax.tree_util.tree_map(
            lambda a: jnp.broadcast_to(a, (b,) + jnp.shape(a)), carry)
        carry = eqx.tree_at(lambda c: c.st, carry, st0)
    blocks = n_steps // save_every
    per_chunk = min(CHUNK_BLOCKS, max(1, -(-blocks // max(chunks, 1))))
    h = device_array(dt, dtype=float)
    outs, done = [], 0
    while done < n_steps:
        nb = min(per_chunk, (n_steps - done) // save_every)
        carry, out = run_chunk(model, integ, carry, h, device_array(nb * save_every),
                               CHUNK_BLOCKS, device_array(save_every, dtype=np.int32),
                               lock_check, batched)
        axis = 1 if batched else 0
        outs.append(tuple(np.take(np.asarray(o), np.arange(nb), axis=axis) for o in out))
        done += nb * save_every
        if progress is not None:
            progress(float(np.max(np.asarray(carry.st.t))), done)
        if batched and not np.any(np.asarray(carry.code) == OK):
            break
    return _assemble_run(st0, outs, blocks, batched, carry, done, dt, save_every)


def _assemble_run(st0, outs, blocks, batched, carry, done, dt, save_every) -> Run:
    axis = 1 if batched else 0
    n_s = blocks + 1

    def series(k, first):
        parts = [np.expand_dims(np.asarray(first), axis)] + [o[k] for o in outs]
        arr = np.concatenate(parts, axis=axis)
        if batched and arr.shape[1] < n_s:   # every variant stopped early
            arr = np.concatenate([arr, np.repeat(arr[:, -1:], n_s - arr.shape[1], axis=1)],
                                 axis=1)
        return arr

    def per_block(k):
        arr = (np.concatenate([o[k] for o in outs], axis=axis) if outs else
               np.zeros((np.shape(st0.t)[0], 0) if batched else (0,), dtype=np.int64))
        if batched and arr.shape[1] < blocks:
            arr = np.concatenate([arr, np.zeros((arr.shape[0], blocks - arr.shape[1]),
                                                dtype=arr.dtype)], axis=1)
        return arr

    if batched:
        t = float(np.asarray(st0.t)[0]) + dt * save_every * np.arange(n_s)
    else:
        t = series(0, st0.t)
    return Run(t, series(1, st0.q), series(2, st0.qd), series(3, st0.qdd), series(4, st0.lam),
               per_block(5), per_block(6), carry, done)


def trajectory(model: Model, integ, st0: State, dt, n_steps: int, *, save_every: int = 1,
               lock_check: bool = False, adjoint=NoAdjoint()):
    """A whole run as one pure jax function (jit, vmap, jvp; grad with `ImplicitAdjoint`).

    Returns (carry, (t, q, q̇, q̈, λ) with the initial state first, each (n_s, ...))."""
    model = with_derived(model)          # the constants the steps read, once, outside the loop
    carry = start_carry(model, integ, st0)
    carry, out = advance_blocks(model, integ, carry, jnp.asarray(dt, dtype=float),
                                jnp.asarray(n_steps), n_steps // save_every, save_every,
                                lock_check, adjoint)
    cat = tuple(jnp.concatenate([first[None], o]) for first, o in
                zip((st0.t, st0.q, st0.qd, st0.qdd, st0.lam), out[:5]))
    return carry, cat
