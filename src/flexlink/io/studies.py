"""The registry of the model file's study analyses: the [[analysis]] types beyond transient,
static, modes and sensitivity (periodic steady state, linearization, Campbell diagram).

Each study is one `Study` entry: its schema class (a pydantic class derived from
`flexlink.io.schema._AnalysisS`, with `type: Literal["<tag>"]`), the function that runs it
from a model file and the function that checks it before any run. They are named as
"module:attribute" and imported only when needed, so that `flexlink.io.schema` (which the
study modules import) needs no import of theirs. The schema's [[analysis]] union, `check`,
`run` and the reference (docs/model-file.md) all read this registry:

- schema: ``class PeriodicS(_AnalysisS)`` (key descriptions: their reference entries);
- run: ``run(console, path, mech, key, a, model, out_path) -> int`` prints the summary,
  writes the results to out_path (<output>.nc, <output>_<name>.nc for the second and later
  analyses; a study may write files next to it with the same stem) and returns the exit code
  (`flexlink.io.runner`: 0 done, 3 failed);
- check: ``check(mech, model, a) -> None`` raises `flexlink.errors.ModelError` with one
  `Problem` per bad key (the analysis is named by the caller), run by `flexlink check` and
  before `flexlink run` starts anything;
- example: the TOML lines of the reference's example.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["Study", "STUDIES", "study_schema", "study_runner", "study_check"]


@dataclass(frozen=True)
class Study:
    """One study analysis type (module doc): tag, schema / run / check as
    "module:attribute" (relative to the `flexlink` package, e.g. "io.periodic_command:PeriodicS"),
    check None where the schema alone validates it; example: TOML lines for the reference."""

    tag: str
    schema: str
    run: str
    check: str | None = None
    example: str = ""


#: tag → Study (the order is the reference's)
STUDIES: dict[str, Study] = {}


def register(study: Study) -> None:
    """Add (or replace) a study type."""
    STUDIES[study.tag] = study


def _load(ref: str):
    mod, _, attr = ref.partition(":")
    return getattr(importlib.import_module(f"flexlink.{mod}"), attr)


def study_schema(tag: str):
    """The schema class of a registered study."""
    return _load(STUDIES[tag].schema)


def study_runner(tag: str):
    """The run function of a registered study (module doc)."""
    return _load(STUDIES[tag].run)


def study_check(tag: str):
    """The check function of a registered study, or None."""
    ref = STUDIES[tag].check
    return None if ref is None else _load(ref)
register(Study("campbell", "io.campbell_command:CampbellS", "io.campbell_command:run", "io.campbell_command:check", '[[analysis]]\ntype = "campbell"\ndrive = "crank_joint"\nspeeds = {start = 0.0, stop = 3000.0, count = 31}\nspeed_unit = "rpm"\nengine_orders = [1, 2, 3]\n'))
register(Study("linearize", "io.linearize_command:LinearizeS", "io.linearize_command:run", "io.linearize_command:check", '[[analysis]]\ntype = "linearize"\ninputs = ["slider_force.x", "rod@mid.y"]\noutputs = ["rod_tip_transverse", "rod@mid.y"]\nbode_frequencies = [10.0, 10000.0]\n'))
register(Study("periodic", "io.periodic_command:PeriodicS", "io.periodic_command:run", "io.periodic_command:check", '[[analysis]]\ntype = "periodic"\ndt = 2.0943951023931956e-4\nrho_inf = 0.9\nfloquet = true\n'))
