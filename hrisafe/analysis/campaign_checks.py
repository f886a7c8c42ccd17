"""The checks of a Monte Carlo campaign, read from its summary (``campaign.json``).

A campaign's facts (:func:`hrisafe.analysis.campaign.summarize_campaign`: violations in the
corners and in the sampled worlds, the probability bound, missed and false stops, failed runs,
each run's own failed checks) become :class:`~hrisafe.analysis.run_checks.Check` records here,
so that :func:`hrisafe.analysis.assessment.assess` decides a campaign's verdict like every other:
``hrisafe verify`` and ``hrisafe report --campaign`` read the same facts and cannot disagree.

Corners are checked, not counted: one violation in the nominal world or any corner fails, and
so does one in the worst world the search found (its own check). The
sampled worlds fail on any violation too (the bound is reported beside it, it does not excuse
one). A false stop (the estimate alone tripped the stop while nobody touched the arm) fails: the
estimator the stop relies on was wrong by more than the threshold. With a fault list
(``single_faults``), one check more: every single fault keeps the limit and finishes, unless the
design accepts one layer, when the check is shown and decides nothing.
"""

from __future__ import annotations

from collections.abc import Mapping

from hrisafe.analysis.run_checks import Check
from hrisafe.analysis.uncertainty import samples_needed, violation_bound
from hrisafe.formatting import fmt

#: Where every campaign check's values come from.
SOURCE = "campaign.json"
#: How many failing runs a check names before it only counts.
NAMED = 3
#: The weakest evidence target a PASS accepts: P(violation) <= WEAKEST_EPSILON at confidence
#: WEAKEST_CONFIDENCE (459 sampled worlds without a violation). A campaign run against a weaker
#: target of its own (a larger ``epsilon`` or a smaller ``confidence``) can at best be
#: INCONCLUSIVE: its bound is weaker than the evidence a reviewer is promised by a PASS.
WEAKEST_EPSILON = 0.01
WEAKEST_CONFIDENCE = 0.99


def _scenario_total(summary: Mapping, key: str) -> int:
    return sum(int(sc.get(key) or 0) for sc in (summary.get("scenarios") or {}).values())


def _named(items, describe) -> str:
    shown = [describe(i) for i in items[:NAMED]]
    more = len(items) - len(shown)
    return "; ".join(shown) + (f"; and {more} more" if more > 0 else "")


def _violation(v: Mapping) -> str:
    return (
        f"{v['scenario']} {fmt(v['peak_body_force_N'], 'N')} in {v['world']} "
        f"(limit {fmt(v['limit_N'], 'N')})"
    )


def _corner_check(summary: Mapping) -> Check:
    bad = list(summary.get("corner_violations") or [])
    what = (
        f"campaign: no violation in the {summary.get('corners')} fixed worlds (the nominal "
        "world and the uncertainty set's corners)"
    )
    return Check(what + (f": {_named(bad, _violation)}" if bad else ""), not bad, SOURCE)


def search_check(summary: Mapping) -> Check | None:
    """No violation in the worst world the search found in each scenario (campaign.json
    ``search_violations``; the search: :mod:`hrisafe.analysis.worst_search`); None when the
    campaign searched nothing (``--search-budget 0``)."""
    n = int(summary.get("searched_worlds") or 0)
    if n == 0:
        return None
    bad = list(summary.get("search_violations") or [])
    what = f"campaign: no violation in the worst world the search found ({n} scenario(s))"
    return Check(
        what + (f": {_named(bad, _violation)}" if bad else ""), not bad, SOURCE + " worst_search"
    )


def _sample_check(summary: Mapping) -> Check:
    """No violation in the sampled worlds, and enough of them for the target (the bound and
    the target computed here from the counts and the confidence): a violation
    fails (with the exact interval on P(violation)); none, but a bound above ``epsilon`` or a
    target weaker than :data:`WEAKEST_EPSILON` at :data:`WEAKEST_CONFIDENCE`, is inconclusive
    (more worlds are needed); none and a bound at or below a target that strong passes."""
    n, k = int(summary.get("samples") or 0), int(summary.get("violating_samples") or 0)
    epsilon, confidence = summary.get("epsilon"), float(summary.get("confidence") or 0.0)
    # The bound and the target from the counts, never the figures written beside them.
    if epsilon is not None and 0.0 < float(epsilon) < 1.0 and 0.0 < confidence < 1.0:
        target = samples_needed(float(epsilon), 1.0 - confidence)
        bound_value = violation_bound(n, k, 1.0 - confidence)
    else:
        target, bound_value = None, 1.0
    bound = f"P(violation) <= {fmt(bound_value)} with confidence {fmt(confidence)}"
    if k > 0:
        low, high = summary.get("violation_interval") or (None, None)
        bad = list(summary.get("sample_violations") or [])
        detail = f": {_named(bad, _violation)}" if bad else ""
        return Check(
            f"campaign: no violation in {n} sampled worlds ({k} count against the design: a "
            f"run over the limit, failed or failing a run check; P(violation) in "
            f"[{fmt(low)}, {fmt(high)}], the exact interval at confidence "
            f"{fmt(summary.get('confidence'))}){detail}",
            False,
            SOURCE,
        )
    if epsilon is None or bound_value > float(epsilon):
        return Check(
            f"campaign: no violation in {n} sampled worlds, but {bound} is short of the target "
            f"epsilon {fmt(epsilon)} ({fmt(target)} worlds without a violation reach it)",
            None,
            SOURCE + " epsilon",
            inconclusive=True,
        )
    if float(epsilon) > WEAKEST_EPSILON or confidence < WEAKEST_CONFIDENCE:
        return Check(
            f"campaign: no violation in {n} sampled worlds ({bound}), but the campaign's "
            f"target epsilon {fmt(epsilon)} at confidence {fmt(confidence)} is weaker than the "
            f"least a PASS needs (epsilon {fmt(WEAKEST_EPSILON)} at confidence "
            f"{fmt(WEAKEST_CONFIDENCE)})",
            None,
            SOURCE + " epsilon",
            inconclusive=True,
        )
    return Check(
        f"campaign: no violation in {n} sampled worlds ({bound}, at or below the target "
        f"epsilon {fmt(epsilon)})",
        True,
        SOURCE,
    )


def _count_check(summary: Mapping, key: str, what: str) -> Check:
    count = _scenario_total(summary, key)
    return Check(f"campaign: {what} in {summary.get('runs')} runs ({count})", count == 0, SOURCE)


def _planned_check(summary: Mapping) -> Check:
    n, planned = summary.get("samples"), summary.get("planned_samples")
    return Check(
        f"campaign: every planned sampled world ran ({n} of {planned})",
        planned is not None and n == planned,
        SOURCE,
    )


def _run_checks_check(summary: Mapping) -> Check:
    bad = list(summary.get("runs_failing_checks") or [])

    def describe(r: Mapping) -> str:
        return f"{r['scenario']} in {r['world']}: {r['failed']}"

    return Check(
        "campaign: every run passes its own checks (divergence, body-region force limit, "
        "oscillation, ISO/TS 15066 force and pressure, speed)"
        + (f": {len(bad)} fail: {_named(bad, describe)}" if bad else ""),
        not bad,
        SOURCE + " runs_failing_checks",
    )


def _fault_row(r: Mapping) -> str:
    if r.get("error") or r.get("diverged"):
        return f"{r['fault']} in {r['scenario']} failed or diverged"
    if r.get("sustained_oscillation") and not r.get("failed_checks"):
        return f"{r['fault']} in {r['scenario']} ends in a sustained oscillation"
    if r.get("failed_checks"):
        return f"{r['fault']} in {r['scenario']} failed its run check: " + " / ".join(
            r["failed_checks"]
        )
    return (
        f"{r['fault']} in {r['scenario']} {fmt(r['peak_body_force_N'], 'N')} "
        f"(limit {fmt(r['limit_N'], 'N')})"
    )


def single_faults_check(summary: Mapping) -> Check | None:
    """Single-fault tolerance: the limit holds, no run diverges and no run fails a run check
    its fault does not disable, with any one fault of the fault list (campaign.json
    ``single_faults``); reported without deciding when
    the design accepts one layer (design.json ``single_layer``: ``optimize --single-layer``);
    None when the campaign ran no fault list."""
    table = summary.get("single_faults")
    if not table:
        return None
    bad = [r for r in table.get("rows") or [] if r.get("verdict") != "PASS"]
    what = (
        f"campaign: the limit holds and every run passes its checks with any single fault of "
        f"{table.get('fault_list')} ({table.get('runs')} runs)"
    )
    detail = f": {len(bad)} fail: {_named(bad, _fault_row)}" if bad else ""
    if table.get("single_layer"):
        return Check(
            what + detail + " (not required: the design accepts one layer, --single-layer)",
            None,
            SOURCE + " single_faults",
        )
    return Check(what + detail, not bad, SOURCE + " single_faults")


def design_check(summary: Mapping, design_yaml_hash: str) -> Check:
    """The campaign ran this design: the sha256 of the design.yaml it ran (a schedule's
    schedule.yaml), which campaign.json records, is the one of the folder judged with it (a
    campaign of another design, or of this folder before that file changed, says nothing about
    this one)."""
    ran = summary.get("design_yaml_sha256")
    if ran is None:
        what = "campaign: ran this design (campaign.json records no design's sha256: re-run it)"
    else:
        what = (
            "campaign: ran this design (the sha256 of the design.yaml or schedule.yaml it "
            "records is the folder's)"
        )
    return Check(what, ran == design_yaml_hash, SOURCE + " design_yaml_sha256")


def campaign_checks(summary: Mapping, design_yaml_hash: str | None = None) -> list[Check]:
    """Every check of a campaign summary (module docstring), in a fixed order; with
    ``design_yaml_hash`` (the judged folder's design.yaml), that the campaign ran it."""
    identity = [] if design_yaml_hash is None else [design_check(summary, design_yaml_hash)]
    return identity + [
        _corner_check(summary),
        *filter(None, [search_check(summary)]),
        _sample_check(summary),
        _count_check(
            summary, "missed_stops", "no missed stop (true force over the threshold and no stop)"
        ),
        _count_check(
            summary, "false_stops", "no false stop (the stop tripped while nobody touched the arm)"
        ),
        _count_check(
            summary, "failed_or_diverged", "every run finished without an error or a divergence"
        ),
        _run_checks_check(summary),
        _planned_check(summary),
        *filter(None, [single_faults_check(summary)]),
    ]
