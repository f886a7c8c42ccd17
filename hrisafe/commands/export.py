"""``hrisafe export DESIGN_DIR [--format ros2-admittance|yaml|json] [--out FILE|-] [--overwrite]``:
the gains where integrators use them (a schedule folder of ``optimize --schedule`` too).

``ros2-admittance`` (default) writes a controller_manager parameter file for ros2_controllers'
``admittance_controller`` on the Gen3
(:func:`hrisafe.optimization.design.design_export.ros2_parameters`)
with a comment block naming the design, its verdict and what ROS's controller does differently
from the loop hrisafe confirmed; ``yaml`` and ``json`` give the plain design
(:func:`~hrisafe.optimization.design.design_export.plain_design`). The text goes to a new folder
``runs/export/<design>-<UTC time>/`` (the file named by
:data:`~hrisafe.optimization.design.design_export.EXPORT_FILES`), to ``--out FILE`` (written
atomically; an existing file is refused, or moved aside with ``--overwrite``: the policy of
:mod:`hrisafe.io`), or to stdout with ``--out -``.

The verdict the file states is the folder's as ``hrisafe report --design DIR`` gives it (the one
assessment over design.json, design.yaml, the confirmation runs and the folder's ``campaign/``),
not the one design.json recorded when optimize wrote it: a design.yaml edited since, or a
campaign that found a violation, fails it.

Exit codes: 0 written, verdict PASS; 1 written, verdict FAIL (the reason on stderr: gains that
failed their checks are not gains to put on a robot near a person); 2 bad input (a folder that
is not a design folder, an unknown format, an existing ``--out``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from hrisafe.commands import add_out_arguments, say_verdict


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "design", metavar="DESIGN_DIR", help="folder of `hrisafe optimize --out` (or --schedule)"
    )
    parser.add_argument(
        "--format",
        default="ros2-admittance",
        help="ros2-admittance (a ros2_controllers admittance_controller parameter file), yaml or "
        "json (the plain design); default ros2-admittance",
    )
    add_out_arguments(
        parser, "a new runs/export/<design>-<UTC time>/ folder; '-': stdout", metavar="FILE"
    )


@dataclasses.dataclass
class Export:
    """What ``hrisafe export`` writes: the text, and the verdict it states (an
    :class:`~hrisafe.analysis.assessment.Assessment`)."""

    text: str
    verdict: object


def run(args: argparse.Namespace) -> int:
    from hrisafe.errors import ConfigError, UnknownNameError
    from hrisafe.io import check_out_file, move_aside, new_out_dir, write_text
    from hrisafe.optimization.design.design_export import EXPORT_FILES, EXPORT_FORMATS

    if args.format not in EXPORT_FORMATS:
        raise UnknownNameError("--format", args.format, EXPORT_FORMATS)
    to_stdout = args.out == "-"
    if to_stdout and args.overwrite:
        raise ConfigError("--out - writes to stdout; drop --overwrite")
    if args.out is None:
        name = Path(args.design).resolve().name
        out = check_out_file(new_out_dir("export", name) / EXPORT_FILES[args.format])
    elif not to_stdout:
        out = check_out_file(args.out, overwrite=args.overwrite)
    export = _export(args.design, args.format)
    if to_stdout:
        sys.stdout.write(export.text)
    else:
        if args.overwrite:
            move_aside(out)  # an earlier file is kept as <name>.old-<time>
        write_text(out, export.text)
        print(f"wrote {out}")
    return say_verdict("export", export.verdict, Path(args.design))


def _export(folder: str, fmt: str) -> Export:
    """The export of a design folder, or of a schedule folder (``schedule.json``)."""
    from hrisafe.analysis.assessment import assess
    from hrisafe.optimization.design.design_export import export_design, export_schedule
    from hrisafe.optimization.design.design_io import load_design
    from hrisafe.optimization.schedule.schedule_io import is_schedule_folder, load_schedule

    if not is_schedule_folder(folder):
        from hrisafe.reports.campaign_page import find_campaign

        design = load_design(folder, what="DESIGN_DIR")
        campaign = find_campaign(design.path)
        verdict = _folder_verdict(design, campaign)
        return Export(export_design(design, fmt, verdict.verdict, campaign is not None), verdict)
    record = load_schedule(folder, what="DESIGN_DIR")
    name = Path(folder).resolve().name
    region = record["conservative"]["region"]
    fallback = None
    if region is not None and fmt == "ros2-admittance":
        fallback = load_design(Path(folder) / "regions" / region, what="DESIGN_DIR")
    return Export(export_schedule(record, name, fallback, fmt), assess(record))


def _folder_verdict(design, found: Path | None):
    """The verdict ``hrisafe report --design DIR`` gives the design folder: design.json,
    design.yaml, its confirmation runs and its campaign folder ``found`` (None: none)."""
    from hrisafe.reports.campaign_page import load_campaign
    from hrisafe.reports.inputs import load_run
    from hrisafe.reports.report import assess_folders

    runs = [load_run(p, what=f"DESIGN_DIR run {p.name!r}") for p in design.run_dirs]
    campaign = None if found is None else load_campaign(found, what="DESIGN_DIR campaign").summary
    return assess_folders(design, runs, campaign=campaign)
