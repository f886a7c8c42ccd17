"""The checks of one run (and the records they share with the request's checks).

:func:`run_checks` judges a :class:`RunEvidence` (a run's summary, config and log): the run
finished (no state left its physical bound, no solver failure); the body region's peak force
within its limit (the design's for the design's own runs, else the run's ``force_limit_N``);
the stop threshold below that limit (:func:`threshold_check`); no missed stop (the true force
past the threshold plus the stop's expected overshoot and no stop: :func:`missed_stop`); the
body-region and contact forces obeying their definitions (contact = body + push:
:func:`body_contact_check`); no sustained oscillation; the ISO/TS 15066 force and pressure
limits per contact episode of the log (:func:`assess_region`); Annex A's speed; a free-motion
run lasting past the motion; and, for the design's own runs, the designed gains and the
record's copy of the run.
:func:`hrisafe.analysis.assessment.assess` gathers them into the one verdict.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hrisafe.analysis import iso15066_limits, iso15066_runs
from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.end_rule import FREED_WITHIN
from hrisafe.diagrams.simulate import FREED_FRACTION
from hrisafe.errors import HrisafeError
from hrisafe.formatting import fmt
from hrisafe.models.gen3.links import contact_radius

#: Relative tolerance for "the run used the designed gains" [-].
GAIN_RTOL = 1e-9
#: Keys by which a design record's copy of a run (confirmed.runs) is matched to the run's summary:
#: the run's own outputs, which the confirmation does not redefine.
RUN_IDENTITY_KEYS = (
    "sim_time_s",
    "final_position_m",
    "peak_contact_force_N",
    "peak_estimated_force_N",
    "max_joint_torque_Nm",
)
#: Relative tolerance of "contact force = body force + push" [-] (rounding of a C++ Adder).
BODY_FORCE_TOL = 1e-9
#: Scenario name -> the kind of limit its body force is checked against.
CONTACT_LIMITS = {"clamping": "clamping", "collision": "collision"}


@dataclass(frozen=True)
class Check:
    """One check behind a verdict.

    Attributes:
        what: what was checked, in words (numbers through :func:`hrisafe.formatting.fmt`).
        passed: True / False (None: not applicable, shown but not counted).
        source: the file (and key) the values come from.
        inconclusive: the evidence is short of its target (``passed`` is then None): the
            verdict it joins can be INCONCLUSIVE at best, never PASS.
        qualifies: a check not made (``passed`` None) that a PASS must name beside it, e.g.
            "Drake confirmation: not run".
    """

    what: str
    passed: bool | None
    source: str
    inconclusive: bool = False
    qualifies: bool = False

    def to_dict(self) -> dict:
        out = {
            "what": self.what,
            "passed": self.passed,
            "source": self.source,
            "inconclusive": self.inconclusive,
        }
        return {**out, "qualifies": True} if self.qualifies else out


@dataclass(frozen=True)
class RunEvidence:
    """One simulated run, as :func:`assess` reads it.

    Attributes:
        name: the scenario name (``summary["scenario"]``).
        summary: its summary (``summary.json``; a confirmation run's extras included).
        config: the config it ran (``scenario.yaml``).
        log: its time series (``log.npz``); None: judged on the summary alone.
        in_design: one of the design's own confirmation runs.
    """

    name: str
    summary: Mapping
    config: ScenarioConfig
    log: Mapping | None = None
    in_design: bool = False

    @classmethod
    def from_run(cls, result, in_design: bool = True) -> RunEvidence:
        """From a ``hrisafe.diagrams.simulate.RunResult`` (``run_scenario``'s)."""
        summary = result.summary
        return cls(str(summary["scenario"]), summary, result.config, result.log, in_design)


@dataclass
class RegionAssessment:
    """A run's contact trace against one body region (``assessment`` None when impossible)."""

    run: RunEvidence
    region: str | None
    table: str | None
    basis: str  # where the region came from
    assessment: iso15066_runs.RunAssessment | None = None
    limits: iso15066_limits.RegionLimits | None = None
    error: str | None = None
    speed: float | None = None  # [m/s] the task speed (trajectory.speed)


def design_limits(design: Mapping) -> dict[str, float]:
    """Scenario kind -> the design's force limit [N] (``force_limits_N``, else the one limit)."""
    limits = dict(design.get("force_limits_N") or {})
    limit = design.get("force_limit_N")
    for kind in ("clamping", "collision"):
        if kind not in limits and limit is not None:
            limits[kind] = float(limit)
    return limits


def speed_check(who: str, speed: float, region: str, table: str, source: str) -> Check:
    v_max = iso15066_limits.region_limits(region, table=table, operational_mass=False).max_speed_m_s
    return Check(
        f"{who}: task speed {fmt(speed, 'm/s')} within the Annex A speed limit "
        f"{fmt(v_max, 'm/s')} of {region}"
        + ("" if v_max is not None else " (transient contact not permitted)"),
        v_max is not None and speed <= v_max,
        f"{source}; Annex A",
    )


def body_force(log: Mapping) -> np.ndarray:
    """The body region's force on the tool [N], (N, 3): ``contact_force - push_force``.

    The logged ``contact_force`` is the sum of every external force on the tool (the station's
    ground truth), so it includes a configured push (in the confirmation runs a constant
    disturbance standing for a payload); the push is not a contact with the body region.
    """
    force = np.asarray(log["contact_force"], dtype=float)
    if "push_force" in log:
        force = force - np.asarray(log["push_force"], dtype=float)
    return force


def _run_region(run: RunEvidence, design: Mapping | None) -> tuple[str | None, str | None, str]:
    s = run.summary
    if s.get("body_region"):
        table = s.get("body_region_table") or run.config.human.table
        return str(s["body_region"]), str(table), "the run's body region (summary.json)"
    if design is not None and design.get("region"):
        return (
            str(design["region"]),
            str(design.get("table") or run.config.human.table),
            "the run has no body region; assessed for the design's region (design.json)",
        )
    return None, None, "the run has no body region and no design names one: not assessed"


def assess_region(run: RunEvidence, design: Mapping | None = None) -> RegionAssessment:
    """The run's contact trace against its body region (ISO/TS 15066 Annex A).

    The region is the run's own; a run without one (no person on the path) is assessed for the
    design's region. The trace is :func:`body_force` (the simulated ground truth); the pressure
    is that of the part the region meets (the tool tip, or a link's cylinder, taken as a sphere
    of its radius: a smaller patch than the cylinder's, so never a lower pressure).
    """
    region, table, basis = _run_region(run, design)
    ra = RegionAssessment(run, region, table, basis, speed=float(run.config.trajectory.speed))
    if region is None:
        return ra
    if run.log is None:
        ra.error = "no log to assess"
        return ra
    try:
        ra.assessment = iso15066_runs.assess_run(
            run.log["time"],
            body_force(run.log),
            region,
            table=table,
            tool_radius=contact_radius(run.config.human.link),
        )
        ra.limits = iso15066_limits.region_limits(region, table=table, operational_mass=False)
    except HrisafeError as err:
        ra.error = " ".join(str(err).split())
    return ra


def _gains_match(config: ScenarioConfig, gains: Mapping) -> bool:
    a = config.admittance
    for key, values in (("mass", a.mass), ("damping", a.damping), ("stiffness", a.stiffness)):
        if not np.allclose(values, gains[key], rtol=GAIN_RTOL, atol=0.0):
            return False
    return True


def _motion_end(config: ScenarioConfig) -> float:
    """Time the reference reaches the goal [s]."""
    t = config.trajectory
    return t.start_time + float(np.linalg.norm(np.subtract(t.goal, t.start))) / t.speed


def run_checks(
    run: RunEvidence, region: RegionAssessment | None = None, design: Mapping | None = None
) -> list[Check]:
    """The checks of one run (module docstring); ``region`` from :func:`assess_region`."""
    region = assess_region(run, design) if region is None else region
    s = run.summary
    checks = [finished_check(run), _force_check(run, design)]
    checks += [threshold_check(run), missed_stop_check(run), body_contact_check(run)]
    checks += filter(None, [freed_check(run)])
    if "sustained_oscillation" in s:
        checks.append(
            Check(
                f"run {run.name}: no sustained oscillation at the end of the run "
                f"(joint speeds: {fmt(s.get('oscillation_amplitude_rad_s'), 'rad/s')})",
                not bool(s["sustained_oscillation"]),
                "summary.json sustained_oscillation",
            )
        )
    speed = None
    if run.in_design and design is not None and region.region == design.get("region"):
        speed = design.get("speed_m_s")
    checks += _region_checks(run, region, speed)
    if run.in_design and run.config.human.mode == "none":
        end = _motion_end(run.config)
        sim = s.get("sim_time_s")
        checks.append(
            Check(
                f"run {run.name}: lasted {fmt(sim, 's')}, past the end of the motion at "
                f"{fmt(end, 's')} (errors are not taken mid-motion)",
                sim is not None and sim >= end,
                "summary.json sim_time_s; scenario.yaml trajectory",
            )
        )
    if run.in_design and design is not None:
        checks += _provenance_checks(run, design)
    return checks


def freed_check(run: RunEvidence) -> Check | None:
    """The person is freed: after the stop latched on a clamp (``human.mode: clamping``, the
    stop obeyed), the body force falls below ``FREED_FRACTION`` of the force limit within
    ``FREED_WITHIN`` [s] of the stop and stays there (summary.json ``freed_time_s``); a run
    that ends while still pressed, however soon after the stop, fails. None when it does not
    apply (no clamp, no stop, the stop disabled)."""
    s = run.summary
    if s.get("human_mode") != "clamping" or not s.get("stopped") or not run.config.safety.stop:
        return None
    freed = s.get("freed_time_s")
    what = (
        f"run {run.name}: the person freed within {fmt(FREED_WITHIN, 's')} of the stop at "
        f"{fmt(s.get('stop_time_s'), 's')} (body force below {fmt(FREED_FRACTION * 100)} % of the "
        f"force limit {fmt(s.get('force_limit_N'), 'N')})"
    )
    if freed is None:
        what += (
            f": still pressed at the end of the run ({fmt(s.get('final_body_force_N'), 'N')} "
            f"at {fmt(s.get('sim_time_s'), 's')})"
        )
    elif freed > FREED_WITHIN:
        what += f": freed only after {fmt(freed, 's')}"
    return Check(
        what,
        freed is not None and freed <= FREED_WITHIN,
        "summary.json freed_time_s, stop_time_s",
    )


def finished_check(run: RunEvidence) -> Check:
    """The run reached its duration: no state left its physical bound, no solver failure."""
    s = run.summary
    bad = bool(s.get("diverged", False)) or bool(s.get("failed", False))
    what = "diverged" if s.get("diverged") else "failed"
    return Check(
        f"run {run.name}: simulation finished (no state left its physical bound, no solver "
        "failure)" + (f"; it {what}: {s.get('message')}" if bad else ""),
        not bad,
        "summary.json diverged, failed, message",
    )


def threshold_check(run: RunEvidence) -> Check:
    """The stop threshold lies below the force limit it protects (the design's rule: a stop
    at or above the limit cannot hold it, the force overshoots the threshold)."""
    s = run.summary
    threshold, limit = s.get("stop_threshold_N"), s.get("force_limit_N")
    below = s.get("stop_threshold_below_force_limit")
    if below is None and threshold is not None and limit is not None:
        below = bool(threshold < limit)  # a summary written before the key existed
    if threshold is None or limit is None or below is None:
        why = "the stop is disabled" if threshold is None else "no force limit applies"
        return Check(
            f"run {run.name}: stop threshold below the force limit: not applicable ({why})",
            None,
            "summary.json stop_threshold_N, force_limit_N",
        )
    return Check(
        f"run {run.name}: stop threshold {fmt(threshold, 'N')} below the force limit "
        f"{fmt(limit, 'N')} it protects ({s.get('force_limit_source')})",
        bool(below),
        "summary.json stop_threshold_below_force_limit",
    )


@dataclass(frozen=True)
class MissedStop:
    """The missed-stop test of one run (:func:`missed_stop`).

    Attributes:
        threshold: the stop threshold [N].
        detection_time: how long a working stop may take to see a force above its threshold
            [s]: three time constants of the estimator (and of its low-pass), the sensing
            latency and one tick.
        time: when the true force first passed the threshold and stayed above it for the
            detection time [s] (None: it never did, with the detection time left in the run).
        overshoot: how far the true force rose past the threshold within the detection time
            from ``time`` [N]: the expected overshoot of a stop that works.
        peak: the largest true force [N].
        missed: the stop was armed, the force passed threshold + overshoot (stayed above the
            threshold past the detection time) and the arm never stopped.
    """

    threshold: float
    detection_time: float
    time: float | None
    overshoot: float
    peak: float
    missed: bool


def detection_time(config: ScenarioConfig) -> float:
    """How long a working stop may take to see a force above its threshold [s]
    (:class:`MissedStop`)."""
    e = config.estimator
    slow = 3.0 / float(e.gain)  # the observer: 95 % of a step in three time constants
    if e.cutoff_hz > 0.0:
        slow += 3.0 / (2.0 * math.pi * float(e.cutoff_hz))
    return slow + (int(config.sensing.latency_steps) + 1) * config.controller.period


def missed_stop(run: RunEvidence) -> MissedStop | None:
    """Whether the armed stop missed a force it should have seen, from the log's true external
    force on the tool (``contact_force``: what the estimate estimates and the stop acts on);
    None without a log, or with the stop disabled."""
    s, log = run.summary, run.log
    if log is None or "contact_force" not in log or not len(log["time"]):
        return None
    if not s.get("stop_enabled", run.config.safety.stop) or s.get("stop_threshold_N") is None:
        return None
    t = np.asarray(log["time"], dtype=float)
    force = np.linalg.norm(np.asarray(log["contact_force"], dtype=float), axis=1)
    threshold = float(s["stop_threshold_N"])
    delay = detection_time(run.config)
    above = force > threshold
    # Each interval above the threshold: [first sample, last sample].
    edges = np.flatnonzero(np.diff(np.concatenate([[False], above, [False]]).astype(int)))
    when = overshoot = None
    for first, stop in zip(edges[::2], edges[1::2] - 1, strict=True):
        if t[stop] - t[first] >= delay - 1e-12:
            seen = (t >= t[first]) & (t <= t[first] + delay + 1e-12)
            when, overshoot = float(t[first]), float(force[seen].max() - threshold)
            break
    missed = when is not None and not bool(s.get("stopped"))
    return MissedStop(threshold, delay, when, overshoot or 0.0, float(force.max()), missed)


def missed_stop_check(run: RunEvidence) -> Check:
    """The armed stop came when the true force passed its threshold plus the expected
    overshoot (:func:`missed_stop`)."""
    m = missed_stop(run)
    if m is None:
        why = "no log" if run.log is None else "the stop is disabled"
        return Check(f"run {run.name}: no missed stop: not applicable ({why})", None, "log.npz")
    est = run.summary.get("peak_estimated_force_N")
    if m.time is None:
        what = (
            f"run {run.name}: no missed stop (the true force, peak {fmt(m.peak, 'N')}, never "
            f"stayed above the threshold {fmt(m.threshold, 'N')} for the stop's detection time "
            f"{fmt(m.detection_time, 's')})"
        )
    else:
        what = (
            f"run {run.name}: no missed stop: the true force passed the threshold "
            f"{fmt(m.threshold, 'N')} at {fmt(m.time, 's')} and the expected overshoot "
            f"{fmt(m.overshoot, 'N')} (its rise within the detection time "
            f"{fmt(m.detection_time, 's')}), reaching {fmt(m.peak, 'N')} (the estimate's peak "
            f"{fmt(est, 'N')}), "
            + ("and the arm stopped" if not m.missed else "and the arm never stopped")
        )
    return Check(
        what,
        not m.missed,
        "log.npz contact_force; summary.json stopped, stop_threshold_N; scenario.yaml estimator",
    )


def body_contact_check(run: RunEvidence) -> Check:
    """The forces obey their definitions: the external (contact) force on the tool is the body
    region's force plus the person's push, sample by sample (from the log), and so the peak
    body force is at most the peak contact force plus the peak push (from the summary)."""
    s = run.summary
    if not s.get("body_region") or s.get("peak_body_force_N") is None:
        return Check(
            f"run {run.name}: body and contact forces consistent: not applicable (no body region)",
            None,
            "summary.json",
        )
    body, contact = float(s["peak_body_force_N"]), float(s.get("peak_contact_force_N") or 0.0)
    push = float(s.get("peak_push_force_N") or 0.0)
    tol = BODY_FORCE_TOL * max(1.0, contact, body)
    ok = body <= contact + push + tol
    detail = (
        f"peak body {fmt(body, 'N')} <= peak contact {fmt(contact, 'N')} + push {fmt(push, 'N')}"
    )
    source = "summary.json peak_body_force_N, peak_contact_force_N, peak_push_force_N"
    log = run.log
    if log is not None and {"contact_force", "body_force"} <= set(log) and len(log["time"]):
        total = np.asarray(log["body_force"], dtype=float)
        if "push_force" in log:
            total = total + np.asarray(log["push_force"], dtype=float)
        gap = float(np.max(np.linalg.norm(np.asarray(log["contact_force"]) - total, axis=1)))
        if not gap <= tol:  # the text stays the summary's, the same with or without a log
            ok = False
            detail += f"; contact - (body + push) reaches {fmt(gap, 'N')} in the log"
        source += "; log.npz contact_force, body_force, push_force"
    return Check(
        f"run {run.name}: body and contact forces consistent (contact = body + push): {detail}",
        ok,
        source,
    )


def _force_check(run: RunEvidence, design: Mapping | None) -> Check:
    """The body region's peak force against the design's limit, or the run's own stop limit."""
    s = run.summary
    kind = CONTACT_LIMITS.get(run.name) if run.config.human.mode != "none" else None
    limit = design_limits(design).get(kind) if (run.in_design and design and kind) else None
    if limit is not None:
        peak = s.get("peak_body_force_N")
        source = "summary.json peak_body_force_N"
        if run.log is not None and "contact_force" in run.log and len(run.log["time"]):
            peak = float(np.linalg.norm(body_force(run.log), axis=1).max())
            source = "log.npz contact_force - push_force"
        return Check(
            f"run {run.name}: peak body-region force {fmt(peak, 'N')} within the design's "
            f"{kind} limit {fmt(limit, 'N')}",
            peak is not None and peak <= limit,
            f"{source}; design.json force_limits_N",
        )
    if (
        s.get("within_force_limit") is None
        and s.get("body_region")
        and (s.get("diverged") or s.get("failed"))
    ):
        return Check(
            f"run {run.name}: peak body-region force not judged: the run did not finish",
            None,
            "summary.json within_force_limit",
        )
    if s.get("within_force_limit") is None:
        return Check(
            f"run {run.name}: no body region on the path (no body-force limit applies)",
            None,
            "scenario.yaml human.mode",
        )
    return Check(
        f"run {run.name}: peak body-region force {fmt(s.get('peak_body_force_N'), 'N')} "
        f"within the force limit {fmt(s.get('force_limit_N'), 'N')} "
        f"({s.get('force_limit_source')})",
        bool(s["within_force_limit"]),
        "summary.json within_force_limit",
    )


def _region_checks(
    run: RunEvidence, ra: RegionAssessment, speed_checked: float | None = None
) -> list[Check]:
    """ISO/TS 15066 limits of the run's log and its Annex A speed (unless ``speed_checked``,
    the design's speed already checked for the same region, is the run's)."""
    if ra.region is None:
        return [Check(f"run {run.name}: ISO/TS 15066 assessment", None, ra.basis)]
    if ra.assessment is None:
        return [
            Check(
                f"run {run.name}: ISO/TS 15066 assessment ({ra.region}, {ra.table}) failed: "
                f"{ra.error}",
                False,
                "log.npz",
            )
        ]
    if not ra.assessment.episodes:  # nothing touched the region: nothing to hold to its limits
        checks = [
            Check(
                f"run {run.name}: ISO/TS 15066 force and pressure limits of {ra.region} "
                f"({ra.table}): not applicable (no contact with the body region in the run)",
                None,
                "log.npz contact_force - push_force; assess_run",
            )
        ]
    else:
        checks = [
            Check(
                f"run {run.name}: ISO/TS 15066 force and pressure limits of {ra.region} "
                f"({ra.table})",
                bool(ra.assessment.passed),
                "log.npz contact_force - push_force; assess_run",
            )
        ]
    if speed_checked is None or ra.speed != speed_checked:
        checks.append(
            speed_check(f"run {run.name}", ra.speed, ra.region, ra.table, "scenario.yaml speed")
        )
    return checks


def _provenance_checks(run: RunEvidence, design: Mapping) -> list[Check]:
    """The run used the designed gains and is the run the record describes."""
    gains = design.get("gains")
    copy = ((design.get("confirmed") or {}).get("runs") or {}).get(run.name)
    parts, ok = [], True
    if gains is not None:
        parts.append("with the designed gains")
        ok = ok and _gains_match(run.config, gains)
    if isinstance(copy, Mapping):
        keys = [k for k in RUN_IDENTITY_KEYS if k in copy and k in run.summary]
        parts.append("the run design.json describes")
        ok = ok and bool(keys) and all(_same(copy[k], run.summary[k]) for k in keys)
    if not parts:
        return []
    return [
        Check(
            f"run {run.name}: simulated " + " and is ".join(parts),
            ok,
            "scenario.yaml admittance; design.json gains, confirmed.runs; summary.json",
        )
    ]


def _same(a, b) -> bool:
    """Equal, with NaN equal to NaN and sequences compared element-wise."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b
