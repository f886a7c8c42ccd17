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
#: Grid points resolved and checked before the plan is printed: a larger grid prints its plan
#: first, then checks its points.
RESOLVE_QUIETLY = 100
#: Time to resolve and check one grid point's config [s]. ASSUMPTION: measured, 1000 points of
#: static_push took 43 s on a two-core machine.
RESOLVE_S = 0.043


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario",
        nargs="?",
        help="built-in scenario name or scenario YAML file (with --resume DIR and no --grid: "
        "taken from DIR)",
    )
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
        "and run only the missing ones; without --grid its scenario, --config, --set and grid "
        "are DIR's",
    )
    add_force_argument(parser, runs=True)
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the result table as JSON on stdout (no progress bar)",
    )


def run(args: argparse.Namespace) -> int:
    from hrisafe.analysis.batch.grid import resolve_points
    from hrisafe.analysis.sweep import SweepInterrupted, run_sweep
    from hrisafe.config import check_duration
    from hrisafe.errors import ConfigError, require_integer

    if not args.grid and args.resume is not None:
        _take_request(args)
    if args.scenario is None:
        raise ConfigError("a sweep needs a SCENARIO (or --resume DIR of an earlier sweep)")
    if not args.grid:
        raise ConfigError("a sweep needs at least one --grid KEY=VALUES; got none")
    if args.workers is not None:
        require_integer("--workers", args.workers, lower=1)
    plan = _plan(args)
    plan.check_size(args.force)
    if plan.runs > RESOLVE_QUIETLY:  # checking every point takes a while: say the plan first
        print(plan.text(), file=sys.stderr, flush=True)
        print(
            f"hrisafe sweep: checking the {plan.runs} points' configs before the first runs "
            f"(about {plan.runs * RESOLVE_S:.0f} s)",
            file=sys.stderr,
            flush=True,
        )
    points = resolve_points(
        args.scenario, args.grid, config_file=args.config, overrides=args.overrides
    )
    for point in points:
        check_duration(point.config, args.force)
    if args.scheduler is not None:  # an unreachable one before the folder is made
        from hrisafe.analysis.batch.workers import check_scheduler

        check_scheduler(args.scheduler)
    out = _out_dir(args)
    if args.resume is not None:  # another sweep's folder: refused before the plan is said
        from hrisafe.analysis.batch.journal import check_resumable
        from hrisafe.analysis.sweep import JOURNAL_NAME

        check_resumable(out / JOURNAL_NAME, {p.key for p in points})
    if plan.runs <= RESOLVE_QUIETLY:  # every input checked: bad input stays one line
        print(plan.text(), file=sys.stderr, flush=True)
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


def _take_request(args: argparse.Namespace) -> None:
    """``--resume DIR`` without ``--grid``: the scenario, config file, overrides and grid of
    DIR's request (those given on the command line must be the same)."""
    from hrisafe.analysis.sweep import read_request
    from hrisafe.errors import ConfigError

    request = read_request(args.resume)
    for flag, given, held in (
        ("SCENARIO", args.scenario, request["scenario"]),
        ("--config", args.config, request["config_file"]),
    ):
        if given is not None and Path(given).resolve() != Path(held).resolve() and given != held:
            raise ConfigError(
                f"--resume {args.resume!r} is a sweep of {flag} {held!r}, not {given!r}; drop "
                f"{flag} (it is taken from the folder) or give --grid"
            )
    if args.overrides and list(args.overrides) != list(request["overrides"]):
        raise ConfigError(
            f"--resume {args.resume!r} was run with --set {request['overrides']}; drop --set "
            "(it is taken from the folder) or give --grid"
        )
    args.scenario, args.config = request["scenario"], request["config_file"]
    args.overrides = list(request["overrides"])
    args.grid = request["grid"]


def _plan(args: argparse.Namespace):
    """The sweep's :class:`~hrisafe.analysis.batch.plan.Plan`, from the grid's sizes and the
    base scenario's duration (no point resolved yet: a large grid takes a while to check)."""
    import math

    from hrisafe.analysis.batch.grid import normalize_grid
    from hrisafe.analysis.batch.plan import Plan
    from hrisafe.config import load_scenario
    from hrisafe.errors import HrisafeError
    from hrisafe.processes import check_workers

    grid = normalize_grid(args.grid)
    sizes = [len(values) for values in grid.values()]
    runs = math.prod(sizes)
    try:
        base = load_scenario(args.scenario, args.config, args.overrides).duration
    except HrisafeError:  # a grid key may be what makes the base valid: known per point
        base = None
    if "duration" in grid:
        per_value = [v for v, _text in grid["duration"]]
        simulated = sum(float(v) for v in per_value) * runs / len(per_value)
    else:
        simulated = None if base is None else base * runs
    shape = " x ".join(str(n) for n in sizes)
    what = f"{shape} grid point(s) of {args.scenario}"
    if args.resume is not None:
        # What is left: the journal's finished points are kept, not run again.
        finished = min(_finished_points(Path(args.resume)), runs)
        what += f", {finished} finished in the journal and kept"
        if simulated is not None and runs:
            simulated *= (runs - finished) / runs
        runs -= finished
    workers = None if args.scheduler is not None else check_workers(args.workers)
    return Plan("sweep", runs, what, simulated, workers)


def _finished_points(folder: Path) -> int:
    """Distinct points the sweep journal in ``folder`` holds without an error (0: none)."""
    from hrisafe.analysis.batch.journal import finished_records
    from hrisafe.analysis.sweep import JOURNAL_NAME

    return len(finished_records(folder / JOURNAL_NAME))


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
