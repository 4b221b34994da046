import os

os.environ.setdefault("FLEXLINK_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".jax_cache"))

import flexlink  # noqa: E402,F401  (enables float64 before any test builds arrays)

import pytest  # noqa: E402

from flexlink.runtime import release_programs  # noqa: E402


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    """Each test module starts from an empty in-memory program cache (programs reload from the
    persistent cache): a long test process otherwise accumulates thousands of XLA executables
    and reaches the kernel's limit on memory mappings (see flexlink.runtime)."""
    yield
    release_programs()
