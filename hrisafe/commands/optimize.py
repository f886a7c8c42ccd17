"""``hrisafe optimize``: design admittance gains under a contact-force limit and confirm them in the
full Drake scenarios; ``--schedule`` designs a gain schedule instead
(:mod:`hrisafe.commands.optimize_schedule`). Flags: ``hrisafe optimize --help`` and
docs/commands.md; the design folder's files: docs/outputs.md, section "The design folder".

The task is move_to_position at ``--speed`` [m/s] (default 3 cm/s, thesis section 6.2). With
neither ``--region`` nor ``--table`` the request is the thesis's own question, 35 N at the front
of the neck (``--table thesis_table_1 --region neck_front_larynx``, Table 1's row 1.4). The table
is ``iso_ts_15066`` unless given: naming a region never switches tables. A ``--table`` without
``--region`` takes that table's ``neck``. Without ``--force-limit`` [N] the limits are the
region's own: quasi-static for clamping, transient for collision (the quasi-static one where
the table permits no transient contact); ``--force-limit`` sets both.

The gains come from :func:`hrisafe.optimization.design.gain_design.design_gains`, the certificates
from :mod:`hrisafe.optimization.certificates`, the confirmation from
:func:`hrisafe.optimization.confirmation.confirm.confirm_design`; the verdict is
:func:`hrisafe.analysis.assessment.assess`'s over the design record and the confirmation runs.
A design that fails its own checks is not run in Drake.

Exit codes: 0 PASS; 1 FAIL (the reason printed, everything written); 2 bad input or an
infeasible request, such as a limit the body-region table does not permit (one line saying what
is feasible; nothing written).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from hrisafe.commands import add_out_arguments, check_task_arguments, finish
from hrisafe.defaults import SPEED
from hrisafe.io import atomic_folder
from hrisafe.models import body_regions

#: The question asked with neither --region nor --table: the thesis's, 35 N at the front of
#: the neck (its Table 1, row 1.4; section 6.2).
THESIS_TABLE = "thesis_table_1"
THESIS_REGION = "neck_front_larynx"
#: The region of a --table given without --region.
DEFAULT_REGION = "neck"
DEFAULT_TABLE = body_regions.DEFAULT_TABLE
DEFAULT_SPEED = SPEED  # [m/s] thesis section 6.2
#: Force limits of the Pareto front [N] (the design's own limit is added).
PARETO_LIMITS = (20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 70.0, 100.0)
#: Worker processes of the confirmation runs.
CONFIRM_WORKERS = 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = (
        "defaults: the thesis's question, 35 N at the front of the neck (--table\n"
        "thesis_table_1 --region neck_front_larynx, what hrisafe demo runs), 3 cm/s, the\n"
        "move_to_position task, law 'thesis'. --region alone uses iso_ts_15066; --table alone\n"
        "its neck (ISO/TS 15066 permits no transient contact with it: name a region).\n"
        "exit codes: 0 PASS; 1 FAIL (a failing check, printed; everything is written);\n"
        "2 bad input or an infeasible request (nothing written)."
    )
    parser.add_argument(
        "--region",
        metavar="NAME",
        help=f"body region the tool may meet (default {THESIS_REGION} of {THESIS_TABLE} with no "
        f"--table, else {DEFAULT_REGION}); its spring constant and effective mass shape the "
        "contact, and without --force-limit its limits are used",
    )
    parser.add_argument(
        "--table",
        metavar="NAME",
        help=f"body-region table: iso_ts_15066 or thesis_table_1 (default {THESIS_TABLE} with "
        f"no --region, {DEFAULT_TABLE} when --region is given: naming a region never switches "
        "to the thesis's Table 1)",
    )
    parser.add_argument(
        "--force-limit",
        type=float,
        metavar="N",
        help="contact-force limit [N] for both clamping and collision (default: the region's "
        "quasi-static limit for clamping, its transient limit for collision)",
    )
    parser.add_argument(
        "--speed",
        type=float,
        default=DEFAULT_SPEED,
        metavar="M_S",
        help=f"tool speed along the path [m/s], 0.005 to 0.5 (default {DEFAULT_SPEED:g}, thesis "
        "section 6.2)",
    )
    parser.add_argument(
        "--law",
        default="thesis",
        metavar="NAME",
        help="admittance law: thesis (damping on the admittance velocity, section 5.4.5) or "
        "tracking (damping on the velocity error, eq. 6.1); default thesis",
    )
    add_out_arguments(parser, "a new runs/optimize/<region>-<UTC time>")
    parser.add_argument(
        "--json", action="store_true", help="print design.json to stdout only (no progress)"
    )
    parser.add_argument(
        "--fronts",
        action="store_true",
        help="also re-solve along the precision fronts (force limit, tolerated latency, "
        "tolerated torque bias and noise) and confirm their gains in Drake's move_to_position; "
        "fronts.png, design.json fronts",
    )
    parser.add_argument(
        "--neighbours",
        action="store_true",
        help="also run the design and its neighbours (K x 0.8/1.25, B x 0.8/1.25) in the nominal "
        "and the worst world in Drake (30 runs) and say whether one dominates it; design.json "
        "neighbours",
    )
    parser.add_argument(
        "--single-layer",
        action="store_true",
        help="accept the stop alone as the protection: neither the admittance's compliance nor "
        "a force cap must hold the limit on its own (design.json single_layer; by default each "
        "protective layer alone holds it)",
    )
    parser.add_argument(
        "--max-push-stiffness",
        type=float,
        metavar="N_MM",
        help="largest apparent stiffness at the tool under a push [N/mm], 1/(1/K + 1/Kp) (the "
        "admittance and the PD in series); default: no bound",
    )
    parser.add_argument(
        "--clamp-position",
        type=float,
        metavar="M",
        help="where along the path a clamped body meets the tool [m], 0 to the path's length "
        "(default 0: the worst case, the reference runs the whole path past the contact)",
    )
    parser.add_argument(
        "--no-confirm",
        action="store_true",
        help="skip the Drake confirmation runs (design.json's confirmed is then null)",
    )
    parser.add_argument(
        "--schedule",
        action="store_true",
        help="design a gain schedule: (B, K, stop threshold) per body region for the same task, "
        "with its fallback and switching certificate (schedule.json; not run in Drake)",
    )
    parser.add_argument(
        "--regions",
        metavar="NAME,...",
        help="with --schedule: the regions of the schedule, comma-separated (default: --all)",
    )
    parser.add_argument(
        "--all", action="store_true", help="with --schedule: every region of the table"
    )


# ----------------------------------------------------------------------------------------------
# Input


def design_spec(args: argparse.Namespace):
    """The :class:`~hrisafe.optimization.design.design_spec.DesignSpec` of the command line,
    checked."""
    from hrisafe.optimization.design.design_spec import DesignSpec

    if args.region is None and args.table is None:
        region, table = THESIS_REGION, THESIS_TABLE  # the default question: 35 N
    else:
        region, table = args.region or DEFAULT_REGION, args.table or DEFAULT_TABLE
    region = _check_region(region, table, named=args.region is not None)
    check_task_arguments(args)
    extra = {}
    if getattr(args, "clamp_position", None) is not None:
        from hrisafe.errors import require_in_range
        from hrisafe.optimization.model.reduced_model import PATH_LENGTH

        require_in_range("--clamp-position [m]", args.clamp_position, lower=0.0, upper=PATH_LENGTH)
        extra["clamp_position"] = float(args.clamp_position)
    if getattr(args, "max_push_stiffness", None) is not None:
        from hrisafe.errors import require_positive

        require_positive("--max-push-stiffness [N/mm]", args.max_push_stiffness)
        extra["max_push_stiffness"] = float(args.max_push_stiffness)
    return DesignSpec(
        force_limit=None if args.force_limit is None else float(args.force_limit),
        region=region,
        table=table,
        speed=float(args.speed),
        law=args.law,
        single_layer=bool(getattr(args, "single_layer", False)),
        **extra,
    )


def _check_default_region(region: str, table: str) -> None:
    """The default region, which the user did not name, must be one the table permits contact
    with; else say so and what to ask instead (ISO/TS 15066 permits no transient contact with
    its neck, so ``hrisafe optimize --table iso_ts_15066`` is refused)."""
    from hrisafe.analysis.assessment import require_permitted
    from hrisafe.errors import InfeasibleError

    try:
        require_permitted(region, table)
    except InfeasibleError as err:
        raise InfeasibleError(
            f"no --region given, and --table {table}'s {region} cannot be designed for: {err}; "
            f"name the region the tool may meet (--region hand_fingers, chest, ...), or ask the "
            f"thesis's question: --table {THESIS_TABLE} --region {THESIS_REGION}"
        ) from None


def _check_region(region: str, table: str, named: bool) -> str:
    """The region's canonical name; it must be in the table (say which table has it, or that
    --region is needed)."""
    from hrisafe.errors import ParameterError, UnknownNameError
    from hrisafe.models.body_regions import TABLES, aliases, region_names

    if table not in TABLES:
        raise UnknownNameError("--table", table, TABLES)
    names = region_names(table)
    if region in names:
        return region
    if region in aliases(table):
        return aliases(table)[region]
    listed = ", ".join(f"{a} -> {c}" for a, c in sorted(aliases(table).items()))
    known = ", ".join(names) + (f"; aliases: {listed}" if listed else "")
    if not named:
        raise ParameterError(
            f"--table {table} has no region {region!r} (the default --region); name one with "
            f"--region (known: {known})"
        )
    others = [t for t in TABLES if t != table and region in region_names(t)]
    where = f"; it is in {others[0]}: add --table {others[0]}" if others else ""
    raise ParameterError(
        f"--region {region!r} is not a region of --table {table} (known: {known}){where}"
    )


# ----------------------------------------------------------------------------------------------
# Output


def pareto_figure(rows, design_limit: float):
    """Steady error and peak force against the force limit (infeasible limits left out)."""
    from matplotlib.figure import Figure

    ok = [dataclasses.astuple(p) for p in rows if p.feasible]
    fig = Figure(figsize=(8.0, 3.4), layout="constrained")
    ax_e, ax_f = fig.subplots(1, 2)
    lim = [r[0] for r in ok]
    ax_e.plot(lim, [1e3 * r[1] for r in ok], "o-", color="#1f77b4")
    ax_e.set_xlabel("force limit [N]")
    ax_e.set_ylabel("worst position error [mm]")
    ax_e.set_title("steady error against the limit")
    ax_f.plot(lim, [r[2] for r in ok], "o-", color="#d62728", label="peak clamping force")
    if lim:
        ax_f.plot([min(lim), max(lim)], [min(lim), max(lim)], "--", color="#444444", label="limit")
    ax_f.set_xlabel("force limit [N]")
    ax_f.set_ylabel("force [N]")
    ax_f.set_title("reduced-model peak force")
    ax_f.legend(loc="upper left")
    for ax in (ax_e, ax_f):
        ax.axvline(design_limit, color="#888888", lw=0.8)
        ax.grid(True, alpha=0.3)
    return fig


def write_output(out: Path, build, overwrite: bool = False) -> tuple[Path, str]:
    """Write the folder atomically: ``build(tmp)`` fills a temporary sibling, renamed onto out
    (an earlier ``out`` moved aside with ``overwrite``).

    Returns:
        (the folder, the design.json text).
    """
    with atomic_folder(out, overwrite=overwrite) as tmp:
        text = build(tmp)
    return out, text


# ----------------------------------------------------------------------------------------------
# Run


def run(args: argparse.Namespace) -> int:
    from hrisafe.commands import optimize_schedule
    from hrisafe.io import resolve_out_dir

    optimize_schedule.check_arguments(args)
    if args.schedule:
        return optimize_schedule.run(args, args.table or DEFAULT_TABLE)
    spec = design_spec(args)
    out = resolve_out_dir(args.out, command="optimize", name=spec.region, overwrite=args.overwrite)
    if args.region is None and args.table is not None:  # after the flags' own errors
        _check_default_region(spec.region, spec.table)
    quiet = args.json

    def say(message: str) -> None:
        if not quiet:
            print(f"hrisafe optimize: {message}", file=sys.stderr, flush=True)

    if args.region is None and args.table is None:
        say(
            f"no --region or --table: the thesis's question, 35 N at the front of the neck "
            f"(--table {THESIS_TABLE} --region {THESIS_REGION}, its Table 1 row 1.4)"
        )

    if args.no_confirm:
        return _run(args, spec, out, say, None)
    from hrisafe.optimization.confirmation.runs import confirmation_workers, stop_workers

    pool = confirmation_workers(CONFIRM_WORKERS)  # the workers import Drake during the design
    try:
        code = _run(args, spec, out, say, pool)
    except BaseException:
        stop_workers(pool)  # bad input, infeasible, interrupted: do not wait for the workers
        raise
    pool.shutdown(wait=True)
    return code


def _run(args, spec, out: Path, say, pool) -> int:
    from hrisafe.analysis.assessment import assess, require_permitted
    from hrisafe.io import save_figure
    from hrisafe.optimization.certificates import certify_design
    from hrisafe.optimization.design import design_io
    from hrisafe.optimization.design import gain_design as gd
    from hrisafe.optimization.design.record import design_record

    require_permitted(spec.region, spec.table, spec.force_limit)
    t0 = time.perf_counter()
    design = gd.design_gains(spec)
    design_s = time.perf_counter() - t0
    say(
        f"design: K = {design.stiffness:.1f} N/m, B = {design.damping:.2f} N s/m, "
        f"M = {design.mass:g} kg (zeta {design.damping_ratio:.2f}), stop threshold "
        f"{_num(design.stop_threshold)} N; predicted peaks {design.peak_force_clamping:.2f} N "
        f"clamping, {design.peak_force_collision:.2f} N collision; worst error "
        f"{1e3 * design.steady_error:.3f} mm ({len(design.solve_times)} IPOPT solves, "
        f"{sum(design.solve_times):.3f} s; design {design_s:.2f} s)"
    )
    timing = {"ipopt_total_s": float(sum(design.solve_times)), "design_s": design_s}
    own = assess(design_record(design, {}, None, timing))
    confirm = not args.no_confirm and own.passed
    skipped = None
    if not args.no_confirm and not own.passed:
        skipped = f"not confirmed in Drake: the design fails its own checks ({own.reason()})"
        say(skipped)
    extra: dict = {}

    def meanwhile() -> None:
        limit = spec.force_limit or design.force_limit_clamping
        limits = sorted(set(PARETO_LIMITS) | {float(limit)})
        extra["pareto"] = gd.pareto_front(spec, limits=limits)
        extra["limit"] = float(limit)
        extra["certified"] = _gains(design)
        extra["certificates"] = certify_design(design)

    def build(tmp: Path) -> str:
        nonlocal design
        confirmation = None
        if confirm:
            from hrisafe.optimization.confirmation.confirm import confirm_design

            confirmation = confirm_design(
                design, out_dir=tmp, pool=pool, progress=say, meanwhile=meanwhile
            )
            design = confirmation.design
        else:
            meanwhile()
        if extra["certified"] != _gains(design):
            extra["certificates"] = certify_design(design)  # the re-design changed the gains
        timing["ipopt_total_s"] = float(sum(design.solve_times))
        record = design_record(design, extra["certificates"], confirmation, timing)
        if skipped:
            record["notes"].append(skipped)
        runs = confirmation.runs if confirmation is not None else ()
        record.update(_optional_studies(args, design, tmp, pool, say))
        record["assessment"] = assess(record, runs).to_dict()
        text = design_io.write_design_files(tmp, design, record, extra["pareto"])
        save_figure(pareto_figure(extra["pareto"], extra["limit"]), tmp / "pareto.png", dpi=110)
        return text

    folder, text = write_output(out, build, overwrite=args.overwrite)
    return finish(text, folder / "design.json", args.json, _text_summary, "optimize")


def _optional_studies(args, design, folder: Path, pool, say) -> dict:
    """``--fronts`` and ``--neighbours``: their design.json entries (fronts.png written)."""
    from hrisafe.io import save_figure

    out: dict = {}
    if args.fronts:
        from hrisafe.optimization.confirmation import fronts

        say("fronts: re-solving along the force limit, latency and estimate error")
        found = fronts.design_fronts(design.spec)
        if not args.no_confirm:
            fronts.confirm_fronts(found, pool=pool, workers=CONFIRM_WORKERS)
        out["fronts"] = fronts.front_records(design.spec, found)
        save_figure(fronts.fronts_figure(out["fronts"]), folder / "fronts.png", dpi=110)
        for axis, rec in out["fronts"].items():
            if rec["flat_reason"]:
                say(f"front {axis}: {rec['flat_reason']}")
    if args.neighbours:
        from hrisafe.optimization.confirmation import neighbours

        say("neighbours: the design and K x 0.8/1.25, B x 0.8/1.25 in the nominal and worst world")
        rows = neighbours.neighbour_table(design, pool=pool, workers=CONFIRM_WORKERS)
        out["neighbours"] = neighbours.neighbour_record(rows)
        who = out["neighbours"]["dominated_by"]
        say("neighbours: " + (f"dominated by {', '.join(who)}" if who else "none dominates"))
    return out


def _gains(design) -> tuple:
    return (design.mass, design.damping, design.stiffness)


def _num(value, digits: int = 2) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}f}"


def _layers_line(record: dict) -> str:
    """Each layer's peak with the others failed, and whether it holds (design.json layers)."""
    layers = record.get("layers") or []
    parts = [
        f"{x['name']} {_num(x['peak_N'])} N {'holds' if x['holds'] else 'FAILS'}"
        + ("" if x["required"] else " (not required)")
        for x in layers
    ]
    rule = "single layer: the limit rests on the stop alone" if record.get("single_layer") else ""
    return "; ".join(parts + ([rule] if rule else [])) or "-"


def _margins_line(record: dict) -> str:
    """design.json stability_margins: stable or not at each changed gain, and the nearest edge."""
    parts = []
    for m in (record.get("stability_margins") or {}).values():
        edge = m.get("edge_factor")
        where = "no edge" if edge is None else f"edge x{edge:.3g}"
        state = "stable" if m["stable"] else "UNSTABLE"
        parts.append(f"{m['parameter']} x{m['factor']:g} {state} ({where})")
    return "; ".join(parts) or "-"


def _unconfirmed(record: dict) -> str:
    """What a verdict without the Drake runs leaves out (empty when they ran)."""
    if record["confirmed"] is not None:
        return ""
    return " (not confirmed in Drake: run optimize without --no-confirm before trusting the gains)"


def _verdict_text(record: dict) -> str:
    """The verdict's line: its reason, with what the missing Drake runs leave out said once."""
    from hrisafe.analysis.assessment import NOT_CONFIRMED  # deferred: --help runs without Drake

    a = record["assessment"]
    if a["verdict"] != "PASS":
        return a["reason"] + _unconfirmed(record)
    named = [q for q in a.get("qualifiers") or () if q != NOT_CONFIRMED]  # said by _unconfirmed
    return "PASS" + (f" ({'; '.join(named)})" if named else "") + _unconfirmed(record)


def _text_summary(r: dict) -> str:
    p, v = r["predicted"], r["confirmed"] or {}
    g = r["gains"]

    def mm(x):
        return "-" if x is None else f"{1e3 * x:.3f}"

    rows = [
        (
            "gains M [kg] / B [N s/m] / K [N/m]",
            f"{g['mass'][1]:g} / {g['damping'][1]:.2f} / {g['stiffness'][1]:.1f} (M, K every "
            f"axis; B along the motion, {g['damping'][0]:.2f} across it)",
        ),
        ("stop threshold [N]", _num(r["stop_threshold_N"])),
        ("force cap [N]", _num(r.get("force_cap_N"))),
        (
            "apparent stiffness at the tool",
            f"{_num(r.get('push_stiffness_N_per_mm'), 4)} N/mm (the admittance "
            f"{_num(r.get('admittance_compliance_share_pct'), 1)} % of the compliance)",
        ),
        ("protective layers", _layers_line(r)),
        ("stability margins", _margins_line(r)),
        ("region", f"{r['region']} ({r['table']}), limit {r['force_limit_N']:g} N"),
        ("", "predicted     confirmed"),
        (
            "worst position error [mm]",
            f"{mm(p['steady_error_m']):>9}  {mm(v.get('steady_error_m')):>11}",
        ),
        ("goal error [mm]", f"{mm(p['goal_error_m']):>9}  {mm(v.get('goal_error_m')):>11}"),
        (
            "peak body force [N]",
            f"{_num(p['peak_contact_force_N']):>9}  {_num(v.get('peak_contact_force_N')):>11}",
        ),
        (
            "settling time (2 %) [s]",
            f"{_num(p['settling_time_s'], 3):>9}  {_num(v.get('settling_time_s'), 3):>11}",
        ),
        ("within limit", "yes" if r["within_limit"] else "NO"),
        ("verdict", _verdict_text(r)),
        ("re-designs", str(r["redesigns"])),
        (
            "certificates",
            ", ".join(
                f"{k} {'holds' if c['holds'] else 'FAILS'}" for k, c in r["certificates"].items()
            ),
        ),
        ("IPOPT / confirmation [s]", f"{r['solve_time_s']:.3f} / {_num(r['confirm_time_s'], 1)}"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {val}" for k, val in rows)
