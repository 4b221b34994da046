"""flexlink's XLA CPU settings (`flexlink._xla_cpu_flags`): YNNPACK fusions off, set before
jax's CPU backend starts, never over the user's own flag, and only for a jaxlib that has it."""
import os
import subprocess
import sys
from importlib import metadata

import pytest

import flexlink

PROBE = """
import os, flexlink, jax, jax.numpy as jnp
f = jax.jit(lambda a, b: a @ b)      # a batched product: XLA 0.10 gives it to YNNPACK
txt = f.lower(jnp.ones((16, 28, 28)), jnp.ones((16, 28, 28))).compile().as_text()
print(repr(os.environ.get("XLA_FLAGS")), txt.count("__ynn_fusion"))
"""


def _jaxlib_has_flag() -> bool:
    v = tuple(int(x) for x in metadata.version("jaxlib").split(".")[:2])
    lo, hi = flexlink.YNN_FLAG_VERSIONS
    return lo <= v < hi


def _probe(**env_extra) -> tuple[str, int]:
    env = {k: v for k, v in os.environ.items() if k not in ("XLA_FLAGS", "FLEXLINK_XLA_FLAGS")}
    env.update(env_extra)
    r = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    flags, count = r.stdout.strip().splitlines()[-1].rsplit(" ", 1)
    return flags, int(count)


@pytest.mark.skipif(not _jaxlib_has_flag(), reason="this jaxlib has no YNNPACK fusion flag")
def test_ynnpack_fusions_are_off_unless_the_user_keeps_xla_defaults():
    flags, count = _probe()
    assert "--xla_cpu_experimental_ynn_fusion_type=" in flags
    assert count == 0
    flags, count_xla = _probe(FLEXLINK_XLA_FLAGS="xla")
    assert flags == "None"                  # nothing set: XLA's own defaults
    assert count_xla >= 1                   # ... which do fuse the product (so the flag acts)
    own = "--xla_cpu_experimental_ynn_fusion_type=dot"
    flags, _ = _probe(XLA_FLAGS=own)
    assert flags == repr(own)               # the user's own setting is left as it is


def test_the_flag_is_set_only_for_a_jaxlib_that_has_it(monkeypatch):
    monkeypatch.delenv("XLA_FLAGS", raising=False)
    monkeypatch.delenv("FLEXLINK_XLA_FLAGS", raising=False)
    for version, expected in (("0.8.0", False), ("0.9.0", True), ("0.10.2", True),
                              ("0.11.0", False)):
        monkeypatch.setattr(metadata, "version", lambda name, v=version: v)
        monkeypatch.delenv("XLA_FLAGS", raising=False)
        flexlink._xla_cpu_flags()
        assert ("ynn_fusion_type" in os.environ.get("XLA_FLAGS", "")) is expected, version
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false")
    monkeypatch.setattr(metadata, "version", lambda name: "0.10.2")
    flexlink._xla_cpu_flags()               # appended to the user's other flags
    assert os.environ["XLA_FLAGS"] == ("--xla_cpu_multi_thread_eigen=false "
                                       "--xla_cpu_experimental_ynn_fusion_type=")
