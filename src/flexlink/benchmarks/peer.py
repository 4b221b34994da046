"""Running a benchmark case in a peer code (`flexlink bench CASE --peer exudyn`): the peer's
model lives in the repository's benchmarks/peers/ and runs in its own process."""
from __future__ import annotations

import json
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
