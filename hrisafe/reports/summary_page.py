"""The report's first pages: the overall verdict, the key results (each run's peak body-region
force against its limit, the campaign's bound with its confidence and number of worlds), what
the rest of the report shows, what was assessed; then every check behind the verdict.

The verdict and checks come from :func:`hrisafe.analysis.assessment.assess` (through
:func:`hrisafe.reports.report.assess_folders`); this page only lays them out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hrisafe.analysis.assessment import Assessment
from hrisafe.analysis.run_checks import Check, RegionAssessment
from hrisafe.formatting import fmt, verdict
from hrisafe.optimization.design.design_io import DesignFolder
from hrisafe.reports.campaign_page import latency_longer, worlds_text, worst_latency
from hrisafe.reports.document import Document
from hrisafe.reports.inputs import RunFolder
from hrisafe.reports.run_pages import run_labels

SUMMARY = "Summary"
CHECKS = "Checks behind the verdict"


#: The key results table: one row per run, its peak body-region force against its limit.
KEY_RESULTS_HEADER = (
    "run",
    "peak body force [N]",
    "force limit [N]",
    "margin [N]",
    "stop threshold [N]",
    "stopped",
)


def key_result_rows(runs: Sequence[RunFolder]) -> list[tuple[str, ...]]:
    """Per run (summary.json): its peak body-region force, the limit it is held to, the margin
    (limit - peak), the stop threshold and whether the stop tripped; '-' where no body
    region was touched or no limit applies."""
    rows = []
    for run, label in zip(runs, run_labels(runs), strict=True):  # as their pages are titled
        s = run.summary
        peak, limit = s.get("peak_body_force_N"), s.get("force_limit_N")
        margin = None if peak is None or limit is None else float(limit) - float(peak)
        rows.append(
            (
                label,
                fmt(peak),
                fmt(limit),
                fmt(margin),
                fmt(s.get("stop_threshold_N")),
                fmt(s.get("stopped")),
            )
        )
    return rows


def campaign_headline(summary: Mapping) -> str:
    """The campaign in one sentence: runs, worlds, violations and the bound with its confidence
    and the number of sampled worlds it rests on."""
    n = int(summary.get("samples") or 0)
    violations = sum(int(sc.get("violations") or 0) for sc in summary["scenarios"].values())
    text = (
        f"Campaign over {summary['uncertainty_set']}: {summary['runs']} runs in "
        f"{worlds_text(summary)} (runs per scenario: campaign page), {violations} of the "
        "runs over the limit"
        + (
            f"; {summary.get('violating_samples', 0)} of the {n} sampled worlds count against "
            "the design (a run over the limit, failed or failing a run check). "
            if n
            else ". "
        )
    )
    worst = summary.get("worst_run")
    if worst:
        text += (
            f"Worst run: {worst['scenario']} in the world {worst['world']}, peak body-region "
            f"force {fmt(worst.get('peak_body_force_N'), 'N')}, margin "
            f"{fmt(worst.get('margin_N'), 'N')}. "
        )
    if not n:
        return text + "Without sampled worlds it bounds no probability of a violation."
    return text + (
        f"From these {n} sampled worlds, P(violation) <= "
        f"{fmt(summary['violation_probability_bound'])} with confidence "
        f"{fmt(summary['confidence'])}; a smaller bound needs more sampled worlds (campaign page)."
    )


#: The verdict line's colour per verdict word.
VERDICT_COLORS = {"PASS": "#1a7f37", "INCONCLUSIVE": "#b26a00", "FAIL": "#c62828"}


def add_verdict_line(doc: Document, word: str) -> None:
    """``Overall verdict: PASS`` (green), ``INCONCLUSIVE`` (amber) or ``FAIL`` (red), large:
    what a reader looks for first."""
    doc.paragraph(
        f"Overall verdict: {word}",
        size=16,
        weight="bold",
        color=VERDICT_COLORS.get(word, VERDICT_COLORS["FAIL"]),
    )


def add_summary_page(
    doc: Document,
    design: DesignFolder | None,
    runs: Sequence[RunFolder],
    assessments: Sequence[RegionAssessment],
    checks: Sequence[Check],
    passed: bool,
    generated: str,
    campaign: Mapping | None = None,
    detection_delay_s: float | None = None,
) -> None:
    """Add the summary page (the verdict, the key results, what was assessed) and the checks
    page (every check behind the verdict)."""
    doc.new_page(SUMMARY)
    doc.paragraph("Safety assessment report", size=18, weight="bold")
    doc.paragraph(
        "Physical human-robot interaction with the Kinova Gen3 7-DoF arm under admittance "
        "control, simulated in Drake and assessed against ISO/TS 15066:2016 Annex A "
        "(power and force limiting). Every number in this report is read from the design and "
        "run files listed below, which record exactly what produced them.",
        size=9,
    )
    doc.space(4)
    word = Assessment(passed, list(checks)).verdict
    add_verdict_line(doc, word)
    failed = [c for c in checks if c.passed is False]
    if failed:
        doc.paragraph(
            f"{len(failed)} of {sum(c.passed is not None for c in checks)} checks failed: "
            + "; ".join(c.what for c in failed),
            size=8.5,
        )
    if design is not None and design.design.get("single_layer"):
        doc.paragraph(
            "SINGLE LAYER: this design was made with --single-layer; the force limit rests on "
            "the stop alone. With the stop or the force estimate failed it is not held (the "
            "single-fault table, where run, shows by how much).",
            size=9,
            weight="bold",
        )
    short = [c for c in checks if c.inconclusive]
    if short and not failed:
        doc.paragraph(
            "INCONCLUSIVE: no check failed, but the evidence is short of its target, so this is "
            "not a PASS: " + "; ".join(c.what for c in short),
            size=8.5,
        )
    doc.paragraph(
        {
            "PASS": "PASS: every check behind the verdict holds (next page)",
            "INCONCLUSIVE": "INCONCLUSIVE: every check run holds, the evidence named above is "
            "short of its target (every check: next page)",
        }.get(word, "FAIL: the checks named above fail (every check: next page)")
        + ", in the simulated worlds they name. This is evidence for a risk assessment, not a "
        "measurement on the physical cell (ISO/TS 15066 asks for force and pressure measured "
        "on the real application).",
        size=8,
    )
    if runs:
        doc.heading("Key results")
        doc.table(KEY_RESULTS_HEADER, key_result_rows(runs))
    if campaign is not None:
        doc.paragraph(campaign_headline(campaign), size=8.5)
        if latency_longer(campaign, detection_delay_s):
            name, seconds = worst_latency(campaign)
            doc.paragraph(
                f"Stop latency: the campaign's longest ({fmt(1e3 * seconds, 'ms')}, {name}) is "
                f"longer than the {fmt(1e3 * detection_delay_s, 'ms')} detection delay the "
                "design assumed (campaign page).",
                size=8.5,
                weight="bold",
            )
    doc.paragraph(contents_text(design is not None, bool(runs), campaign is not None), size=8)
    doc.heading("What was assessed")
    pairs = [
        ("generated", generated),
        ("scenarios", ", ".join(r.name for r in runs) or "none (design only)"),
    ]
    regions = sorted({(a.region, a.table) for a in assessments if a.region is not None})
    if design is not None:
        d = design.design
        if d.get("region"):
            regions = sorted(set(regions) | {(str(d["region"]), str(d.get("table")))})
        pairs.append(("design", str(design.path)))
        pairs.append(("force limit", fmt(d.get("force_limit_N"), "N") + " (design.json)"))
        if "speed_m_s" in d:
            pairs.append(("task speed", fmt(d["speed_m_s"], "m/s") + " (design.json)"))
        if "law" in d:
            pairs.append(("admittance law", str(d["law"])))
    pairs.append(("body region (table)", ", ".join(f"{r} ({t})" for r, t in regions) or "none"))
    for run in runs:
        pairs.append(
            (
                f"run {run.name}",
                f"{run.path}; stop threshold {fmt(run.summary.get('stop_threshold_N'), 'N')}, "
                f"force limit {fmt(run.summary.get('force_limit_N'), 'N')}, "
                f"person: {run.summary.get('human_mode', run.config.human.mode)}",
            )
        )
    doc.key_values(pairs)
    doc.new_page(CHECKS)
    doc.paragraph(
        f"Every check behind the overall verdict ({word}), its own verdict and [the file and "
        "key its values come from]; a run's files are in its run folder (Summary). '-': not "
        "applicable, not counted.",
        size=8,
    )
    for c in checks:
        doc.lines(
            [f"{verdict(c.passed, c.inconclusive):<4}  {c.what} [{c.source}]"], size=8, indent=2
        )
    doc.paragraph(
        "Provenance (date, command, package versions, the sha256 of every configuration) is in "
        "the appendix.",
        size=8,
    )


def contents_text(design: bool, runs: bool, campaign: bool) -> str:
    """What the pages after the summary show, in their order."""
    parts = []
    if design:
        parts.append(
            "the gain design (the gains, predicted beside confirmed, the Pareto front) and its "
            "certificates"
        )
    if campaign:
        parts.append("the campaign (the design in uncertain worlds) and its worst run")
    if runs:
        parts.append(
            "each confirmation run (positions, forces against the threshold and the limit, "
            "joint torques), then the ISO/TS 15066 assessment of every contact"
        )
    parts.append("the Annex A limits of the body-region table and the configurations")
    return (
        "The next page lists every check behind the verdict; the pages after it show "
        + "; ".join(parts)
        + "."
    )
