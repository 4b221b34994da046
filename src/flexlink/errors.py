"""Errors that flexlink raises at its boundary.

Every error names the model item involved and says how to fix the problem; a `ModelError`
collects *all* problems of a model at once instead of stopping at the first.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass


def planar_only(model, what: str, instead: str | None = None):
    """Raise NotImplementedError when `model` is spatial (dim 3) and `what` (an output or
    analysis) is planar so far; `instead`: what to use in space (default: the Solution's
    outputs, the results file and `flexlink.analyses.rigid_dynamics`)."""
    if getattr(model.top, "dim", 2) != 2:
        raise NotImplementedError(
            f"{what} is not yet supported in space (model {model.top.name!r} is spatial): use "
            + (instead or "the Solution's q, qd, qdd, frame(), position() and energy(), the "
               "results file (flexlink.results.dataset.to_dataset: joint outputs, body frames, "
               "points, reactions) and flexlink.analyses.rigid_dynamics"))


@dataclass(frozen=True)
class Problem:
    """One problem found in a model.

    Attributes:
        item: name of the model item (body, link, joint, drive, ...) the problem is about.
        message: what is wrong: what was expected and what was given.
        fix: how to fix it.
    """

    item: str
    message: str
    fix: str

    def __str__(self) -> str:
        return f"{self.item}: {self.message} -> fix: {self.fix}"


class FlexlinkError(Exception):
    """Base class of all errors raised by flexlink."""


class ModelError(FlexlinkError, ValueError):
    """A model that cannot be built; `problems` lists every problem found, each naming its item."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"{len(self.problems)} problem(s) in the model:\n{lines}")


@dataclass(frozen=True)
class Remedy:
    """One thing a user can change about a failure: `text` (what to do, with the current value)
    and `key`, the model-file key it refers to ("analysis.max_iter": key `max_iter` of the
    [[analysis]] table; "joint.drive", ...), None where no single key does it."""

    text: str
    key: str | None = None


def remedy_text(remedies) -> str:
    """The remedies as one sentence ("reduce dt (now 0.001 s), raise max_iter (...), or ...")."""
    texts = [r.text for r in remedies]
    if len(texts) <= 1:
        return "".join(texts)
    return ", ".join(texts[:-1]) + ", or " + texts[-1]


class SimulationError(FlexlinkError, RuntimeError):
    """An analysis that could not be completed (Newton did not converge, singular configuration...).

    Attributes:
        time: simulated time [s] at which it failed (None for time-independent analyses).
        residual: norm of the residual at the last iteration.
        iterations: Newton iterations done in the last attempt.
        remedy: what to change (text); remedies: the same as `Remedy` items, each naming the
            model-file key it refers to.
    """

    def __init__(self, message: str, *, time: float | None = None, residual: float | None = None,
                 iterations: int | None = None, remedy: str = "", remedies=()):
        self.time = time
        self.residual = residual
        self.iterations = iterations
        self.remedies = tuple(remedies)
        remedy = remedy or remedy_text(self.remedies)
        self.remedy = remedy
        parts = [message]
        if time is not None:
            parts.append(f"at t = {time:.6g} s")
        if residual is not None:
            parts.append(f"residual = {residual:.3e}")
        if iterations is not None:
            parts.append(f"after {iterations} Newton iterations")
        text = ", ".join(parts)
        if remedy:
            text += f". What to change: {remedy}"
        super().__init__(text)


class FlexlinkValidityWarning(UserWarning):
    """A run that completed but left the range of its model (a validity monitor fired: see
    `flexlink.results.monitors`); the message names the item, the time, the value, the limit
    and what to do."""


_format_warning = warnings.formatwarning


def _one_line(message, category, filename, lineno, line=None):
    """flexlink's warnings as one clean line ("FlexlinkValidityWarning: …"), without the
    file, line number and source-line echo of Python's default format (which points into the
    caller's code, not at the model item the message names); every other warning as Python
    formats it."""
    if isinstance(category, type) and issubclass(category, FlexlinkValidityWarning):
        return f"{category.__name__}: {message}\n"
    return _format_warning(message, category, filename, lineno, line)


warnings.formatwarning = _one_line


def unknown_name(kind: str, name: str, known) -> tuple[str, str]:
    """(message tail, fix) for a reference to a `kind` named `name` that does not exist among
    `known`: "… does not exist (did you mean 'X'?)" with the close name (difflib, case-
    insensitive) where there is one, and the fix naming them all."""
    import difflib

    known = list(known)
    by_lower = {k.lower(): k for k in known}
    close = difflib.get_close_matches(str(name).lower(), list(by_lower), n=1, cutoff=0.6)
    near = by_lower[close[0]] if close else None
    msg = "does not exist" + (f" (did you mean {near!r}?)" if near else "")
    fix = (f"rename it to {near!r}, or " if near else "") + \
        f"name one of the {kind}: {', '.join(known) or 'none defined'}"
    return msg, fix
