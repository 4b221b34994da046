"""The guard that keeps a long-lived process inside the kernel's memory-mapping limit."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink
from flexlink import runtime
from flexlink.library import spin_up_beam


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
@pytest.mark.skipif(runtime.mapping_count() is None, reason="needs /proc/<pid>/maps (Linux)")
def test_release_frees_the_mappings_of_compiled_programs():
    before = runtime.mapping_count()
    for k in range(1, 50):           # 49 eager programs of new shapes
        (jnp.ones(k) * 2.0)[k // 2].block_until_ready()
    grown = runtime.mapping_count()
    assert grown > before + 250      # about a dozen mappings per executable
    runtime.release_programs()
    assert runtime.mapping_count() < grown - 250


@pytest.mark.skipif(runtime.mapping_count() is None, reason="needs /proc/<pid>/maps (Linux)")
@pytest.mark.slow
def test_guard_releases_only_above_its_threshold_and_results_are_unchanged():
    model = spin_up_beam(elements=2).compile()
    first = flexlink.simulate(model, 0.05, 1e-3)
    cleared = []
    runtime.register_program_cache(lambda: cleared.append(True))
    try:
        assert not runtime.release_programs_if_needed(fraction=1.0)
        assert not cleared
        assert runtime.release_programs_if_needed(fraction=1e-9)
        assert cleared
    finally:
        runtime._clearers.pop()
    again = flexlink.simulate(model, 0.05, 1e-3)
    np.testing.assert_array_equal(np.asarray(first.q), np.asarray(again.q))


def test_guard_does_nothing_while_tracing():
    seen = []

    @jax.jit
    def f(x):
        seen.append(runtime.release_programs_if_needed(fraction=1e-9))
        return x + 1.0

    f(1.0)
    assert seen == [False]


def test_limit_is_read_from_the_kernel():
    assert runtime.mapping_limit() >= 1000
