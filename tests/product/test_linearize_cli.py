"""[[analysis]] type = "linearize" from a model file (issue 25): `flexlink check` names each
bad input or output with its fix, `flexlink run` writes <output>.nc with A, B, C, D and the
names (read back as a `LinearModel`, its static tip compliance L³/(3 EI)) and the Bode plot,
and `flexlink linearize` takes --input/--output and writes --bode."""
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from flexlink.cli import app

runner = CliRunner()
L, EI = 1.0, 1000.0

MODEL = f'''schema_version = 1
name = "cantilever"
gravity = [0.0, 0.0]
elastic_link = [
    {{ name = "beam", length = {L}, EA = 1e8, EI = {EI}, mass_per_length = 1.0, elements = 4 }},
]
joint = [
    {{ name = "clamp", type = "clamp", parent = "ground", child = "beam" }},
]

[[point_load]]
name = "tip_load"
body = "beam"
at = "tip"
force = [0.0, 0.0]

[[analysis]]
type = "linearize"
inputs = [{{INPUTS}}]
outputs = [{{OUTPUTS}}]
bode_frequencies = [10.0, 5000.0]
bode_points = 50
'''


def _file(tmp_path, inputs='"tip_load.y"', outputs='"beam_tip_transverse", "beam@tip.y"'):
    p = tmp_path / "cantilever.toml"
    p.write_text(MODEL.replace("{INPUTS}", inputs).replace("{OUTPUTS}", outputs))
    return p


def test_check_names_each_bad_input_and_output(tmp_path):
    p = _file(tmp_path, '"tip_lod.y", "tip_load.w", "beam@top.y"',
              '"beam_tip_transvers", "beam_transverse[9]"')
    r = runner.invoke(app, ["check", str(p)])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert "5 problem(s)" in r.output, r.output
    for words in ("inputs 'tip_lod.y'", "did you mean", "inputs 'tip_load.w'",
                  "'w' is not a component of point load 'tip_load'", "inputs 'beam@top.y'",
                  "'top' is not a node of link 'beam'",
                  "outputs 'beam_tip_transvers'", "did you mean 'beam_tip_transverse'",
                  "outputs 'beam_transverse[9]'", "the entries are 0..4"):
        assert words in r.output, (words, r.output)


def test_run_writes_the_linear_model_and_bode_plot(tmp_path):
    from flexlink import read_linear_model
    p = _file(tmp_path)
    assert runner.invoke(app, ["check", str(p)]).exit_code == 0
    out = tmp_path / "res.nc"
    r = runner.invoke(app, ["run", str(p), "-o", str(out)])
    assert r.exit_code == 0, r.output
    lm = read_linear_model(out)
    assert lm.input_names == ("tip_load.y",) and lm.input_units == ("N",)
    assert lm.output_names == ("beam_tip_transverse", "beam@tip.y")
    assert lm.output_units == ("m", "m") and lm.A.shape == (24, 24)
    g0 = lm.frequency_response([0.0])[:, 0, 0].real
    np.testing.assert_allclose(g0, L ** 3 / (3 * EI), rtol=1e-9)   # static compliance
    assert (tmp_path / "res_bode.png").stat().st_size > 10_000
    # the command: --input/--output override the file's, --bode writes where asked
    r = runner.invoke(app, ["linearize", str(p), "--input", "beam@tip.x", "--output",
                            "beam_tip_axial", "-o", str(tmp_path / "lin.nc"), "--bode",
                            str(tmp_path / "b.png")])
    assert r.exit_code == 0, r.output
    lm2 = read_linear_model(tmp_path / "lin.nc")
    assert lm2.input_names == ("beam@tip.x",)
    np.testing.assert_allclose(lm2.frequency_response([0.0])[0, 0, 0].real, L / 1e8,
                               rtol=1e-9)                          # axial compliance L/EA
    assert (tmp_path / "b.png").stat().st_size > 10_000


def test_linearize_command_without_names_says_what_to_give(tmp_path):
    p = tmp_path / "bare.toml"
    p.write_text(MODEL.split("[[analysis]]")[0])
    r = runner.invoke(app, ["linearize", str(p)])
    assert r.exit_code == 2 and "give the inputs and outputs" in r.output, r.output
