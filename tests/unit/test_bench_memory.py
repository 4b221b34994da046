"""Peak memory in benchmark records belongs to the process that reports it (a peer started by
a large flexlink process must not report its parent's peak, as ru_maxrss does across exec)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

PEER = Path(__file__).parents[2] / "benchmarks" / "peers" / "exudyn_peer.py"


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="Linux /proc needed")
def test_child_reports_its_own_peak_not_the_parents():
    from flexlink.benchmarks.runner import _peak_rss_mb

    big = np.ones(40_000_000)          # 320 MB in this process
    parent = _peak_rss_mb()
    assert parent > 300
    code = ("import importlib.util, json, sys\n"
            f"spec = importlib.util.spec_from_file_location('peer', {str(PEER)!r})\n"
            "src = open(spec.origin).read()\n"
            "start = src.index('def _peak_rss_mb')\n"
            "end = src.index('\\ndef ', start + 1)\n"
            "ns = {}\n"
            "exec('import resource\\n' + src[start:end], ns)\n"
            "from flexlink.benchmarks.runner import _peak_rss_mb\n"
            "print(json.dumps([ns['_peak_rss_mb'](), _peak_rss_mb()]))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    peer_mb, runner_mb = json.loads(out.stdout.strip().splitlines()[-1])
    del big
    assert peer_mb < parent - 200 and runner_mb < parent - 200
