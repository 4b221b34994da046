"""[[analysis]] type = "linearize" of a model file and `flexlink linearize`: the state-space
model ẋ = A x + B u, y = C x + D u of `flexlink.linearize` with named inputs and outputs,
written to a NetCDF file (`flexlink.results.linear_model`), with a Bode plot when asked.

The state (`about`): "equilibrium", the state `flexlink.modes` linearizes about (the static
equilibrium at t; with drives at constant speed the steady rotation; where the drives fix
every joint coordinate the quasi-static running state at t).
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field

from ..keys import key
from .runner import EXIT_FAILED, EXIT_INPUT, EXIT_OK, load_checked, print_problems
from .schema import NonNeg, _AnalysisS

__all__ = ["LinearizeS", "check", "run", "run_linearize_command", "bode_path"]


class LinearizeS(_AnalysisS):
    """A linearized state-space model about the equilibrium at time t [s]
    (`flexlink.linearize`): named inputs and outputs, the file <output>.nc with A, B, C, D and
    the names, a Bode plot where bode_frequencies is given."""

    type: Literal["linearize"] = key(unit="", doc="the analysis type")
    t: NonNeg = key(0.0, unit="s", doc="the time of the state to linearize about (drives and "
                    "loads at t)")
    about: Literal["equilibrium"] = key(
        "equilibrium", unit="", doc="the state: 'equilibrium', the state of the modes "
        "analysis (the static equilibrium at t; drives at constant speed: the steady rotation; "
        "drives fixing every joint: the quasi-static running state at t)")
    inputs: Annotated[list[str], Field(min_length=1)] = key(
        unit="", type_text="array of strings", doc="the inputs u: a free joint's name or a "
        "joint load's (a torque or force on its coordinate), a point load's component "
        "'tip_load.y' ('.moment' or '.mx'... for a moment), a force at any place 'beam@tip.y', "
        "an actuator's name, a controller reference 'controller.joint'")
    outputs: Annotated[list[str], Field(min_length=1)] = key(
        unit="", type_text="array of strings", doc="the outputs y: results-file variables "
        "('beam_tip_transverse', 'beam_transverse[4]', 'crank_angle', 'hub_drive_force', "
        "'beam_fibre_stress[0, 0]'; a whole variable gives one output per entry), a tool "
        "frame's position 'tool0.x', a place's position 'beam@tip.y'")
    bode_frequencies: Annotated[list[Annotated[float, Field(gt=0)]],
                                Field(min_length=2, max_length=2)] | None = key(
        None, unit="rad/s", type_text="array of 2 numbers", default_text="no plot",
        doc="[ω_min, ω_max] of a Bode plot of every input-output pair, written as "
        "<output>_bode.png (ω_min < ω_max)")
    bode_points: Annotated[int, Field(ge=2)] = key(400, unit="-", doc="frequencies of the "
                                                   "Bode plot (log-spaced)")


def check(mech, model, a) -> None:
    """Raise one `ModelError` with a problem per unknown input or output name, a Bode range
    that does not increase, and a loop that leaves no independent coordinate."""
    from ..analyses.linear_io import resolve_inputs, resolve_outputs
    from ..errors import ModelError, Problem
    problems = []
    for fn, names, where in ((lambda n, w: resolve_inputs(model, n, mech, w), a.inputs,
                              "inputs"), (lambda n, w: resolve_outputs(model, n, w),
                                          a.outputs, "outputs")):
        try:
            fn(names, where)
        except ModelError as exc:
            problems.extend(exc.problems)
    if a.bode_frequencies is not None and a.bode_frequencies[0] >= a.bode_frequencies[1]:
        problems.append(Problem("bode_frequencies", f"{a.bode_frequencies} does not increase",
                                "write [ω_min, ω_max] with ω_min < ω_max [rad/s]"))
    if model.top.n_free <= model.top.n_constraints:
        problems.append(Problem("linearize", f"the loops' {model.top.n_constraints} constraint "
                                f"rows fix all {model.top.n_free} free coordinates: there is "
                                "no independent coordinate to linearize over",
                                "free a joint of the loop (remove a drive) or make a link "
                                "elastic"))
    if problems:
        raise ModelError(problems)


def bode_path(out: Path) -> Path:
    """Where the Bode plot of a linearize analysis goes: <results stem>_bode.png."""
    out = Path(out)
    return out.with_name(f"{out.stem}_bode.png")


def print_linear_model(console, lm) -> None:
    """Print a linear model's summary: sizes, the state, the names with units, the lowest
    eigenvalues."""
    import numpy as np
    console.print(f"  linear model about {lm.about}", markup=False)
    console.print(f"  {lm.n_states} states ({lm.n_states // 2} independent coordinates and "
                  f"their rates), {len(lm.input_names)} inputs, {len(lm.output_names)} "
                  "outputs", markup=False)
    console.print("  inputs:  " + ", ".join(f"{n} [{u}]" for n, u in
                                           zip(lm.input_names, lm.input_units)), markup=False)
    console.print("  outputs: " + ", ".join(f"{n} [{u}]" for n, u in
                                           zip(lm.output_names, lm.output_units)), markup=False)
    s = lm.eigenvalues()
    s = s[np.argsort(np.abs(s))]
    low = [x for x in s if x.imag >= 0][:6]
    console.print("  lowest eigenvalues of A [1/s]: " + ", ".join(
        f"{x.real:.4g}{x.imag:+.6g}j" for x in low), markup=False)


def _bode(console, lm, a, p: Path) -> None:
    import numpy as np
    from ..viz.bode import bode_plot
    w = np.geomspace(a.bode_frequencies[0], a.bode_frequencies[1], a.bode_points)
    bode_plot(lm, omega=w, path=p)
    console.print(f"  Bode plot: {p}", markup=False)


def run(console, path, mech, key: str, a, model, out_path, bode_to=None) -> int:
    """One [[analysis]] type = "linearize" of `flexlink run` (`flexlink.io.studies`):
    linearize, print the summary, write out_path (and the Bode plot, to `bode_to`, default
    `bode_path(out_path)`). Returns the exit code (0 done, 2 bad names, 3 no state to
    linearize about)."""
    from ..analyses.linearize import linearize
    from ..errors import ModelError, SimulationError
    try:
        lm = linearize(model, t=a.t, about=a.about, inputs=a.inputs, outputs=a.outputs,
                       mechanism=mech)
    except ModelError as exc:
        print_problems(console, path, exc.problems)
        return EXIT_INPUT
    except SimulationError as exc:
        console.print(f"  FAILED: {exc}", style="bold red", markup=False)
        return EXIT_FAILED
    lm.extra.update({"analysis": key, "model_file": str(path)})
    print_linear_model(console, lm)
    console.print(f"  linear model: {lm.write(out_path)}", markup=False)
    if a.bode_frequencies is not None:
        _bode(console, lm, a, Path(bode_to) if bode_to else bode_path(out_path))
    return EXIT_OK


def run_linearize_command(console, model_file, *, inputs=(), outputs=(), t=None,
                          output=None, bode=None, analysis=None) -> int:
    """What `flexlink linearize` does: the model file's [[analysis]] type = "linearize"
    (`analysis` names one; the first by default) with the --input/--output/--t overrides, or
    those alone where the file has none; writes `output` (default <model stem>_linear.nc) and
    the Bode plot `bode` (its range the analysis' bode_frequencies, else 1 … 10⁴ rad/s).
    Returns the exit code (0, 2 bad input, 3 failed)."""
    from ..errors import ModelError
    loaded = load_checked(console, model_file)
    if loaded is None:
        return EXIT_INPUT
    mech, analyses, _ = loaded
    found = [(k, x) for k, x in analyses.items() if x.type == "linearize"
             and (analysis is None or k == analysis)]
    if analysis is not None and not found:
        console.print(f"{model_file}: error: no linearize analysis called {analysis!r}",
                      style="red", markup=False)
        return EXIT_INPUT
    base = found[0][1] if found else None
    fields = {"type": "linearize", "inputs": list(inputs) or (base.inputs if base else []),
              "outputs": list(outputs) or (base.outputs if base else [])}
    if not fields["inputs"] or not fields["outputs"]:
        console.print("error: give the inputs and outputs (--input tip_load.y --output "
                      "beam_tip_transverse, repeatable) or an [[analysis]] type = "
                      "\"linearize\" with inputs and outputs", style="red", markup=False)
        return EXIT_INPUT
    if base is not None:
        fields.update({k: getattr(base, k) for k in ("t", "about", "formulation",
                                                     "bode_frequencies", "bode_points")})
    if t is not None:
        fields["t"] = float(t)
    if bode is not None and fields.get("bode_frequencies") is None:
        fields["bode_frequencies"] = [1.0, 1e4]
    try:
        a = LinearizeS(**fields)
        model = mech.compile(formulation=a.formulation)
        check(mech, model, a)
    except ModelError as exc:
        print_problems(console, model_file, exc.problems)
        return EXIT_INPUT
    except ValueError as exc:         # pydantic: a bad --t
        console.print(f"error: {exc}", style="red", markup=False)
        return EXIT_INPUT
    out = Path(output) if output is not None else Path(model_file).with_name(
        f"{Path(model_file).stem}_linear.nc")
    if bode is None:
        a = a.model_copy(update={"bode_frequencies": None})
    return run(console, model_file, mech, found[0][0] if found else "linearize", a, model,
               out, bode_to=bode)
