import os

os.environ.setdefault("FLEXLINK_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".jax_cache"))

import flexlink  # noqa: E402,F401  (enables float64 before any test builds arrays)
