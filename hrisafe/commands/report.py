"""``hrisafe report``: a PDF report of a gain design, its confirmation runs, its campaign and run
folders; ``--design SCHEDULE_DIR`` reports a gain schedule
(:mod:`hrisafe.reports.schedule_pages`). Flags: ``hrisafe report --help`` and docs/commands.md;
the pages: docs/outputs.md, section "The report". Example::

    hrisafe optimize --out runs/design
    hrisafe report --design runs/design --out runs/design/report.pdf
    hrisafe report --run runs/clamping-20260101-120000 --scenario collision --out collision.pdf

* ``--design``: a folder of ``hrisafe optimize --out`` (or its ``design.json``), with its
  confirmation runs (``DIR/runs/<scenario>/``).
* ``--campaign DIR``: a folder of ``hrisafe verify --out``; without it, the design folder's own
  ``campaign/`` when it holds one. Its checks join the verdict and its pages are added.
* ``--scenario NAME`` (repeatable): simulate the scenario (with the design's ``design.yaml``
  merged over it when ``--design`` is given) into ``<out stem>-runs/<name>/`` beside the PDF.
* ``--run DIR`` (repeatable): include an existing run folder.

Every input is read and checked before anything is simulated or written. The PDF (default a new
``runs/report/<name>-<UTC time>/report.pdf``) is written atomically under the rules of
:mod:`hrisafe.io`. Prints the PDF's path, page count and verdict.

Exit codes, as ``optimize`` and ``verify`` give them for the same files: 0 the verdict is PASS;
1 it is FAIL, or a requested simulation diverged (the PDF is still written and says why); 2 bad
input, such as a missing or corrupt file (one line, no PDF).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from hrisafe.commands import add_force_argument, add_out_arguments, say_verdict, worst_exit

NAME = "report"
HELP = "build a PDF report"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--design",
        metavar="DIR_OR_JSON",
        help="design folder of `hrisafe optimize --out` (or its design.json); its runs are "
        "included",
    )
    parser.add_argument(
        "--campaign",
        metavar="DIR",
        help="campaign folder of `hrisafe verify --out` (default: the design folder's "
        "campaign/ when it has one)",
    )
    parser.add_argument(
        "--scenario",
        dest="scenarios",
        action="append",
        default=[],
        metavar="NAME",
        help="simulate this scenario (with the design's config when --design is given) into a "
        "run folder beside the PDF and include it (repeatable)",
    )
    parser.add_argument(
        "--run",
        dest="runs",
        action="append",
        default=[],
        metavar="RUN_DIR",
        help="include an existing run folder (repeatable)",
    )
    add_out_arguments(parser, "a new runs/report/<name>-<UTC time>/report.pdf", metavar="FILE")
    add_force_argument(parser)


def _out_file(args: argparse.Namespace) -> Path:
    """The PDF path: ``--out`` checked, or ``report.pdf`` in a new folder named after the input."""
    from hrisafe.errors import ConfigError
    from hrisafe.io import check_out_file, new_out_dir

    if args.out is None:
        first = args.design or next(iter(args.runs + args.scenarios), "report")
        name = Path(first).stem if Path(first).suffix else Path(first).name
        return check_out_file(new_out_dir("report", name or "report") / "report.pdf")
    path = Path(args.out)
    if path.suffix.lower() != ".pdf":
        raise ConfigError(f"--out must name a .pdf file; got {args.out!r}")
    return check_out_file(path, overwrite=args.overwrite)


def _load_scenarios(names, design):
    """Resolve every ``--scenario`` before anything runs (bad names fail here)."""
    from hrisafe.config import load_scenario
    from hrisafe.errors import ConfigError, HrisafeError

    config_file = None if design is None else design.path / "design.yaml"
    configs = []
    for name in dict.fromkeys(names):  # each name once, in order
        try:
            configs.append(load_scenario(name, config_file))
        except HrisafeError as err:
            raise ConfigError(f"--scenario {name!r}: {err}") from None
    return configs


def _campaign(path, design):
    """The campaign folder of ``--campaign``, else the design folder's own, else None."""
    from hrisafe.reports.campaign_page import find_campaign, load_campaign

    if path is not None:
        return load_campaign(path)
    found = None if design is None else find_campaign(design.path)
    return None if found is None else load_campaign(found, what="--design campaign")


def run_dir_for(out: Path, name: str) -> Path:
    """Run folder of ``--scenario name`` for the PDF ``out``: ``<out stem>-runs/<name>``."""
    return out.with_name(f"{out.stem}-runs") / Path(name).stem


def _command_line(args: argparse.Namespace) -> str:
    """The command as the options were understood (for the report's title page)."""
    parts = ["hrisafe", "report"]
    if args.design is not None:
        parts += ["--design", args.design]
    if args.campaign is not None:
        parts += ["--campaign", args.campaign]
    for name in args.scenarios:
        parts += ["--scenario", name]
    for path in args.runs:
        parts += ["--run", path]
    if args.out is not None:
        parts += ["--out", args.out]
    return shlex.join(parts)


def run(args: argparse.Namespace) -> int:
    from hrisafe.analysis.assessment import Assessment
    from hrisafe.errors import ConfigError
    from hrisafe.optimization.design.design_io import load_design
    from hrisafe.optimization.schedule.schedule_io import is_schedule_folder
    from hrisafe.reports.inputs import load_run
    from hrisafe.reports.report import build_report

    if args.design is None and not args.scenarios and not args.runs:
        raise ConfigError("nothing to report: give --design, --scenario or --run")
    if args.design is not None and is_schedule_folder(args.design):
        return _schedule_report(args)
    design = None if args.design is None else load_design(args.design)
    campaign = _campaign(args.campaign, design)
    runs = []
    seen = set()
    if design is not None:
        for path in design.run_dirs:
            runs.append(load_run(path, what=f"--design run {path.name!r}"))
            seen.add(path.resolve())
    for path in args.runs:
        if Path(path).resolve() in seen:
            continue
        runs.append(load_run(path))
        seen.add(Path(path).resolve())
    configs = _load_scenarios(args.scenarios, design)
    out = _out_file(args)  # inputs first, then the output: all before anything is written
    diverged = False
    if configs:
        from hrisafe.config import check_duration
        from hrisafe.diagrams.simulate import run_scenario
        from hrisafe.io import check_out_dir

        for cfg in configs:
            check_duration(cfg, args.force)
            check_out_dir(run_dir_for(out, cfg.name), overwrite=args.overwrite, flag="run folder")
        for cfg in configs:
            folder = run_dir_for(out, cfg.name)
            print(f"simulating {cfg.name} ({cfg.duration:g} s) into {folder}", file=sys.stderr)
            result = run_scenario(cfg, out_dir=folder, progress=True, overwrite=args.overwrite)
            diverged |= not result.finished
            if folder.resolve() not in seen:
                runs.append(load_run(folder, what=f"--scenario {cfg.name!r}"))
                seen.add(folder.resolve())
    command = _command_line(args)
    if args.overwrite:
        from hrisafe.io import move_aside

        move_aside(out)  # an earlier PDF is kept as <name>.old-<time>
    result = build_report(out, design, runs, campaign=campaign, command=command)
    print(f"wrote {result.path} ({result.pages} pages); verdict {result.verdict}")
    code = say_verdict("report", Assessment(result.passed, result.checks), result.path)
    return worst_exit(1 if diverged else 0, code)


def _schedule_report(args: argparse.Namespace) -> int:
    """The report of a schedule folder (:mod:`hrisafe.reports.schedule_pages`)."""
    from hrisafe.errors import ConfigError
    from hrisafe.optimization.schedule.schedule_io import load_schedule
    from hrisafe.reports.campaign_page import load_campaign
    from hrisafe.reports.schedule_pages import build_schedule_report

    if args.scenarios or args.runs:
        raise ConfigError("a schedule's report takes --campaign, not --scenario or --run")
    folder = Path(args.design)
    record = load_schedule(folder, what="--design")
    campaign = None if args.campaign is None else load_campaign(args.campaign)
    out = _out_file(args)
    if args.overwrite:
        from hrisafe.io import move_aside

        move_aside(out)
    pages, verdict = build_schedule_report(
        out, folder, record, campaign, command=_command_line(args)
    )
    print(f"wrote {out} ({pages} pages); verdict {verdict.verdict}")
    return say_verdict("report", verdict, out)
