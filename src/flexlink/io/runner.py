"""Running the analyses of a model file (what `flexlink run` does), with a rich progress bar.

Exit codes: 0 = every analysis done; 2 = bad input (the model file has problems, a bad option,
a loop of rigid bodies that cannot close); 3 = an analysis failed (the partial results of a
transient run are still written), or, with strict, a transient run has validity warnings
(`flexlink.results.monitors`; results written). The loops are checked before anything runs
(`check_loops`); the warnings of that check (a loop that elastic links must deform to close)
are printed and stored in the results as the attribute ``loop_closure_warnings``.
"""
from __future__ import annotations

import math
import time
import warnings
from pathlib import Path

import numpy as np

EXIT_OK, EXIT_INPUT, EXIT_FAILED = 0, 2, 3


def print_problems(console, path, problems) -> None:
    """Print every `Problem` of a model file (item, message, fix) on a rich console."""
    console.print(f"{path}: {len(problems)} problem(s)", style="bold red", markup=False)
    for p in problems:
        console.print(f"  - {p.item}: {p.message}", markup=False)
        console.print(f"      fix: {p.fix}", style="dim", markup=False)


def parse_checked(console, path):
    """The parsed model file (mechanism, analyses, sha256, monitors as attributes) or None
    after printing every problem."""
    from .model_file import _parse

    try:
        res = _parse(path)
    except Exception as exc:  # noqa: BLE001 - never a traceback for bad input
        console.print(f"{path}: error: could not read the model ({type(exc).__name__}: {exc})",
                      style="bold red", markup=False)
        return None
    if res.problems:
        print_problems(console, path, res.problems)
        return None
    return res


def load_checked(console, path):
    """(mechanism, analyses, sha256) or None after printing every problem."""
    res = parse_checked(console, path)
    return None if res is None else (res.mechanism, res.analyses, res.sha256)


def analysis_label(key: str, a) -> str:
    """How an analysis is named in summaries: its name, with its type where the name is not
    the type ("transient", "fast (transient)", "transient_2 (transient)")."""
    return key if key == a.type else f"{key} ({a.type})"


def print_hints(console, path, mech) -> list:
    """Print the sanity hints of a mechanism (`flexlink.model.sanity`: values that are valid
    but look like a unit slip) as "hint:" lines with their fix; returns them."""
    from ..model.sanity import sanity_hints

    hints = sanity_hints(mech)
    for h in hints:
        console.print(f"{path}: hint: {h.item}: {h.message}", style="yellow", markup=False)
        console.print(f"      fix: {h.fix}", style="dim", markup=False)
    return hints


def horizon(analyses, t_end=None) -> float | None:
    """The end time [s] of the transient analyses (the `--t-end` override where given), None
    without a transient analysis."""
    ends = [a.t_end for a in analyses.values() if a.type == "transient"]
    if not ends:
        return None
    return t_end if t_end is not None else max(ends)


def check_loops(console, path, mech, analyses, t_end=None):
    """Check that the loops of `mech` close at t = 0 and over the drives' motion
    (`flexlink.analyses.closure.loop_closure`) and print what it finds: errors as problems,
    warnings as "warning:" lines with their fix, else one line saying what closed. Returns the
    `ClosureReport` (its `errors`: loops of rigid bodies that cannot close)."""
    from ..analyses.closure import loop_closure

    rep = loop_closure(mech, t_end=horizon(analyses, t_end))
    if rep.errors:
        print_problems(console, path, [f.as_problem() for f in rep.errors])
    for f in rep.warnings:
        console.print(f"{path}: warning: {f.joint}: {f.message}", style="yellow", markup=False)
        console.print(f"      fix: {f.fix}", style="dim", markup=False)
    for note in rep.notes:
        console.print(f"  {note}", markup=False)
    if rep.joints and not rep.findings:
        span = (f" and at every position of the drives over 0 ≤ t ≤ {rep.window:.4g} s "
                f"({rep.samples + 1} positions, rigid kinematics)" if rep.window > 0 else "")
        which = ", ".join(repr(j) for j in rep.joints)
        console.print(f"  {'loop' if len(rep.joints) == 1 else 'loops'} {which} "
                      f"{'closes' if len(rep.joints) == 1 else 'close'} at t = 0{span}",
                      markup=False)
    return rep


def print_assembly(console, sol) -> None:
    """Print the assembled joint coordinates and speeds at the first time of a `Solution`
    (named, rad and rad/s or m and m/s; angles also in degrees)."""
    from ..spec import JOINT_TYPES

    if not sol.t.size:
        return
    console.print(f"  assembled state at t = {float(sol.t[0]):.6g} s:", markup=False)
    top = sol.model.top
    for jt in top.joints:
        kinds = JOINT_TYPES[jt.type].coordinates
        for c, (what, u) in zip(jt.coords, kinds):
            x, v = float(sol.q[0, c]), float(sol.qd[0, c])
            deg = f" ({math.degrees(x):.4f} deg)" if u == "rad" else ""
            driven = "  (driven)" if c in top.prescribed else ""
            console.print(f"    {jt.name} {what} {x:+.10g} {u}{deg}, speed {v:+.10g} {u}/s"
                          f"{driven}", markup=False)


def _progress_runner(console, model, a, t_end, integ, quiet, monitors):
    from rich.progress import (BarColumn, Progress, TextColumn, TimeElapsedColumn)

    from ..analyses.simulate import simulate

    n_steps = int(round(t_end / a.dt))
    chunks = max(1, min(50, n_steps // max(a.save_every, 1) // 10))
    if quiet:
        return simulate(model, t_end, a.dt, integrator=integ, save_every=a.save_every,
                        chunks=1, raise_on_failure=False, monitors=monitors,
                        allow_redundant=a.allow_redundant, initial=a.initial)
    t_start = time.perf_counter()
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                  TextColumn("t = {task.fields[t]:.4g} / {task.fields[t_end]:.4g} s"),
                  TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), console=console,
                  transient=False) as prog:
        task = prog.add_task("compiling + simulating", total=n_steps, t=0.0, t_end=t_end,
                             rate="")

        def cb(t, done):
            el = time.perf_counter() - t_start
            prog.update(task, completed=done, t=t, rate=f"{done / max(el, 1e-9):,.0f} steps/s",
                        description="simulating")

        return simulate(model, t_end, a.dt, integrator=integ, save_every=a.save_every,
                        chunks=chunks, progress=cb, raise_on_failure=False, monitors=monitors,
                        allow_redundant=a.allow_redundant, initial=a.initial)


def _summary_transient(console, sol, ds, wall):
    steps = sol.steps
    console.print(f"  steps: {steps}   saved states: {sol.t.size}   "
                  f"run time: {wall:.2f} s ({steps / max(wall, 1e-9):,.0f} steps/s incl. "
                  "compile)", markup=False)
    console.print(f"  Newton iterations per step (mean): {sol.newton_mean:.3f}", markup=False)
    if sol.initial != "undeformed":
        console.print(f"  started from equilibrium: initial = \"{sol.initial}\"", markup=False)
    if sol.model.top.n_constraints:
        console.print(f"  constraint drift max |g|: {sol.constraint_drift():.3e}", markup=False)
    t = ds["time"].values
    for lt in sol.model.top.links:
        if f"{lt.name}_tip_axial" not in ds:          # a meshed or reduced link
            _summary_field(console, lt.name, ds, t)
            continue
        # in the chord frame the tip's transverse displacement is zero by definition: report
        # the largest transverse displacement along the link instead
        rows = [("tip axial", ds[f"{lt.name}_tip_axial"].values)]
        sides = ([""] if f"{lt.name}_transverse" in ds else ["_y", "_z"])   # plane / space
        for side in sides:
            name = f"transverse{side}"
            if lt.reference == "chord":
                w = ds[f"{lt.name}_{name}"].values                 # (time, node)
                node = int(np.argmax(np.max(np.abs(w), axis=0)))
                rows.append((f"node {node} {name.replace('_', ' ')} (chord frame)", w[:, node]))
            else:
                rows.append((f"tip {name.replace('_', ' ')}", ds[f"{lt.name}_tip_{name}"].values))
        for what, v in rows:
            k = int(np.argmax(np.abs(v)))
            console.print(f"  {lt.name} {what} displacement: peak {v[k]:+.5e} m at "
                          f"t = {t[k]:.4g} s (min {v.min():+.4e}, max {v.max():+.4e})",
                          markup=False)
        env = ds.get(f"{lt.name}_sigma_envelope")
        if env is not None:
            console.print(f"  {lt.name} peak |fibre stress|: {env.attrs['peak']:.4e} Pa at "
                          f"x = {env.attrs['peak_x']:.4g} m, t = {env.attrs['peak_time']:.4g} s",
                          markup=False)


def _summary_field(console, name, ds, t) -> None:
    """The peak nodal displacement and von Mises stress of a meshed link, or the peak shape
    amplitudes of a reduced one."""
    u = ds.get(f"{name}_mesh_displacement")
    parts = [ds.get(f"{name}_{w}displacement_{a}") for w in ("mesh_", "") for a in "xyz"]
    if u is None and (all(p is not None for p in parts[:3]) or
                      all(p is not None for p in parts[3:])):     # a solid link (space)
        xyz = parts[:3] if parts[0] is not None else [p[:, 1:] for p in parts[3:]]
        u = np.stack([p.values for p in xyz], -1)
    if u is not None:
        mag = np.linalg.norm(np.asarray(u)[..., :3], axis=-1)
        k, node = np.unravel_index(int(np.argmax(mag)), mag.shape)
        console.print(f"  {name} peak |displacement|: {mag[k, node]:.5e} m at mesh node "
                      f"{node}, t = {t[k]:.4g} s", markup=False)
    env = ds.get(f"{name}_von_mises_envelope")
    if env is not None:
        console.print(f"  {name} peak von Mises stress: {env.attrs['peak']:.4e} Pa in element "
                      f"{env.attrs['peak_element']}, t = {env.attrs['peak_time']:.4g} s",
                      markup=False)


def print_validity(console, sol) -> None:
    """Print the energy balance figures and every validity warning of a transient run."""
    bal = sol.energy_balance
    if bal is not None and bal.scale > 0:                 # "energy check blind: …" or figures
        console.print(f"  {bal.line()}", markup=False)
    for w in sol.warnings:
        console.print(f"  WARNING ({w.check}): {w.message}", style="bold yellow", markup=False)
        console.print(f"      what to do: {w.remedy}", style="yellow", markup=False)


def _tips_static(console, st, ds):
    for lt in st.model.top.links:
        ux = float(ds[f"{lt.name}_tip_axial"].values[0])
        uy = float(ds[f"{lt.name}_tip_transverse"].values[0])
        console.print(f"  {lt.name} tip displacement: axial {ux:+.6e} m, transverse "
                      f"{uy:+.6e} m", markup=False)


def _zeta_text(z: float) -> str:
    if math.isnan(z):
        return ""
    if z == 0.0:
        return "0"
    return f"{z:.3g}" + (" (overdamped)" if z > 1.0 else "")


def print_modes(console, res, n=None):
    """Print the modes of a `ModalResult` as a table (the first n, default all): per row the
    natural frequency ω [rad/s] and f [Hz], ζ, the damped frequency ω_d and the undamped ω₀ of
    the same mode (K φ = ω₀² M φ), and the equilibrium they are linearized about."""
    from rich.table import Table

    if res.equilibrium:
        console.print(f"  linearized about the {res.equilibrium}", markup=False)
    tab = Table("mode", "ω [rad/s]", "f [Hz]", "ζ", "ω_d [rad/s]", "ω₀ undamped [rad/s]")
    k = res.n_modes if n is None else min(n, res.n_modes)
    w0 = res.undamped_frequencies if res.undamped_frequencies is not None else \
        np.sqrt(np.maximum(res.omega_squared, 0.0))
    wd = res.damped_frequencies if res.damped_frequencies is not None else res.frequencies
    for i in range(k):
        w = float(res.frequencies[i])
        w0i = float(w0[i])
        tab.add_row(str(i + 1), "unstable" if math.isnan(w) else f"{w:.6g}",
                    "" if math.isnan(w) else f"{w / (2 * math.pi):.6g}",
                    _zeta_text(float(res.damping_ratio[i])),
                    "" if math.isnan(w) else f"{float(wd[i]):.6g}",
                    f"imaginary (ω₀² = {float(res.omega_squared[i]):.4g})" if math.isnan(w0i)
                    else f"{w0i:.6g}")
    console.print(tab)


def _toml(mech) -> str | None:
    """The mechanism as model-file text for the results' provenance (None if it holds Python
    functions that a model file cannot carry)."""
    from .model_file import dumps_model

    try:
        return dumps_model(mech)
    except ValueError:
        return None


def _out_path(out: Path, key: str, first: bool) -> Path:
    return out if first else out.with_name(f"{out.stem}_{key}{out.suffix or '.nc'}")


def run_file(console, path, out=None, t_end=None, only=None, quiet=False,
             strict=False) -> int:
    """Run the analyses of a model file; returns the exit code (strict: a transient run with
    validity warnings fails with EXIT_FAILED, its results still written)."""
    from ..analyses.modes import modes
    from ..analyses.static import solve_static
    from ..analyses.time_step import time_step_note
    from ..errors import FlexlinkError, FlexlinkValidityWarning, SimulationError
    from ..results.dataset import to_dataset
    from .netcdf import write_results
    from .studies import STUDIES, study_runner

    path = Path(path)
    if t_end is not None and not (math.isfinite(t_end) and t_end > 0):
        console.print(f"error: --t-end must be a number > 0 [s], got {t_end}", style="red",
                      markup=False)
        return EXIT_INPUT
    loaded = parse_checked(console, path)
    if loaded is None:
        return EXIT_INPUT
    mech, analyses, sha = loaded.mechanism, loaded.analyses, loaded.sha256
    print_hints(console, path, mech)
    if only:
        analyses = {k: v for k, v in analyses.items() if v.type in only}
    closure = check_loops(console, path, mech, analyses, t_end) if analyses else None
    if closure is not None and closure.errors:
        return EXIT_INPUT
    if not analyses:
        console.print(f"{path}: no [[analysis]] to run (add one with type = \"transient\", "
                      "\"static\" or \"modes\")", style="red", markup=False)
        return EXIT_INPUT
    out = Path(out) if out is not None else Path(f"{path.stem}.nc")
    code, first = EXIT_OK, True
    models = dict(loaded.models)   # compiled while checking the file
    for key, a in analyses.items():
        from rich.text import Text

        console.print(Text.assemble((analysis_label(key, a), "bold"),
                                    f", formulation {a.formulation}"))
        if a.formulation not in models:
            models[a.formulation] = mech.compile(formulation=a.formulation)
        model = models[a.formulation]
        t0 = time.perf_counter()
        try:
            if a.type == "transient":
                te = a.t_end if t_end is None else t_end
                if te < a.dt:
                    console.print(f"error: t_end = {te} s is shorter than dt = {a.dt} s",
                                  style="red", markup=False)
                    return EXIT_INPUT
                integ = a.integrator()
                step_note = time_step_note(model, a.dt, integ.rho_inf)
                if step_note:
                    console.print(f"{path}: warning: {key}: {step_note}", style="yellow",
                                  markup=False)
                with warnings.catch_warnings():     # the summary prints them
                    warnings.simplefilter("ignore", FlexlinkValidityWarning)
                    sol = _progress_runner(console, model, a, te, integ, quiet,
                                           loaded.monitors)
                wall = time.perf_counter() - t0
                ds = to_dataset(sol, mech, model_file=path, model_sha256=sha,
                                model_toml=_toml(mech), analysis=key)
                ds.attrs["t_end"] = te
                if step_note:
                    ds.attrs["time_step_note"] = step_note
                if model.top.n_constraints:
                    print_assembly(console, sol)
                _summary_transient(console, sol, ds, wall)
                print_validity(console, sol)
                if strict and sol.warnings:
                    console.print(f"  FAILED (--strict): {len(sol.warnings)} validity "
                                  "warning(s); the results are written", style="bold red",
                                  markup=False)
                    code = EXIT_FAILED
                if sol.failure is not None:
                    console.print(f"  FAILED: {sol.failure}", style="bold red", markup=False)
                    code = EXIT_FAILED
            elif a.type == "sensitivity":    # value and gradient to <output>_<name>.json
                from .sensitivity_command import run_sensitivity_analysis

                code = max(code, run_sensitivity_analysis(console, path, mech, key, a, out,
                                                          t_end))
                continue
            elif a.type in STUDIES:     # flexlink.io.studies: prints, writes, returns its code
                code = max(code, study_runner(a.type)(console, path, mech, key, a, model,
                                                      _out_path(out, key, first)))
                first = False
                continue
            elif a.type == "static":
                st = solve_static(model, a.t, linear=a.linear)
                ds = to_dataset(st, mech, model_file=path, model_sha256=sha,
                                model_toml=_toml(mech), analysis=key)
                console.print(f"  converged in {st.iterations} Newton iterations, residual "
                              f"{st.residual:.3e}", markup=False)
                _tips_static(console, st, ds)
            else:
                from ..results.modal import modes_dataset

                res = modes(model, a.t, gyroscopic=a.gyroscopic, n_modes=a.n_modes)
                print_modes(console, res)
                ds = modes_dataset(res, model, model_file=str(path))
                ds.attrs["analysis"] = key
        except (SimulationError, FlexlinkError) as exc:
            console.print(f"  FAILED: {exc}", style="bold red", markup=False)
            code = EXIT_FAILED
            continue
        if closure is not None and closure.warnings:
            ds.attrs["loop_closure_warnings"] = "\n".join(f"{f.joint}: {f.message}"
                                                          for f in closure.warnings)
        p = write_results(ds, _out_path(out, key, first))
        first = False
        console.print(f"  results: {p}", markup=False)
    return code
