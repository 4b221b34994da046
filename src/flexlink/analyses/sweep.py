"""Batches of variants of one mechanism, run together with `jax.vmap`.

    res = flexlink.sweep(mech, {"rod.diameter": [5e-3, 6e-3, 7e-3],
                                "crank_joint.drive.speed": [100.0, 150.0]}, t_end=0.1, dt=1e-5)
    res.code            # (6,) result code per variant: 0 = completed
    res.solution(3)     # the Solution of variant 3 (outputs by name, as for `simulate`)
    res.to_dataset()    # xarray Dataset (variant × time) with the parameter values as coordinates

Variants with the same structure (same mesh, joints, drives' types) run in one vmapped program:
only values change, so the program is traced and compiled once per structure and reused for
every batch, also by later sweeps (`TRACES` counts the traces). Each variant carries its own
result code; one that fails stops alone, its states after the failure are NaN.
"""
from __future__ import annotations

import itertools
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..errors import ModelError, Problem, SimulationError
from ..integrators.generalized_alpha import (NON_FINITE, NOT_CONVERGED, OK, GeneralizedAlpha,
                                             empty_matrix)
from ..model.model import Model
from ..parameters import check_parameters, with_parameters
from ..results.solution import Solution
from ..spec import Mechanism
from .simulate import CHUNK_BLOCKS, LOCKED, _Carry, _check_settings, _initial, _run_chunk
from ..runtime import release_programs_if_needed

ASSEMBLY_FAILED = 4
INVALID = 5
CODE_TEXT = {OK: "completed", NOT_CONVERGED: "Newton iteration did not converge",
             NON_FINITE: "non-finite values (NaN or inf)",
             LOCKED: "the mechanism locks (constraint block lost rank)",
             ASSEMBLY_FAILED: "the loops could not be closed at the start",
             INVALID: "invalid parameter values"}

TRACES: Counter = Counter()   # traces of the batched run program, by model name


def variants(parameters: Mapping[str, Sequence[float]], grid: str = "product") -> list[dict]:
    """The variants of a sweep as dicts {path: value}.

    grid='product': every combination of the value lists (the first path varies slowest);
    grid='zip': the i-th values of all lists together (lists of equal length).
    """
    names = list(parameters)
    lists = [list(np.atleast_1d(np.asarray(parameters[n], dtype=float))) for n in names]
    if grid == "product":
        return [dict(zip(names, combo)) for combo in itertools.product(*lists)]
    if grid == "zip":
        lens = {len(v) for v in lists}
        if len(lens) > 1:
            raise ModelError([Problem("sweep", f"grid='zip' needs value lists of equal length, "
                                      f"got {[len(v) for v in lists]}",
                                      "give every parameter the same number of values, or use "
                                      "grid='product'")])
        return [dict(zip(names, combo)) for combo in zip(*lists)]
    raise ModelError([Problem("sweep", f"grid must be 'product' or 'zip', got {grid!r}",
                              "choose one of those")])


def build_variants(mechanism: Mechanism, vs: list[dict], formulation: str = "coupled"):
    """(mechanisms, models) of the variants `vs` ({path: value} each), every one validated;
    raises one `ModelError` listing the problems of every bad variant."""
    mechs, models, problems = [], [], []
    for k, v in enumerate(vs):
        try:
            mv = with_parameters(mechanism, v)
            models.append(mv.compile(formulation))
            mechs.append(mv)
        except ModelError as e:
            vals = ", ".join(f"{n}={x:g}" for n, x in v.items())
            problems.extend(Problem(f"variant {k} ({vals}): {p.item}", p.message, p.fix)
                            for p in e.problems)
    if problems:
        raise ModelError(problems)
    return mechs, models


@dataclass
class SweepResult:
    """The states of every variant of a sweep.

    Attributes:
        parameters: {path: (n_var,) values}; t: (n_s,) saved times [s] (the same for all);
        q, qd, qdd: (n_var, n_s, n_full); lam: (n_var, n_s, n_c) — NaN after a variant's failure
        (and beyond a variant's own n_full / n_c when the sweep changes the mesh);
        code: (n_var,) result code (0 = completed; see CODE_TEXT); failure_time: (n_var,) [s]
        (NaN where completed); newton_iterations: (n_var, n_s − 1) per saved block;
        models: the compiled Model of each variant; message: per-variant failure text.
    """

    parameters: dict[str, np.ndarray]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    lam: np.ndarray
    code: np.ndarray
    failure_time: np.ndarray
    newton_iterations: np.ndarray
    models: list
    dt: float
    integrator: Any = None
    mechanisms: list = field(default_factory=list)
    message: list = field(default_factory=list)

    @property
    def n_variants(self) -> int:
        return int(self.code.size)

    @property
    def ok(self) -> np.ndarray:
        """(n_var,) True where the variant completed."""
        return self.code == OK

    def values(self, k: int) -> dict[str, float]:
        """The parameter values of variant k."""
        return {n: float(v[k]) for n, v in self.parameters.items()}

    def solution(self, k: int) -> Solution:
        """Variant k as a `Solution` (truncated at its failure, with `failure` set)."""
        n = self.t.size
        if self.code[k] != OK:
            n = int(np.sum(np.isfinite(self.q[k, :, 0]))) if self.q.shape[2] else 0
        steps = int(round((self.t[n - 1] - self.t[0]) / self.dt)) if n else 0
        nq, nc = self.models[k].top.n_full, self.models[k].top.n_constraints
        sol = Solution(model=self.models[k], t=self.t[:n], q=self.q[k, :n, :nq],
                       qd=self.qd[k, :n, :nq], qdd=self.qdd[k, :n, :nq], lam=self.lam[k, :n, :nc],
                       newton_iterations=self.newton_iterations[k, :max(n - 1, 0)],
                       steps=steps, dt=self.dt, code=int(self.code[k]), integrator=self.integrator)
        if self.code[k] != OK:
            sol.failure = SimulationError(self.message[k] or CODE_TEXT[int(self.code[k])],
                                          time=float(self.failure_time[k]))
        return sol

    def to_dataset(self, outputs: Mapping[str, Callable[[Solution], Any]] | None = None):
        """An xarray Dataset over (variant, time): q, qd (and λ), the result code and, for each
        entry of `outputs` {name: fn(Solution) → (n_s,) array}, that output (NaN after a failure);
        the parameter values are coordinates along `variant`."""
        import xarray as xr

        from .. import __version__

        coords = {"variant": np.arange(self.n_variants), "time": ("time", self.t, {"units": "s"})}
        for n, v in self.parameters.items():
            coords[n] = ("variant", np.asarray(v), {"long_name": f"parameter {n}"})
        model = self.models[0]
        data = {
            "q": (("variant", "time", "coordinate"), self.q,
                  {"long_name": "generalized coordinates", "units": "m or rad"}),
            "qd": (("variant", "time", "coordinate"), self.qd,
                   {"long_name": "generalized speeds", "units": "m/s or rad/s"}),
            "code": ("variant", self.code.astype(np.int32),
                     {"long_name": "result code (0 = completed)",
                      "flag_meanings": "; ".join(f"{k}: {v}" for k, v in CODE_TEXT.items())}),
            "failure_time": ("variant", self.failure_time,
                             {"long_name": "time of the failure (NaN: completed)", "units": "s"}),
        }
        if self.lam.shape[2]:
            data["lam"] = (("variant", "time", "constraint"), self.lam,
                           {"long_name": "constraint multipliers", "units": "N or N m"})
        for name, fn in (outputs or {}).items():
            arr = np.full((self.n_variants, self.t.size), np.nan)
            for k in range(self.n_variants):
                sol = self.solution(k)
                if sol.t.size:
                    arr[k, :sol.t.size] = np.asarray(fn(sol), dtype=float)
            data[name] = (("variant", "time"), arr, {"long_name": name})
        ds = xr.Dataset(data, coords=coords)
        if len({m.top.coord_names for m in self.models}) == 1:
            ds = ds.assign_coords(coordinate=("coordinate", list(model.top.coord_names)))
        ds.attrs.update({"title": f"flexlink sweep of {model.top.name}", "flexlink": __version__,
                         "jax": jax.__version__, "dt": self.dt,
                         "parameters": ", ".join(self.parameters)})
        return ds


@eqx.filter_jit
def _run_batch(model: Model, integ: GeneralizedAlpha, carry: _Carry, h, n_active,
               n_blocks: int, save_every: int, lock_check: bool):
    """`_run_chunk` vmapped over the leading axis of model.p and carry (one trace per
    structure and batch size)."""
    TRACES[model.top.name] += 1

    def one(p, c):
        m = Model(top=model.top, p=p, names=model.names)
        return _run_chunk.__wrapped__(m, integ, c, h, n_active, n_blocks, save_every, lock_check,
                                      axis_name="variant")

    return jax.vmap(one, axis_name="variant")(model.p, carry)


@eqx.filter_jit
def _initial_batch(model: Model, t0, q0, qd0, integ):
    def one(p, a, b):
        return _initial.__wrapped__(Model(top=model.top, p=p, names=model.names), t0, a, b,
                                    integ)

    return jax.vmap(one)(model.p, q0, qd0)


def _stack(trees):
    def stack(*xs):   # explicit dtype: a weakly typed leaf would change the trace
        return jnp.stack([jnp.asarray(x, dtype=jnp.asarray(xs[0]).dtype) for x in xs])

    return jax.tree_util.tree_map(stack, *trees)


def _structure_key(model: Model):
    leaves, treedef = jax.tree_util.tree_flatten(model.p)
    return (model.top, model.names, treedef, tuple(np.shape(x) for x in leaves))


def sweep(mechanism: Mechanism, parameters: Mapping[str, Sequence[float]], *, t_end: float,
          dt: float, formulation: str = "coupled", integrator: GeneralizedAlpha | None = None,
          t0: float = 0.0, save_every: int = 1, grid: str = "product", batch_size: int = 64,
          allow_redundant: bool = False,
          progress: Callable[[int, int], None] | None = None) -> SweepResult:
    """Run every variant of `mechanism` given by `parameters` {path: values} (see
    `flexlink.parameters` for the paths) from t0 to t_end with step dt, in vmapped batches.

    Args:
        mechanism: the `Mechanism` (the values not named keep their values).
        parameters: {path: sequence of values}; combined by `grid` ('product' or 'zip').
        t_end, dt, t0, save_every, integrator, allow_redundant: as for `simulate`.
        formulation: 'coupled' | 'simplified' | 'linear' | 'rigid'.
        batch_size: variants per vmapped batch (bounds memory; the last batch is padded, so
            every batch reuses one compiled program).
        progress: called as progress(finished variants, total) after each batch.
    Returns:
        A `SweepResult`. Raises `ModelError` (every bad variant listed) if a variant's values
        are invalid, before anything runs.
    """
    release_programs_if_needed()
    _check_settings(t0, t_end, dt, save_every)
    if not isinstance(batch_size, int) or batch_size < 1:
        raise ModelError([Problem("sweep", f"batch_size must be an integer ≥ 1, got "
                                  f"{batch_size!r}", "give a positive batch size")])
    check_parameters(mechanism, list(parameters))
    vs = variants(parameters, grid)
    if not vs:
        raise ModelError([Problem("sweep", "no variants (an empty value list)",
                                  "give every parameter at least one value")])
    integ = integrator or GeneralizedAlpha()
    mechs, models = build_variants(mechanism, vs, formulation)

    n_steps = int(round((t_end - t0) / dt))
    n_steps -= n_steps % save_every
    blocks = n_steps // save_every
    n_var = len(vs)
    n_full = max(m.top.n_full for m in models)   # variants of other meshes: padded with NaN
    out = {}
    code = np.zeros(n_var, dtype=np.int32)
    fail_t = np.full(n_var, np.nan)
    message = [""] * n_var
    groups: dict = {}
    for k, m in enumerate(models):
        groups.setdefault(_structure_key(m), []).append(k)
    t_saved = t0 + dt * save_every * np.arange(blocks + 1)
    done_count = 0
    for idx in groups.values():
        top = models[idx[0]].top
        lock_check = top.n_constraints > 0 and not allow_redundant
        starts = {}
        for k in idx:
            q0, qd0 = models[k].p.q0, models[k].p.qd0
            if top.n_constraints:
                from .assembly import assemble as _assemble, check_redundancy
                try:
                    q0, qd0 = _assemble(models[k], t0, q0, qd0)
                    if not allow_redundant:
                        check_redundancy(models[k], q0)
                except (SimulationError, ModelError) as e:
                    code[k] = ASSEMBLY_FAILED
                    fail_t[k] = t0
                    message[k] = str(e)
                    continue
            starts[k] = (jnp.asarray(q0, dtype=float), jnp.asarray(qd0, dtype=float))
        run = [k for k in idx if k in starts]
        for b0 in range(0, len(run), batch_size):
            chunk = run[b0:b0 + batch_size]
            # pad to a fixed batch shape (batch_size, or the next power of two for a small
            # sweep): every batch, and later sweeps, reuse one compiled program
            size = batch_size if len(run) > batch_size else min(
                batch_size, 1 << max(len(run) - 1, 0).bit_length())
            pad = chunk + [chunk[-1]] * (size - len(chunk))
            res = _run_variants(models, pad, starts, integ, t0, dt, n_steps, save_every,
                                lock_check)
            for j, k in enumerate(chunk):
                out[k] = {key: arr[j] for key, arr in res.items()}
                code[k] = int(res["code"][j])
                if code[k] != OK:
                    fail_t[k] = float(res["fail_t"][j])
                    message[k] = (f"{CODE_TEXT[code[k]]} "
                                  f"(residual {float(res['fail_res'][j]):.3g}, "
                                  f"{int(res['fail_it'][j])} iterations)")
            done_count += len(chunk)
            if progress is not None:
                progress(done_count, n_var)
        for k in idx:
            if k not in starts:
                done_count += 1
    n_s = blocks + 1
    n_c = max(m.top.n_constraints for m in models)

    def gather(key, width):
        arr = np.full((n_var, n_s, width), np.nan)
        for k in range(n_var):
            if k in out:
                arr[k, :, :out[k][key].shape[-1]] = out[k][key]
        return arr

    q, qd, qdd, lam = (gather("q", n_full), gather("qd", n_full), gather("qdd", n_full),
                       gather("lam", n_c))
    its = np.zeros((n_var, blocks), dtype=np.int64)
    for k in range(n_var):
        if k in out:
            its[k] = out[k]["its"]
    # NaN after a failure: the states up to the last completed step stay
    for k in np.nonzero(code != OK)[0]:
        bad = t_saved > fail_t[k] - 0.5 * dt
        for arr in (q, qd, qdd, lam):
            arr[k, bad] = np.nan
    return SweepResult(parameters={n: np.asarray([v[n] for v in vs]) for n in parameters},
                       t=t_saved, q=q, qd=qd, qdd=qdd, lam=lam, code=code, failure_time=fail_t,
                       newton_iterations=its, models=models, dt=dt, integrator=integ,
                       mechanisms=mechs, message=message)


def _run_variants(models, ks, starts, integ, t0, dt, n_steps, save_every, lock_check):
    """Run the variants ks (same structure) together; returns numpy arrays with a leading
    variant axis: q, qd, qdd, lam (n_s, ·), its (blocks,), code, fail_t, fail_res, fail_it."""
    base = models[ks[0]]
    params = _stack([models[k].p for k in ks])
    bm = Model(top=base.top, p=params, names=base.names)
    q0 = jnp.stack([starts[k][0] for k in ks])
    qd0 = jnp.stack([starts[k][1] for k in ks])
    b = len(ks)
    st = _initial_batch(bm, jnp.asarray(t0, dtype=float), q0, qd0, integ)
    mat = jax.tree_util.tree_map(lambda a: jnp.broadcast_to(a, (b,) + a.shape),
                                 empty_matrix(base, integ))
    carry = _Carry(st, mat, jnp.full(b, OK), jnp.zeros(b), jnp.zeros(b),
                   jnp.zeros(b, dtype=jnp.int32))
    h = jnp.asarray(dt, dtype=float)
    outs = []
    done = 0
    while done < n_steps:
        nb = min(CHUNK_BLOCKS, (n_steps - done) // save_every)
        carry, o = _run_batch(bm, integ, carry, h, jnp.asarray(nb * save_every), CHUNK_BLOCKS,
                              save_every, lock_check)
        outs.append(tuple(np.asarray(x)[:, :nb] for x in o))
        done += nb * save_every
        if not np.any(np.asarray(carry.code) == OK):
            break

    def series(k, first):
        parts = [np.asarray(first)[:, None]] + [o[k] for o in outs]
        arr = np.concatenate(parts, axis=1)
        n_s = n_steps // save_every + 1
        if arr.shape[1] < n_s:   # every variant stopped early
            fill = np.repeat(arr[:, -1:], n_s - arr.shape[1], axis=1)
            arr = np.concatenate([arr, fill], axis=1)
        return arr

    its = np.concatenate([o[5] for o in outs], axis=1) if outs else np.zeros((b, 0))
    n_blocks = n_steps // save_every
    if its.shape[1] < n_blocks:
        its = np.concatenate([its, np.zeros((b, n_blocks - its.shape[1]))], axis=1)
    return {"q": series(1, st.q), "qd": series(2, st.qd), "qdd": series(3, st.qdd),
            "lam": series(4, st.lam), "its": its, "code": np.asarray(carry.code),
            "fail_t": np.asarray(carry.fail_t), "fail_res": np.asarray(carry.fail_res),
            "fail_it": np.asarray(carry.fail_it)}
