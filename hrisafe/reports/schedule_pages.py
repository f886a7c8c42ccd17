"""The report of a gain schedule (``hrisafe report --design SCHEDULE_DIR [--campaign DIR]``).

Pages: **Gain schedule** (the verdict and every check behind it, one row per region: status,
K, B, stop threshold, limits, its own verdict; the fallback and why; the switching certificate),
then the campaign's pages (:mod:`hrisafe.reports.campaign_page`: worlds, violations, the worst
run with its plots). The verdict is :func:`hrisafe.analysis.assessment.assess` over the
schedule record and the campaign's facts, as ``hrisafe verify SCHEDULE_DIR`` decides it.
"""

from __future__ import annotations

import os
from datetime import UTC, datetime
from pathlib import Path

from hrisafe.analysis.assessment import Assessment, assess
from hrisafe.formatting import fmt, verdict
from hrisafe.optimization.schedule.schedule_io import schedule_yaml_hash
from hrisafe.reports.campaign_page import CampaignFolder, add_campaign_pages
from hrisafe.reports.document import Document
from hrisafe.reports.summary_page import add_verdict_line

TITLE = "hrisafe gain schedule: Kinova Gen3 admittance gains per body region"
SCHEDULE = "Gain schedule"


def schedule_rows(record: dict) -> list[tuple[str, ...]]:
    """One row per region: region, status, K [N/m], B [N s/m], stop [N], limits [N], verdict."""
    rows = []
    for e in record["regions"]:
        if e.get("gains") is None:
            rows.append((e["region"], f"{e['status']}: {e['action']}", "-", "-", "-", "-", "-"))
            continue
        lim = e["force_limits_N"]
        rows.append(
            (
                e["region"],
                e["status"],
                fmt(e["gains"]["stiffness"][1]),
                fmt(e["gains"]["damping"][1]),
                fmt(e["stop_threshold_N"]),
                f"{fmt(lim['clamping'])} / {fmt(lim['collision'])}",
                e["assessment"]["verdict"],
            )
        )
    return rows


def assessment_word(passed: bool, checks) -> str:
    """The verdict word of ``checks`` (PASS, FAIL or INCONCLUSIVE)."""
    return Assessment(passed, list(checks)).verdict


def add_schedule_page(
    doc: Document, record: dict, checks, passed: bool, folder: Path, simulated: bool = False
) -> None:
    """The schedule page (module docstring); ``simulated``: a campaign (Drake runs) follows."""
    doc.new_page(SCHEDULE)
    add_verdict_line(doc, assessment_word(passed, checks))
    doc.paragraph(
        f"Admittance gains per body region for one task ({record['table']}, "
        f"{fmt(record['speed_m_s'], 'm/s')}, law {record['law']}; schedule folder {folder}): "
        "the arm switches to a region's gains when the camera names the region it is about "
        "to touch, and to the fallback gains while the camera is unsure. "
        + (
            "Each region's design is checked on the reduced loop model only: nothing here was "
            "simulated in Drake (hrisafe verify SCHEDULE_DIR runs the scheduled arm)."
            if not simulated
            else "The campaign's pages follow: the scheduled arm simulated in Drake."
        ),
        size=8.5,
    )
    doc.table(
        (
            "region",
            "status",
            "K [N/m]",
            "B [N s/m]",
            "stop threshold [N]",
            "clamping / collision limit [N]",
            "verdict",
        ),
        schedule_rows(record),
        align="llrrrrl",
    )
    c = record["conservative"]
    sw = record["switching"] or {}
    doc.key_values(
        [
            ("fallback", f"{c['region']}: {c['why']}"),
            (
                "switching",
                f"{sw.get('kind', '-')}; min interval {fmt(record['min_switch_interval_s'], 's')}",
            ),
        ]
    )
    doc.paragraph(sw.get("detail", "no switching certificate"), size=8)
    doc.heading("Checks")
    doc.lines([f"{verdict(ch.passed):>4}  {ch.what}" for ch in checks], size=8, indent=6)


def build_schedule_report(
    out: str | os.PathLike,
    folder: Path,
    record: dict,
    campaign: CampaignFolder | None = None,
    *,
    command: str | None = None,
    now: datetime | None = None,
):
    """Write the schedule's PDF to ``out``; returns (pages, the verdict's Assessment)."""
    now = datetime.now(UTC) if now is None else now
    generated = now.strftime("%Y-%m-%d %H:%M:%S %Z").strip()
    verdict_ = assess(
        record,
        design_yaml_hash=schedule_yaml_hash(folder, what="--design"),
        campaign=None if campaign is None else campaign.summary,
    )
    doc = Document(TITLE, footer=f"{generated} by {command or '-'}")
    add_schedule_page(
        doc, record, verdict_.checks, verdict_.passed, folder, simulated=campaign is not None
    )
    if campaign is not None:
        add_campaign_pages(doc, campaign)
    pages = doc.save(
        Path(out),
        metadata={"Subject": f"verdict {verdict_.verdict}", "CreationDate": now},
    )
    return pages, verdict_
