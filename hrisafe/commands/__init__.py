"""One module per ``hrisafe`` subcommand.

Each module defines ``add_arguments(parser)`` and ``run(args) -> int``. Modules are imported
only when their command runs, so ``hrisafe --help`` stays fast. The flags every writing command
shares (``--out``, ``--overwrite``, ``--force``) are declared here once; what they mean is the
output-folder policy of :mod:`hrisafe.io`.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping
from pathlib import Path

from hrisafe.defaults import MAX_DURATION, MAX_RUNS


def add_out_arguments(parser: argparse.ArgumentParser, default: str, metavar: str = "DIR") -> None:
    """``--out`` (``default`` says what is written without it) and ``--overwrite``."""
    thing = "file" if metavar == "FILE" else "folder"
    state = "new" if metavar == "FILE" else "new or empty"
    parser.add_argument(
        "--out", metavar=metavar, help=f"output {thing}: {state} (default: {default})"
    )
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help=f"if the --out {thing} exists, move it aside to <out>.old-<UTC time> first "
        "(nothing is deleted)",
    )


def add_set_argument(parser: argparse.ArgumentParser, help: str) -> None:
    """``--set KEY=VALUE`` (repeatable) into ``args.overrides``."""
    parser.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=help
    )


def add_force_argument(
    parser: argparse.ArgumentParser, *, duration: bool = True, runs: bool = False
) -> None:
    """``--force``: run a scenario longer than :data:`hrisafe.defaults.MAX_DURATION`
    (``duration``) and a batch of more than :data:`hrisafe.defaults.MAX_RUNS` runs
    (``runs``); both are refused without it."""
    what = []
    if duration:
        what.append(f"a simulated duration above {MAX_DURATION:g} s")
    if runs:
        what.append(f"more than {MAX_RUNS} runs")
    parser.add_argument(
        "--force", action="store_true", help=f"run {' or '.join(what)} (refused without it)"
    )


#: Exit codes of a verdict: PASS, FAIL, and INCONCLUSIVE (evidence short of its target).
EXIT_PASS, EXIT_FAIL, EXIT_INCONCLUSIVE = 0, 1, 3


def worst_exit(*codes: int) -> int:
    """The exit code of several steps: any code but a verdict's first (2: bad input), then FAIL,
    INCONCLUSIVE, PASS."""
    for code in codes:
        if code not in (EXIT_PASS, EXIT_FAIL, EXIT_INCONCLUSIVE):
            return code
    for code in (EXIT_FAIL, EXIT_INCONCLUSIVE):
        if code in codes:
            return code
    return EXIT_PASS


def say_verdict(command: str, verdict, where: Path) -> int:
    """The exit code of ``verdict`` (an :class:`~hrisafe.analysis.assessment.Assessment`, or its
    JSON form: the ``assessment`` of design.json or campaign.json): 0 on PASS; on FAIL (1) or
    INCONCLUSIVE (3) its reason on stderr, ``hrisafe <command>: FAIL, not met: <what failed>; see
    <where>``, as every command that gives a verdict says it."""
    if isinstance(verdict, Mapping):
        word, reason = verdict["verdict"], verdict["reason"]
    else:
        word, reason = verdict.verdict, verdict.reason()
    if word == "PASS":
        return EXIT_PASS
    print(f"hrisafe {command}: {reason}; see {where}", file=sys.stderr)
    return EXIT_INCONCLUSIVE if word == "INCONCLUSIVE" else EXIT_FAIL


def check_task_arguments(args: argparse.Namespace) -> None:
    """--law, --speed and --force-limit (the task every design of the command shares)."""
    from hrisafe.config import MAX_TOOL_SPEED
    from hrisafe.defaults import ADMITTANCE_LAWS
    from hrisafe.errors import UnknownNameError, require_in_range, require_positive
    from hrisafe.optimization.design.design_spec import SPEED_BOUNDS

    if args.law not in ADMITTANCE_LAWS:
        raise UnknownNameError("--law", args.law, ADMITTANCE_LAWS)
    # The slowest speed the design considers: below it the reduced model's horizon (the path
    # over the speed) grows without bound (1e-5 m/s filled the memory until the process was
    # killed).
    require_in_range("--speed [m/s]", args.speed, lower=SPEED_BOUNDS[0], upper=MAX_TOOL_SPEED)
    if args.force_limit is not None:
        require_positive("--force-limit [N]", args.force_limit)


def print_json_record(record: Mapping, folder: Path) -> None:
    """``record`` as JSON on stdout with ``out_dir`` (the folder written) added, and
    ``wrote FOLDER`` on stderr: a ``--json`` command says where it wrote, as the text does."""
    print(json.dumps({**record, "out_dir": str(folder)}, indent=2, allow_nan=False))
    print(f"wrote {folder}", file=sys.stderr)


def finish(text: str, record_file: Path, as_json: bool, summary, command: str) -> int:
    """Print the record (``text``, its JSON, with ``out_dir``: :func:`print_json_record`) or
    its ``summary(record)`` and where it is; the exit code of its verdict (1 with the reason on
    stderr when it fails)."""
    record = json.loads(text)
    if as_json:
        print_json_record(record, record_file.parent)
    else:
        print(summary(record))
        print(f"wrote {record_file.parent}")
    return say_verdict(command, record["assessment"], record_file)
