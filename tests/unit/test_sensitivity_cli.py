"""`flexlink sensitivity` and [[analysis]] type = "sensitivity": the response language
(`flexlink.results.expressions`) against the results-file variables, its errors, the schema
table, the units; and (slow) the command's gradient against central differences on a coarse
crank-rocker (relative step 1e-4, Newton tolerances 1e-12) to 1e-5, the same record written by
`flexlink run`."""
import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import flexlink as fl
from flexlink.cli import app
from flexlink.io.model_file import check_model, load_model
from flexlink.io.sensitivity_command import gradient_unit, parameter_unit
from flexlink.library import crank_rocker, spinning_beam
from flexlink.parameters import with_parameters
from flexlink.results.dataset import to_dataset
from flexlink.results.expressions import parse_expression
from flexlink.results.stresses import link_stresses

EXAMPLE = Path(__file__).parents[2] / "examples" / "crank_rocker.toml"
runner = CliRunner()
PARAMS = ["coupler.diameter", "rocker.E", "crank_joint.drive.speed"]
OF = "peak(coupler_fibre_stress)"


def coarse_crank_rocker(tmp_path, extra: str = "") -> Path:
    """examples/crank_rocker.toml with 3 and 2 elements, a quarter turn (0.013 s) at dt = 5e-4,
    Newton tolerances 1e-12, started "quasi_static", only
    the transient analysis (+ `extra`)."""
    text = EXAMPLE.read_text()
    text = text.replace("elements = 8", "elements = 3").replace("elements = 6", "elements = 2")
    head = text[:text.index("[[analysis]]")]
    p = tmp_path / "cr.toml"
    p.write_text(head + '[[analysis]]\ntype = "transient"\nt_end = 0.013\ndt = 5e-4\n'
                 'atol = 1e-12\nrtol = 1e-12\ninitial = "quasi_static"\n' + extra)
    return p


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_expressions_are_the_results_file_variables():
    model = spinning_beam(speed=3.0, elements=2).compile()
    sol = fl.simulate(model, 0.2, 0.02)
    ds = to_dataset(sol, None)
    traced = fl.TracedSolution(model, *(np.asarray(x) for x in (sol.t, sol.q, sol.qd, sol.qdd,
                                                                 sol.lam)), np.asarray(0))

    def value(text):
        return float(parse_expression(text, model)(traced))

    w = ds["beam_transverse"].values
    assert value("max(beam_transverse[2])") == pytest.approx(w[:, 2].max(), rel=1e-12)
    assert value("min(beam_transverse)") == pytest.approx(w.min(), rel=1e-12)
    assert value("peak(beam_transverse)") == pytest.approx(np.abs(w).max(), rel=1e-12)
    assert value("max(peak(beam_transverse, over = time))") == value("peak(beam_transverse)")
    assert value("final(beam_tip_axial)") == pytest.approx(ds["beam_tip_axial"].values[-1],
                                                           rel=1e-12)
    assert value("initial(hub_speed)") == pytest.approx(3.0)
    assert value("mean(hub_drive_force)") == pytest.approx(
        ds["hub_drive_force"].values.mean(), rel=1e-9, abs=1e-12)
    m = ds["beam_bending_moment"].values
    assert value("mean(peak(beam_bending_moment, over=time))") == pytest.approx(
        np.abs(m).max(axis=0).mean(), rel=1e-9)
    assert parse_expression("peak(beam_bending_moment)", model).unit == "N m"


def test_expression_errors_name_the_fix():
    model = crank_rocker(coupler_elements=3, rocker_elements=2).compile()
    cases = {"peak(coupler_fibre_stres)": "unknown variable 'coupler_fibre_stres'",
             "biggest(coupler_fibre_stress)": "'biggest' is not a reduction",
             "final(coupler_transverse)": "gives 4 values",
             "max(coupler_transverse[4])": "index must be an integer in -4..3",
             "peak(rocker_joint_angle[0])": "takes no [index]",
             "peak(coupler_transverse": "expected ')'",
             "max(final(rocker_joint_angle), over = time)": "already reduced over time",
             "final(rocker_joint_angle, over = all)": "over = 'all' is not possible",
             "peak(rocker_joint_angle) + 1": "unexpected '+'", "": "empty expression"}
    for text, msg in cases.items():
        with pytest.raises(fl.ModelError) as exc:
            parse_expression(text, model, where="--of")
        (p,) = exc.value.problems
        assert p.item == "--of" and msg in p.message, (text, p.message)
    with pytest.raises(fl.ModelError) as exc:
        parse_expression("peak(nothing)", model)
    fix = exc.value.problems[0].fix
    assert "coupler_fibre_stress" in fix and "rocker_joint_angle" in fix
    assert "crank_joint_drive_force" in fix


def test_units_of_parameters_and_gradients():
    mech, _ = load_model(EXAMPLE)
    assert parameter_unit(mech, "coupler.diameter") == "m"
    assert parameter_unit(mech, "rocker.E") == "Pa"
    assert parameter_unit(mech, "crank_joint.drive.speed") == "rad/s"
    assert parameter_unit(mech, "gravity[1]") == "m/s²"
    assert gradient_unit("Pa", "m") == "Pa/m"
    assert gradient_unit("Pa", "rad/s") == "Pa/(rad/s)"
    assert gradient_unit("Pa", "Pa") == "1"


def test_sensitivity_table_in_the_schema(tmp_path):
    p = coarse_crank_rocker(tmp_path, '\n[[analysis]]\ntype = "sensitivity"\nname = "stress"\n'
                            't_end = 0.013\ndt = 5e-4\nparameters = ["coupler.diameter"]\n'
                            f'of = "{OF}"\nmode = "forward"\n')
    _, analyses = load_model(p)
    a = analyses["stress"]
    assert (a.type, a.parameters, a.of, a.mode, a.initial) == (
        "sensitivity", ["coupler.diameter"], OF, "forward", "undeformed")
    bad = p.read_text().replace('of = "peak(coupler_fibre_stress)"\n', "").replace(
        'mode = "forward"', 'mode = "sideways"')
    probs = check_model(p, bad)
    text = "\n".join(f"{q.item}: {q.message}" for q in probs)
    assert "required key 'of' is missing" in text and "sideways" in text


def test_cli_bad_input_exits_2(tmp_path):
    p = coarse_crank_rocker(tmp_path)
    r = runner.invoke(app, ["sensitivity", str(p), "--param", "coupler.diameter", "--of",
                            "peak(coupler_stress)"])
    assert r.exit_code == 2, r.output
    assert "unknown variable 'coupler_stress'" in r.output and "coupler_fibre_stress" in r.output
    r = runner.invoke(app, ["sensitivity", str(p), "--param", "coupler.diameterr", "--of", OF])
    assert r.exit_code == 2 and "coupler.diameterr" in r.output, r.output
    r = runner.invoke(app, ["sensitivity", str(p), "--of", OF])
    assert r.exit_code == 2 and "--param" in r.output, r.output
    r = runner.invoke(app, ["sensitivity", str(p), "--param", "coupler.diameter", "--of", OF,
                            "--analysis", "nope"])
    assert r.exit_code == 2 and "'nope'" in r.output, r.output


def _central(path, x, mech, a, rel=1e-4):
    def peak(m):
        model = m.compile()
        sol = fl.simulate(model, a.t_end, a.dt, integrator=a.integrator(), initial=a.initial)
        return link_stresses(model, sol.q)["coupler"].envelope()["sigma_max"]

    h = abs(x) * rel
    return ((peak(with_parameters(mech, {path: x + h})) -
             peak(with_parameters(mech, {path: x - h}))) / (2 * h)), peak(mech)


@pytest.mark.slow
def test_cli_equals_central_differences_on_the_crank_rocker(tmp_path):
    p = coarse_crank_rocker(tmp_path, '\n[[analysis]]\ntype = "sensitivity"\nname = "stress"\n'
                            't_end = 0.013\ndt = 5e-4\natol = 1e-12\nrtol = 1e-12\n'
                            f'initial = "quasi_static"\nparameters = {json.dumps(PARAMS)}\n'
                            f'of = "{OF}"\n')
    out = tmp_path / "sens.json"
    args = ["sensitivity", str(p), "--analysis", "transient", "--of", OF, "--json", str(out)]
    for q in PARAMS:
        args += ["--param", q]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    rec = json.loads(out.read_text())
    assert rec["unit"] == "Pa" and rec["initial"] == "quasi_static"
    assert re.search(r"peak\(coupler_fibre_stress\) = [0-9.e+]+ Pa", r.output)
    mech, analyses = load_model(p)
    a = analyses["transient"]
    rows = {row["name"]: row for row in rec["parameters"]}
    for path in PARAMS:
        fd, v = _central(path, rows[path]["value"], mech, a)
        assert rec["value"] == pytest.approx(v, rel=1e-9)
        assert rows[path]["gradient"] == pytest.approx(fd, rel=1e-5), path
        assert rows[path]["relative"] == pytest.approx(
            rows[path]["value"] / rec["value"] * rows[path]["gradient"], rel=1e-12)
    assert rows["coupler.diameter"]["gradient_unit"] == "Pa/m"
    # flexlink run: the sensitivity table gives the same record, next to the results
    r = runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "cr.nc"), "--quiet"])
    assert r.exit_code == 0, r.output
    table = json.loads((tmp_path / "cr_stress.json").read_text())
    assert table["analysis"] == "stress" and table["value"] == pytest.approx(rec["value"],
                                                                             rel=1e-12)
    for row in table["parameters"]:
        assert row["gradient"] == pytest.approx(rows[row["name"]]["gradient"], rel=1e-9)
