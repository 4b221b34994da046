"""XLA compile options of flexlink's stored programs (`flexlink.programs`, module doc).

Every stored program is compiled with XLA's loop emitters for its CPU fusions; the vmapped
batch programs also with YNNPACK fusions off. `FLEXLINK_XLA_FLAGS=xla`, or a user's own
setting of the option in `XLA_FLAGS`, keeps XLA's defaults.
"""
from __future__ import annotations

import os

YNN_OFF = {"xla_cpu_experimental_ynn_fusion_type": ""}
LEGACY_EMITTERS = {"xla_cpu_use_fusion_emitters": False}


def _xla_defaults() -> bool:
    return os.environ.get("FLEXLINK_XLA_FLAGS", "").lower() == "xla"


def base_options() -> dict | None:
    """XLA compile options of every stored program (module doc): XLA's loop emitters for
    CPU fusions instead of its MLIR fusion emitters (`xla_cpu_use_fusion_emitters=false`),
    which compile flexlink's many small fusions in about half the time at the same speed
    (`benchmarks/xla_flags.py`); unless FLEXLINK_XLA_FLAGS=xla or XLA_FLAGS sets that option
    itself. Returns a dict or None (XLA's defaults)."""
    if _xla_defaults() or "xla_cpu_use_fusion_emitters" in os.environ.get("XLA_FLAGS", ""):
        return None
    return dict(LEGACY_EMITTERS)


def batch_options() -> dict | None:
    """XLA compile options of a vmapped batch program (module doc): `base_options` and
    YNNPACK fusions off, unless FLEXLINK_XLA_FLAGS=xla or XLA_FLAGS sets that option
    itself. Returns a dict or None (XLA's defaults)."""
    out = base_options() or {}
    if not (_xla_defaults()
            or "xla_cpu_experimental_ynn_fusion_type" in os.environ.get("XLA_FLAGS", "")):
        out.update(YNN_OFF)
    return out or None
