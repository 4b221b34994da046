"""XLA compile options per stored program (`flexlink.programs`): every stored program is
compiled with XLA's loop emitters for CPU fusions, the vmapped batch programs also with
YNNPACK fusions off; an option this jaxlib lacks falls back to the defaults; the user can
keep XLA's defaults."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink import programs
from flexlink.integrators import loop
from flexlink.library import spin_up_beam


def _exported_product():
    f = jax.jit(lambda a, b: a @ b)      # a batched product: XLA 0.10 gives it to YNNPACK
    x = jnp.ones((16, 28, 28))
    return jax.export.export(f)(x, x), x


def _has_ynn_option() -> bool:
    exp, x = _exported_product()
    try:
        jax.jit(exp.call).lower(x, x).compile(compiler_options=programs.YNN_OFF)
    except Exception:   # noqa: BLE001
        return False
    return True


@pytest.mark.skipif(not _has_ynn_option(), reason="this jaxlib has no YNNPACK fusion option")
def test_the_batch_options_turn_ynnpack_fusions_off():
    exp, x = _exported_product()
    default = programs._Compiled(exp)
    off = programs._Compiled(exp, programs.batch_options())
    np.testing.assert_array_equal(np.asarray(default(x, x)), np.asarray(off(x, x)))
    assert default.compiled.as_text().count("__ynn_fusion") >= 1    # so the option acts
    assert off.compiled.as_text().count("__ynn_fusion") == 0


def test_an_option_this_jaxlib_lacks_compiles_with_the_defaults():
    exp, x = _exported_product()
    prog = programs._Compiled(exp, {"xla_cpu_no_such_option_in_any_jaxlib": ""})
    np.testing.assert_allclose(np.asarray(prog(x, x)), np.asarray(x @ x))


def test_the_user_can_keep_xla_defaults(monkeypatch):
    monkeypatch.delenv("FLEXLINK_XLA_FLAGS", raising=False)
    monkeypatch.delenv("XLA_FLAGS", raising=False)
    assert programs.batch_options() == {**programs.LEGACY_EMITTERS, **programs.YNN_OFF}
    assert programs.base_options() == programs.LEGACY_EMITTERS
    monkeypatch.setenv("FLEXLINK_XLA_FLAGS", "xla")
    assert programs.batch_options() is None and programs.base_options() is None
    monkeypatch.delenv("FLEXLINK_XLA_FLAGS")
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_experimental_ynn_fusion_type=dot")
    assert programs.batch_options() == programs.LEGACY_EMITTERS
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=true")
    assert programs.base_options() is None
    assert programs.batch_options() == programs.YNN_OFF


def test_the_base_options_compile_the_same_numbers():
    """The loop emitters give the stored programs' results to round-off (a residual-like
    program of small products and reductions)."""
    f = jax.jit(lambda a, b: jnp.sum(jnp.sin(a)[:, :, None] * b[None], axis=1) + a.T @ b)
    x = jnp.asarray(np.random.default_rng(0).normal(size=(7, 7)))
    exp = jax.export.export(f)(x, x)
    a = programs._Compiled(exp)(x, x)
    b = programs._Compiled(exp, programs.base_options())(x, x)
    np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-13, atol=1e-13)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_a_sweep_compiles_its_batch_with_the_batch_options_a_single_run_with_the_base(
        monkeypatch):
    if programs.program_dir() is None:
        pytest.skip("stored programs off (no compilation cache)")
    monkeypatch.delenv("FLEXLINK_XLA_FLAGS", raising=False)
    monkeypatch.delenv("XLA_FLAGS", raising=False)
    seen = []
    original = programs._Compiled.__init__

    def record(self, exp, options=None):
        seen.append(options)
        original(self, exp, options)

    monkeypatch.setattr(programs._Compiled, "__init__", record)
    loop.run_chunk.clear()
    loop.initial.clear()
    m = spin_up_beam(elements=2)
    fl.simulate(m.compile(), 0.01, 1e-3)
    single, seen[:] = list(seen), []
    res = fl.sweep(m, {"beam.EI": [1.0e4, 2.0e4]}, t_end=0.01, dt=1e-3, monitors=None)
    assert np.all(res.code == 0)
    assert single and all(o == programs.LEGACY_EMITTERS for o in single)
    # the batched step chunk and initial state
    assert seen.count({**programs.LEGACY_EMITTERS, **programs.YNN_OFF}) == 2
