"""Running a benchmark case in a peer code (`flexlink bench CASE --peer exudyn`): the peer's
model lives in the repository's benchmarks/peers/ and runs in its own process."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

PEERS = ("exudyn",)


def run_peer(peer: str, case: str, *, elements=None, dt=None, sets=()) -> dict:
    """The peer's result record of `case` (the last JSON line it prints).

    Raises:
        RuntimeError saying what is missing: an unknown peer, no repository checkout, or a
        failed peer run (its stderr included).
    """
    if peer not in PEERS:
        raise RuntimeError(f"unknown peer {peer!r}; known: {', '.join(PEERS)}")
    script = Path(__file__).resolve().parents[3] / "benchmarks" / "peers" / f"{peer}_peer.py"
    if not script.exists():
        raise RuntimeError("the Exudyn peer models live in the repository's benchmarks/peers/; "
                           "run from a clone of flexlink")
    cmd = [sys.executable, str(script), case]
    if elements:
        cmd += ["--elements", str(elements)]
    if dt:
        cmd += ["--dt", str(dt)]
    for s in sets:
        cmd += ["--set", s]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"{out.stderr}\nthe peer run failed (is exudyn installed? pip "
                           "install 'flexlink[bench]')")
    return json.loads(out.stdout.strip().splitlines()[-1])


def parse_sets(sets: list[str]) -> dict[str, float]:
    """`flexlink bench --set KEY=VALUE` items as {key: number or model choice}; raises
    typer.BadParameter naming a malformed item."""
    import typer

    out = {}
    for s in sets:
        if "=" not in s:
            raise typer.BadParameter(f"--set {s!r}: expected KEY=VALUE, e.g. final_speed_ws=4")
        k, v = s.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            if not v.strip().replace("_", "").isalnum():
                raise typer.BadParameter(f"--set {s!r}: VALUE must be a number, or a model "
                                         "choice such as beam=large_rotation") from None
            out[k.strip()] = v.strip()     # a model choice (the case's [choices] table)
    return out


def finite(x):
    """x, or None where x is a non-finite float (JSON output)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x
