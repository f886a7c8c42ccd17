"""The front door: ``import hrisafe`` lists its public names in ``__all__``, each resolves to the
object of the module that defines it, and the import itself loads neither Drake nor CasADi (so
``hrisafe --help`` stays quick)."""

import dataclasses
import importlib
import subprocess
import sys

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
