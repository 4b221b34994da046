"""Sanity hints of `flexlink check` / `run`: valid values that look like unit slips, reported
as hints naming the item (never errors); the shipped examples give none."""
from pathlib import Path

import pytest
from typer.testing import CliRunner

import flexlink as fl
from flexlink.cli import app
from flexlink.io.model_file import load_model
from flexlink.model.sanity import sanity_hints

EXAMPLES = Path(__file__).parents[2] / "examples"
runner = CliRunner()


def _hints(**link):
    m = fl.Mechanism("m")
    m.add(fl.ElasticLink(name="rod", length=0.32, elements=2, **link))
    return sanity_hints(m)


@pytest.mark.parametrize("link,needle", [
    (dict(E=2e11, density=7850.0, diameter=8.0), "diameter = 8 m is larger than the link's"),
    (dict(E=70000.0, density=7850.0, diameter=0.006), "E = 7e+04 Pa is below 1 MPa"),
    (dict(E=2e15, density=7850.0, diameter=0.006), "above 1 TPa"),
    (dict(E=2e11, density=7.85, diameter=0.006), "density = 7.85 kg/m³ is below 10"),
    (dict(E=2e11, density=7.85e4, diameter=0.006), "above 25000"),
    (dict(E=2e11, density=7850.0, A=1e-4, I=1e-9, fibre_distance=0.5), "section height"),
    (dict(E=2e11, density=7850.0, A=1.0, I=1e-9), "√A"),
    (dict(EA=1e2, EI=1e7, mass_per_length=1.0), "√(12 EI/EA)"),          # EA and EI swapped
    (dict(EA=50.0, EI=1e-3, mass_per_length=1.0, A=1e-4), "EA/A = 5e+05 Pa is below"),
    (dict(EA=2e7, EI=1.0, mass_per_length=1e-4, A=1e-4), "mass_per_length/A = 1 kg/m³"),
])
def test_suspicious_values_give_a_hint_naming_the_link(link, needle):
    hints = _hints(**link)
    assert len(hints) == 1 and hints[0].item == "rod", hints
    assert needle in hints[0].message, hints[0].message
    assert hints[0].fix


def test_plausible_links_give_no_hint():
    assert _hints(E=2e11, density=7850.0, diameter=0.006) == []
    assert _hints(EA=1e7, EI=1e3, mass_per_length=1.0) == []


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.name)
def test_shipped_examples_give_no_hint(path):
    mech, _ = load_model(path)
    assert sanity_hints(mech) == []


def test_check_prints_hints_and_still_passes(tmp_path):
    text = (EXAMPLES / "pd_arm.toml").read_text().replace(
        "EA = 1.0e7\nEI = 1.0e3\nmass_per_length = 1.0\n",
        "E = 70000.0\ndensity = 1000.0\ndiameter = 8\n", 1)
    p = tmp_path / "m.toml"
    p.write_text(text)
    r = runner.invoke(app, ["check", str(p)])
    assert r.exit_code == 0, r.output
    assert "hint: upper: diameter = 8 m is larger than the link's length 1 m" in r.output
    assert "hint: upper: Young's modulus E = 7e+04 Pa is below 1 MPa" in r.output
    assert "2 hint(s) above" in r.output
