"""Unknown keys of a model file get a "did you mean" with the close valid key (issue 23):
in the sections, in inline tables (a drive) and in [monitors]; none where nothing is close."""
from pathlib import Path

from flexlink.io.model_file import check_model

EXAMPLES = Path(__file__).parents[2] / "examples"


def test_unknown_keys_get_a_did_you_mean():
    text = (EXAMPLES / "crank_rocker.toml").read_text()
    text = text.replace("gravity = [0.0, 0.0]", "gravty = [0.0, 0.0]")
    text = text.replace("length = 0.28", "lenght = 0.28")
    text = text.replace("speed = 120.0", "sped = 120.0")
    text = text.replace("yield_strength = 3.5e8            # Pa", "yield_stress = 3.5e8  # Pa")
    msgs = {p.message: p.fix for p in check_model("typo.toml", text)}
    for typo, right in (("gravty", "gravity"), ("lenght", "length"),
                        ("drive.sped", "speed"), ("yield_stress", "yield_strength")):
        m = next(m for m in msgs if f"unknown key {typo!r}" in m)
        assert m.endswith(f"did you mean {right!r}?"), m
        assert msgs[m].startswith(f"rename it to {right!r}"), msgs[m]
    # no suggestion where nothing is close
    far = text.replace("name = \"crank_rocker\"", "name = \"crank_rocker\"\nzzzqqq = 1.0")
    (m,) = [p.message for p in check_model("far.toml", far) if "zzzqqq" in p.message]
    assert "did you mean" not in m


def test_unknown_monitor_key_gets_a_did_you_mean():
    text = (EXAMPLES / "spin_up_beam.toml").read_text() + "\n[monitors]\nenergie = 0.01\n"
    (p,) = check_model("m.toml", text)
    assert "unknown key 'energie'; did you mean 'energy'?" in p.message


def test_unknown_names_get_a_did_you_mean():
    text = (EXAMPLES / "crank_rocker.toml").read_text()
    text = text.replace('parent = "crank"', 'parent = "crnk"')
    (p,) = [p for p in check_model("names.toml", text) if "'crnk'" in p.message]
    assert p.message == "parent 'crnk' does not exist (did you mean 'crank'?)", p.message
    assert p.fix.startswith("rename it to 'crank', or name one of the bodies: ")


def test_sensitivity_table_is_checked_before_a_run():
    text = (EXAMPLES / "crank_rocker.toml").read_text() + (
        '\n[[analysis]]\ntype = "sensitivity"\nt_end = 0.0524\ndt = 5e-5\n'
        'parameters = ["coupler.diamter", "coupler.elements"]\nof = "peak(coupler_fibre_strss)"\n')
    probs = [f"{p.item}: {p.message}" for p in check_model("sens.toml", text)]
    assert any("coupler.diamter" in m and "does not name a parameter" in m for m in probs), probs
    assert any("coupler.elements" in m and "no derivative" in m for m in probs), probs
    assert any("coupler_fibre_strss" in m for m in probs), probs
    assert len(probs) >= 3 and all(m.startswith("analysis 'sensitivity'") for m in probs), probs
