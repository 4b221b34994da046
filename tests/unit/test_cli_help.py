"""The command line's help: every command's and option's help text shown in full (no words lost
to markup), flags without a value type, `flexlink --version`."""
import re

import pytest
import typer
from typer.testing import CliRunner

from flexlink._version import __version__
from flexlink.cli import app

runner = CliRunner()
GROUP = typer.main.get_command(app)


def _flat(text: str) -> str:
    """Text without whitespace (help is re-wrapped, possibly at hyphens)."""
    return re.sub(r"\s+", "", text)


def _help(*args: str) -> str:
    r = runner.invoke(app, [*args, "--help"], terminal_width=200, env={"COLUMNS": "200"})
    assert r.exit_code == 0, r.output
    return r.output


@pytest.mark.parametrize("name", sorted(GROUP.commands))
def test_every_help_text_of_a_command_is_shown_verbatim(name):
    cmd = GROUP.commands[name]
    out = _help(name)
    assert _flat(cmd.help) in _flat(out), f"{name}: command help not shown verbatim:\n{out}"
    for p in cmd.params:
        if getattr(p, "help", None):
            assert _flat(p.help) in _flat(out), f"{name} {p.name}: help lost:\n{out}"
        for opt in getattr(p, "opts", []):
            if opt.startswith("-"):
                assert opt in out, (name, opt)
    assert "<bool>" not in out, out          # flags take no value


def test_root_help_and_version():
    out = _help()
    assert _flat(GROUP.help) in _flat(out) and "--version" in out and "<bool>" not in out
    for name in GROUP.commands:
        assert name in out
    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0 and r.output.strip() == f"flexlink {__version__}"


def test_brackets_in_help_survive():
    # the texts Rich markup used to eat: "[[analysis]] tables", "end time [s] of",
    # "Natural frequencies [rad/s and Hz] and"
    assert "[[analysis]] tables" in _help("run")
    assert "end time [s] of" in " ".join(_help("run").split())
    assert "Natural frequencies [rad/s and Hz] and" in " ".join(_help("modes").split())
    assert "tip_load.force[1]" in _help("sweep")


def test_check_names_each_analysis_once():
    from pathlib import Path

    from flexlink.io.runner import analysis_label
    from flexlink.io.schema import TransientS

    a = TransientS(type="transient", t_end=1.0, dt=0.1)
    assert analysis_label("transient", a) == "transient"
    assert analysis_label("fast", a) == "fast (transient)"
    example = Path(__file__).parents[2] / "examples" / "pd_arm.toml"
    r = runner.invoke(app, ["check", str(example)])
    assert r.exit_code == 0, r.output
    assert "analyses: transient" in r.output and "transient (transient)" not in r.output
