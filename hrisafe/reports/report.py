"""The PDF report: what a person signing off a collaborative application reads.

:func:`build_report` turns a design folder (``hrisafe optimize --out``), a campaign folder
(``hrisafe verify --out``) and run folders (``hrisafe simulate --out``) into one PDF. The pages,
in order, and what each shows are listed in docs/outputs.md, section "The report".

Numbers are taken from the files as they are (``summary.json``, ``design.json``,
``pareto.csv``), never retyped, and printed with the one formatter
:func:`hrisafe.formatting.fmt`. The ISO/TS 15066 episodes are computed from each run's
``log.npz``, as :func:`hrisafe.analysis.iso15066_runs.assess_run` does; everything else is read.

The overall verdict and every check behind it come from
:func:`hrisafe.analysis.assessment.assess`, the one function that decides PASS/FAIL for every
command; the page modules only lay them out: :mod:`hrisafe.reports.summary_page`,
:mod:`~hrisafe.reports.design_pages`, :mod:`~hrisafe.reports.run_pages`,
:mod:`~hrisafe.reports.iso_pages`, :mod:`~hrisafe.reports.campaign_page`,
:mod:`~hrisafe.reports.reaction_page`, :mod:`~hrisafe.reports.appendix`. This module assembles
them.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from hrisafe.analysis import assessment
from hrisafe.analysis.run_checks import Check, RunEvidence
from hrisafe.errors import ConfigError
from hrisafe.optimization.design.design_io import DesignFolder
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.reports.appendix import (
    ReportSources,
    add_appendix,
)
from hrisafe.reports.campaign_page import CampaignFolder, add_campaign_pages
from hrisafe.reports.design_pages import (
    add_certificates_page,
    add_gain_design_pages,
)
from hrisafe.reports.document import Document
from hrisafe.reports.inputs import RunFolder
from hrisafe.reports.iso_pages import add_annex_a_page, add_iso_pages
from hrisafe.reports.reaction_page import add_reaction_page
from hrisafe.reports.robust_pages import (
    add_robustness_page,
    add_threshold_window,
)
from hrisafe.reports.run_pages import (
    add_run_pages,
    run_titles,
)
from hrisafe.reports.summary_page import add_summary_page

REPORT_TITLE = "hrisafe safety assessment: Kinova Gen3 admittance control"


@dataclass
class ReportResult:
    """What :func:`build_report` wrote.

    Attributes:
        path: the PDF.
        pages: its page count.
        page_titles: the title of every page.
        passed: the overall verdict.
        checks: every check behind it.
        page_fill: how much of each page's body is covered, in [0, 1].
        sections: the title of every section, in order (a page may hold two:
            its title is then both, ``A; B``).
    """

    path: Path
    pages: int
    page_titles: list[str]
    passed: bool
    checks: list[Check] = field(default_factory=list)
    page_fill: list[float] = field(default_factory=list)
    sections: list[str] = field(default_factory=list)

    @property
    def verdict(self) -> str:
        """``"PASS"``, ``"FAIL"`` or ``"INCONCLUSIVE"``, as :func:`assessment.assess` words it."""
        return assessment.Assessment(self.passed, self.checks).verdict


def design_detection_delay(design: DesignFolder | None, runs: Sequence[RunFolder]) -> float | None:
    """The detection delay [s] the design assumed (its stop threshold's overshoot budget):
    :func:`hrisafe.optimization.model.closed_forms.detection_delay` at the estimator gain of
    the design's runs and the design's control period (design.json ``period_s``); None without
    a design."""
    if design is None:
        return None
    mine = {p.resolve() for p in design.run_dirs}
    configs = [r.config for r in runs if r.path.resolve() in mine]
    gain = configs[0].estimator.gain if configs else cf.ESTIMATOR_GAIN
    period = design.design.get("period_s") or (
        configs[0].controller.period if configs else cf.CONTROL_PERIOD
    )
    return cf.detection_delay(float(gain), float(period))


def run_evidence(design: DesignFolder | None, runs: Sequence[RunFolder]) -> list[RunEvidence]:
    """The run folders as the assessment reads them (the design's own marked ``in_design``)."""
    design_runs = {p.resolve() for p in design.run_dirs} if design is not None else set()
    return [
        RunEvidence(r.name, r.summary, r.config, r.log, in_design=r.path.resolve() in design_runs)
        for r in runs
    ]


def assess_folders(
    design: DesignFolder | None, runs: Sequence[RunFolder], campaign: dict | None = None
) -> assessment.Assessment:
    """The one verdict (:func:`hrisafe.analysis.assessment.assess`) over the folders read (and
    a campaign's ``campaign.json``)."""
    evidence = run_evidence(design, runs)
    if design is None:
        return assessment.assess(None, evidence, campaign=campaign)
    return assessment.assess(
        design.design, evidence, design_yaml_hash=design.config_hash, campaign=campaign
    )


def build_report(
    out: str | os.PathLike,
    design: DesignFolder | None = None,
    runs: Sequence[RunFolder] = (),
    *,
    campaign: CampaignFolder | None = None,
    now: datetime | None = None,
    command: str | None = None,
) -> ReportResult:
    """Write the PDF report of ``design`` and ``runs`` to ``out`` (atomically).

    Args:
        out: the PDF path.
        design: a design folder (:func:`hrisafe.optimization.design.design_io.load_design`), or
        None.
        runs: run folders (:func:`hrisafe.reports.inputs.load_run`), in the order shown.
        campaign: a campaign folder (:func:`hrisafe.reports.campaign_page.load_campaign`):
            its checks join the verdict and its pages follow the design's.
        now: the report's date (default: now, UTC).
        command: the command line that asked for the report (shown on the title page).

    Returns:
        :class:`ReportResult`.

    Raises:
        ConfigError: nothing to report (no design and no runs).
    """
    if design is None and not runs:
        raise ConfigError("nothing to report: give a design (--design) or runs (--run, --scenario)")
    now = datetime.now(UTC) if now is None else now
    generated = now.strftime("%Y-%m-%d %H:%M:%S %Z").strip()
    verdict_ = assess_folders(design, runs, None if campaign is None else campaign.summary)
    assessments, checks, passed = verdict_.regions, verdict_.checks, verdict_.passed
    anchor = design.config_hash if design is not None else runs[0].config_hash
    doc = Document(REPORT_TITLE, footer=f"{generated}; config sha256 {anchor[:16]}...")
    delay = design_detection_delay(design, runs)
    add_summary_page(
        doc,
        design,
        runs,
        assessments,
        checks,
        passed,
        f"{generated} by {command or '-'}",
        campaign=None if campaign is None else campaign.summary,
        detection_delay_s=delay,
    )
    if design is not None:
        add_gain_design_pages(doc, design)
        add_certificates_page(doc, design)
        add_threshold_window(doc, design)
        add_robustness_page(doc, design)
    if campaign is not None:
        add_campaign_pages(doc, campaign, delay)
    for run, title in zip(runs, run_titles(runs), strict=True):
        add_run_pages(doc, run, title)
    if runs:
        add_iso_pages(doc, assessments)
        add_reaction_page(doc, runs)
    tables: dict[str, set[str]] = {}
    for ra in assessments:
        if ra.table is not None:
            tables.setdefault(ra.table, set()).add(ra.region)
    if design is not None and design.design.get("table"):
        t = str(design.design["table"])
        tables.setdefault(t, set()).add(str(design.design.get("region")))
    for table, regions in tables.items():
        add_annex_a_page(doc, table, regions)
    add_appendix(doc, ReportSources(design, tuple(runs), generated, command))
    path = Path(out)
    pages = doc.save(
        path,
        metadata={
            "Subject": f"verdict {verdict_.verdict}",
            "CreationDate": now,
            "Keywords": "ISO/TS 15066; Kinova Gen3; admittance control; hrisafe",
        },
    )
    return ReportResult(
        path, pages, doc.page_titles(), passed, list(checks), doc.page_fill(), doc.sections()
    )
