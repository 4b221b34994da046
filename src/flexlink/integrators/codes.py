"""Result codes of every analysis: one enumeration, each code with its message and remedy.

A failure inside a jitted run is a value (an int32 code carried with the state), raised after the
run for single runs and returned per variant for batches. Codes are stored in results files
(``code`` variables), so their numbers never change.
"""
from __future__ import annotations

import enum

from ..errors import Remedy, remedy_text


class Code(enum.IntEnum):
    """Result code of a run, a step or a Newton solve (0 = completed)."""

    OK = 0
    NOT_CONVERGED = 1
    NON_FINITE = 2
    LOCKED = 3
    ASSEMBLY_FAILED = 4
    INVALID = 5
    TASK_FAILED = 6

    @property
    def message(self) -> str:
        """What happened, in one sentence."""
        return _TEXT[self][0]

    @property
    def remedies(self) -> tuple[Remedy, ...]:
        """What a user can change about it, each `Remedy` naming the model-file key it
        refers to (or None)."""
        return _TEXT[self][1]

    @property
    def remedy(self) -> str:
        """What a user can change about it, as one sentence."""
        return remedy_text(self.remedies)


_TEXT = {
    Code.OK: ("completed", ()),
    Code.NOT_CONVERGED: ("the Newton iteration did not converge",
                         (Remedy("reduce dt", "analysis.dt"),
                          Remedy("raise max_iter", "analysis.max_iter"),
                          Remedy("allow more sub-step retries (max_halvings)",
                                 "analysis.max_halvings"),
                          Remedy("add numerical damping (rho_inf < 1)", "analysis.rho_inf"),
                          Remedy("check the model for a singular configuration"))),
    Code.NON_FINITE: ("the iteration produced non-finite values (NaN or inf)",
                      (Remedy("reduce dt", "analysis.dt"),
                       Remedy("check loads and drive laws for values that grow without "
                              "bound"))),
    Code.LOCKED: ("the mechanism locks: the joint-coordinate block of the constraint Jacobian "
                  "lost rank",
                  (Remedy("avoid the singular configuration (another drive, other lengths)"),
                   Remedy("set allow_redundant = true if the loop is closed by elastic "
                          "coordinates only", "analysis.allow_redundant"))),
    Code.ASSEMBLY_FAILED: ("the loops could not be closed at the start",
                           (Remedy("where a closure gap is reported the loop cannot close with "
                                   "any joint angles: correct the lengths and joint places of "
                                   "the loop or its drive's initial value (`flexlink check` "
                                   "names the geometric reason)"),
                            Remedy("otherwise give initial joint angles near an assembled "
                                   "configuration", "joint.angle"))),
    Code.INVALID: ("invalid parameter values",
                   (Remedy("give values in the ranges the model accepts"),)),
    Code.TASK_FAILED: ("the task running this variant failed (worker lost or error)",
                       (Remedy("run the sweep again; a variant that fails alone can be run "
                               "with flexlink.simulate to see its error"),)),
}

OK, NOT_CONVERGED, NON_FINITE, LOCKED = Code.OK, Code.NOT_CONVERGED, Code.NON_FINITE, Code.LOCKED
ASSEMBLY_FAILED, INVALID, TASK_FAILED = Code.ASSEMBLY_FAILED, Code.INVALID, Code.TASK_FAILED


def describe(code: int) -> str:
    """The message of a result code number ('unknown code N' for a number not in `Code`)."""
    try:
        return Code(int(code)).message
    except ValueError:
        return f"unknown code {int(code)}"


def flag_meanings() -> str:
    """'0: completed; 1: ...' for the ``flag_meanings`` attribute of results files."""
    return "; ".join(f"{c.value}: {c.message}" for c in Code)
