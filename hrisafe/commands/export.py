"""``hrisafe export DESIGN_DIR [--format ros2-admittance|yaml|json] [--out FILE] [--overwrite]``:
the gains where integrators use them.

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
    from hrisafe.optimization.design_export import EXPORT_FORMATS, export_design
    from hrisafe.optimization.design_io import load_design

    if args.format not in EXPORT_FORMATS:
        raise UnknownNameError("--format", args.format, EXPORT_FORMATS)
    out = None if args.out is None else check_out_file(args.out, overwrite=args.overwrite)
    text = export_design(load_design(args.design, what="DESIGN_DIR"), args.format)
    if out is None:
        sys.stdout.write(text)
    else:
        if args.overwrite:
            move_aside(out)  # an earlier file is kept as <name>.old-<time>
        write_text(out, text)
        print(f"wrote {out}")
    return 0
