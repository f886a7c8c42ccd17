"""A gain schedule: admittance gains and a stop threshold for each body region, for one task.

The thesis (section 7.2) proposes a camera that recognises the body part nearest the tool and
changes the gains accordingly. :func:`design_schedule` designs (B, K, stop threshold) for each
region of a table with :func:`gain_design.design_gains`, the same task for all, and adds what a
schedule needs beyond its entries:

* regions the table does not permit contact with (ISO/TS 15066: no transient contact with the
  skull, face or neck) or whose limits no gains meet keep their reason and fall back to a
  **protective stop** while they are nearest the tool (no contact is admitted there);
* the **conservative gains**, used while the perception is uncertain or stale: among the designed
  entries, the one whose gains keep every designed region's limits on the reduced model, with
  the largest smallest margin (checked against each region, not assumed);
* the **switching certificate** (:mod:`hrisafe.optimization.schedule.switching`) over the designed
gain
  sets on the coupled 1 kHz loop (:mod:`hrisafe.optimization.model.loop_stability`), for body
  stiffnesses up to the stiffest scheduled region's.
"""

from __future__ import annotations

import dataclasses as dc
import math

from hrisafe.analysis.assessment import assess, require_permitted
from hrisafe.errors import InfeasibleError, ParameterError
from hrisafe.models.body_regions import canonical_name, region_names
from hrisafe.optimization.certificates import (
    Certificate,
    certified_stiffness,
    certify_design,
    design_loop,
)
from hrisafe.optimization.design.design_problem import evaluate, make_problem
from hrisafe.optimization.design.design_spec import DesignSpec, GainDesign
from hrisafe.optimization.design.gain_design import design_gains
from hrisafe.optimization.design.record import design_record
from hrisafe.optimization.schedule.switching import (
    SwitchingCertificate,
    coupled_closed_loop,
    switching_certificate,
)

#: Status of a schedule entry.
DESIGNED, NOT_PERMITTED, INFEASIBLE = "designed", "not_permitted", "infeasible"
#: What the loop does while an entry's region is nearest the tool.
OWN_GAINS, PROTECTIVE_STOP = "own_gains", "protective_stop"


@dc.dataclass
class ScheduleEntry:
    """One region of a schedule.

    Attributes:
        region: canonical region name.
        status: :data:`DESIGNED`, :data:`NOT_PERMITTED` or :data:`INFEASIBLE`.
        reason: why the region has no design (None when designed).
        action: :data:`OWN_GAINS` (its design) or :data:`PROTECTIVE_STOP`.
        design: its :class:`GainDesign` (None without one).
        certificates: its certificates (robust stability, passivity).
        record: its design.json record with ``assessment`` (None without a design).
    """

    region: str
    status: str
    reason: str | None = None
    action: str = OWN_GAINS
    design: GainDesign | None = None
    certificates: dict[str, Certificate] = dc.field(default_factory=dict)
    record: dict | None = None

    @property
    def designed(self) -> bool:
        return self.status == DESIGNED


@dc.dataclass(frozen=True)
class CrossCheck:
    """A designed entry's gains (and stop threshold) on another region's reduced model."""

    region: str  # the region the gains meet
    peak_force_clamping: float  # [N]
    peak_force_collision: float  # [N]
    limit_clamping: float  # [N]
    limit_collision: float  # [N]
    feasible: bool  # both limits met and the gains stable over the region's stiffness band

    @property
    def margin(self) -> float:
        """Smallest relative margin to the two limits [-] (negative: a limit broken)."""
        return min(
            1.0 - self.peak_force_clamping / self.limit_clamping,
            1.0 - self.peak_force_collision / self.limit_collision,
        )


@dc.dataclass
class Conservative:
    """The gains used while the perception is uncertain or stale.

    Attributes:
        region: the entry whose gains are used (None when no entry is designed).
        safe_for_all: its gains keep every designed region's limits (reduced model).
        checks: its gains on each designed region.
        why: how it was chosen.
    """

    region: str | None
    safe_for_all: bool
    checks: list[CrossCheck]
    why: str


@dc.dataclass
class GainSchedule:
    """Per-region designs for one task, with the fallback and the switching certificate."""

    table: str
    speed: float  # [m/s]
    law: str
    force_limit: float | None  # [N] given for every region (None: each region's own)
    entries: list[ScheduleEntry]
    conservative: Conservative
    switching: SwitchingCertificate | None

    @property
    def designed(self) -> list[ScheduleEntry]:
        return [e for e in self.entries if e.designed]

    def entry(self, region: str) -> ScheduleEntry:
        """The entry of ``region`` (canonical name or alias)."""
        name = canonical_name(region, self.table)
        for e in self.entries:
            if e.region == name:
                return e
        raise ParameterError(
            f"region {region!r} is not in the schedule; it has {', '.join(self.region_names)}"
        )

    @property
    def region_names(self) -> list[str]:
        return [e.region for e in self.entries]


def schedule_regions(table: str, regions=None) -> list[str]:
    """The canonical names of ``regions`` (aliases resolved, order kept, no repeats); every
    region of ``table`` when None."""
    if regions is None:
        return list(region_names(table))
    out: list[str] = []
    for name in regions:
        canonical = canonical_name(str(name).strip(), table)
        if canonical not in out:
            out.append(canonical)
    if not out:
        raise ParameterError("a schedule needs at least one region; got none")
    return out


def design_schedule(
    regions, table: str, *, force_limit=None, speed=None, law: str = "thesis", progress=None
) -> GainSchedule:
    """Design every region of the schedule, choose its fallback and certify its switching.

    Args:
        regions: region names of ``table`` (aliases allowed); None: every region of the table.
        table: body-region table.
        force_limit: limit [N] for every region (None: each region's own limits).
        speed: task speed [m/s] (the thesis's 3 cm/s if None); law: admittance law.
        progress: optional ``progress(message)`` called as each region is done.
    """
    base = DesignSpec(force_limit=force_limit, table=table, law=law)
    if speed is not None:
        base = dc.replace(base, speed=float(speed))
    entries = []
    for name in schedule_regions(table, regions):
        entry = _design_entry(dc.replace(base, region=name))
        entries.append(entry)
        if progress is not None:
            progress(_entry_line(entry))
    designed = [e for e in entries if e.designed]
    conservative = choose_conservative(designed)
    switching = None
    if designed:
        loops = [design_loop(e.design) for e in designed]
        stiffnesses = [certified_stiffness(e.design) for e in designed]  # the sets' bands too
        switching = switching_certificate(
            distinct_gains(loops),
            max(stiffnesses),
            stiffnesses=stiffnesses,
            closed_loop=coupled_closed_loop,
        )
    return GainSchedule(table, base.speed, law, force_limit, entries, conservative, switching)


def _design_entry(spec: DesignSpec) -> ScheduleEntry:
    # DesignSpec refuses regions without an effective mass; require_permitted the standard's.
    try:
        require_permitted(spec.region, spec.table, spec.force_limit)
    except InfeasibleError as err:
        return ScheduleEntry(spec.region, NOT_PERMITTED, _one_line(err), PROTECTIVE_STOP)
    try:
        design = design_gains(spec)
    except InfeasibleError as err:
        return ScheduleEntry(spec.region, INFEASIBLE, _one_line(err), PROTECTIVE_STOP)
    certificates = certify_design(design)
    timing = {"ipopt_total_s": float(sum(design.solve_times)), "design_s": None}
    record = design_record(design, certificates, None, timing)
    record["assessment"] = assess(record).to_dict()
    return ScheduleEntry(spec.region, DESIGNED, None, OWN_GAINS, design, certificates, record)


def distinct_gains(loops):
    """The loops with distinct gains (M, B, K, law): the stop threshold, which differs between
    regions, does not enter the linear loop the switching certificate is about."""
    out = {}
    for lp in loops:
        out.setdefault((lp.mass, lp.damping, lp.stiffness, lp.law), lp)
    return list(out.values())


def cross_check(design: GainDesign, other: GainDesign) -> CrossCheck:
    """``design``'s gains and stop threshold against ``other``'s region and limits."""
    problem = make_problem(other.spec)
    ev = evaluate(
        problem,
        design.stiffness,
        design.damping,
        design.mass,
        design.speed,
        design.stop_threshold,
    )
    # What depends on the other region: its limits and its stiffness band's stability. The
    # gains' own constraints (damping ratio, the error) are the design's, checked by its own
    # assessment.
    within = (
        ev.peak_force_clamping <= problem.lim_clamp and ev.peak_force_collision <= problem.lim_coll
    )
    stable = problem.boundary.stable(design.mass, design.damping, design.stiffness)
    return CrossCheck(
        other.region,
        ev.peak_force_clamping,
        ev.peak_force_collision,
        problem.lim_clamp,
        problem.lim_coll,
        bool(within and stable),
    )


def choose_conservative(designed: list[ScheduleEntry]) -> Conservative:
    """The designed entry whose gains keep every designed region's limits with the most margin.

    Every candidate is checked on every designed region (:func:`cross_check`); among those
    safe for all, the largest smallest margin wins (ties: the lower stop threshold). When none
    is safe for all, the one with the largest smallest margin is named and ``safe_for_all`` is
    False (a failing check of the schedule).
    """
    if not designed:
        return Conservative(None, False, [], "no region of the schedule has a design")
    scored = []
    for cand in designed:
        checks = [cross_check(cand.design, e.design) for e in designed]
        safe = all(c.feasible for c in checks)
        worst = min(c.margin for c in checks)
        threshold = cand.design.stop_threshold
        scored.append((safe, worst, -(math.inf if threshold is None else threshold), cand, checks))
    safe, worst, _, best, checks = max(scored, key=lambda s: s[:3])
    if safe:
        why = (
            f"{best.region}'s gains keep every designed region's limits on the reduced model, "
            f"with the largest smallest margin ({100 * worst:.1f} %)"
        )
    else:
        broken = ", ".join(c.region for c in checks if not c.feasible)
        why = (
            f"no designed entry's gains keep every region's limits; {best.region}'s come closest"
            f" (smallest margin {100 * worst:.1f} %) and break {broken}"
        )
    return Conservative(best.region, safe, checks, why)


def _entry_line(entry: ScheduleEntry) -> str:
    if not entry.designed:
        return f"{entry.region}: {entry.status} ({entry.reason}); fallback {entry.action}"
    d = entry.design
    verdict = entry.record["assessment"]["verdict"]
    return (
        f"{entry.region}: K = {d.stiffness:.1f} N/m, B = {d.damping:.2f} N s/m, stop "
        f"threshold {d.stop_threshold:.2f} N (limits {d.force_limit_clamping:g} / "
        f"{d.force_limit_collision:g} N), {verdict}"
        if d.stop_threshold is not None
        else f"{entry.region}: K = {d.stiffness:.1f} N/m, B = {d.damping:.2f} N s/m, "
        f"no stop, {verdict}"
    )


def _one_line(err) -> str:
    return " ".join(str(err).split())
