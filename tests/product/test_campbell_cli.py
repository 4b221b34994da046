"""[[analysis]] type = "campbell" from a model file (issue 25): `flexlink run` and
`flexlink campbell` write the results file (read back as a `CampbellResult`) and the picture;
`flexlink check` gives one error for each bad campbell key, naming the key and the fix.
A planar spinning cantilever of 3 elements and 3 speeds keeps it fast."""
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.results.campbell_result import CampbellResult

runner = CliRunner()
L, EI, RHO_A = 1.0, 100.0, 1.0
# the clamped beam's first bending frequency [Hz]: 1.8751² / (2π) √(EI / (ρA L⁴))
F1 = 1.8751040687 ** 2 / (2 * math.pi) * math.sqrt(EI / (RHO_A * L ** 4))

MODEL = f'''schema_version = 1
name = "spinning_beam"
gravity = [0.0, 0.0]
elastic_link = [
    {{ name = "beam", length = {L}, EA = 1e7, EI = {EI}, mass_per_length = {RHO_A}, elements = 3 }},
]

[[joint]]
name = "hub"
type = "revolute"
parent = "ground"
child = "beam"
drive = {{law = "constant_speed", speed = 1.0}}

[[analysis]]
type = "campbell"
speeds = [0.0, 20.0, 40.0]
n_modes = 2
engine_orders = [1, 2]
'''


def _file(tmp_path, *edits):
    """The model file with each (old, new) text replaced (old must be there)."""
    text = MODEL
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    p = tmp_path / "spinning_beam.toml"
    p.write_text(text)
    return p


def test_run_and_campbell_write_the_results_file_and_the_picture(tmp_path):
    p = _file(tmp_path)
    assert runner.invoke(app, ["check", str(p)]).exit_code == 0
    out = tmp_path / "res.nc"
    r = runner.invoke(app, ["run", str(p), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "chordwise 1" in r.output and "critical speed" in r.output
    import xarray as xr
    with xr.open_dataset(out) as ds:
        res = CampbellResult.from_dataset(ds.load())
        assert ds.attrs["analysis"] == "campbell" and ds.attrs["drive"] == "hub"
        assert ds["natural_frequency"].attrs["units"] == "rad/s"
    np.testing.assert_array_equal(res.speeds, [0.0, 20.0, 40.0])
    assert res.labels == ["chordwise 1", "chordwise 2"] and res.mac.min() > 0.99
    assert res.frequencies_hz[0, 0] == pytest.approx(F1, rel=1e-3)      # at rest: clamped beam
    assert np.all(np.diff(res.frequencies[:, 0]) > 0)                    # centrifugal stiffening
    # the crossings read back equal the ones found again from the curves in the file
    again = CampbellResult(**{k: getattr(res, k) for k in (
        "speeds", "frequencies", "damped_frequencies", "damping_ratio", "labels", "kinds",
        "energy_shares", "mac", "engine_orders")})
    assert len(res.crossings) == len(again.crossings) > 0
    for a, b in zip(res.crossings, again.crossings):
        assert (a.order, a.label) == (b.order, b.label)
        assert a.speed == pytest.approx(b.speed, rel=1e-12)
    for c in res.crossings:                                              # on the order's line
        assert c.frequency == pytest.approx(c.order * c.speed, rel=1e-12)
    assert (tmp_path / "res.png").stat().st_size > 10_000
    # the command: --speeds (rpm), -n and --orders override the file's
    r = runner.invoke(app, ["campbell", str(p), "--speeds", "0:300:4", "--rpm", "-n", "1",
                            "--orders", "3", "-o", str(tmp_path / "c.nc"), "--plot",
                            str(tmp_path / "c.svg")])
    assert r.exit_code == 0, r.output
    with xr.open_dataset(tmp_path / "c.nc") as ds:
        np.testing.assert_allclose(ds["speed_rpm"].values, [0.0, 100.0, 200.0, 300.0])
        assert ds.sizes["curve"] == 1 and list(ds["order"].values) == [3.0]
        np.testing.assert_allclose(ds["frequency"].values[0, 0], res.frequencies_hz[0, 0],
                                   rtol=1e-10)
    assert (tmp_path / "c.svg").stat().st_size > 10_000


DRIVE = 'drive = {law = "constant_speed", speed = 1.0}'
BAD = {
    "drive not at constant speed": (
        [(DRIVE, 'drive = {law = "harmonic", amplitude = 0.5, frequency = 6.28}')],
        ["drive: joint 'hub' is driven by the law 'harmonic', not at constant speed",
         "fix: give joint 'hub' drive = {law = \"constant_speed\", speed = ...}"]),
    "no drive": (
        [(DRIVE + "\n", "")],
        ["drive: joint 'hub' has no drive (it moves freely)",
         "fix: give joint 'hub' drive = {law = \"constant_speed\""]),
    "two constant-speed drives, none named": (
        [("elements = 3 },\n]", "elements = 3 },\n    { name = \"arm\", length = 0.5, "
          "EA = 1e7, EI = 100.0, mass_per_length = 1.0, elements = 1 },\n]"),
         ("[[analysis]]", '[[joint]]\nname = "elbow"\ntype = "revolute"\nparent = "beam"\n'
          'parent_at = "tip"\nchild = "arm"\n'
          'drive = {law = "constant_speed", speed = 2.0}\n\n[[analysis]]')],
        ["drive: the model has 2 constant-speed drives (hub, elbow)",
         "fix: name the joint whose speed the diagram varies: drive = 'JOINT'"]),
    "unknown drive joint": (
        [('type = "campbell"\n', 'type = "campbell"\ndrive = "hbu"\n')],
        ["drive: 'hbu' does not exist (did you mean 'hub'?)", "fix: rename it to 'hub'"]),
    "speeds empty": (
        [("speeds = [0.0, 20.0, 40.0]", "speeds = []")],
        ["speeds: has 0 value(s); a diagram needs at least two",
         "fix: give two or more speeds"]),
    "speeds negative": (
        [("speeds = [0.0, 20.0, 40.0]", "speeds = [-10.0, 20.0, 40.0]")],
        ["speeds: has negative values (-10 rad/s)", "fix: give speeds ≥ 0"]),
    "speeds not increasing": (
        [("speeds = [0.0, 20.0, 40.0]", "speeds = [0.0, 40.0, 20.0]")],
        ["speeds: are not strictly increasing (40 then 20 rad/s)",
         "fix: sort the speeds"]),
    "speed range without count": (
        [("speeds = [0.0, 20.0, 40.0]", "speeds = {start = 0.0, stop = 40.0}")],
        ["required key 'speeds.count' is missing", "fix: add `count = ...` inside speeds"]),
    "speeds a number": (
        [("speeds = [0.0, 20.0, 40.0]", "speeds = 40.0")],
        ["speeds: must be a list of speeds", "or a table {start"]),
    "n_modes zero": (
        [("n_modes = 2", "n_modes = 0")],
        ["n_modes must be ≥ 1, got 0", "fix: give n_modes a physical value ≥ 1"]),
    "n_modes above the coordinates": (
        [("n_modes = 2", "n_modes = 40")],
        ["n_modes: 40 is more than the model's 9 free coordinates",
         "fix: give n_modes ≤ 9 (or refine the mesh)"]),
    "unknown key": (
        [("n_modes = 2", "n_mode = 2")],
        ["unknown key 'n_mode' (given 2); did you mean 'n_modes'?",
         "fix: rename it to 'n_modes', or remove it"]),
    "engine order not positive": (
        [("engine_orders = [1, 2]", "engine_orders = [0, 2]")],
        ["engine_orders: must be numbers > 0", "fix: give the orders k"]),
}


@pytest.mark.parametrize("case", list(BAD))
def test_check_gives_one_error_naming_the_key_and_the_fix(tmp_path, case):
    edits, words = BAD[case]
    r = runner.invoke(app, ["check", str(_file(tmp_path, *edits))])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert "1 problem(s)" in r.output, r.output
    text = " ".join(r.output.split())             # rich wraps long lines
    for w in words:
        assert w in text, (w, r.output)


def test_campbell_command_names_bad_options(tmp_path):
    p = _file(tmp_path)
    for args, words in ((["--speeds", "0:40:1"], "--speeds '0:40:1': give START:STOP:COUNT"),
                        (["--speeds", "0,x"], "--speeds '0,x': give START:STOP:COUNT"),
                        (["--orders", "1,a"], "--orders '1,a': give numbers separated by"),
                        (["--rpm"], "--rpm gives the unit of --speeds"),
                        (["--drive", "hbu"], "drive: 'hbu' does not exist (did you mean 'hub'?)"),
                        (["-n", "0"], "n_modes: must be a whole number ≥ 1, got 0")):
        r = runner.invoke(app, ["campbell", str(p), *args])
        assert r.exit_code == 2, (args, r.output)
        assert words in " ".join(r.output.split()), (args, r.output)
    bare = tmp_path / "bare.toml"                  # no campbell analysis: --speeds is needed
    bare.write_text(MODEL[:MODEL.index("[[analysis]]")])
    r = runner.invoke(app, ["campbell", str(bare)])
    assert r.exit_code == 2 and "no [[analysis]] type = \"campbell\" and no --speeds" in r.output
