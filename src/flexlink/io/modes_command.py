"""The `flexlink modes` command: the modes of a model file printed as a table, and optionally
written to a modes file and drawn (a picture or an animation of one mode)."""
from __future__ import annotations

import math
from pathlib import Path

from .runner import EXIT_FAILED, EXIT_INPUT, EXIT_OK, load_checked, print_modes


def run_modes_command(console, model_file, *, n_modes: int | None = None,
                      t: float | None = None, formulation: str | None = None,
                      output: Path | None = None, mode: int = 1, picture: Path | None = None,
                      animate: Path | None = None) -> int:
    """What `flexlink modes` does: load the file (its first [[analysis]] type = "modes" gives
    the defaults of n_modes, t, formulation, gyroscopic), compute the modes (`flexlink.modes`),
    print them; `output`: write the modes file (`flexlink.results.modal.modes_dataset`);
    `picture` / `animate`: draw mode `mode` (1-based) at its largest displacement / over one
    period. Returns the exit code (0 done, 2 bad input, 3 no modes: e.g. no equilibrium)."""
    from ..analyses.modes import modes
    from ..errors import FlexlinkError

    loaded = load_checked(console, model_file)
    if loaded is None:
        return EXIT_INPUT
    mech, analyses, _ = loaded
    a = next((x for x in analyses.values() if x.type == "modes"), None)
    n = n_modes or (a.n_modes if a and a.n_modes else 10)
    if n < 1:
        console.print(f"error: --n-modes must be ≥ 1, got {n}", style="red", markup=False)
        return EXIT_INPUT
    form = formulation or (a.formulation if a else "coupled")
    try:
        model = mech.compile(formulation=form)
        res = modes(model, t if t is not None else (a.t if a else 0.0),
                    gyroscopic=a.gyroscopic if a else True, n_modes=n)
    except FlexlinkError as exc:
        console.print(f"error: {exc}", style="red", markup=False)
        return EXIT_INPUT if isinstance(exc, ValueError) else EXIT_FAILED
    print_modes(console, res)
    if output is not None:
        from ..results.modal import modes_dataset
        from .netcdf import write_results

        p = write_results(modes_dataset(res, model, model_file=str(model_file)), output)
        console.print(f"  modes file: {p}", markup=False)
    if picture is None and animate is None:
        return EXIT_OK
    if not 1 <= mode <= res.n_modes:
        console.print(f"error: --mode must be 1..{res.n_modes}, got {mode}", style="red",
                      markup=False)
        return EXIT_INPUT
    ds, sol = mode_pictures_dataset(res, model, mech, mode)
    try:
        if picture is not None:
            from ..viz.plots import snapshot

            snapshot(ds, picture, time=float(sol.t[(sol.t.size - 1) // 4]))
            console.print(f"  picture: {picture}", markup=False)
        if animate is not None:
            from ..viz.animate import animate as _animate

            _animate(ds, animate)
            console.print(f"  animation: {animate}", markup=False)
    except ValueError as exc:
        console.print(f"error: {exc}", style="red", markup=False)
        return EXIT_INPUT
    return EXIT_OK


def mode_title(res, mode: int) -> str:
    """The title of the drawings of mode `mode` (1-based) of a `ModalResult`: its number, its
    frequency f [Hz] (ω [rad/s]) and its damping ratio ζ, e.g. 'mode 1: f = 206.6 Hz
    (ω = 1298 rad/s), ζ = 0'."""
    w = float(res.frequencies[mode - 1])
    z = float(res.damping_ratio[mode - 1])
    if math.isnan(w):
        return f"mode {mode}: unstable"
    zeta = "n/a" if math.isnan(z) else ("0" if z == 0.0 else f"{z:.3g}")
    return f"mode {mode}: f = {w / (2 * math.pi):.5g} Hz (ω = {w:.5g} rad/s), ζ = {zeta}"


def mode_pictures_dataset(res, model, mech, mode: int):
    """(results Dataset, Solution) of one period of mode `mode` (1-based,
    `flexlink.results.modal.mode_solution`) for the picture and animation commands; the
    drawings are titled by `mode_title` (attribute ``frame_title``), not by a time."""
    from ..results.dataset import to_dataset
    from ..results.modal import mode_solution

    sol = mode_solution(res, model, mode - 1)
    ds = to_dataset(sol, mech, stresses=False, analysis=f"mode {mode}", loads=False)
    ds.attrs["title"] = f"{mode_title(res, mode)} (amplitude {sol.extra['amplitude']:.3g})"
    ds.attrs["frame_title"] = mode_title(res, mode)
    return ds, sol
