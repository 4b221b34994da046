"""Model-file keys: pydantic fields that carry their own description, unit and allowed values.

Every field of a spec item, an [[analysis]] table and the [monitors] table is declared with
`key`, so validation and the model-file reference (`flexlink.io.reference`, written to
docs/model-file.md) read one source. Unit convention: SI unit text (``"m"``, ``"N m²"``,
``"rad or m"`` where it depends on the joint type); ``"-"`` for dimensionless numbers and
counts; ``""`` only for keys with no numeric value (names, tags, choices, true/false).
"""
from __future__ import annotations

from typing import Any

from pydantic import Field
from pydantic_core import PydanticUndefined


def key(default: Any = PydanticUndefined, *, unit: str, doc: str, allowed: str | None = None,
        type_text: str | None = None, default_text: str | None = None, **constraints) -> Any:
    """A pydantic `Field` with the reference data of one model-file key.

    Args:
        default: the default value (leave out for a required key); `default_factory=` in
            `constraints` works as in pydantic.
        unit: SI unit text, "-" for dimensionless numbers, "" for strings, tags, booleans.
        doc: one or two sentences saying what the key is.
        allowed: the allowed values where no pydantic constraint states them (e.g. "> 0",
            checked when the mechanism is compiled).
        type_text: how the value is written, where the annotation alone does not say it.
        default_text: what the reference says for the default, where the value does not say it
            (e.g. a key a model file must give although the Python class has a default).
        constraints: further `Field` arguments (gt, ge, le, default_factory, ...).
    """
    extra = {"unit": unit}
    if allowed is not None:
        extra["allowed"] = allowed
    if type_text is not None:
        extra["type"] = type_text
    if default_text is not None:
        extra["default"] = default_text
    return Field(default, description=doc, json_schema_extra=extra, **constraints)
