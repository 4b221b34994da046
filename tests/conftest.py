import os

os.environ.setdefault("FLEXLINK_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".jax_cache"))

import flexlink  # noqa: E402,F401  (enables float64 before any test builds arrays)

import pytest  # noqa: E402

from flexlink.runtime import release_programs_if_needed  # noqa: E402


@pytest.fixture(autouse=True)
def _release_compiled_programs():
    """After a test, drop the in-memory compiled programs if the process holds more than 40 %
    of its allowed memory mappings: a long test process otherwise accumulates thousands of XLA
    executables and reaches the kernel's limit (see flexlink.runtime). Releasing only then
    keeps the traced programs that later test modules share."""
    yield
    release_programs_if_needed(0.4)
