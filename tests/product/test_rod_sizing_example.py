"""examples/rod_sizing.py: SLSQP with exact gradients finds the diameter at which the peak
bending stress equals the limit (checked by an independent plain run)."""
import importlib.util
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rod_sizing.py"


@pytest.mark.slow
def test_rod_sizing_reaches_the_stress_limit():
    spec = importlib.util.spec_from_file_location("rod_sizing", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    limit = 180e6
    d_opt, peak, res = mod.main(limit=limit, turns=0.5, elements=4)
    assert res.success, res.message
    assert abs(peak / limit - 1.0) < 1e-3          # the constraint is active at the optimum
    assert 3e-3 < d_opt < 20e-3
