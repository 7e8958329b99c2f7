"""Every command has help with an example (STYLE.md, after sqlite-utils)."""

import pytest

from srbfdp.cli import app, main


def _commands():
    return [c.name or c.callback.__name__ for c in app.registered_commands]


def test_the_contract_commands_exist():
    names = set(_commands())
    for required in ("analyze", "predict", "simulate", "calibrate", "track", "batch", "validate"):
        assert required in names, f"command {required!r} missing"


@pytest.mark.parametrize("cmd", [c for c in app.registered_commands], ids=lambda c: c.name or c.callback.__name__)
def test_every_command_has_an_example(cmd):
    doc = cmd.callback.__doc__ or ""
    assert "Example:" in doc and "srbfdp " in doc.split("Example:", 1)[1], f"{cmd.callback.__name__}: no example in its help"


@pytest.mark.parametrize("name", ["analyze", "simulate", "validate", "batch", "track", "calibrate", "predict"])
def test_help_exits_zero(name, capsys):
    assert main([name, "--help"]) == 0
    assert "Example" in capsys.readouterr().out
