"""``hrisafe export DESIGN_DIR [--format ros2-admittance|yaml|json] [--out FILE] [--overwrite]``:
the gains where integrators use them (a schedule folder of ``optimize --schedule`` too).

``ros2-admittance`` (default) writes the parameter file of ros2_controllers'
``admittance_controller`` (``admittance.selected_axes``, ``mass``, ``damping_ratio`` with
zeta = D / (2 sqrt(K M)), ``stiffness``; six entries each) with a comment block naming the
design, its verdict and what the file cannot carry (the stop threshold, the law); ``yaml`` and
``json`` give the plain design (:func:`hrisafe.optimization.design_export.plain_design`). The text
goes to stdout, or to ``--out FILE`` (written atomically; an existing file is refused, or moved
aside with ``--overwrite``: the policy of :mod:`hrisafe.io`).

Exit codes: 0 written; 2 bad input (a folder that is not a design folder, an unknown format, an
existing ``--out``).
"""

from __future__ import annotations

import argparse
import sys

from hrisafe.commands import add_out_arguments


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("design", metavar="DESIGN_DIR", help="folder of `hrisafe optimize --out`")
    parser.add_argument("--format", default="ros2-admittance", help="ros2-admittance, yaml or json")
    add_out_arguments(parser, "stdout", metavar="FILE")


def run(args: argparse.Namespace) -> int:
    from hrisafe.errors import UnknownNameError
    from hrisafe.io import check_out_file, move_aside, write_text
    from hrisafe.optimization.design_export import EXPORT_FORMATS

    if args.format not in EXPORT_FORMATS:
        raise UnknownNameError("--format", args.format, EXPORT_FORMATS)
    out = None if args.out is None else check_out_file(args.out, overwrite=args.overwrite)
    text = _export(args.design, args.format)
    if out is None:
        sys.stdout.write(text)
    else:
        if args.overwrite:
            move_aside(out)  # an earlier file is kept as <name>.old-<time>
        write_text(out, text)
        print(f"wrote {out}")
    return 0


def _export(folder: str, fmt: str) -> str:
    """The export text of a design folder, or of a schedule folder (``schedule.json``)."""
    from pathlib import Path

    from hrisafe.optimization.design_export import export_design, export_schedule
    from hrisafe.optimization.design_io import load_design
    from hrisafe.optimization.schedule_io import is_schedule_folder, load_schedule

    if not is_schedule_folder(folder):
        return export_design(load_design(folder, what="DESIGN_DIR"), fmt)
    record = load_schedule(folder, what="DESIGN_DIR")
    name = Path(folder).resolve().name
    region = record["conservative"]["region"]
    fallback = None
    if region is not None and fmt == "ros2-admittance":
        fallback = load_design(Path(folder) / "regions" / region, what="DESIGN_DIR")
    return export_schedule(record, name, fallback, fmt)
