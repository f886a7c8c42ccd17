"""``hrisafe sweep``: run a scenario over the Cartesian product of config value grids.

Example::

    hrisafe sweep static_push --grid admittance.stiffness=50,150,300,750,3000 \\
        --grid admittance.damping=25,250 --set duration=4 --workers 2 --out runs/sweep_k_b

Writes ``rows.jsonl`` (journal), ``results.csv`` (+ ``results.parquet`` with pyarrow),
``plot_<metric>.png``, ``sweep.json`` and ``scenario.yaml`` into ``--out`` (default a new
``runs/sweep/<scenario>-<UTC time>``; an explicit one must be new or empty unless
``--overwrite``, see :mod:`hrisafe.io`), or into the earlier sweep folder named by ``--resume DIR``
(its finished points are kept, the rest run). See :mod:`hrisafe.analysis.sweep` for the grid
syntax and the table's encoding. Every point is resolved and checked before a folder is touched.
Exit codes: 0 every point ran, 1 some points failed (their ``error`` cell says why), 2 bad input
(nothing run), 130 interrupted (finished points kept; continue with ``--resume DIR``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hrisafe.commands import add_force_argument, add_out_arguments, add_set_argument

NAME = "sweep"
HELP = "run a scenario over a grid of config values"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="built-in scenario name or scenario YAML file")
    parser.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=VALUES",
        help="a config key and its values, separated by ',' or ';' outside brackets, each a "
        "YAML value: admittance.stiffness=50,150,3000 or 'admittance.stiffness=[50,50,300];"
        "[150,150,600]' (a bracketed item is one vector value; a scalar is repeated on every "
        "axis). Repeat for more keys: the sweep runs their Cartesian product",
    )
    add_set_argument(parser, "override a config value at every point (dotted key, YAML value)")
    parser.add_argument("--config", metavar="FILE", help="YAML merged on top of the scenario")
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes (default: the machine's CPU count)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask distributed cluster at ADDRESS (tcp://host:8786); "
        "needs the 'dask' extra; --workers is then ignored",
    )
    add_out_arguments(parser, "a new runs/sweep/<scenario>-<UTC time>")
    parser.add_argument(
        "--resume",
        metavar="DIR",
        help="continue the sweep in DIR (an earlier --out): keep the points in DIR/rows.jsonl "
        "and run only the missing ones",
    )
    add_force_argument(parser)
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the result table as JSON on stdout (no progress bar)",
    )


def run(args: argparse.Namespace) -> int:
    from hrisafe.analysis.sweep import SweepInterrupted, resolve_points, run_sweep
    from hrisafe.config import check_duration
    from hrisafe.errors import ConfigError, require_integer

    if not args.grid:
        raise ConfigError("a sweep needs at least one --grid KEY=VALUES; got none")
    if args.workers is not None:
        require_integer("--workers", args.workers, lower=1)
    points = resolve_points(
        args.scenario, args.grid, config_file=args.config, overrides=args.overrides
    )
    for point in points:
        check_duration(point.config, args.force)
    if args.scheduler is not None:  # an unreachable one before the folder is made
        from hrisafe.analysis.batch.workers import check_scheduler

        check_scheduler(args.scheduler)
    out = _out_dir(args)
    try:
        result = run_sweep(
            args.scenario,
            args.grid,
            config_file=args.config,
            overrides=args.overrides,
            workers=args.workers,
            scheduler=args.scheduler,
            out_dir=out,
            resume=args.resume is not None,
            progress=not args.json,
        )
    except SweepInterrupted as stop:
        print(f"hrisafe sweep: {stop}", file=sys.stderr)
        raise
    if args.json:
        doc = {
            "scenario": args.scenario,
            "out_dir": str(out),
            "points": len(result.rows),
            "ran": result.ran,
            "reused": result.reused,
            "failed": result.failed,
            "columns": result.columns,
            "rows": result.rows,
            "paths": {name: str(path) for name, path in result.paths.items()},
        }
        print(json.dumps(doc, indent=2, allow_nan=False))
    else:
        print(
            f"sweep {args.scenario}: {len(result.rows)} points ({result.ran} run, "
            f"{result.reused} from the journal, {result.failed} failed) -> {result.paths['csv']}"
        )
    if result.failed:
        print(
            f"hrisafe sweep: {result.failed} point(s) failed; see the error column of "
            f"{result.paths['csv']}",
            file=sys.stderr,
        )
        return 1
    return 0


def _out_dir(args: argparse.Namespace) -> Path:
    """The sweep's folder: the one ``--resume`` names, or this call's new one."""
    from hrisafe.errors import ConfigError
    from hrisafe.io import check_writable, make_out_dir, resolve_out_dir

    if args.resume is not None:
        if args.out is not None or args.overwrite:
            raise ConfigError("--resume DIR names the sweep to continue; drop --out/--overwrite")
        path = Path(args.resume)
        if not (path / "rows.jsonl").is_file():
            raise ConfigError(f"--resume {args.resume!r} is not a sweep folder (no rows.jsonl)")
        check_writable(path / "rows.jsonl", flag="--resume")
        return path
    name = Path(args.scenario).stem
    out = resolve_out_dir(args.out, command="sweep", name=name, overwrite=args.overwrite)
    return make_out_dir(out, overwrite=True) if args.overwrite else out
