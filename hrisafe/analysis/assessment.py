"""One verdict: a design's record and its runs turned into PASS or FAIL, with every check behind it.

:func:`assess` is the one place that decides; ``hrisafe optimize``, the confirmation, the report
and the tests call it, so they cannot disagree. The verdict is PASS when there is at least one
applicable check and every applicable one passes, so it is never more optimistic than any of
its parts. The checks:

* the request (a design record, the ``design.json`` object of
  :mod:`hrisafe.optimization.design.design_io`): the certificates and the closed loop's stability,
  the stop threshold [N] below the force limit [N], limits the body-region table permits, the
  predicted peak forces [N] and tool pressures [N/cm^2] within their limits, the worst position
  error [m] smaller than the path, the task speed [m/s] within Annex A's, and ``design.yaml``
  being the file the record was made from;
* each run (:class:`~hrisafe.analysis.run_checks.RunEvidence`): the checks of
  :func:`~hrisafe.analysis.run_checks.run_checks`, and, for the design's own runs, the designed
  gains and the record's copy of the run;
* a campaign (``campaign``, the facts of ``campaign.json``): the checks of
  :mod:`hrisafe.analysis.campaign_checks`.

Each check names what it compares and with what; the list with the reasons behind each is in
docs/design.md, section "The front door, the verdict and the design folder".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from hrisafe.analysis import iso15066, iso15066_runs
from hrisafe.analysis.campaign_checks import campaign_checks
from hrisafe.analysis.run_checks import (
    Check,
    RegionAssessment,
    RunEvidence,
    assess_region,
    design_limits,
    run_checks,
    speed_check,
)
from hrisafe.errors import InfeasibleError
from hrisafe.formatting import fmt, verdict
from hrisafe.models.body_regions import load_region
from hrisafe.models.contact_classification import ContactEpisode

#: The qualifier of a design verdict made without its Drake confirmation runs.
NOT_CONFIRMED = "Drake confirmation: not run"


@dataclass
class Assessment:
    """The verdict of :func:`assess`.

    Attributes:
        passed: True when there is at least one applicable check and every one passed.
        checks: every check, request first, then per run.
        regions: each run's contact trace against its body region (for the report's pages).
    """

    passed: bool
    checks: list[Check] = field(default_factory=list)
    regions: list[RegionAssessment] = field(default_factory=list)

    @property
    def inconclusive(self) -> bool:
        """No check failed, but one's evidence is short of its target (``Check.inconclusive``)."""
        return not self.failures and any(c.inconclusive for c in self.checks)

    @property
    def verdict(self) -> str:
        """``"PASS"``, ``"FAIL"`` or ``"INCONCLUSIVE"`` (never PASS with inconclusive evidence)."""
        if self.inconclusive:
            return verdict(None, inconclusive=True)
        return verdict(self.passed and not any(c.inconclusive for c in self.checks))

    @property
    def failures(self) -> list[Check]:
        """The checks that failed, in order."""
        return [c for c in self.checks if c.passed is False]

    @property
    def qualifiers(self) -> list[str]:
        """The checks not made that a PASS names beside it (``Check.qualifies``)."""
        return [c.what for c in self.checks if c.qualifies]

    def reason(self) -> str:
        """One line: PASS (and what was not checked, e.g. ``PASS (Drake confirmation: not
        run)``), ``FAIL, not met:`` and the claims that failed, or INCONCLUSIVE and what is
        short."""
        if self.inconclusive:
            short = [c.what for c in self.checks if c.inconclusive]
            return f"{self.verdict}: " + "; ".join(short)
        if self.passed:
            return "PASS" + (f" ({'; '.join(self.qualifiers)})" if self.qualifiers else "")
        failed = self.failures
        if not failed:
            return "FAIL: nothing applicable was checked"
        # A check's ``what`` states the claim ("peak ... within the force limit ..."): a failure
        # says it is not met, so the line cannot read as the opposite of what happened.
        return "FAIL, not met: " + "; ".join(c.what for c in failed)

    def text(self) -> str:
        """Every check on its own line, the verdict last."""
        lines = [f"{verdict(c.passed, c.inconclusive):>4}  {c.what}" for c in self.checks]
        return "\n".join([*lines, f"verdict: {self.reason()}"])

    def to_dict(self) -> dict:
        """JSON-ready: ``passed``, ``inconclusive``, ``verdict``, ``reason``, ``qualifiers`` and
        ``checks``."""
        return {
            "passed": self.passed,
            "inconclusive": self.inconclusive,
            "verdict": self.verdict,
            "reason": self.reason(),
            "qualifiers": self.qualifiers,
            "checks": [c.to_dict() for c in self.checks],
        }


def overall(checks: Sequence[Check]) -> bool:
    """True when there is at least one applicable check, every applicable one passed and none
    is inconclusive (an inconclusive check is never a pass)."""
    applicable = [c.passed for c in checks if c.passed is not None]
    return bool(applicable) and all(applicable) and not any(c.inconclusive for c in checks)


def assess(
    design=None,
    runs: Sequence = (),
    *,
    design_yaml_hash: str | None = None,
    campaign: Mapping | None = None,
) -> Assessment:
    """The one verdict over a design record, runs and a campaign (module docstring).

    Runs no Drake simulation: it judges the records and runs it is given.

    Args:
        design: the design record (``design.json``'s mapping); or what ``hrisafe.design_gains``
            or ``hrisafe.confirm_design`` returned (a ``GainDesign``, a ``Confirmation``: any
            object with a ``record()`` method giving that mapping; a ``Confirmation``'s own
            ``runs`` are judged too); or None (runs only).
        runs: the runs to judge: :class:`RunEvidence` (those with ``in_design`` are the
            design's own) or what ``hrisafe.run_scenario`` returned (a ``RunResult``, taken
            as one of the design's own runs, :meth:`RunEvidence.from_run`).
        design_yaml_hash: sha256 of the design.yaml read beside the record (checked against
            the record's ``config_hash``); None: not checked.
        campaign: a campaign's summary (``campaign.json``), or None.

    Returns:
        The :class:`Assessment`.
    """
    if design is not None and not isinstance(design, Mapping):
        runs = [*getattr(design, "runs", ()), *runs]
        design = design.record()
    runs = [r if isinstance(r, RunEvidence) else RunEvidence.from_run(r) for r in runs]
    checks: list[Check] = []
    if design is not None and design.get("kind") == "schedule":
        checks += schedule_checks(design)
    elif design is not None:
        checks += request_checks(design, design_yaml_hash)
        checks += _record_run_checks(design, {r.name for r in runs if r.in_design})
    regions = []
    for run in runs:
        region = assess_region(run, design)
        regions.append(region)
        checks += run_checks(run, region, design)
    if campaign is not None:
        checks += campaign_checks(campaign, design_yaml_hash)
    return Assessment(overall(checks), checks, regions)


# ----------------------------------------------------------------------------------------------
# A gain schedule


def schedule_checks(schedule: Mapping) -> list[Check]:
    """The checks of a gain schedule (``schedule.json``): each designed region's own verdict,
    the regions without a design (no contact admitted: not judged here), the fallback gains
    against every region, and the switching certificate."""
    checks = []
    for entry in schedule.get("regions", ()):
        region = entry.get("region")
        if entry.get("record") is None:
            checks.append(
                Check(
                    f"{region}: {entry.get('status')} ({entry.get('reason')}); "
                    f"{entry.get('action')} while it is nearest the tool: no contact admitted, "
                    "not judged here",
                    None,
                    f"schedule.json regions.{region}",
                )
            )
            continue
        own = assess(entry["record"])
        checks.append(
            Check(f"{region}: design {own.reason()}", own.passed, f"schedule.json {region}")
        )
    fallback = schedule.get("conservative") or {}
    checks.append(
        Check(
            f"fallback gains while the perception is uncertain: {fallback.get('why')}",
            bool(fallback.get("safe_for_all")),
            "schedule.json conservative",
        )
    )
    switching = schedule.get("switching")
    checks.append(
        Check(
            "switching between the scheduled gains is stable: "
            + ("no gain set designed" if switching is None else switching["detail"]),
            None if switching is None else bool(switching["holds"]),
            "schedule.json switching",
        )
    )
    return checks


# ----------------------------------------------------------------------------------------------
# The request


def permitted_force_limit(region: str, table: str) -> float:
    """The highest force limit [N] ``table`` permits a design for ``region``: the smaller of its
    quasi-static and transient limits (a design's limit holds for its clamping and its
    collision alike); the quasi-static one where no transient contact is permitted."""
    r = load_region(region, table)
    if r.transient_force is None:
        return float(r.quasi_static_force)
    return float(min(r.quasi_static_force, r.transient_force))


def require_permitted(region: str, table: str, force_limit: float | None = None) -> None:
    """Raise InfeasibleError for a request the body-region table does not permit.

    A region with which the table permits no transient contact cannot be met in a collision
    at any speed; a ``force_limit`` [N] above the region's quasi-static or transient limit is
    one the table does not permit.
    """
    r = load_region(region, table)
    if r.transient_force is None:
        raise InfeasibleError(
            f"{region}: {table} permits no transient contact; no speed is permissible for a "
            "collision; plan to avoid contact or choose another region"
        )
    if force_limit is not None:
        highest = permitted_force_limit(region, table)
        if force_limit > highest:
            raise InfeasibleError(
                f"force limit {fmt(force_limit, 'N')} is above what {table} permits for "
                f"{region} (quasi-static {fmt(r.quasi_static_force, 'N')}, transient "
                f"{fmt(r.transient_force, 'N')}); use at most {fmt(highest, 'N')}"
            )


def request_checks(design: Mapping, design_yaml_hash: str | None = None) -> list[Check]:
    """The checks of the request and the design's own claims (module docstring)."""
    checks = [
        Check(
            f"certificate {name} holds (margin {fmt(cert.get('margin'))})",
            bool(cert["holds"]),
            f"design.json certificates.{name}",
        )
        for name, cert in design.get("certificates", {}).items()
    ]
    rho = design.get("spectral_radius")
    if rho is not None:
        checks.append(
            Check(
                f"discrete closed loop stable over the region's stiffness range (spectral "
                f"radius {fmt(rho)} < 1)",
                rho < 1.0,
                "design.json spectral_radius",
            )
        )
    checks += _margin_checks(design)
    checks += _transverse_checks(design)
    limits = design_limits(design)
    checks += _stop_checks(design, limits)
    region, table = design.get("region"), design.get("table")
    if region and table:
        checks += _standard_checks(design, str(region), str(table), limits)
    checks += _error_checks(design)
    recorded = design.get("config_hash")
    if design_yaml_hash is not None:
        checks.append(
            Check(
                "design.yaml is the file design.json was made from (sha256)",
                None if recorded is None else recorded == design_yaml_hash,
                "design.json config_hash" if recorded else "design.json has no config_hash",
            )
        )
    if design.get("confirmed") is None:
        checks.append(Check(NOT_CONFIRMED, None, "design.json confirmed", qualifies=True))
    return checks


def _margin_checks(design: Mapping) -> list[Check]:
    """Whether the coupled loop stays robustly stable with each gain and the control period off
    by the factors design.json's ``stability_margins`` names (K x2, B x0.5, M x0.5, the longer
    period). A design is made to hold them (the gain design's stability bound), so one not held
    fails the design, except the period where the PD alone does not hold it against the region
    (``pd_holds`` false: no admittance gains would): a limit of the controller, named beside the
    verdict with the longest period the design holds."""
    checks = []
    for name, m in (design.get("stability_margins") or {}).items():
        edge = m.get("edge_factor")
        where = "no edge found" if edge is None else f"its edge x{fmt(edge)}"
        change = f"{m['parameter']} x{fmt(m['factor'])} ({where})"
        source = f"design.json stability_margins.{name}"
        claim = f"robustly stable with {change}"
        if not m["stable"] and m.get("pd_holds") is False:
            checks.append(_pd_limit(claim, "at the longer period", source))
        else:
            checks.append(Check(claim, bool(m["stable"]), source))
    return checks


def _pd_limit(claim: str, where: str, source: str) -> Check:
    """The qualifier for a stability ``claim`` not held where the PD alone (the admittance held
    still) is not robustly stable either: a limit of the controller, not of the design."""
    what = (
        f"NOT {claim}: in the reduced loop model the PD alone is not, against this region, "
        f"{where} (a controller limit)"
    )
    return Check(what, None, source, qualifies=True)


def _transverse_checks(design: Mapping) -> list[Check]:
    """Whether the axes across the motion hold the stability margins in contact at their
    damping (design.json ``transverse_axes``; designs without the key have none). Where the PD
    alone does not (``pd_holds`` false: no admittance gains would), a limit of the controller,
    named beside the verdict as :func:`_margin_checks` names a PD-limited period."""
    t = design.get("transverse_axes")
    if t is None:
        return []
    b = fmt(t["damping_N_s_per_m"], "N s/m")
    claim = f"robustly stable across the motion (x, z) in contact, with its margins, at B {b}"
    source = "design.json transverse_axes"
    if not t["stable"] and t.get("pd_holds") is False:
        return [_pd_limit(claim, "across the motion", source)]
    return [Check(claim, bool(t["stable"]), source)]


def _stop_checks(design: Mapping, limits: dict[str, float]) -> list[Check]:
    threshold = design.get("stop_threshold_N")
    limit = limits.get("clamping")
    if threshold is None or limit is None:
        return []
    robust = design.get("robustness") or {}
    floor = robust.get("floor_N")
    if floor is None:
        return [
            Check(
                f"stop threshold {fmt(threshold, 'N')} below the force limit {fmt(limit, 'N')}",
                threshold < limit,
                "design.json stop_threshold_N; force_limits_N",
            )
        ]
    # Over an uncertainty set the threshold also clears what free motion makes the estimate read.
    return [
        Check(
            f"stop threshold {fmt(threshold, 'N')} in [false-stop floor {fmt(floor, 'N')}, "
            f"limit {fmt(limit, 'N')})",
            floor <= threshold < limit,
            "design.json robustness",
        )
    ]


def _standard_checks(design: Mapping, region: str, table: str, limits) -> list[Check]:
    """The limits against the table's, the predicted peaks, pressures and the task speed."""
    r = load_region(region, table)
    checks = []
    table_limits = {"clamping": r.quasi_static_force, "collision": r.transient_force}
    kinds = {"clamping": "quasi-static", "collision": "transient"}
    if "collision" in limits and r.transient_force is None:
        checks.append(
            Check(
                f"collision: {table} permits no transient contact with {region}; no speed is "
                "permissible for a collision (plan to avoid contact or choose another region)",
                False,
                table,
            )
        )
    within = {k: v for k, v in limits.items() if k in table_limits and table_limits[k] is not None}
    if within:
        checks.append(
            Check(
                "limits within those "
                + f"{table} permits for {region}: "
                + ", ".join(
                    f"{k} {fmt(v, 'N')} (its {kinds[k]} limit {fmt(table_limits[k], 'N')})"
                    for k, v in within.items()
                ),
                all(v <= table_limits[k] for k, v in within.items()),
                f"design.json force_limits_N; {table}",
            )
        )
    predicted = design.get("predicted") or {}
    peaks = {
        "clamping": predicted.get("peak_force_clamping_N"),
        "collision": predicted.get("peak_force_collision_N"),
    }
    judged = {k: p for k, p in peaks.items() if p is not None and k in limits}
    if judged:
        checks.append(
            Check(
                "predicted peaks within the design's limits: "
                + ", ".join(
                    f"{k} {fmt(p, 'N')} (limit {fmt(limits[k], 'N')})" for k, p in judged.items()
                ),
                all(p <= limits[k] for k, p in judged.items()),
                "design.json predicted.peak_force_*_N; force_limits_N",
            )
        )
    checks += _pressure_checks(peaks, r)
    speed = design.get("speed_m_s")
    if speed is not None:
        checks.append(speed_check("design", float(speed), region, table, "design.json speed_m_s"))
    return checks


def _pressure_checks(peaks: Mapping, region) -> list[Check]:
    """Tool pressure at the predicted peaks, judged as a run's episodes are (assess_episodes)."""
    kinds = {"clamping": iso15066.QUASI_STATIC, "collision": iso15066.TRANSIENT}
    episodes = [
        ContactEpisode(0.0, 0.0, 0.0, float(peaks[k]), kinds[k])
        for k in kinds
        if peaks.get(k) is not None
    ]
    if not episodes:
        return []
    result = iso15066_runs.assess_episodes(episodes, region)
    judged = [e for e in result.episodes if e.force_limit_N is not None]  # else: not permitted
    if not judged:
        return []
    parts = ", ".join(
        f"{e.kind} {fmt(e.peak_pressure_N_per_cm2, 'N/cm^2')} (limit "
        f"{fmt(e.pressure_limit_N_per_cm2, 'N/cm^2')})"
        for e in judged
    )
    return [
        Check(
            f"predicted tool pressure at the peaks within the limits of {result.region} "
            f"({result.pressure_body_area}): {parts}",
            all(e.pressure_ok for e in judged),
            f"design.json predicted; {result.table}",
        )
    ]


def _error_checks(design: Mapping) -> list[Check]:
    path = design.get("path_length_m")
    errors = {
        part: (design.get(part) or {}).get("steady_error_m") for part in ("predicted", "confirmed")
    }
    errors = {part: err for part, err in errors.items() if err is not None}
    if path is None or not errors:
        return []
    return [
        Check(
            "worst position error "
            + ", ".join(f"{part} {fmt(err, 'm')}" for part, err in errors.items())
            + f", smaller than the path {fmt(path, 'm')}",
            all(err < path for err in errors.values()),
            "design.json " + ", ".join(f"{p}.steady_error_m" for p in errors) + "; path_length_m",
        )
    ]


def _record_run_checks(design: Mapping, given: set[str]) -> list[Check]:
    """The record's own verdict on the confirmation runs not given as evidence."""
    runs = (design.get("confirmed") or {}).get("runs") or {}
    checks = []
    for name, rec in runs.items():
        if name in given or not isinstance(rec, Mapping):
            continue
        checks.append(
            Check(
                f"run {name} (design.json): simulation finished (did not diverge or fail)",
                not (bool(rec.get("diverged", False)) or bool(rec.get("failed", False))),
                f"design.json confirmed.runs.{name}.diverged",
            )
        )
        within = rec.get("within_design_limit")
        if within is not None:
            checks.append(
                Check(
                    f"run {name} (design.json): peak body-region force "
                    f"{fmt(rec.get('peak_body_force_N'), 'N')} within its limit "
                    f"{fmt(rec.get('limit_N'), 'N')}",
                    bool(within),
                    f"design.json confirmed.runs.{name}.within_design_limit",
                )
            )
    return checks
