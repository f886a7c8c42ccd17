"""``hrisafe optimize --schedule [--regions NAME,...|--all] [--table NAME]``: a gain schedule.

Designs (B, K, stop threshold) for each region (every region of the table with ``--all`` or
without ``--regions``) for the same task (``--speed``, ``--law``, ``--force-limit`` as for one
design), certifies switching between them and writes the schedule folder
(:mod:`hrisafe.optimization.schedule.schedule_io`): ``schedule.json`` (what ``--json`` prints),
``schedule.yaml`` and ``regions/<region>/`` (one design folder per designed region). Regions
the table does not permit contact with, or whose limits no gains meet, are listed with the
reason and fall back to a protective stop. The designs are not run in Drake here: ``hrisafe
verify`` runs a campaign of the schedule.

Exit codes: 0 PASS; 1 FAIL (the reason is printed; everything is written); 2 bad input.
"""

from __future__ import annotations

import argparse
import sys


def check_arguments(args: argparse.Namespace) -> None:
    """Flags that only make sense with or without ``--schedule`` (ParameterError)."""
    from hrisafe.errors import ParameterError

    if not args.schedule:
        for flag, value in (("--regions", args.regions), ("--all", args.all)):
            if value:
                raise ParameterError(f"{flag} needs --schedule (one design takes --region)")
        return
    if args.region is not None:
        raise ParameterError("--schedule takes --regions NAME,... or --all, not --region")
    for flag, value in (("--fronts", args.fronts), ("--neighbours", args.neighbours)):
        if value:  # it would be ignored: a schedule's designs are not re-solved or run here
            raise ParameterError(f"{flag} studies one design; --schedule does not take it")
    if args.regions is not None and args.all:
        raise ParameterError("--regions and --all exclude each other; got both")


def schedule_regions(args: argparse.Namespace):
    """The regions of the command line (canonical names), or None for every region."""
    from hrisafe.errors import ParameterError
    from hrisafe.optimization.schedule.schedule import schedule_regions as resolve

    if args.regions is None or args.all:
        return None
    names = [n.strip() for n in args.regions.split(",") if n.strip()]
    if not names:
        raise ParameterError(f"--regions must name at least one region; got {args.regions!r}")
    return resolve(args.table, names)


def run(args: argparse.Namespace, table: str) -> int:
    from hrisafe.commands import check_task_arguments, finish
    from hrisafe.errors import UnknownNameError
    from hrisafe.io import atomic_folder, resolve_out_dir
    from hrisafe.models.body_regions import TABLES
    from hrisafe.optimization.schedule.schedule import design_schedule
    from hrisafe.optimization.schedule.schedule_io import write_schedule_files

    if table not in TABLES:
        raise UnknownNameError("--table", table, TABLES)
    args.table = table
    regions = schedule_regions(args)
    check_task_arguments(args)
    out = resolve_out_dir(
        args.out, command="optimize", name=f"schedule-{table}", overwrite=args.overwrite
    )

    def say(message: str) -> None:
        if not args.json:
            print(f"hrisafe optimize --schedule: {message}", file=sys.stderr, flush=True)

    schedule = design_schedule(
        regions,
        table,
        force_limit=args.force_limit,
        speed=args.speed,
        law=args.law,
        progress=say,
    )
    with atomic_folder(out, overwrite=args.overwrite) as tmp:
        text = write_schedule_files(tmp, schedule)
    return finish(text, out / "schedule.json", args.json, summary_text, "optimize --schedule")


def summary_text(record: dict) -> str:
    """The schedule as a table, then the fallback, the switching certificate and the verdict."""
    rows = [("region", "K [N/m]", "B [N s/m]", "stop [N]", "limits [N]", "verdict")]
    for e in record["regions"]:
        if e.get("record") is None:
            rows.append((e["region"], "-", "-", "-", "-", f"{e['action']} ({e['status']})"))
            continue
        g, lim = e["gains"], e["force_limits_N"]
        stop = e["stop_threshold_N"]
        rows.append(
            (
                e["region"],
                f"{g['stiffness'][1]:.1f}",
                f"{g['damping'][1]:.2f}",
                "-" if stop is None else f"{stop:.2f}",
                f"{lim['clamping']:g} / {lim['collision']:g}",
                e["assessment"]["verdict"]
                + (" (see below)" if e["assessment"]["qualifiers"] else ""),
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    # A region's qualifiers (what its PASS does not cover) in full, under the table.
    lines += [
        f"{e['region']}: {e['assessment']['reason']}"
        for e in record["regions"]
        if e.get("record") is not None and e["assessment"]["qualifiers"]
    ]
    sw = record["switching"]
    lines += [
        f"fallback (uncertain or stale perception): {record['conservative']['why']}",
        "switching: " + ("-" if sw is None else f"{sw['kind']}; {sw['detail']}"),
        f"verdict: {record['assessment']['reason']}",
    ]
    return "\n".join(lines)
