"""The checks of one run (and the records they share with the request's checks).

:func:`run_checks` judges a :class:`RunEvidence` (a run's summary, config and log): no
divergence; the body region's peak force within its limit (the design's for the design's own
runs, else the run's ``force_limit_N``); the stop threshold at or below that limit; no sustained
oscillation; the ISO/TS 15066 force and pressure limits per contact episode of the log
(:func:`assess_region`); Annex A's speed; a free-motion run lasting past the motion; and, for
the design's own runs, the designed gains and the record's copy of the run.
:func:`hrisafe.analysis.assessment.assess` gathers them into the one verdict.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hrisafe.analysis import iso15066_limits, iso15066_runs
from hrisafe.config import ScenarioConfig
from hrisafe.errors import HrisafeError
from hrisafe.formatting import fmt
from hrisafe.models.gen3.links import contact_radius

#: Relative tolerance for "the run used the designed gains" [-].
GAIN_RTOL = 1e-9
#: Keys by which a design record's copy of a run (verified.runs) is matched to the run's summary:
#: the run's own outputs, which the verification does not redefine.
RUN_IDENTITY_KEYS = (
    "sim_time_s",
    "final_position_m",
    "peak_contact_force_N",
    "peak_estimated_force_N",
    "max_joint_torque_Nm",
)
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
    """

    what: str
    passed: bool | None
    source: str
    inconclusive: bool = False

    def to_dict(self) -> dict:
        return {
            "what": self.what,
            "passed": self.passed,
            "source": self.source,
            "inconclusive": self.inconclusive,
        }


@dataclass(frozen=True)
class RunEvidence:
    """One simulated run, as :func:`assess` reads it.

    Attributes:
        name: the scenario name (``summary["scenario"]``).
        summary: its summary (``summary.json``; a verification run's extras included).
        config: the config it ran (``scenario.yaml``).
        log: its time series (``log.npz``); None: judged on the summary alone.
        in_design: one of the design's own verification runs.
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
    ground truth), so it includes a configured push (in the verification runs a constant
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
    checks = [
        Check(
            f"run {run.name}: simulation did not diverge",
            not bool(s.get("diverged", False)),
            "summary.json diverged",
        )
    ]
    checks.append(_force_check(run, design))
    if s.get("stop_threshold_within_force_limit") is False:
        checks.append(
            Check(
                f"run {run.name}: stop threshold {fmt(s.get('stop_threshold_N'), 'N')} at or "
                f"below the force limit {fmt(s.get('force_limit_N'), 'N')} it protects",
                False,
                "summary.json stop_threshold_within_force_limit",
            )
        )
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
    checks = [
        Check(
            f"run {run.name}: ISO/TS 15066 force and pressure limits of {ra.region} ({ra.table})",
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
    copy = ((design.get("verified") or {}).get("runs") or {}).get(run.name)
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
            "scenario.yaml admittance; design.json gains, verified.runs; summary.json",
        )
    ]


def _same(a, b) -> bool:
    """Equal, with NaN equal to NaN and sequences compared element-wise."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b
