"""``hrisafe verify DESIGN_DIR``: a Monte Carlo campaign of a design, and its single faults.

Runs the design's confirmation scenarios (``DESIGN_DIR/runs/``: the design's gains, region,
push and stop) in the nominal world, each corner of the uncertainty set, the worst world a
search finds (``--search-budget`` full runs per scenario, :mod:`hrisafe.analysis.worst_search`,
printed with its replay command) and N sampled worlds (:mod:`hrisafe.analysis.campaign`), and
every fault of a fault list (``--faults``, default ``single_faults``) on its clamping and
collision; a campaign run ends once its outcome is decided (:mod:`hrisafe.diagrams.end_rule`)
unless ``--full-runs``. A schedule folder runs each designed region's scheduled clamping and
collision over ``schedule_perception`` by default, and no fault list. Writes into ``--out``
(default ``runs/verify/<design>-<UTC time>``; ``--resume`` finishes an earlier one, its search
run again): ``runs.jsonl``, ``campaign.csv``, ``campaign.json``, ``worst_run/``,
``worst_runs/<scenario>/`` and ``runs/`` (by ``--write-runs``).

The verdict is :func:`hrisafe.analysis.assessment.assess` over the design record, its own
confirmation runs (read as ``hrisafe report`` reads them) and the campaign's facts, so
``optimize``, ``verify`` and ``report --campaign`` cannot disagree. ``--epsilon`` at
``--confidence`` fixes the sampled worlds a PASS needs (459 for 0.01 at 0.99); fewer, or a
target weaker than 0.01 at 0.99: INCONCLUSIVE at best.

Exit codes: 0 PASS; 1 FAIL (a violation, in the worst world found too, a missed or false stop, a
failed run or run check, a single fault that breaks the limit or diverges (unless the design
accepts one layer), or a design that fails its own checks; everything is still written); 3
INCONCLUSIVE (nothing failed, but the evidence is short of the target or the target weaker
than 0.01 at 0.99); 2 bad input (nothing run); 130 interrupted (``--resume`` goes on).
"""

import argparse
import sys
from pathlib import Path

from hrisafe.commands import (
    add_force_argument,
    add_out_arguments,
    print_json_record,
    say_verdict,
)

NAME = "verify"
HELP = "Monte Carlo verification of a design over an uncertainty set"
#: Default uncertainty sets of a design folder and of a schedule folder.
DESIGN_UNCERTAINTY = "gen3_realistic"
SCHEDULE_UNCERTAINTY = "schedule_perception"
#: The fault list a design folder's campaign runs by default (``--faults none``: none).
DESIGN_FAULTS = "single_faults"
#: Scenarios of a design folder, in the order they run.
DESIGN_SCENARIOS = ("move_to_position", "clamping", "collision")
#: Default simulations of the worst-world search per scenario (``--search-budget``): the
#: 64-world screening of a design scenario's 58-62 variables, a third of the budget on flips,
#: the rest on model steps and uniform worlds (hrisafe.analysis.worst_search).
DEFAULT_SEARCH_BUDGET = 120


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("design_dir", metavar="DESIGN_DIR", help="folder written by optimize")
    parser.add_argument(
        "--uncertainty",
        metavar="NAME|FILE",
        help=f"built-in uncertainty set or YAML file (default: {DESIGN_UNCERTAINTY}; for a "
        f"schedule folder, {SCHEDULE_UNCERTAINTY})",
    )
    parser.add_argument(
        "--faults",
        metavar="NAME|FILE|none",
        help=f"fault list whose single faults run on the design's clamping and collision "
        f"(default: {DESIGN_FAULTS}; none: no fault runs; a schedule folder runs none)",
    )
    parser.add_argument(
        "--epsilon",
        type=float,
        default=0.01,
        metavar="E",
        help="target bound on P(violation), in (0, 1): a PASS needs it at --confidence, and a "
        "target at most 0.01 at confidence at least 0.99 (default 0.01; a weaker target runs, but "
        "is INCONCLUSIVE at best)",
    )
    parser.add_argument(
        "--samples",
        type=int,
        default=None,
        metavar="N",
        help="worlds sampled from the set, besides the nominal one and every corner, >= 1 "
        "(default: the number --epsilon needs at --confidence; fewer can only be INCONCLUSIVE)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        metavar="S",
        help="seed of the search and the sampling (default 0)",
    )
    parser.add_argument(
        "--search-budget",
        type=int,
        default=DEFAULT_SEARCH_BUDGET,
        metavar="N",
        help="simulations per scenario of the search for the worst world in the set, before "
        f"sampling (0: no search; default {DEFAULT_SEARCH_BUDGET})",
    )
    parser.add_argument(
        "--confidence",
        type=float,
        default=0.99,
        metavar="C",
        help="confidence 1 - beta of the violation probability bound, in (0, 1) (default 0.99; "
        "below 0.99 a campaign is INCONCLUSIVE at best)",
    )
    parser.add_argument(
        "--workers", type=int, default=2, metavar="N", help="worker processes (default 2)"
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster at ADDRESS (tcp://host:8786) instead (default: local "
        "worker processes)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="finish the campaign in --out (its runs.jsonl)"
    )
    parser.add_argument(
        "--full-runs",
        action="store_true",
        help="simulate every run to its duration (default: a run ends once its outcome is "
        "decided, the rule of hrisafe.diagrams.end_rule)",
    )
    parser.add_argument(
        "--write-runs",
        choices=("all", "failing", "none"),
        default="failing",
        help="which runs get a run folder (log, plots) under runs/: every run, the failing ones "
        "or none (default: failing); each scenario's worst world is always in worst_runs/",
    )
    add_out_arguments(parser, "a new runs/verify/<design>-<UTC time>")
    add_force_argument(parser, duration=False, runs=True)
    parser.add_argument("--json", action="store_true", help="print campaign.json on stdout")


def design_scenarios(folder):
    """The confirmation scenarios of a design folder (:class:`DesignFolder`), with the force
    limit each is judged against."""
    from hrisafe.analysis.campaign import CampaignScenario
    from hrisafe.config import load_scenario
    from hrisafe.errors import ConfigError
    from hrisafe.optimization.design.design_io import read_json

    confirmed = (folder.design.get("confirmed") or {}).get("runs") or {}
    scenarios = []
    for run_dir in folder.run_dirs:
        name = run_dir.name
        if name not in DESIGN_SCENARIOS or not (run_dir / "scenario.yaml").is_file():
            continue
        cfg = load_scenario(run_dir / "scenario.yaml")
        run = confirmed.get(name) or read_json(run_dir / "summary.json", "DESIGN_DIR")
        limit = run.get("limit_N", cfg.safety.force_limit)
        if limit is None:
            limit = run.get("body_region_limit_N")
        if cfg.human.mode != "none" and limit is None:
            raise ConfigError(
                f"DESIGN_DIR: {str(folder.path / 'design.json')!r} gives no force limit for "
                f"{name!r}, which has a body region; a campaign cannot judge it"
            )
        scenarios.append(CampaignScenario(name, cfg, limit, run.get("full_duration_s")))
    if not scenarios:
        raise ConfigError(
            f"DESIGN_DIR {str(folder.path)!r} has no confirmation runs under runs/ "
            f"({', '.join(DESIGN_SCENARIOS)}); re-run hrisafe optimize without --no-confirm"
        )
    return scenarios


def schedule_campaign(folder: Path):
    """(schedule.json, the campaign scenarios) of a schedule folder: every designed region's
    scheduled clamping and collision, judged against that region's limits."""
    from hrisafe.analysis.campaign import CampaignScenario
    from hrisafe.optimization.schedule.schedule_io import load_schedule
    from hrisafe.optimization.schedule.schedule_runs import load_scheduled_runs

    record = load_schedule(folder, what="DESIGN_DIR")
    runs = load_scheduled_runs(folder, record)
    return record, [CampaignScenario(r.name, r.config, r.limit, None) for r in runs]


def design_evidence(folder):
    """The design's own confirmation runs, read and checked as ``hrisafe report`` reads them
    (:func:`hrisafe.reports.report.run_evidence`): the campaign's verdict includes theirs."""
    from hrisafe.reports.inputs import load_run
    from hrisafe.reports.report import run_evidence

    runs = [load_run(p, what=f"DESIGN_DIR run {p.name!r}") for p in folder.run_dirs]
    return run_evidence(folder, runs)


def _say_if_failing(record, evidence, yaml_hash) -> None:
    """Before the campaign runs: if the design already fails its own checks, say so (its
    verdict will be FAIL whatever the worlds show; the campaign still runs, for its facts)."""
    from hrisafe.analysis.assessment import assess

    own = assess(record, evidence, design_yaml_hash=yaml_hash)
    if not own.passed:
        print(
            f"hrisafe verify: the design already fails its own checks ({own.reason()}); the "
            "campaign runs, and its verdict is FAIL whatever it finds",
            file=sys.stderr,
        )


def campaign_plan(scenarios, uncertainty, args: argparse.Namespace, design_dir: Path, faults=None):
    """The campaign's :class:`~hrisafe.analysis.batch.plan.Plan`, counted before a world is
    drawn: per scenario the nominal world, its corners and ``--samples`` sampled worlds, then
    the fault list's runs; the cost per simulated second measured on the design's own runs
    when it has them."""
    from hrisafe.analysis.batch.plan import WALL_PER_SIMULATED_S, Plan, measured_cost
    from hrisafe.analysis.campaign import plan_fault_runs
    from hrisafe.analysis.uncertainty import applies
    from hrisafe.analysis.worst_search import searchable
    from hrisafe.optimization.design.design_io import read_json

    runs, simulated, corners = 0, 0.0, 0
    for sc in scenarios:
        worlds = uncertainty.corners(sc.config)
        n_corners = sum(1 for w in worlds if any(applies(k, sc.config) for k in w.values))
        corners += n_corners
        searched = getattr(args, "search_budget", 0) and searchable(sc.config, sc.limit)
        n = 1 + n_corners + args.samples + (args.search_budget + 1 if searched else 0)
        runs += n
        simulated += n * sc.config.duration
    summaries = []
    for path in sorted((design_dir / "runs").glob("*/summary.json")):
        try:
            summaries.append(read_json(path, "DESIGN_DIR"))
        except ValueError:
            continue
    cost = measured_cost(summaries)
    what = (
        f"{len(scenarios)} scenario(s), each in the nominal world, its corners of "
        f"{uncertainty.name} ({corners} in all) and {args.samples} sampled worlds"
    )
    if getattr(args, "search_budget", 0):
        what += f" + a search of up to {args.search_budget} worlds per scenario"
    if faults is not None:
        fault_runs = plan_fault_runs(scenarios, faults)
        runs += len(fault_runs)
        simulated += sum(r.config.duration for r in fault_runs)
        what += f" + {len(fault_runs)} single-fault run(s) of {faults.name}"
    workers = None if args.scheduler is not None else args.workers
    return Plan(
        "verify",
        runs,
        what,
        simulated,
        workers,
        wall_per_simulated_s=WALL_PER_SIMULATED_S if cost is None else cost,
        measured=cost is not None,
    )


def _holds(folder: Path, inner: Path) -> bool:
    """Whether ``folder`` is ``inner`` or one of its parents."""
    inner = inner.resolve()
    return folder.resolve() in (inner, *inner.parents)


def _out_dir(args: argparse.Namespace, design_dir: Path) -> Path:
    """The campaign's folder: with ``--resume`` the earlier campaign in ``--out``; otherwise
    this call's new folder (the project's policy, :mod:`hrisafe.io`)."""
    from hrisafe.analysis.campaign import JOURNAL_NAME
    from hrisafe.errors import ConfigError
    from hrisafe.io import check_writable, make_out_dir, resolve_out_dir

    if args.resume:
        if args.out is None or args.overwrite:
            raise ConfigError(
                "--resume continues the campaign in --out DIR; give --out, not --overwrite"
            )
        path = Path(args.out)
        if not (path / JOURNAL_NAME).is_file():
            raise ConfigError(f"--out {args.out!r} is not a campaign folder (no {JOURNAL_NAME})")
        check_writable(path / JOURNAL_NAME)
        return path
    if args.out is not None and _holds(Path(args.out), design_dir):
        raise ConfigError(
            f"--out {args.out!r} holds DESIGN_DIR {str(design_dir)!r}: the campaign would be "
            "written over the design it verifies; choose a folder outside it (or inside: "
            "DESIGN_DIR/campaign)"
        )
    out = resolve_out_dir(
        args.out, command="verify", name=design_dir.resolve().name, overwrite=args.overwrite
    )
    return make_out_dir(out, overwrite=True) if args.overwrite else out


def run(args: argparse.Namespace) -> int:
    from hrisafe.analysis.batch import RunsInterrupted
    from hrisafe.analysis.campaign import run_campaign
    from hrisafe.analysis.uncertainty import load_uncertainty, samples_needed
    from hrisafe.errors import ConfigError, ParameterError, require_in_range
    from hrisafe.optimization.design.design_io import load_design
    from hrisafe.optimization.schedule.schedule_io import is_schedule_folder, schedule_yaml_hash

    design_dir = Path(args.design_dir)
    for flag, value in (("--confidence", args.confidence), ("--epsilon", args.epsilon)):
        require_in_range(
            flag, value, lower=0.0, upper=1.0, lower_inclusive=False, upper_inclusive=False
        )
    if args.samples is None:
        args.samples = samples_needed(args.epsilon, 1.0 - args.confidence)
    require_in_range("--samples", args.samples, lower=1)
    if args.search_budget < 0:
        raise ParameterError(
            f"--search-budget must be >= 0 simulations per scenario (0: no search); got "
            f"{args.search_budget}"
        )
    if args.scheduler is None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1; got {args.workers}")
    if is_schedule_folder(design_dir):
        if args.faults not in (None, "none"):
            raise ConfigError(
                f"--faults {args.faults}: a schedule folder's runs take their gains from the "
                "schedule, which a fault list's overrides do not reach; give --faults none or "
                "verify one region's design folder (DESIGN_DIR/regions/<region>)"
            )
        record, scenarios = schedule_campaign(design_dir)
        files = {}
        name, evidence = args.uncertainty or SCHEDULE_UNCERTAINTY, ()
        yaml_hash = schedule_yaml_hash(design_dir, what="DESIGN_DIR")
    else:
        folder = load_design(design_dir, what="DESIGN_DIR")
        record, scenarios = folder.design, design_scenarios(folder)
        files = {p.name: p / "scenario.yaml" for p in folder.run_dirs}
        name, evidence = args.uncertainty or DESIGN_UNCERTAINTY, design_evidence(folder)
        yaml_hash = folder.config_hash
    uncertainty = load_uncertainty(name, scenarios[0].config)
    faults = _fault_list(args.faults, scenarios, is_schedule_folder(design_dir))
    plan = campaign_plan(scenarios, uncertainty, args, design_dir, faults)
    plan.check_size(args.force)
    if args.scheduler is not None:  # an unreachable one before the folder is made
        from hrisafe.analysis.batch.workers import check_scheduler

        check_scheduler(args.scheduler)
    out = _out_dir(args, design_dir)
    _say_if_failing(record, evidence, yaml_hash)  # after every input check: one error line
    print(plan.text(), file=sys.stderr, flush=True)
    out.mkdir(parents=True, exist_ok=True)  # where it writes exists before the long work
    print(f"hrisafe verify: writing {out}", file=sys.stderr, flush=True)
    try:
        search = _search(args, scenarios, uncertainty, record, files)
        result = run_campaign(
            scenarios,
            uncertainty,
            samples=args.samples,
            seed=args.seed,
            out_dir=out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            confidence=args.confidence,
            epsilon=args.epsilon,
            progress=not args.json,
            design=record,
            evidence=evidence,
            design_yaml_hash=yaml_hash,
            faults=faults,
            full_runs=args.full_runs,
            write_runs=args.write_runs,
            search=search,
        )
    except RunsInterrupted as stop:
        print(f"hrisafe verify: {stop}", file=sys.stderr)
        raise
    s = result.summary
    if args.json:
        print_json_record(s, result.paths["json"].parent)
    else:
        print(_text(s, result.paths["json"]))
    return say_verdict("verify", s["assessment"], result.paths["json"])


def _search(args, scenarios, uncertainty, record, files) -> dict:
    """The worst-world search of every scenario (:mod:`hrisafe.analysis.worst_search`), each
    with the command that replays its world (a schedule's runs have no scenario file: None)."""
    from hrisafe.analysis.campaign import CampaignRunner
    from hrisafe.analysis.worst_search import (
        batch_runner,
        replay_command,
        search_worlds,
        searchable,
    )
    from hrisafe.processes import start_pool, stop_pool
    from hrisafe.progress import ProgressBar

    if args.search_budget == 0:
        return {}
    runner = CampaignRunner(
        {sc.name: sc.full_duration for sc in scenarios},
        record,
        {sc.name: sc.limit for sc in scenarios},
    )
    searched = sum(1 for sc in scenarios if searchable(sc.config, sc.limit))
    bar = ProgressBar(searched * args.search_budget, "search", enabled=not args.json)
    done = 0
    pool = None if args.scheduler is not None else start_pool(args.workers)
    run_batch = batch_runner(scheduler=args.scheduler, pool=pool)

    def run_and_count(jobs, runner):
        nonlocal done
        results = run_batch(jobs, runner)
        done += len(jobs)
        bar.update(min(done, bar.total))
        return results

    try:
        found = search_worlds(
            scenarios,
            uncertainty,
            runner,
            budget=args.search_budget,
            seed=args.seed,
            run_batch=run_and_count,
        )
    finally:
        bar.close()
        if pool is not None:
            stop_pool(pool)
    out = {}
    for sc in scenarios:
        if sc.name not in found:
            continue
        r = found[sc.name]
        file = files.get(sc.name)
        command = None if file is None else replay_command(r, str(file), sc.full_duration)
        out[sc.name] = r.to_dict(command)
        if not args.json:
            print(
                f"hrisafe verify: search {sc.name}: smallest {r.what} margin {r.margin:.3f} N "
                f"after {r.evaluations} simulations",
                file=sys.stderr,
                flush=True,
            )
    return out


def _fault_list(choice: str | None, scenarios, schedule: bool):
    """The fault list ``--faults`` names (default :data:`DESIGN_FAULTS`; none for a schedule
    folder, or with ``none``), checked against the first scenario with a body region."""
    from hrisafe.analysis.single_faults import load_fault_list
    from hrisafe.errors import HrisafeError

    if schedule or choice == "none":
        return None
    touched = [sc.config for sc in scenarios if sc.config.human.mode != "none"]
    if not touched:
        return None
    try:
        return load_fault_list(choice or DESIGN_FAULTS, touched[0])
    except HrisafeError as err:
        raise err.at("--faults") from None


def _fault_lines(s: dict) -> list[str]:
    table = s.get("single_faults")
    if not table:
        return []
    lines = [
        f"single faults {table['fault_list']}: {table['runs']} runs, {table['failing']} fail"
        + (" (the design accepts one layer: not required)" if table["single_layer"] else "")
    ]
    for r in table["rows"]:
        peak = "-" if r["peak_body_force_N"] is None else f"{r['peak_body_force_N']:.2f} N"
        limit = "" if r["limit_N"] is None else f" / {r['limit_N']:.1f} N"
        safe = r["time_to_safe_state_s"]
        lines.append(
            f"  {r['fault']:<19} {r['scenario']:<10} peak {peak}{limit}  held by "
            f"{r['layer_held']:<10} safe after {'-' if safe is None else f'{safe:.3f} s'}  "
            f"{r['verdict']}"
        )
    return lines


def _search_lines(s: dict) -> list[str]:
    lines = []
    for name, e in (s.get("worst_search") or {}).items():
        peak = e.get("campaign_peak_body_force_N")
        what = "peak body force" if e["margin_of"] == "body_force" else "peak estimated force"
        lines.append(
            f"worst world found in {name} ({e['evaluations']} simulations): {what} "
            f"{'-' if e['peak_N'] is None else format(e['peak_N'], '.3f')} N, margin "
            f"{e['margin_N']:.3f} N" + ("" if peak is None else f" (campaign run: {peak:.3f} N)")
        )
        if e.get("replay"):
            lines.append(f"  replay: {e['replay']}")
    return lines


def _text(s: dict, path: Path) -> str:
    lines = [
        f"campaign {s['uncertainty_set']} (seed {s['seed']}): {s['runs']} runs, "
        f"{s['samples']} sampled worlds, {s['corners']} fixed worlds (the nominal one and "
        f"{max(int(s['corners']) - 1, 0)} corners)"
    ]
    for name, sc in s["scenarios"].items():
        worst = sc["worst_peak_body_force_N"]
        peak = "-" if worst is None else f"{worst:.3f} N"
        limit = "" if sc["limit_N"] is None else f" (limit {sc['limit_N']:.1f} N)"
        lines.append(
            f"  {name:<17} runs {sc['runs']:>4}  violations {sc['violations']:>3}  "
            f"worst peak {peak}{limit}  worst world {sc['worst_sample'] or '-'}  "
            f"false stops {sc['false_stops']}  missed stops {sc['missed_stops']}"
        )
    lines.append(
        f"P(violation) <= {s['violation_probability_bound']:.4f} with confidence "
        f"{s['confidence']:g} ({s['violating_samples']} of {s['samples']} worlds count against "
        f"the design; target epsilon {s.get('epsilon')}: {s.get('target_samples')} worlds "
        "without a violation)"
    )
    lines += _search_lines(s)
    lines += _fault_lines(s)
    lines.append(f"verdict {s['assessment']['reason']}")
    lines.append(f"wrote {path}")
    return "\n".join(lines)
