"""``hrisafe CMD --help``: every option that has a default says what it is (found missing on
verify --samples/--seed/--workers and export --format), checked on each command's parser; and
the help of every command is printed without importing Drake, CasADi, cvxpy or matplotlib."""

import argparse
import importlib
import subprocess
import sys

import pytest

from hrisafe.cli import COMMANDS


def _options(command: str) -> list[argparse.Action]:
    parser = argparse.ArgumentParser(prog=f"hrisafe {command}")
    importlib.import_module(COMMANDS[command][0]).add_arguments(parser)
    return [a for a in parser._actions if a.option_strings and a.help != argparse.SUPPRESS]


@pytest.mark.parametrize("command", COMMANDS)
def test_every_option_with_a_default_names_it(command):
    for action in _options(command):
        if isinstance(action, argparse._HelpAction) or action.default in (None, False, []):
            continue  # a flag, or an option whose absence the help text describes
        assert action.help and "default" in action.help, (command, action.option_strings)
        shown = f"{action.default:g}" if isinstance(action.default, float) else action.default
        assert str(shown) in action.help, (command, action.option_strings, action.default)


def test_the_ranges_the_help_states_are_the_checked_ones():
    from hrisafe.config import MAX_TOOL_SPEED
    from hrisafe.models.gen3 import MAX_PAYLOAD
    from hrisafe.optimization.design.design_spec import SPEED_BOUNDS

    speed = next(a for a in _options("optimize") if "--speed" in a.option_strings)
    assert f"{SPEED_BOUNDS[0]:g} to {MAX_TOOL_SPEED:g}" in speed.help
    payload = next(a for a in _options("iso") if "--payload" in a.option_strings)
    assert f"rated {MAX_PAYLOAD:g} kg" in payload.help


@pytest.mark.parametrize("command", COMMANDS)
def test_help_imports_no_drake(command):
    # A fresh interpreter (an import made by an earlier test would hide one): the parser that
    # `hrisafe CMD --help` prints is built, and none of the heavy libraries was imported.
    code = (
        "import contextlib, io, sys\n"
        "from hrisafe.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        f"    code = main([{command!r}, '--help'])\n"
        "heavy = ('pydrake', 'casadi', 'cvxpy', 'matplotlib')\n"
        "print(code, 'usage: hrisafe' in out.getvalue(), [m for m in heavy if m in sys.modules])\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split(maxsplit=2) == ["0", "True", "[]\n"]


def test_the_reproduce_help_names_the_runners_experiments():
    from hrisafe.thesis import EXPERIMENT_NAMES
    from hrisafe.thesis.runner import experiment_names

    assert list(EXPERIMENT_NAMES) == experiment_names()
