"""Programs stored on disk per structure (`flexlink.programs`): a warm process loads the traced
program instead of tracing, gets the same numbers, and never reuses a program for another
structure, other code or a function it cannot key."""
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from flexlink import programs
from flexlink.programs import StoredProgram, program_key

TRACES = []


def _square_sum(x, scale: float, n: int):
    TRACES.append(n)            # runs only while tracing
    return {"y": jnp.sum(x ** 2) * scale * n, "z": x[:n] + 1.0}


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setattr(programs, "program_dir", lambda: tmp_path / "programs")
    TRACES.clear()
    return tmp_path / "programs"


def test_a_second_process_loads_the_program_and_does_not_trace(store):
    x = jnp.arange(4.0)
    first = StoredProgram(_square_sum, "square_sum")(x, 2.0, 3)
    assert TRACES == [3] and len(list(store.glob("*.bin"))) == 1
    second = StoredProgram(_square_sum, "square_sum")(x, 2.0, 3)   # a fresh process's view
    assert TRACES == [3]                                            # loaded, not traced
    for a, b in ((first["y"], second["y"]), (first["z"], second["z"])):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert float(second["y"]) == pytest.approx(2.0 * 3 * 14.0)
    # new array values reuse it; a new static value or shape is another program
    StoredProgram(_square_sum, "square_sum")(x + 1.0, 2.0, 3)
    assert TRACES == [3]
    StoredProgram(_square_sum, "square_sum")(x, 2.0, 2)
    StoredProgram(_square_sum, "square_sum")(jnp.arange(5.0), 2.0, 3)
    assert TRACES == [3, 2, 3] and len(list(store.glob("*.bin"))) == 3


def test_functions_tracers_and_switched_off_runs_are_not_stored(store, monkeypatch):
    prog = StoredProgram(lambda x, f: f(x), "apply")
    assert program_key("apply", (jnp.ones(2), jnp.sin)) is None      # a function: no key
    np.testing.assert_allclose(np.asarray(prog(jnp.ones(2), jnp.sin)), np.sin(1.0))
    assert not list(store.glob("*.bin")) if store.exists() else True
    sq = StoredProgram(_square_sum, "square_sum")
    g = jax.grad(lambda x: sq(x, 1.0, 2)["y"])(jnp.arange(3.0))      # tracers: plain jit
    np.testing.assert_allclose(np.asarray(g), 2.0 * 2 * np.arange(3.0))
    assert not store.exists() or not list(store.glob("*.bin"))
    monkeypatch.setattr(programs, "program_dir", lambda: None)
    StoredProgram(_square_sum, "square_sum")(jnp.ones(3), 1.0, 2)
    assert not store.exists() or not list(store.glob("*.bin"))


def test_a_damaged_program_file_is_traced_again(store):
    x = jnp.arange(3.0)
    StoredProgram(_square_sum, "square_sum")(x, 1.0, 2)
    (path,) = store.glob("*.bin")
    path.write_bytes(path.read_bytes()[:100])
    out = StoredProgram(_square_sum, "square_sum")(x, 1.0, 2)
    assert TRACES == [2, 2] and float(out["y"]) == pytest.approx(10.0)
    assert len(path.read_bytes()) > 100


def test_foreign_code_is_part_of_the_key(tmp_path, monkeypatch):
    """A class from a user's module keys the program by that module's source: editing the
    module gives another key; a class without a source file gives none."""
    mod = tmp_path / "userlaw.py"
    mod.write_text("class Law:\n    k = 1.0\n    def __repr__(self):\n        return 'Law()'\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import userlaw
    k1 = program_key("p", (jnp.ones(2), userlaw.Law()))
    assert k1 is not None
    programs._FILE_HASHES.clear()
    programs._KEYS.clear()
    mod.write_text("class Law:\n    k = 2.0\n    def __repr__(self):\n        return 'Law()'\n")
    os.utime(mod, ns=(1, 10**18))
    assert program_key("p", (jnp.ones(2), userlaw.Law())) not in (None, k1)
    interactive = type("Typed", (), {"__module__": "__notebook_cell__",
                                     "__repr__": lambda self: "Typed()"})
    assert program_key("p", (jnp.ones(2), interactive())) is None


@pytest.mark.slow
def test_warm_cli_run_loads_stored_programs_and_gives_the_same_results(tmp_path):
    """Two `flexlink run`s of the spin-up beam with one cache: the second traces neither the
    step chunk nor the initial state nor the time-step bound, and writes the same numbers."""
    root = Path(__file__).resolve().parents[2]
    script = textwrap.dedent(f"""
        import logging, sys
        import jax
        jax.config.update("jax_log_compiles", True)
        traced = []
        class H(logging.Handler):
            def emit(self, r):
                m = r.getMessage()
                if m.startswith("Finished tracing"):
                    traced.append(m.split(" for ")[0].split()[-1])
        logging.getLogger("jax").addHandler(H()); logging.getLogger("jax").setLevel(logging.DEBUG)
        from flexlink.cli import app
        try:
            app(["run", sys.argv[2], "--t-end", "0.05", "-o", sys.argv[1], "--quiet"])
        except SystemExit:
            pass
        print("TRACED", ",".join(traced))
    """)
    env = dict(os.environ, FLEXLINK_CACHE_DIR=str(tmp_path / "cache"))
    # rho_inf = 1: the run computes the time-step bound (with rho_inf < 1 it says nothing)
    model = tmp_path / "spin_up_beam.toml"
    model.write_text((root / "examples" / "spin_up_beam.toml").read_text()
                     .replace("rho_inf = 0.9", "rho_inf = 1.0"))
    outs = []
    for k in range(2):
        r = subprocess.run([sys.executable, "-c", script, str(tmp_path / f"r{k}.nc"), str(model)],
                           capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
        assert r.returncode == 0, r.stderr[-2000:]
        line = next(line for line in r.stdout.splitlines() if line.startswith("TRACED "))
        outs.append(line.removeprefix("TRACED ").split(","))
    for name in ("run_chunk", "initial", "element_matrices"):
        assert name in outs[0], outs[0]   # exported on the cold run
    for name in ("run_chunk", "initial", "element_matrices", "_element_matrix_program"):
        assert name not in outs[1], outs[1]
    import xarray as xr
    with xr.open_dataset(tmp_path / "r0.nc") as a, xr.open_dataset(tmp_path / "r1.nc") as b:
        np.testing.assert_array_equal(a["q"].values, b["q"].values)


def test_the_command_line_imports_no_heavy_library_it_does_not_need():
    """`import flexlink.cli` (every command's start) loads neither SciPy nor xarray nor
    matplotlib: they are imported where a command uses them."""
    code = ("import sys, flexlink.cli; print(sorted({m.split('.')[0] for m in sys.modules} & "
            "{'scipy', 'xarray', 'matplotlib', 'meshio', 'dask'}))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() == "[]", r.stdout


def _per_state(model_scale, t, q):
    TRACES.append(t.shape[0])   # runs only while tracing: the block size
    return {"a": t * model_scale, "b": jnp.sum(q ** 2, axis=1)}


@pytest.mark.parametrize("n", [1, programs.STATE_BLOCK, 3 * programs.STATE_BLOCK + 5])
def test_a_results_program_serves_every_number_of_saved_states(store, n):
    """One program (one trace, block-sized) for histories of any length; the outputs are the
    function's on the whole history, the padding dropped."""
    prog = StoredProgram(_per_state, "per_state", states=("t", "q"))
    g = np.random.default_rng(n)
    t, q = jnp.asarray(g.normal(size=n)), jnp.asarray(g.normal(size=(n, 3)))
    out = prog(jnp.asarray(2.0), t, q)
    ref = _per_state(2.0, t, q)
    for k in ("a", "b"):
        assert out[k].shape == (n,)
        np.testing.assert_allclose(np.asarray(out[k]), np.asarray(ref[k]), rtol=1e-15)
    TRACES.clear()
    prog(jnp.asarray(3.0), t[: max(n // 2, 1)], q[: max(n // 2, 1)])
    assert TRACES == []                      # another length: the same program


def test_a_new_run_length_builds_no_results_program(traces):
    """A second `simulate` with another t_end (another number of saved states) obtains none
    of the energy, drive-force and stress programs again."""
    import flexlink as fl
    from flexlink.library import spin_up_beam
    from flexlink.results.energy_balance import energy_balance

    model = spin_up_beam(elements=2).compile()
    first = fl.simulate(model, 0.02, 1e-3)
    energy_balance(first)
    before = {k: traces[k] for k in ("energy_terms", "drive_forces", "family_outputs")}
    long = fl.simulate(model, 0.3, 1e-3)          # 301 saved states: three blocks
    energy_balance(long)
    assert {k: traces[k] for k in before} == before
    np.testing.assert_allclose(long.q[:first.t.size], first.q, rtol=0,
                               atol=1e-12 * float(np.max(np.abs(first.q))))
