"""Monte Carlo verification campaigns: a design's scenarios over the corners and sampled worlds
of an uncertainty set, and what they say about the chance of hurting someone.

A campaign runs every scenario of a design (its confirmation configs) in the nominal world, in
each corner of the uncertainty set and in N worlds sampled from it
(:mod:`hrisafe.analysis.uncertainty`), on the run engine (:func:`hrisafe.analysis.batch.run_jobs`).
Each run is judged from its log:

* violation: the body region's peak force on the tool is above the scenario's limit [N];
* false stop: the stop tripped while nobody touched the arm (the estimate alone tripped it);
* missed stop: the true force on the tool passed the stop threshold and the stop never tripped;
* stop latency [s]: from the true force passing the threshold to the stop;
* the run checks every confirmation run gets (:func:`hrisafe.analysis.run_checks.run_checks`).

With N sampled worlds of which k violate (in any scenario), P(violation) <=
``violation_probability_bound`` with confidence ``1 - beta`` (the scenario approach for a fixed
design: the exact binomial bound; 1 - beta^(1/N) when k = 0). Corners are checked, not counted:
a violation in any corner fails the campaign whatever the bound. The verdict is
:func:`hrisafe.analysis.assessment.assess` over the design's record, its own confirmation runs
and these facts, so a campaign is never more optimistic than the design it verifies.

A run's config depends only on (design, uncertainty set, seed, world), never on the number of
workers or the order runs finish in; rows are written in plan order without wall-clock figures,
so the same seed gives the same CSV bytes.
"""

import dataclasses as dc
import hashlib
import json
import math
import os
import shutil
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from hrisafe.analysis.assessment import assess
from hrisafe.analysis.batch import Job, run_jobs, write_csv, write_parquet
from hrisafe.analysis.campaign_checks import WEAKEST_CONFIDENCE, WEAKEST_EPSILON
from hrisafe.analysis.run_checks import RunEvidence, run_checks
from hrisafe.analysis.single_faults import FaultList, unexpected_failures
from hrisafe.analysis.uncertainty import (
    UncertaintySet,
    World,
    applicable,
    applies,
    samples_needed,
    violation_bound,
    violation_interval,
)
from hrisafe.analysis.worst_search import SEARCH_WORLD
from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.simulate import (
    FREED_FRACTION,
    run_finished,
    run_scenario,
    write_run_folder,
)
from hrisafe.errors import require_choice, require_in_range
from hrisafe.io import move_aside, write_json
from hrisafe.progress import ProgressBar

#: Output names inside the campaign folder.
JOURNAL_NAME = "runs.jsonl"
CSV_NAME = "campaign.csv"
PARQUET_NAME = "campaign.parquet"
JSON_NAME = "campaign.json"
WORST_NAME = "worst_run"
#: Folder of the per-scenario worst runs (one run folder per scenario) in the campaign folder.
WORST_RUNS_NAME = "worst_runs"
#: Folder of the runs written in the workers (failing ones; every one on request).
RUNS_NAME = "runs"
#: What ``write_runs`` may ask for: a run folder for every run, for failing runs, or for none.
WRITE_RUNS = ("all", "failing", "none")
#: A shortened run whose peak falls this close to its end is re-run at full length [s].
INCONCLUSIVE_TAIL = 0.25
#: campaign.json's key holding the SHA-256 of campaign.csv (the rows its figures are from).
CSV_DIGEST = "csv_sha256"
#: Sampled runs from which the planning shows a progress bar (a second or more of planning).
PLAN_BAR = 1000
#: A body-region force below this counts as no touch [N] (the contact solver's idle force is 0).
TOUCH_FORCE = 1e-3
#: Percentiles reported for the peak force, the margin and the stop latency [%].
PERCENTILES = (50, 90, 99)
#: Default confidence 1 - beta of the probability bound (the weakest a PASS accepts).
DEFAULT_CONFIDENCE = WEAKEST_CONFIDENCE
#: The PD's commanded force counts as at its cap from this share of the cap on [-] (the cap
#: scales the force to exactly the cap; the share leaves room for rounding).
AT_CAP = 1.0 - 1e-6
#: Default target epsilon on P(violation) (the weakest a PASS accepts).
DEFAULT_EPSILON = WEAKEST_EPSILON
#: Per-run metrics in the table, in order (after the world columns).
METRICS = (
    "peak_body_force_N",
    "limit_N",
    "margin_N",
    "violation",
    "stop_threshold_N",
    "stopped",
    "stop_time_s",
    "true_crossing_s",
    "stop_latency_s",
    "false_stop",
    "missed_stop",
    "peak_estimated_force_N",
    "max_tracking_error_m",
    "diverged",
    "sustained_oscillation",
    "rerun_full",
    "failed_checks",
    "time_to_safe_state_s",
    "force_cap_acted",
    "sim_time_s",
)


@dc.dataclass(frozen=True)
class CampaignScenario:
    """One scenario of the design, as its confirmation ran it.

    Attributes:
        name: scenario name (``clamping``).
        config: the confirmation's resolved config (the design's gains, region, push, stop).
        limit: the body region's force limit the design must keep [N]; None without a region.
        full_duration: the scenario's full length [s], for re-running an inconclusive
            shortened run; None: never re-run.
    """

    name: str
    config: ScenarioConfig
    limit: float | None
    full_duration: float | None = None


@dc.dataclass(frozen=True)
class CampaignRun:
    """One planned run: a scenario in a world."""

    index: int
    scenario: str
    world: World
    config: ScenarioConfig
    key: str  # SHA-256 of the resolved config YAML: the run's identity in the journal
    fault: str = ""  # the single fault it runs (a fault list's entry), "" for a world


@dc.dataclass
class CampaignResult:
    """What :func:`run_campaign` produced."""

    summary: dict
    rows: list[dict]
    columns: list[str]
    paths: dict[str, Path]
    ran: int
    reused: int


# ----------------------------------------------------------------------------------------------
# Plan


def plan_campaign(
    scenarios: Sequence[CampaignScenario],
    uncertainty: UncertaintySet,
    samples: int,
    seed: int,
    searched: Mapping[str, World] | None = None,
    progress: bool = False,
) -> list[CampaignRun]:
    """Every run of the campaign in a fixed order: per scenario the nominal world, the corners,
    the worst world the search found in it (``searched``, by scenario name; named
    :data:`~hrisafe.analysis.worst_search.SEARCH_WORLD`), then sampled worlds 0..samples-1
    (corners that change nothing in a scenario are left out). ``progress``: a bar on stderr
    while the worlds are drawn and their configs checked, from :data:`PLAN_BAR` sampled runs."""
    require_in_range("samples", samples, lower=0)
    runs = []
    total = len(scenarios) * samples
    bar = ProgressBar(total, "planning", "sampled runs", enabled=progress and total >= PLAN_BAR)
    step, drawn_runs = max(1, total // 100), 0  # at most 100 lines in a log file
    for sc in scenarios:
        worlds = [World("nominal", None, {})]
        worlds += [
            w
            for w in uncertainty.corners(sc.config)
            if any(applies(k, sc.config) for k in w.values)
        ]
        if searched and sc.name in searched:
            worlds.append(searched[sc.name])
        worlds += [uncertainty.sample(sc.config, seed, i) for i in range(samples)]
        for drawn in worlds:
            world = dc.replace(drawn, values=applicable(drawn.values, sc.config))
            cfg = uncertainty.apply(sc.config, world)
            runs.append(CampaignRun(len(runs), sc.name, world, cfg, run_key(sc.name, cfg)))
            if drawn.sample is not None:
                drawn_runs += 1
                if drawn_runs % step == 0 or drawn_runs == total:
                    bar.update(drawn_runs)
    bar.close()
    return runs


def plan_fault_runs(
    scenarios: Sequence[CampaignScenario], faults: FaultList, start: int = 0
) -> list[CampaignRun]:
    """The single-fault runs: every fault of ``faults`` in every scenario with a body region,
    in the nominal world (the scenario's config with the fault's overrides), numbered from
    ``start``. A fault that changes nothing in a scenario has the nominal run's key, so the
    run engine runs it once for both."""
    runs = []
    for sc in scenarios:
        if sc.config.human.mode == "none":
            continue
        for fault in faults.faults:
            cfg = fault.apply(sc.config, where=f"fault list {faults.name}")
            key = run_key(sc.name, cfg)
            world = World(f"fault {fault.name}", None, {})
            runs.append(CampaignRun(start + len(runs), sc.name, world, cfg, key, fault.name))
    return runs


# ----------------------------------------------------------------------------------------------
# One run (in a worker)


def _first_time(t: np.ndarray, mask: np.ndarray) -> float | None:
    return float(t[np.argmax(mask)]) if mask.any() else None


def judge_log(log: Mapping[str, np.ndarray], summary: Mapping, threshold: float) -> dict:
    """The stop's behaviour in one run: true crossing, stop latency, false and missed stops."""
    t = np.asarray(log["time"])
    force = np.linalg.norm(np.asarray(log["contact_force"]), axis=1)  # [N] true, on the tool
    body = log.get("body_force")
    touched = np.zeros(t.size, bool) if body is None else np.linalg.norm(body, axis=1) > TOUCH_FORCE
    # A disabled stop (infinite threshold) never stopped the arm, whatever the latch logged.
    stop = summary.get("stop_time_s") if math.isfinite(threshold) else None
    crossing = _first_time(t, force > threshold)
    first_touch = _first_time(t, touched)
    return {
        "stop_threshold_N": float(threshold),
        "stopped": bool(summary.get("stopped")) and stop is not None,
        "stop_time_s": stop,
        "true_crossing_s": crossing,
        "stop_latency_s": None if stop is None or crossing is None else float(stop - crossing),
        "false_stop": bool(stop is not None and (first_touch is None or first_touch > stop)),
        "missed_stop": bool(crossing is not None and stop is None),
    }


@dc.dataclass(frozen=True)
class CampaignRunner:
    """The worker's runner: simulate, judge the log (the stop, and the run checks against the
    design record), re-run a shortened run at full length if its peak came in its last
    :data:`INCONCLUSIVE_TAIL` (picklable; the sweep engine sends it)."""

    full_durations: dict  # scenario name -> full duration [s] or None
    design: Mapping | None = None  # the design record (design.json) the runs are judged with
    limits: Mapping = dc.field(default_factory=dict)  # scenario name -> force limit [N] or None
    runs_dir: str | None = None  # where run folders go (RUNS_NAME in the campaign folder)
    write_runs: str = "failing"  # which runs get a run folder: one of WRITE_RUNS

    def __call__(self, cfg: ScenarioConfig) -> dict:
        metrics, result = self._judged(cfg)
        metrics["run_folder"] = self._write(cfg, metrics, result)
        return metrics

    def _write(self, cfg: ScenarioConfig, metrics: dict, result) -> str | None:
        """The run's folder under :attr:`runs_dir` (its name, relative to the campaign folder)
        when :attr:`write_runs` asks for it: ``all`` runs, or ``failing`` ones
        (:func:`run_fails`); None when none is written."""
        if self.runs_dir is None or self.write_runs == "none":
            return None
        if self.write_runs == "failing" and not run_fails(metrics, self.limits.get(cfg.name)):
            return None
        name = f"{cfg.name}-{run_key(cfg.name, cfg)[:12]}"
        write_run_folder(result, Path(self.runs_dir) / name, None, overwrite=True)
        return f"{RUNS_NAME}/{name}"

    def _judged(self, cfg: ScenarioConfig):
        result = run_scenario(cfg)
        full = self.full_durations.get(cfg.name)
        rerun = False
        peak_time = _peak_time(result.log)
        if (
            full is not None
            and cfg.duration < full
            and peak_time > cfg.duration - INCONCLUSIVE_TAIL
        ):
            result = run_scenario(dc.replace(cfg, duration=float(full)))
            rerun = True
        s = result.summary
        threshold = cfg.safety.stop_threshold if cfg.safety.stop else math.inf
        evidence = RunEvidence.from_run(result, in_design=False)
        failed = [c.what for c in run_checks(evidence, design=self.design) if c.passed is False]
        judged = judge_log(result.log, s, threshold)
        return {
            "sim_time_s": s.get("sim_time_s"),
            "ended_early": s.get("ended_early"),
            "time_to_safe_state_s": time_to_safe_state(
                result.log, self.limits.get(cfg.name), judged["stop_time_s"]
            ),
            "force_cap_acted": force_cap_acted(result.log, cfg),
            "peak_body_force_N": s.get("peak_body_force_N"),
            "peak_estimated_force_N": s.get("peak_estimated_force_N"),
            "max_tracking_error_m": s.get("max_tracking_error_m"),
            "diverged": not run_finished(s),  # diverged, or the simulation failed
            "sustained_oscillation": s.get("sustained_oscillation"),
            "rerun_full": rerun,
            "failed_checks": "; ".join(failed),
            **judged,
        }, result


def run_fails(metrics: Mapping, limit: float | None) -> bool:
    """Whether a run's metrics (:class:`CampaignRunner`'s) count against the design, as its row
    will (:func:`_fails`): the peak above ``limit`` [N], a divergence or a failed run check."""
    peak = metrics.get("peak_body_force_N")
    violation = limit is not None and peak is not None and peak > limit
    return bool(violation or metrics.get("diverged") or metrics.get("failed_checks"))


def common_samples(sampled: Sequence[Mapping]) -> set:
    """The sampled worlds (``sample`` of the sampled rows) that every scenario among the rows
    has run: a world counts as evidence once all of them ran it."""
    by_scenario: dict[str, set] = {}
    for r in sampled:
        by_scenario.setdefault(r["scenario"], set()).add(r["sample"])
    return set.intersection(*by_scenario.values()) if by_scenario else set()


def run_key(scenario: str, cfg: ScenarioConfig) -> str:
    """A run's identity: SHA-256 of its scenario name and its resolved config, every field with
    every number as a float (so 20 and 20.0 are one run), as sorted JSON."""
    text = json.dumps(_canonical(dc.asdict(cfg)), sort_keys=True)
    return hashlib.sha256(f"{scenario}\n{text}".encode()).hexdigest()


def _canonical(value):
    """``value`` with every number a float, tuples as lists and numpy scalars as Python's."""
    if isinstance(value, Mapping):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_canonical(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | float | np.integer | np.floating):
        return float(value)
    return value


def _body_norms(log: Mapping[str, np.ndarray]) -> np.ndarray | None:
    body = log.get("body_force")
    return None if body is None else np.linalg.norm(np.asarray(body), axis=1)


def time_to_safe_state(
    log: Mapping[str, np.ndarray], limit: float | None, stop_time: float | None
) -> float | None:
    """How long the person was at risk [s]: from the first time the body-region force reaches
    :data:`~hrisafe.diagrams.simulate.FREED_FRACTION` of ``limit`` to the safe state, the stop
    (``stop_time``, an obeyed stop's) or else the time from which the force stays below that
    share to the end of the run; 0 when the force never reached it or the stop came first; None
    when nobody was touched, there is no limit, or the force never fell back within the run."""
    body = _body_norms(log)
    if body is None or limit is None:
        return None
    t = np.asarray(log["time"])
    if not (body > TOUCH_FORCE).any():
        return None
    high = np.flatnonzero(body >= FREED_FRACTION * float(limit))
    if high.size == 0:
        return 0.0
    at_risk = float(t[high[0]])
    if stop_time is not None:
        return max(0.0, float(stop_time) - at_risk)
    if high[-1] + 1 >= t.size:
        return None  # still above it at the end of the run
    return float(t[high[-1] + 1]) - at_risk


def force_cap_acted(log: Mapping[str, np.ndarray], cfg: ScenarioConfig) -> bool | None:
    """Whether the PD's commanded Cartesian force reached its cap (``cartesian_pd.force_cap``
    [N]) while the body region was touched; None without a cap or without the
    ``commanded_force`` log."""
    cap = getattr(cfg.cartesian_pd, "force_cap", None)
    command = log.get("commanded_force")
    body = _body_norms(log)
    if cap is None or command is None or body is None:
        return None
    touched = body > TOUCH_FORCE
    if not touched.any():
        return False
    commanded = np.linalg.norm(np.asarray(command), axis=1)[touched]
    return bool(commanded.max() >= AT_CAP * float(cap))


def _peak_time(log: Mapping[str, np.ndarray]) -> float:
    body = log.get("body_force")
    if body is None or not len(log["time"]):
        return -math.inf
    return float(log["time"][np.argmax(np.linalg.norm(body, axis=1))])


# ----------------------------------------------------------------------------------------------
# Rows and the summary


def _world_columns(uncertainty: UncertaintySet) -> list[str]:
    return sorted(p.key for p in uncertainty.parameters)


def _row(run: CampaignRun, metrics: dict | None, error: str | None, limit, keys) -> dict:
    cfg = run.config
    row: dict[str, Any] = {
        "run": run.index,
        "scenario": run.scenario,
        "world": run.world.name,
        "fault": run.fault,
        "sample": run.world.sample,
        "seed": cfg.seed,
    }
    for key in keys:
        node = cfg
        for part in key.split("."):
            node = getattr(node, part)
        row[key] = json.dumps(node) if isinstance(node, list) else node
    m = dict(metrics or {})
    peak = m.get("peak_body_force_N")
    m["limit_N"] = limit
    m["margin_N"] = None if limit is None or peak is None else float(limit - peak)
    m["violation"] = bool(limit is not None and peak is not None and peak > limit)
    for name in METRICS:
        row[name] = m.get(name)
    row["error"] = error or ""
    return row


def _percentiles(values: Sequence[float]) -> dict | None:
    x = np.asarray([v for v in values if v is not None], dtype=float)
    if x.size == 0:
        return None
    return {f"p{p}": float(np.percentile(x, p)) for p in PERCENTILES} | {
        "min": float(x.min()),
        "max": float(x.max()),
    }


def _bad(row: dict) -> bool:
    """A run that says nothing reliable (failed, diverged, or a peak force that is not a
    number): counted against the design."""
    peak = row.get("peak_body_force_N")
    nan = isinstance(peak, float) and math.isnan(peak)
    return bool(row["error"]) or bool(row["diverged"]) or nan


def scenario_summary(rows: Sequence[dict]) -> dict:
    """campaign.json's entry for one scenario's rows."""
    peaks = [r["peak_body_force_N"] for r in rows]
    worst = None
    for r in rows:
        if r["peak_body_force_N"] is not None and (
            worst is None or r["peak_body_force_N"] > worst["peak_body_force_N"]
        ):
            worst = r
    return {
        "runs": len(rows),
        "violations": sum(bool(r["violation"]) for r in rows),
        "failed_or_diverged": sum(_bad(r) for r in rows),
        "worst_peak_body_force_N": None if worst is None else worst["peak_body_force_N"],
        "worst_sample": None if worst is None else worst["world"],
        "worst_run": None if worst is None else worst["run"],
        "limit_N": rows[0]["limit_N"] if rows else None,
        "peak_body_force_N": _percentiles(peaks),
        "margin_N": _percentiles([r["margin_N"] for r in rows]),
        "false_stops": sum(bool(r["false_stop"]) for r in rows),
        "missed_stops": sum(bool(r["missed_stop"]) for r in rows),
        "stop_latency_s": _percentiles([r["stop_latency_s"] for r in rows]),
    }


def _fails(row: dict) -> bool:
    """A run that counts against the design: a violation, a failed run or a failed run check."""
    return bool(row["violation"]) or _bad(row) or bool(row.get("failed_checks"))


def _violation_entry(row: dict) -> dict:
    return {
        "scenario": row["scenario"],
        "world": row["world"],
        "peak_body_force_N": row["peak_body_force_N"],
        "limit_N": row["limit_N"],
    }


def summarize_campaign(
    rows: Sequence[dict],
    *,
    samples: int,
    confidence: float,
    uncertainty: UncertaintySet,
    seed: int,
    epsilon: float = DEFAULT_EPSILON,
    design: Mapping | None = None,
    evidence: Sequence[RunEvidence] = (),
    design_yaml_hash: str | None = None,
    faults: FaultList | None = None,
) -> dict:
    """campaign.json: per scenario figures, the probability bound, the single-fault table
    (with ``faults``: the rows whose ``fault`` names one of its entries; the other figures are
    the worlds' alone), and the verdict of :func:`hrisafe.analysis.assessment.assess` over the
    design record, its own confirmation runs (``evidence``) and these facts."""
    fault_rows = [r for r in rows if r.get("fault")]
    rows = [r for r in rows if not r.get("fault")]
    beta = 1.0 - confidence
    names = list(dict.fromkeys(r["scenario"] for r in rows))
    per_scenario = {n: scenario_summary([r for r in rows if r["scenario"] == n]) for n in names}
    sampled = [r for r in rows if r["sample"] is not None]
    found = [r for r in rows if r["sample"] is None and r["world"] == SEARCH_WORLD]
    corners = [r for r in rows if r["sample"] is None and r["world"] != SEARCH_WORLD]
    n = len(common_samples(sampled))
    k = len({r["sample"] for r in sampled if _fails(r)})
    summary = {
        "uncertainty_set": uncertainty.name,
        "seed": int(seed),
        "samples": n,
        "planned_samples": int(samples),
        "corners": len({r["world"] for r in corners}),
        "runs": len(rows),
        "scenarios": per_scenario,
        "corner_violations": [_violation_entry(r) for r in corners if r["violation"]],
        "sample_violations": [_violation_entry(r) for r in sampled if r["violation"]],
        "searched_worlds": len(found),
        "search_violations": [_violation_entry(r) for r in found if r["violation"]],
        "runs_failing_checks": [
            {
                "run": r["run"],
                "scenario": r["scenario"],
                "world": r["world"],
                "failed": r["failed_checks"],
            }
            for r in rows
            if r.get("failed_checks")
        ],
        "violating_samples": k,
        "violation_probability_bound": violation_bound(n, k, beta) if n else 1.0,
        "violation_interval": list(violation_interval(n, k, confidence)),
        "confidence": confidence,
        "epsilon": epsilon,
        "target_samples": samples_needed(epsilon, beta),
        "design_yaml_sha256": design_yaml_hash,  # the design it ran (the report checks it)
    }
    if faults is not None:
        single_layer = bool((design or {}).get("single_layer"))
        summary["single_faults"] = single_fault_table(fault_rows, faults, single_layer)
    verdict = assess(design, evidence, design_yaml_hash=design_yaml_hash, campaign=summary)
    summary["assessment"] = verdict.to_dict()
    summary["verdict"] = verdict.verdict
    return summary


def layer_held(row: Mapping) -> str:
    """Which protective layer held the person under the limit in a fault run: ``stop`` (the
    stop tripped), ``force_cap`` (the PD's commanded force reached its cap), else
    ``compliance``; ``none`` when the limit broke, the run failed or diverged, or the arm ended
    in a sustained oscillation (:func:`hrisafe.metrics.sustained_oscillation`)."""
    if row.get("violation") or _bad(row) or row.get("sustained_oscillation"):
        return "none"
    if row.get("stopped"):
        return "stop"
    if row.get("force_cap_acted"):
        return "force_cap"
    return "compliance"


def single_fault_table(rows: Sequence[dict], faults: FaultList, single_layer: bool) -> dict:
    """campaign.json's ``single_faults``: one entry per fault run (fault, scenario, peak body
    force against the limit, margin, whether the stop tripped, the layer that held, how long
    the person was at risk before the safe state (:func:`time_to_safe_state`), the run checks
    it failed that the fault does not disable (:func:`~hrisafe.analysis.single_faults.
    unexpected_failures`), the verdict: PASS when the limit held, the run finished without an
    error or a divergence and it failed no such check)."""
    by_name = {f.name: f for f in faults.faults}
    table = []
    for r in rows:
        fault = by_name.get(r["fault"])
        disables = [] if fault is None else list(fault.disables)
        unexpected = unexpected_failures(r.get("failed_checks"), disables)
        oscillating = bool(r.get("sustained_oscillation"))  # no fault excuses it
        failed = bool(r["violation"]) or _bad(r) or bool(unexpected) or oscillating
        table.append(
            {
                "fault": r["fault"],
                "description": "" if fault is None else fault.description,
                "disables": disables,
                "scenario": r["scenario"],
                "run": r["run"],
                "peak_body_force_N": r["peak_body_force_N"],
                "limit_N": r["limit_N"],
                "margin_N": r["margin_N"],
                "stopped": bool(r.get("stopped")),
                "stop_time_s": r.get("stop_time_s"),
                "layer_held": layer_held(r),
                "time_to_safe_state_s": None if _bad(r) else r.get("time_to_safe_state_s"),
                "diverged": bool(r.get("diverged")),
                "sustained_oscillation": oscillating,
                "error": r.get("error") or "",
                "failed_checks": unexpected,
                "verdict": "FAIL" if failed else "PASS",
            }
        )
    return {
        "fault_list": faults.name,
        "single_layer": single_layer,
        "runs": len(table),
        "failing": sum(e["verdict"] == "FAIL" for e in table),
        "rows": table,
    }


# ----------------------------------------------------------------------------------------------
# The campaign


def run_campaign(
    scenarios: Sequence[CampaignScenario],
    uncertainty: UncertaintySet,
    *,
    samples: int,
    seed: int = 0,
    out_dir: str | os.PathLike,
    workers: int = 1,
    scheduler: str | None = None,
    pool: Executor | None = None,
    resume: bool = False,
    confidence: float = DEFAULT_CONFIDENCE,
    epsilon: float = DEFAULT_EPSILON,
    progress: bool = True,
    design: Mapping | None = None,
    evidence: Sequence[RunEvidence] = (),
    design_yaml_hash: str | None = None,
    worst_run_folder: bool = True,
    faults: FaultList | None = None,
    full_runs: bool = False,
    write_runs: str = "failing",
    search: Mapping[str, Mapping] | None = None,
) -> CampaignResult:
    """Plan, run (journaled, resumable) and summarise a campaign into ``out_dir``.

    The runs go where ``workers``, ``scheduler`` and ``pool`` say, as for every batch of runs
    (:func:`hrisafe.analysis.batch.run_jobs`): local processes (0: in this process), a Dask
    cluster, or a warm pool the caller started.

    Every run ends once its outcome is decided (``end_when_decided``, the rule of
    :mod:`hrisafe.diagrams.end_rule`) unless ``full_runs``, which simulates every run to its
    duration. Run folders (log, plots, scenario.yaml): ``worst_run/`` (the worlds' worst),
    ``worst_runs/<scenario>/`` (each scenario's worst world) and, by ``write_runs``, under
    ``runs/`` every failing run (``failing``, the default), every run (``all``) or none
    (``none``); campaign.json's ``run_folders`` lists them.

    With ``faults`` (a fault list, :mod:`hrisafe.analysis.single_faults`) every fault also runs
    in every scenario with a body region (:func:`plan_fault_runs`), after the worlds: its rows
    in campaign.csv (``fault`` names it) and campaign.json's ``single_faults`` table.

    ``design`` (the design record, design.json), ``evidence`` (its own confirmation runs) and
    ``design_yaml_hash`` go to :func:`hrisafe.analysis.assessment.assess` with the campaign's
    facts: the verdict is the design's and the campaign's together.

    ``search`` (by scenario name, each :meth:`~hrisafe.analysis.worst_search.SearchResult.to_dict`
    of :func:`~hrisafe.analysis.worst_search.search_worlds`) adds each scenario's worst world
    found to its runs (judged like a corner, by its own check) and to campaign.json's
    ``worst_search``.

    Raises:
        ParameterError: bad ``samples``, ``workers``, ``confidence`` or ``epsilon`` (nothing has
            run).
        RunsInterrupted: on Ctrl-C; the finished runs are in the journal
            (``resume=True`` runs only the rest).
    """
    require_in_range(
        "confidence", confidence, lower=0.0, upper=1.0, lower_inclusive=False, upper_inclusive=False
    )
    require_in_range(
        "epsilon", epsilon, lower=0.0, upper=1.0, lower_inclusive=False, upper_inclusive=False
    )
    require_choice("write_runs", write_runs, WRITE_RUNS)
    if not full_runs:
        scenarios = ended_when_decided(scenarios)
    searched = {
        name: World(SEARCH_WORLD, None, dict(entry["world"]))
        for name, entry in (search or {}).items()
    }
    runs = plan_campaign(scenarios, uncertainty, samples, seed, searched, progress=progress)
    if faults is not None:
        runs += plan_fault_runs(scenarios, faults, start=len(runs))
    limits = {sc.name: sc.limit for sc in scenarios}
    out = Path(out_dir)
    durations = {sc.name: sc.full_duration for sc in scenarios}
    runner = CampaignRunner(durations, design, limits, str(out / RUNS_NAME), write_runs)
    out.mkdir(parents=True, exist_ok=True)
    journal_path = out / JOURNAL_NAME
    jobs = [Job(r.config, {"scenario": r.scenario, "world": r.world.name}, r.key) for r in runs]
    # (a fault run with a world's config shares its key: the engine runs it once for both)
    results = run_jobs(
        jobs,
        runner,
        workers=workers,
        scheduler=scheduler,
        pool=pool,
        journal=journal_path,
        resume=resume,
        progress=progress,
    )
    ran = sum(not r.reused for r in results)
    reused = len(results) - ran
    keys = _world_columns(uncertainty)
    rows = [
        _row(run, result.summary, result.error, limits[run.scenario], keys)
        for run, result in zip(runs, results, strict=True)
    ]
    columns = list(rows[0]) if rows else []
    paths = {"journal": journal_path, "csv": write_csv(out / CSV_NAME, rows, columns)}
    parquet = write_parquet(out / PARQUET_NAME, rows, columns)
    if parquet is not None:
        paths["parquet"] = parquet
    summary = summarize_campaign(
        rows,
        samples=samples,
        confidence=confidence,
        uncertainty=uncertainty,
        seed=seed,
        epsilon=epsilon,
        design=design,
        evidence=evidence,
        design_yaml_hash=design_yaml_hash,
        faults=faults,
    )
    summary[CSV_DIGEST] = hashlib.sha256(paths["csv"].read_bytes()).hexdigest()
    summary["run_folders"] = _run_folders(runs, rows, results)
    if search:
        summary["worst_search"] = search_summary(search, rows)
    if worst_run_folder:
        worst = _worst_run([r for r in rows if not r["fault"]])  # the worlds' worst
        if worst is not None:
            paths["worst_run"] = _write_worst(runs[worst["run"]], worst, out / WORST_NAME, runner)
            summary["worst_run"] = {
                "scenario": worst["scenario"],
                "world": worst["world"],
                "peak_body_force_N": worst["peak_body_force_N"],
                "margin_N": worst["margin_N"],
                "folder": WORST_NAME,
            }
        summary["worst_runs"] = write_worst_runs(runs, rows, out, runner, worst)
    paths["json"] = write_json(out / JSON_NAME, summary)
    return CampaignResult(summary, rows, columns, paths, ran=ran, reused=reused)


def search_summary(search: Mapping[str, Mapping], rows: Sequence[dict]) -> dict:
    """campaign.json's ``worst_search``: per scenario the search's entry and the campaign's own
    run of that world (its peak and margin, which the replay command reproduces)."""
    out = {}
    for name, entry in search.items():
        ran = [r for r in rows if r["scenario"] == name and r["world"] == SEARCH_WORLD]
        out[name] = dict(entry) | {
            "campaign_run": ran[0]["run"] if ran else None,
            "campaign_peak_body_force_N": ran[0]["peak_body_force_N"] if ran else None,
            "campaign_margin_N": ran[0]["margin_N"] if ran else None,
        }
    return out


def _worst_run(rows: Sequence[dict]) -> dict | None:
    """The run with the smallest margin to its limit (the largest peak where no limit)."""
    judged = [r for r in rows if r["margin_N"] is not None]
    if judged:
        return min(judged, key=lambda r: (r["margin_N"], r["run"]))
    return None


def _write_worst(run: CampaignRun, row: dict, folder: Path, runner: CampaignRunner) -> Path:
    """The worst run's full run folder (log, plots, scenario.yaml), re-simulated in this process
    at the length its row was judged on (``run_scenario`` writes it atomically)."""
    cfg = run.config
    if row["rerun_full"]:
        cfg = dc.replace(cfg, duration=float(runner.full_durations[cfg.name]))
    return run_scenario(cfg, out_dir=folder, overwrite=True).out_dir  # a resume's: moved aside


def ended_when_decided(scenarios: Sequence[CampaignScenario]) -> list[CampaignScenario]:
    """``scenarios`` with every config ending once its outcome is decided
    (``end_when_decided``, :mod:`hrisafe.diagrams.end_rule`)."""
    return [dc.replace(sc, config=dc.replace(sc.config, end_when_decided=True)) for sc in scenarios]


def _run_folders(runs: Sequence[CampaignRun], rows: Sequence[dict], results) -> list[dict]:
    """campaign.json's ``run_folders``: each run folder the workers wrote (its run, scenario,
    world and folder relative to the campaign folder)."""
    folders = []
    for run, row, result in zip(runs, rows, results, strict=True):
        folder = (result.summary or {}).get("run_folder")
        if folder:
            folders.append(
                {
                    "run": run.index,
                    "scenario": run.scenario,
                    "world": row["world"],
                    "folder": folder,
                }
            )
    return folders


def write_worst_runs(
    runs: Sequence[CampaignRun],
    rows: Sequence[dict],
    out: Path,
    runner: CampaignRunner,
    overall: dict | None,
) -> dict:
    """Each scenario's worst world (:func:`_worst_run` over its rows, faults aside) as a run
    folder ``worst_runs/<scenario>/``; the overall worst's is a copy of ``worst_run/``.
    Returns campaign.json's ``worst_runs``: per scenario its run, world, peak, margin, folder."""
    entries = {}
    names = list(dict.fromkeys(r["scenario"] for r in rows if not r["fault"]))
    for name in names:
        worst = _worst_run([r for r in rows if not r["fault"] and r["scenario"] == name])
        if worst is None:
            continue
        folder = out / WORST_RUNS_NAME / name
        if overall is not None and worst["run"] == overall["run"] and (out / WORST_NAME).is_dir():
            move_aside(folder)  # a resumed campaign's earlier one
            folder.parent.mkdir(parents=True, exist_ok=True)
            shutil.copytree(out / WORST_NAME, folder)
        else:
            _write_worst(runs[worst["run"]], worst, folder, runner)
        entries[name] = {
            "run": worst["run"],
            "world": worst["world"],
            "peak_body_force_N": worst["peak_body_force_N"],
            "margin_N": worst["margin_N"],
            "folder": f"{WORST_RUNS_NAME}/{name}",
        }
    return entries
