"""Bundled public benchmark problems (copies of the project's benchmark files) and their runners.

`load_case(name)` reads `<name>.toml` shipped with the package; `run_case(name, ...)` runs it and
returns the JSON-ready record described in DESIGN §7.
"""
from .runner import CASES, load_case, run_case

__all__ = ["CASES", "load_case", "run_case"]
