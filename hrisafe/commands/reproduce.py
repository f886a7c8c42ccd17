"""``hrisafe reproduce [--out DIR] [--overwrite] [--only NAME ...] [--workers N] [--quick]
[--json]``: re-run the thesis's experiments (chapters 5.3.1 and 6) in simulation.

Writes, into ``--out`` (default a new ``runs/reproduce/<experiments>-<UTC time>``; an explicit one
must be new or empty unless ``--overwrite`` moves it aside, so the folder holds this call's
results only, see :mod:`hrisafe.io`), one folder per experiment with
its CSV table and PNG figures beside the thesis's values, ``runs/<family>/`` with the sweeps that
produced them, ``reproduce.md`` (per experiment: thesis value, simulated value, agree/disagree
and the likely cause of a difference) and ``reproduce.json`` (the same as data). See
:mod:`hrisafe.thesis` for the experiments and the agreement rules.

Exit codes: 0 every run finished; 1 some run failed or diverged (its row says why; the rest is
written); 2 bad input (unknown experiment, bad --workers, --out not empty), nothing run.
"""

from __future__ import annotations

import argparse
import json
import sys

from hrisafe.commands import add_out_arguments, print_json_record
from hrisafe.thesis import EXPERIMENT_NAMES


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out_arguments(parser, "a new runs/reproduce/<experiments>-<UTC time>")
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        help=f"run only these experiments (of: {', '.join(EXPERIMENT_NAMES)}); runs they "
        "depend on are run too",
    )
    parser.add_argument(
        "--workers", type=int, metavar="N", help="worker processes (default: the CPU count)"
    )
    parser.add_argument(
        "--quick", action="store_true", help="shortened runs (for tests; numbers differ)"
    )
    parser.add_argument(
        "--json", action="store_true", help="print reproduce.json on stdout (no progress)"
    )


def run(args: argparse.Namespace) -> int:
    from hrisafe.errors import require_integer
    from hrisafe.io import make_out_dir, resolve_out_dir
    from hrisafe.thesis.runner import check_only, reproduce

    check_only(args.only)  # bad names fail before a folder is chosen
    if args.workers is not None:
        require_integer("--workers", args.workers, lower=1)
    name = "+".join(args.only) if args.only else "all"
    out = resolve_out_dir(args.out, command="reproduce", name=name, overwrite=args.overwrite)
    out = make_out_dir(out, overwrite=args.overwrite)  # this call's own, empty folder
    result = reproduce(
        out, args.only, workers=args.workers, quick=args.quick, progress=not args.json
    )
    if args.json:
        record = json.loads(result.paths["json"].read_text(encoding="utf-8"))
        print_json_record(record, out)
    else:
        for r in result.reports:
            agree = sum(1 for c in r.comparisons if c.agree is True)
            disagree = sum(1 for c in r.comparisons if c.agree is False)
            checks = sum(1 for c in r.checks if c.passed)
            print(
                f"{r.name:<13} {agree} agree, {disagree} disagree; closed-form checks "
                f"{checks}/{len(r.checks)} passed"
            )
        print(
            f"{result.runs} runs ({result.failed_runs} failed), {result.wall_time_s:.0f} s; "
            f"wrote {result.paths['markdown']}"
        )
    if result.failed_runs:
        print(
            f"hrisafe reproduce: {result.failed_runs} run(s) failed or diverged; see the CSVs",
            file=sys.stderr,
        )
        return 1
    return 0
