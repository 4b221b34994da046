"""Batches of variants of one mechanism, run together with `jax.vmap`.

    res = flexlink.sweep(mech, {"rod.diameter": [5e-3, 6e-3, 7e-3],
                                "crank_joint.drive.speed": [100.0, 150.0]}, t_end=0.1, dt=1e-5)
    res.code            # (6,) result code per variant: 0 = completed
    res.solution(3)     # the Solution of variant 3 (outputs by name, as for `simulate`)
    res.to_dataset()    # xarray Dataset (variant × time) with the parameter values as coordinates

Variants with the same structure (same mesh, joints, drives' types) run in one vmapped program
of the stepping core (`flexlink.integrators.loop.run_steps(..., batched=True)`): only values
change, so the program is traced and compiled once per structure and batch shape and reused
for every batch, also by later sweeps. Each variant carries its own result code; one that
fails stops alone, its states after the failure are NaN.
"""
from __future__ import annotations

import itertools
import json
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from .._version import __version__
from ..errors import FlexlinkValidityWarning, ModelError, Problem, SimulationError
from ..integrators.codes import ASSEMBLY_FAILED, OK, describe, flag_meanings
from ..integrators.generalized_alpha import GeneralizedAlpha
from ..integrators.loop import initial, run_steps, step_count
from ..model.model import Model
from ..parameters import check_parameters, with_parameters
from ..results.monitors import Monitors, check_validity
from ..results.solution import Solution
from ..runtime import release_programs_if_needed
from ..spec import Mechanism
from .initial_state import check_initial
from ..results.period_outputs import kept, period_variables
from .periods import variant_ends
from .simulate import check_settings, start_model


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
        code: (n_var,) result code (0 = completed; see `flexlink.integrators.codes.Code`); failure_time: (n_var,) [s]
        (NaN where completed); newton_iterations: (n_var, n_s − 1) per saved block;
        models: the compiled Model of each variant; message: per-variant failure text;
        warnings: per variant, the validity monitors' findings (a list of `ValidityWarning`
        dicts, `ValidityWarning.as_dict`; empty lists where the monitors were off);
        energy_balances: {variant: its `EnergyBalance`} where the monitors evaluated one;
        period, end_time: (n_var,) drive period and own end [s] of a sweep over drive periods
        (NaN otherwise; states after the end are NaN, `flexlink.analyses.periods`).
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
    warnings: list = field(default_factory=list)
    energy_balances: dict = field(default_factory=dict)
    period: np.ndarray | None = None
    end_time: np.ndarray | None = None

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
        if self.end_time is not None:
            n = min(n, int(np.sum(kept(self.t, self.end_time[k]))))
        steps = int(round((self.t[n - 1] - self.t[0]) / self.dt)) if n else 0
        nq, nc = self.models[k].top.n_full, self.models[k].top.n_constraints
        sol = Solution(model=self.models[k], t=self.t[:n], q=self.q[k, :n, :nq],
                       qd=self.qd[k, :n, :nq], qdd=self.qdd[k, :n, :nq], lam=self.lam[k, :n, :nc],
                       newton_iterations=self.newton_iterations[k, :max(n - 1, 0)],
                       steps=steps, dt=self.dt, code=int(self.code[k]), integrator=self.integrator)
        if self.code[k] != OK:
            sol.failure = SimulationError(self.message[k] or describe(self.code[k]),
                                          time=float(self.failure_time[k]))
        return sol

    def to_dataset(self, outputs: Mapping[str, Callable[[Solution], Any]] | None = None):
        """An xarray Dataset over (variant, time): q, qd (and λ), the result code and, for each
        entry of `outputs` {name: fn(Solution) → (n_s,) array}, that output (NaN after a failure);
        the parameter values are coordinates along `variant`."""
        import xarray as xr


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
                      "flag_meanings": flag_meanings()}),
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
        data.update(period_variables(self)[0])
        if self.warnings:
            data["validity_warnings"] = (
                "variant", np.asarray([len(w) for w in self.warnings], dtype=np.int32),
                {"long_name": "number of validity warnings of the variant (the attribute "
                              "warnings lists them)", "units": "1"})
        ds = xr.Dataset(data, coords=coords)
        if self.warnings:
            ds.attrs["warnings"] = json.dumps([dict(w, variant=k) for k, ws in
                                               enumerate(self.warnings) for w in ws])
        if len({m.top.coord_names for m in self.models}) == 1:
            ds = ds.assign_coords(coordinate=("coordinate", list(model.top.coord_names)))
        ds.attrs.update({"title": f"flexlink sweep of {model.top.name}", "flexlink": __version__,
                         "jax": jax.__version__, "dt": self.dt,
                         "parameters": ", ".join(self.parameters), **period_variables(self)[1]})
        return ds


def _stack(trees):
    def stack(*xs):   # explicit dtype: a weakly typed leaf would change the trace
        return jnp.stack([jnp.asarray(x, dtype=jnp.asarray(xs[0]).dtype) for x in xs])

    return jax.tree_util.tree_map(stack, *trees)


def batch_shape(n_var: int, batch_size: int) -> int:
    """The padded batch size of a sweep of n_var variants: batch_size, or the next power of
    two for a smaller sweep (every batch, and later sweeps, reuse one compiled program)."""
    return batch_size if n_var > batch_size else min(batch_size,
                                                     1 << max(n_var - 1, 0).bit_length())


def _structure_key(model: Model):
    leaves, treedef = jax.tree_util.tree_flatten(model.p)
    return (model.top, model.names, treedef, tuple(np.shape(x) for x in leaves))


def sweep(mechanism: Mechanism, parameters: Mapping[str, Sequence[float]], *,
          t_end: float | None = None, dt: float, periods: int | None = None,
          formulation: str = "coupled", integrator: GeneralizedAlpha | None = None,
          t0: float = 0.0, save_every: int = 1, grid: str = "product", batch_size: int = 64,
          allow_redundant: bool = False, initial: str = "undeformed",
          progress: Callable[[int, int], None] | None = None,
          monitors: Monitors | None = Monitors()) -> SweepResult:
    """Run every variant of `mechanism` given by `parameters` {path: values} (see
    `flexlink.parameters` for the paths) from t0 to t_end with step dt, in vmapped batches.

    Args:
        mechanism: the `Mechanism` (the values not named keep their values).
        parameters: {path: sequence of values}; combined by `grid` ('product' or 'zip').
        t_end, dt, t0, save_every, integrator, allow_redundant, initial: as for `simulate`
            (each variant starts from its own equilibrium for "static" / "steady").
        formulation: 'coupled' | 'simplified' | 'linear' | 'rigid'.
        batch_size: variants per vmapped batch (bounds memory; the last batch is padded, so
            every batch reuses one compiled program).
        progress: called as progress(finished variants, total) after each batch.
        periods: run every variant this many periods of its drives (then t_end, default the
            latest end, is the batch's run length; `flexlink.analyses.periods`).
        monitors: the validity monitors evaluated on every variant, as for `simulate`
            (`flexlink.results.monitors`; None: no checks); the findings are
            `SweepResult.warnings`, emitted as one `FlexlinkValidityWarning` per variant.
    Returns:
        A `SweepResult`. Raises `ModelError` (every bad variant listed) if a variant's values
        are invalid, before anything runs.
    """
    release_programs_if_needed()
    check_settings(t0, t0 + dt * save_every if t_end is None else t_end, dt, save_every)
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
    period = ends = np.full(len(vs), np.nan)
    if periods is not None:
        period, ends, t_end = variant_ends(models, periods, t0, t_end, dt * save_every)
    elif t_end is None:
        raise ModelError([Problem("sweep", "no t_end", "give t_end [s] or periods=")])
    check_settings(t0, t_end, dt, save_every)
    check_initial(models[0], initial)
    n_steps = step_count(t0, t_end, dt, save_every)
    n_var = len(vs)
    parts, done_count, starts = [], 0, {}
    for k in range(n_var):
        try:
            # a spatial loop runs on its independent rows: the variant's model may lose rows
            models[k], *st = start_model(models[k], t0, models[k].p.q0, models[k].p.qd0,
                                         assemble=True, allow_redundant=allow_redundant,
                                         initial=initial)
            starts[k] = tuple(jnp.asarray(x, dtype=float) for x in st)
        except (SimulationError, ModelError) as e:
            parts.append(_failed_part([k], ASSEMBLY_FAILED, t0, str(e)))
            done_count += 1
    groups: dict = {}
    for k in starts:
        groups.setdefault(_structure_key(models[k]), []).append(k)
    for run in groups.values():
        for b0 in range(0, len(run), batch_size):
            chunk = run[b0:b0 + batch_size]
            pad = chunk + [chunk[-1]] * (batch_shape(len(run), batch_size) - len(chunk))
            parts.append(_run_variants(models, pad, starts, integ, t0, dt, n_steps, save_every,
                                       allow_redundant)[len(chunk)])
            parts[-1]["end_time"], parts[-1]["period"] = ends[chunk], period[chunk]
            done_count += len(chunk)
            if progress is not None:
                progress(done_count, n_var)
    arrays = gather_variants(parts, n_var, t0 + dt * save_every * np.arange(n_steps // save_every
                                                                             + 1), dt,
                             max(m.top.n_full for m in models),
                             max(m.top.n_constraints for m in models))
    arrays.pop("warnings")
    res = SweepResult(parameters={n: np.asarray([v[n] for v in vs]) for n in parameters},
                      models=models, dt=dt, integrator=integ, mechanisms=mechs, **arrays)
    res.warnings = variant_warnings(res, monitors)
    return res


def variant_warnings(res: SweepResult, monitors: Monitors | None, only=None,
                     emit: bool = True) -> list[list[dict]]:
    """The validity monitors' findings (`ValidityWarning.as_dict`) of every variant of a
    sweep that has states, each a list (empty: nothing found, monitors None, or k not in
    `only`, an iterable of variant indices: None = all); with `emit`, each finding is also
    emitted as a `FlexlinkValidityWarning` naming the variant."""
    out: list[list[dict]] = []
    keep = set(range(res.n_variants)) if only is None else set(only)
    for k in range(res.n_variants):
        sol = res.solution(k) if monitors is not None and k in keep else None
        if sol is None or sol.t.size < 2:
            out.append([])
            continue
        val = check_validity(sol, monitors)
        found = val.warnings
        if val.energy_balance is not None:
            res.energy_balances[k] = val.energy_balance
        for w in found if emit else ():
            warnings.warn(f"variant {k} ({_values_text(res.values(k))}): {w.message}",
                          FlexlinkValidityWarning, stacklevel=3)
        out.append([w.as_dict() for w in found])
    return out


def _values_text(values: Mapping[str, float]) -> str:
    return ", ".join(f"{n} = {v:g}" for n, v in values.items())


class _Part(dict):
    """Results of some variants: {"indices", "q", "qd", "qdd", "lam", "its", "code",
    "fail_t", "message"} with a leading axis over `indices`; part[n] keeps the first n."""

    def __getitem__(self, key):
        if isinstance(key, int):
            return _Part({k: v[:key] for k, v in self.items()})
        return super().__getitem__(key)


def _failed_part(indices, code, t, message):
    n = len(indices)
    return _Part(indices=np.asarray(indices), code=np.full(n, int(code)),
                 fail_t=np.full(n, float(t)), message=[message] * n)


def gather_variants(parts: Iterable[Mapping], n_var: int, t: np.ndarray, dt: float,
                    n_full: int, n_c: int) -> dict:
    """Put the results of every part at its variants' indices: the arrays of a `SweepResult`
    (q, qd, qdd (n_var, n_s, n_full), lam (n_var, n_s, n_c) NaN where a part has none or past a
    variant's own sizes, and after a variant's failure; newton_iterations; code; failure_time;
    message). A part without states (a failed assembly or task) gives NaN states.

    parts: mappings with "indices" and "code" (n,), optional "fail_t" (n,), "message" (n,),
    and the states "q", "qd", "qdd", "lam" (n, n_s, ·) and "its" (n, n_s − 1), optional
    "warnings" (n,) lists of validity findings, "period" and "end_time" (n,) of a sweep over
    drive periods (states after the saved time nearest end_time are NaN)."""
    n_s = t.size
    arr = {k: np.full((n_var, n_s, w), np.nan)
           for k, w in (("q", n_full), ("qd", n_full), ("qdd", n_full), ("lam", n_c))}
    code = np.zeros(n_var, dtype=np.int32)
    fail_t = np.full(n_var, np.nan)
    its = np.zeros((n_var, max(n_s - 1, 0)), dtype=np.int64)
    period, end_time = np.full(n_var, np.nan), np.full(n_var, np.nan)
    message = [""] * n_var
    found: list = [[] for _ in range(n_var)]
    for part in parts:
        ix = np.asarray(part["indices"], dtype=np.int64)
        for k in arr:
            if k in part:
                arr[k][ix, :, :part[k].shape[2]] = part[k]
        if "its" in part:
            its[ix] = part["its"]
        for k, a in (("period", period), ("end_time", end_time)):
            a[ix] = part.get(k, np.nan)
        code[ix] = part["code"]
        if "fail_t" in part:
            fail_t[ix] = np.where(np.asarray(part["code"]) != OK, part["fail_t"], np.nan)
        for j, k in enumerate(ix):
            message[k] = part.get("message", [""] * ix.size)[j]
            if "warnings" in part:
                found[k] = list(part["warnings"][j])
    # NaN after a failure: the states up to the last completed step stay
    for k in np.nonzero(code != OK)[0]:
        bad = t > fail_t[k] - 0.5 * dt if np.isfinite(fail_t[k]) else np.ones(n_s, bool)
        for a in arr.values():
            a[k, bad] = np.nan
    for k in np.nonzero(np.isfinite(end_time))[0]:     # after a variant's own drive periods
        for a in arr.values():
            a[k, ~kept(t, end_time[k])] = np.nan
    return {"t": t, "q": arr["q"], "qd": arr["qd"], "qdd": arr["qdd"], "lam": arr["lam"],
            "code": code, "failure_time": fail_t, "newton_iterations": its, "message": message,
            "warnings": found, "period": period, "end_time": end_time}


def _run_variants(models, ks, starts, integ, t0, dt, n_steps, save_every, allow_redundant):
    """Run the variants ks (same structure) together as one vmapped batch of the stepping core;
    returns a `_Part` over ks."""
    base = models[ks[0]]
    bm = Model(top=base.top, p=_stack([models[k].p for k in ks]), names=base.names)
    q0 = jnp.stack([starts[k][0] for k in ks])
    qd0 = jnp.stack([starts[k][1] for k in ks])
    st = initial(bm, integ, jnp.asarray(t0, dtype=float), q0, qd0, batched=True)
    lock_check = (base.top.n_constraints > 0 and not allow_redundant
                  and base.top.joint_lock_check)
    run = run_steps(bm, integ, st, dt=dt, n_steps=n_steps, save_every=save_every,
                    lock_check=lock_check, batched=True)
    c = run.carry
    code = np.asarray(c.code)
    message = [f"{describe(cd)} (residual {float(r):.3g}, {int(i)} iterations)" if cd != OK
               else "" for cd, r, i in zip(code, np.asarray(c.fail_res), np.asarray(c.fail_it))]
    return _Part(indices=np.asarray(ks), q=run.q, qd=run.qd, qdd=run.qdd, lam=run.lam,
                 its=run.its, code=code, fail_t=np.asarray(c.fail_t), message=message)
