"""One results schema: a sweep file has every named output of a run file (same names, units,
dimensions plus `variant`), and the variant run at the file's own values equals the run."""
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.io.netcdf import load_results

SPIN = Path(__file__).parents[2] / "examples" / "spin_up_beam.toml"


def test_sweep_file_carries_every_output_of_the_run_file(tmp_path):
    """And `flexlink plot` overlays its variants and plots a peak against the parameter."""
    runner = CliRunner()
    run_nc, sweep_nc = tmp_path / "run.nc", tmp_path / "sweep.nc"
    r = runner.invoke(app, ["run", str(SPIN), "--t-end", "0.05", "-o", str(run_nc), "--quiet"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["sweep", str(SPIN), "--values", "beam.EI=1.4e4,2.0e4", "--t-end",
                            "0.05", "-o", str(sweep_nc), "--quiet"])
    assert r.exit_code == 0, r.output
    run, sw = load_results(run_nc), load_results(sweep_nc)
    missing = [n for n in run.data_vars if n not in sw.data_vars]
    assert not missing, missing
    for n, v in run.data_vars.items():
        w = sw[n]
        assert w.dims == ("variant",) + v.dims, n
        assert w.attrs.get("units") == v.attrs.get("units"), n
        assert w.attrs.get("long_name") == v.attrs.get("long_name"), n
    assert "beam.EI" in sw.coords and list(sw["beam.EI"].values) == [1.4e4, 2.0e4]
    # variant 0 is the file's own EI: the same numbers as the run, output by output
    for n in ("hub_angle", "hub_drive_force", "beam_tip_transverse", "hub_reaction_force_x",
              "beam_bending_moment", "beam_x"):
        np.testing.assert_allclose(sw[n].values[0], run[n].values, rtol=1e-9, atol=1e-12,
                                   err_msg=n)
    a, b = sw["beam_tip_transverse"].values
    assert np.max(np.abs(a - b)) > 1e-4 * np.max(np.abs(a))      # the stiffer beam differs
    assert sw["beam_tip_transverse"].attrs["units"] == "m"
    assert list(sw["code"].values) == [0, 0]

    # flexlink plot: overlay of chosen variants, a peak against the parameter, bad requests
    png = tmp_path / "tip.png"
    r = runner.invoke(app, ["plot", str(sweep_nc), "beam_tip_transverse", "--variants", "0,1",
                            "-o", str(png)])
    assert r.exit_code == 0 and png.stat().st_size > 1000, r.output
    from flexlink.viz.plots import against_parameter
    x, y, label, units, xlabel = against_parameter(sw, "beam_tip_transverse", "beam.EI")
    assert list(x) == [1.4e4, 2.0e4] and units == "m" and label.startswith("peak of")
    assert xlabel == "beam.EI [N m²]"
    np.testing.assert_allclose(y, np.max(np.abs(sw["beam_tip_transverse"].values), axis=1))
    r = runner.invoke(app, ["plot", str(sweep_nc), "beam_tip_transverse", "--against",
                            "beam.EI", "-o", str(tmp_path / "peak.png")])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["plot", str(sweep_nc), "beam_tip_transverse", "--against",
                            "beam.EA", "-o", str(tmp_path / "bad.png")])
    assert r.exit_code == 2 and "its parameters: beam.EI" in r.output
    r = runner.invoke(app, ["plot", str(sweep_nc), "beam_tip_transverse", "--variants", "7",
                            "-o", str(tmp_path / "bad.png")])
    assert r.exit_code == 2 and "variants 0..1" in r.output
    # a variant of a sweep file draws as a run file does; without --variant it says how
    # (the HTML page instead carries every variant, with a selector)
    r = runner.invoke(app, ["html", str(sweep_nc), "-o", str(tmp_path / "v1.html"),
                            "--variant", "1"])
    assert r.exit_code == 0, r.output
    assert 'id="variant"' not in (tmp_path / "v1.html").read_text()
    r = runner.invoke(app, ["animate", str(sweep_nc), "-o", str(tmp_path / "v.gif")])
    assert r.exit_code == 2 and "--variant K" in r.output
    r = runner.invoke(app, ["html", str(sweep_nc), "-o", str(tmp_path / "all.html")])
    assert r.exit_code == 0, r.output
    import json
    import re
    text = (tmp_path / "all.html").read_text()
    assert '<select id="variant"' in text
    data = json.loads(re.search(r'id="flexlink-data">(.*?)</script>', text, re.S).group(1))
    labels = [v["label"] for v in data["variants"]]
    assert labels == ["variant 0: beam.EI = 1.4e+04", "variant 1: beam.EI = 2e+04"], labels
    # one scale and one plotted output for all variants, each variant its own numbers
    assert len({v["scale"] for v in data["variants"]}) == 1
    assert {v["series"]["name"] for v in data["variants"]} == {"beam_tip_transverse"}
    for k, v in enumerate(data["variants"]):
        np.testing.assert_allclose(np.array(v["series"]["v"], dtype=float),
                                   sw["beam_tip_transverse"].values[k], rtol=1e-8, atol=1e-15)
