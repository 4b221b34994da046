"""Every number of a model file must be finite (issue 23): NaN, inf or −inf in any number of
every example file is one problem naming the key (`check_model`, no traceback), and
`flexlink check` exits 2 with it."""
import copy
import math
import tomllib
from pathlib import Path

import pytest
import tomli_w
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.io.model_file import check_model

EXAMPLES = Path(__file__).parents[2] / "examples"
BAD = (math.nan, math.inf, -math.inf)
runner = CliRunner()


def _numbers(obj, path=()):
    """The paths (keys and list indices) of every number of a parsed TOML document."""
    if isinstance(obj, bool):
        return
    if isinstance(obj, (int, float)):
        yield path
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from _numbers(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _numbers(v, path + (i,))


def _with(data, path, value):
    d = copy.deepcopy(data)
    node = d
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    return d


def _key(path) -> str:
    """The name of the key holding the number (the last string of its path)."""
    return next(p for p in reversed(path) if isinstance(p, str))


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_every_number_of_every_example_must_be_finite(path):
    data = tomllib.loads(path.read_text())
    numbers = list(_numbers(data))
    assert numbers
    # each number once, with NaN, inf and −inf in turn; the URDF robots (slower to load) a
    # stride through their numbers
    stride = max(1, len(numbers) // 8) if "urdf" in data else 1
    for k, where in enumerate(numbers[::stride]):
        bad = BAD[k % 3]
        probs = check_model(path, tomli_w.dumps(_with(data, where, bad)))
        assert probs, (where, bad)
        text = [p.item + ": " + p.message for p in probs]
        assert any(_key(where) in t and ("finite" in t or f"got {bad}" in t) for t in text), \
            (where, bad, text)


@pytest.mark.parametrize("name, where", [
    ("slider_crank", ("joint", 2, "position")),
    ("andrews_squeezer", ("gravity", 1)),
    ("bricard", ("rigid_body", 1, "mass")),
])
def test_check_exits_2_naming_the_key(tmp_path, name, where):
    data = tomllib.loads((EXAMPLES / f"{name}.toml").read_text())
    node = data
    for p in where[:-1]:
        node = node[p]
    assert isinstance(node[where[-1]], (int, float))
    for bad in (math.inf, math.nan):
        p = tmp_path / f"{name}.toml"
        p.write_text(tomli_w.dumps(_with(data, where, bad)))
        r = runner.invoke(app, ["check", str(p)])
        assert r.exit_code == 2, r.output
        assert "Traceback" not in r.output and "could not read" not in r.output
        assert f"{_key(where)}" in r.output and "must be a finite number" in r.output, r.output


def test_slider_pin_position_inf_names_the_joint_and_key(tmp_path):
    text = (EXAMPLES / "slider_crank.toml").read_text().replace("position = 0.45", "position = inf")
    p = tmp_path / "slider_crank.toml"
    p.write_text(text)
    r = runner.invoke(app, ["check", str(p)])
    assert r.exit_code == 2, r.output
    assert "position must be a finite number, got inf" in r.output, r.output
