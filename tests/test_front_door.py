"""The front door: ``import hrisafe`` lists its public names in ``__all__``, each resolves to the
object of the module that defines it, and the import itself loads neither Drake nor CasADi (so
``hrisafe --help`` stays quick)."""

import ast
import dataclasses
import importlib
import inspect
import pydoc
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hrisafe
from hrisafe.errors import ParameterError


def test_every_public_name_resolves_to_its_defining_object():
    for name in hrisafe.__all__:
        value = getattr(hrisafe, name)
        if name == "__version__":
            continue
        module = importlib.import_module(hrisafe._EXPORTS[name])
        assert value is getattr(module, name)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        hrisafe.nope  # noqa: B018


def test_import_is_light():
    heavy = "('pydrake', 'casadi', 'cvxpy')"
    code = f"import sys, hrisafe; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_redesign_is_a_replaced_spec():
    spec = hrisafe.DesignSpec(force_limit=35.0, speed=0.03)
    softer = dataclasses.replace(spec, force_limit=50.0)
    assert dataclasses.asdict(softer) == {**dataclasses.asdict(spec), "force_limit": 50.0}
    with pytest.raises(ParameterError, match="speed"):
        dataclasses.replace(spec, speed=-1.0)


#: What a public function's docstring says about Drake (the user must know what is slow).
_DRAKE_STATEMENT = re.compile(r"Runs (no Drake simulation|(one )?Drake simulations?)")


def test_every_public_function_says_whether_it_runs_drake():
    for name in hrisafe.__all__:
        value = getattr(hrisafe, name, None)
        if not inspect.isfunction(value):
            continue
        doc = " ".join((value.__doc__ or "").split())
        assert _DRAKE_STATEMENT.search(doc), f"hrisafe.{name}'s docstring"
    assert "Runs no Drake simulation" in pydoc.render_doc(hrisafe.design_gains)
    method = hrisafe.GainDesign.apply_to
    assert _DRAKE_STATEMENT.search(" ".join(method.__doc__.split()))


def test_design_gains_runs_no_drake_simulation():
    # Drake's simulator replaced by one that refuses to start, before hrisafe is imported: the
    # design succeeds, and a scenario run (which does simulate) trips it.
    code = (
        "import pydrake.systems.analysis as a\n"
        "class Boom:\n"
        "    def __init__(self, *args, **kwargs):\n"
        "        raise RuntimeError('a Drake simulation was started')\n"
        "a.Simulator = Boom\n"
        "a.Simulator_ = {float: Boom}\n"
        "import hrisafe\n"
        "print(hrisafe.design_gains(hrisafe.DesignSpec()).stiffness > 0)\n"
        "try:\n"
        "    hrisafe.run_scenario(hrisafe.load_scenario('clamping'))\n"
        "except RuntimeError as err:\n"
        "    print(err)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.splitlines() == ["True", "a Drake simulation was started"]


def test_the_python_door_refuses_what_the_command_refuses(tmp_path, capsys):
    # 100 N at the front of the neck (thesis_table_1 permits 35 N): the command exits 2; the
    # library designed against a silently capped limit instead.
    from hrisafe.cli import main
    from hrisafe.errors import InfeasibleError

    assert main(["optimize", "--force-limit", "100", "--no-confirm", "--out", str(tmp_path)]) == 2
    cli_line = capsys.readouterr().err.splitlines()[-1]
    with pytest.raises(InfeasibleError) as refused:
        hrisafe.design_gains(hrisafe.DesignSpec(force_limit=100.0))
    assert cli_line == f"hrisafe optimize: error: {refused.value}"
    assert "35 N" in cli_line and "100 N" in cli_line
    # The example script (the door's walk-through) says the same, exit 2, before any run.
    example = Path(__file__).resolve().parents[1] / "examples" / "design_and_assess.py"
    out = subprocess.run(
        [sys.executable, str(example), "--force-limit", "100", "--confirm"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr == f"design_and_assess: error: {refused.value}\n"
    assert not any(tmp_path.iterdir())  # the command wrote nothing either


def test_the_example_needs_nothing_from_inside_the_package():
    example = Path(__file__).resolve().parents[1] / "examples" / "design_and_assess.py"
    tree = ast.parse(example.read_text(encoding="utf-8"))
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {m for m in imported if m.startswith("hrisafe")} == {"hrisafe"}


def test_assess_takes_a_design_as_design_gains_returns_it():
    # The verdict over the object is the verdict over its record (the mapping optimize writes).
    design = hrisafe.design_gains(hrisafe.DesignSpec())
    record = design.record()
    assert record["confirmed"] is None and record["gains"]["stiffness"] == [design.stiffness] * 3
    by_object, by_record = hrisafe.assess(design), hrisafe.assess(record)
    assert by_object.to_dict() == by_record.to_dict()
    assert by_object.passed and by_object.qualifiers == ["Drake confirmation: not run"]
