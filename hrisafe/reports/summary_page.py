"""The report's first page: what was assessed, the overall verdict and every check behind it.

The verdict and checks come from :func:`hrisafe.analysis.assessment.assess` (through
:func:`hrisafe.reports.report.assess_folders`); this page only lays them out.
"""

from __future__ import annotations

from collections.abc import Sequence

from hrisafe.analysis.assessment import Check, RegionAssessment
from hrisafe.reports.document import Document
from hrisafe.reports.formatting import fmt, verdict
from hrisafe.reports.inputs import DesignFolder, RunFolder

SUMMARY = "Summary"


def add_summary_page(
    doc: Document,
    design: DesignFolder | None,
    runs: Sequence[RunFolder],
    assessments: Sequence[RegionAssessment],
    checks: Sequence[Check],
    passed: bool,
    generated: str,
) -> None:
    """Add the summary page: what was assessed, the verdict and every check."""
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
    word = verdict(passed)
    doc.paragraph(
        f"Overall verdict: {word}",
        size=16,
        weight="bold",
        color="#1a7f37" if passed else "#c62828",
    )
    failed = [c for c in checks if c.passed is False]
    if failed:
        doc.paragraph(
            f"{len(failed)} of {sum(c.passed is not None for c in checks)} checks failed: "
            + "; ".join(c.what for c in failed),
            size=8.5,
        )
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
    doc.heading("Checks behind the verdict")
    doc.paragraph(
        "Each check, its verdict and [the file and key its values come from]; a run's files "
        "are in its run folder (above). '-': not applicable, not counted.",
        size=7.5,
    )
    for c in checks:
        doc.lines([f"{verdict(c.passed):<4}  {c.what} [{c.source}]"], size=7, indent=2)
    doc.paragraph(
        "Provenance (date, command, package versions, the sha256 of every configuration) is in "
        "the appendix.",
        size=7.5,
    )
