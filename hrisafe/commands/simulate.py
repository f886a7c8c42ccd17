"""``hrisafe simulate SCENARIO [--config FILE] [--set key=value ...] [--out DIR] [--overwrite]
[--force] [--json] [--replay]``: simulate a scenario in Drake and write its run folder.

The folder (default a new ``runs/simulate/<scenario>-<UTC time>``; an explicit ``--out`` must be
new or empty unless ``--overwrite``, see :mod:`hrisafe.io`) gets the resolved ``scenario.yaml``,
``log.npz`` and ``log.csv`` of every logged signal, ``summary.json``, PNG plots and, with
``--replay``, a self-contained Meshcat ``replay.html``. It is written atomically: bad input
(unknown scenario, key or region, a wrong vector length, NaN, a goal beyond the 902 mm reach,
an unreachable start, a duration above 120 s without ``--force``) is a one-line error with exit
code 2 and nothing written.

The run's verdict is :func:`hrisafe.assess`'s (its run checks: finished, the body-region force
within the limit, the stop threshold below it, no missed stop, body and contact forces
consistent, no sustained oscillation, ISO/TS 15066 per contact episode), printed with the checks
that failed and written to ``assessment.json`` in the folder.

Exit codes: 0 the verdict is PASS; 1 it is FAIL, or the simulation diverged or failed (the folder
keeps the log up to that moment and the summary says what left which bound when); 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys

from hrisafe.commands import (
    add_force_argument,
    add_out_arguments,
    add_set_argument,
    print_json_record,
)

#: The run leaves nothing behind it (the plot helpers have ended, every file is closed), so the
#: program may end without the interpreter's teardown (:func:`hrisafe.cli.program`).
EXIT_AT_ONCE = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario", help="built-in scenario name (see `hrisafe scenarios`) or a YAML file"
    )
    parser.add_argument("--config", metavar="FILE", help="YAML file merged over the scenario")
    add_set_argument(parser, "override a config key, e.g. --set admittance.damping=25 (repeatable)")
    add_out_arguments(parser, "a new runs/simulate/<scenario>-<UTC time>")
    add_force_argument(parser)
    parser.add_argument("--json", action="store_true", help="print summary.json to stdout only")
    parser.add_argument("--replay", action="store_true", help="also write a Meshcat replay.html")


def run(args: argparse.Namespace) -> int:
    from hrisafe.config import check_duration, load_scenario
    from hrisafe.diagrams.plot_helper import PlotHelper
    from hrisafe.io import resolve_out_dir

    cfg = load_scenario(args.scenario, args.config, args.overrides)
    check_duration(cfg, args.force)
    out = resolve_out_dir(args.out, command="simulate", name=cfg.name, overwrite=args.overwrite)
    # Started once the input is accepted, so that they import matplotlib on the other core
    # while this process builds and steps the diagram.
    with PlotHelper() as plots:
        return _run(args, cfg, out, plots)


def _run(args: argparse.Namespace, cfg, out, plots) -> int:
    from hrisafe.diagrams.simulate import run_scenario

    result = run_scenario(
        cfg,
        out_dir=out,
        progress=not args.json,
        replay=args.replay,
        overwrite=args.overwrite,
        plots=plots,
        assessment=run_verdict,
    )
    s = result.summary
    verdict = result.assessment
    if args.json:
        record = json.loads((result.out_dir / "summary.json").read_text(encoding="utf-8"))
        print_json_record(record, result.out_dir)
    else:
        print(_text_summary(s))
        for check in verdict.failures:
            print(f"FAIL  {check.what}")
        print(
            f"verdict: {verdict.verdict} ({len(verdict.failures)} of "
            f"{sum(c.passed is not None for c in verdict.checks)} checks failed; "
            "assessment.json lists every check)"
        )
        print(f"wrote {result.out_dir}")
    if not result.finished:
        print(f"hrisafe simulate: {s['message']}", file=sys.stderr)
        return 1
    if not verdict.passed:
        print(f"hrisafe simulate: verdict {verdict.reason()}", file=sys.stderr)
        return 1
    return 0


def run_verdict(result):
    """The run's verdict: :func:`hrisafe.analysis.assessment.assess` of its evidence."""
    from hrisafe.analysis.assessment import assess
    from hrisafe.analysis.run_checks import RunEvidence

    return assess(runs=[RunEvidence.from_run(result, in_design=False)])


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _timed(value, time_s) -> str | None:
    """``value at t s`` (or None)."""
    if value is None:
        return None
    return f"{_fmt(value)}" + (f" at {time_s:.3f} s" if time_s is not None else "")


def _region_text(s: dict) -> str | None:
    """The body region the tool meets; with a region schedule, also the regions whose gains the
    loop switched between (the force limit and the checks are the region met's)."""
    if s.get("body_region") is None:
        return None
    text = f"{s['body_region']} ({s.get('body_region_table')})"
    regions = s.get("schedule_regions")
    if regions and len(regions) > 1:
        text += f"; gains scheduled over {', '.join(regions)}"
    return text


def _limit_text(s: dict) -> str | None:
    if s.get("force_limit_N") is None and s.get("force_limit_source") is None:
        return None
    return f"{_fmt(s.get('force_limit_N'))} ({s.get('force_limit_source')})"


def _stop_text(s: dict) -> str | None:
    """When the arm stopped; with the stop disabled, when the latch tripped instead."""
    if s["stopped"]:
        return f"{s['stop_time_s']:.3f}"
    if s.get("stop_latched") and not s.get("stop_enabled", True):
        return f"- (stop disabled; the latch tripped at {s['stop_latch_time_s']:.3f} s)"
    return None


def _within_text(s: dict):
    if s["within_force_limit"] is None and (s.get("diverged") or s.get("failed")):
        return "not judged: the run " + ("diverged" if s.get("diverged") else "failed")
    return s["within_force_limit"]


def _oscillation_text(s: dict) -> str:
    if not s.get("sustained_oscillation"):
        return "no"
    how = "" if s.get("oscillation_resolved_in_log") else ", faster than the log resolves"
    return (
        f"YES: joint {s.get('oscillation_joint')}, "
        f"{_fmt(s.get('oscillation_amplitude_rad_s'))} rad/s{how}"
    )


def _isolated_text(s: dict) -> str:
    if s.get("isolated_part") is None:
        return "no joint's residual above its threshold"
    return f"{s['isolated_part']}, {_fmt(s.get('isolated_force_N'))} N"


def _text_summary(s: dict) -> str:
    rows = [
        ("scenario", s["scenario"]),
        ("simulated / wall [s]", f"{s['sim_time_s']:.3f} / {s['wall_time_s']:.2f}"),
        ("realtime factor", s["realtime_factor"]),
        ("final position [m]", s["final_position_m"]),
        ("final position error [m]", s["final_position_error_m"]),
        ("max tracking error [m]", s["max_tracking_error_m"]),
        ("max admittance deviation [m]", s["max_admittance_deviation_m"]),
        ("settling time [s]", s["settling_time_s"]),
        ("peak contact force [N]", s["peak_contact_force_N"]),  # body + push, as vectors
        ("peak estimated force [N]", s["peak_estimated_force_N"]),
        ("contact type", s["contact_type"]),
        ("stopped at [s]", _stop_text(s)),
        ("stop threshold [N]", s["stop_threshold_N"]),
        ("body region", _region_text(s)),
        (
            "peak body force [N]",
            _timed(s.get("peak_body_force_N"), s.get("peak_body_force_time_s")),
        ),
        ("  at the impact [N]", _timed(s.get("impact_peak_body_force_N"), s.get("impact_time_s"))),
        (
            "  after the impact [N]",
            _timed(s.get("after_impact_peak_body_force_N"), s.get("after_impact_peak_time_s")),
        ),
        ("  at the end [N]", s.get("final_body_force_N")),
        ("force limit [N]", _limit_text(s)),
        ("within the force limit", _within_text(s)),
        ("sustained oscillation", _oscillation_text(s)),
    ]
    if s.get("contact_part") not in (None, "tool"):
        rows[14:14] = [
            ("met by", s["contact_part"]),
            ("isolated (residual) at peak", _isolated_text(s)),
        ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {_fmt(v)}" for k, v in rows)
