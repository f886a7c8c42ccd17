"""``hrisafe scenarios``: list the built-in scenarios with a one-line description each."""

from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print {name: description} as JSON")


def describe(name: str) -> str:
    """The first comment line of a built-in scenario's YAML file (its description)."""
    from hrisafe.config import scenario_dir

    for line in (scenario_dir() / f"{name}.yaml").read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            return line.lstrip("#").strip()
    return ""


def run(args: argparse.Namespace) -> int:
    from hrisafe.config import builtin_scenarios

    names = builtin_scenarios()
    if args.json:
        print(json.dumps({n: describe(n) for n in names}, indent=2))
        return 0
    width = max((len(n) for n in names), default=0)
    for n in names:
        print(f"{n:<{width}}  {describe(n)}")
    return 0
