"""examples/four_bar.toml through `flexlink run` (shortened): the rocker angle follows the
closed-form Freudenstein output, as stated in the file."""
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.io.netcdf import load_results
from flexlink.library.four_bar import freudenstein_output

EXAMPLE = Path(__file__).parents[2] / "examples" / "four_bar.toml"


@pytest.mark.slow
def test_four_bar_example_follows_freudenstein(tmp_path):
    out = tmp_path / "fb.nc"
    r = CliRunner().invoke(app, ["run", str(EXAMPLE), "--t-end", "0.02", "--quiet",
                                 "-o", str(out)])
    assert r.exit_code == 0, r.output
    ds = load_results(out)
    assert abs(float(ds["time"][-1]) - 0.02) < 1e-9
    theta = ds["crank_joint_angle"].values
    psi = ds["rocker_joint_angle"].values
    ref = freudenstein_output(theta, 0.1, 0.35, 0.3, 0.3)
    dev = np.abs(np.angle(np.exp(1j * (psi - ref))))
    # stated in the file: within 2e-5 rad; peak 1.32e-5 rad at t = 0.008 s
    assert dev.max() < 2e-5
    assert abs(dev.max() - 1.32e-5) < 0.1e-5
    assert abs(float(ds["time"].values[np.argmax(dev)]) - 0.008) < 1.5e-3
    # the coupler is elastic: it does deform
    assert np.abs(ds["coupler_axial"].values).max() > 1e-7
