"""The ISO/TS 15066 pages: each run's contact episodes against its body region, and Annex A.

The episodes come from :func:`hrisafe.analysis.iso15066_runs.assess_run` (through the one
assessment); the Annex A table of every body-region table used lists each region's force,
speed, energy and pressure limits with the table's citation.
"""

from __future__ import annotations

from collections.abc import Sequence

from hrisafe.analysis import iso15066_limits
from hrisafe.analysis.iso15066 import TRANSIENT
from hrisafe.analysis.run_checks import RegionAssessment
from hrisafe.formatting import fmt, verdict
from hrisafe.models import gen3
from hrisafe.models.body_regions import table_source
from hrisafe.reports.document import Document
from hrisafe.reports.run_pages import numbered

#: Page titles (the Annex A page adds its table's name after ": ").
ISO_ASSESSMENT = "ISO/TS 15066 assessment"
ANNEX_A = "Annex A limits"


def add_iso_pages(doc: Document, assessments: Sequence[RegionAssessment]) -> None:
    """Add the ISO/TS 15066 assessment: each run's episodes, grouped by body region."""
    doc.new_page(ISO_ASSESSMENT)
    doc.paragraph(
        "Each run's body-region force trace (log.npz contact_force - push_force: the simulated "
        "truth, without a configured push standing for a payload or a hand) is split "
        "into contact episodes, each classified transient or quasi-static (IFA definitions), "
        "and checked against the body region's limit for its kind: force, and the mean "
        "pressure under the spherical tool tip (a link: a sphere of its capsule's radius) at "
        "the peak force (ISO/TS 15066 Annex A; "
        "hrisafe.analysis.iso15066_runs.assess_run). Margin = limit - value; a run passes when "
        "every episode passes (also when there was no contact).",
        size=8,
    )
    # Runs named as their pages are (a repeated name numbered), grouped by body region.
    names = numbered([ra.run.name for ra in assessments])
    groups: dict[tuple, list[tuple[RegionAssessment, str]]] = {}
    for ra, name in zip(assessments, names, strict=True):
        groups.setdefault((ra.region, ra.table), []).append((ra, name))
    for (region, table), items in groups.items():
        if region is None:
            doc.heading("Runs without a body region", size=10)
            for ra, name in items:
                doc.paragraph(f"{name}: {ra.basis}.", size=8)
            continue
        lim = next((ra.limits for ra, _ in items if ra.limits is not None), None)
        doc.heading(f"{region} ({table})", size=10)
        if lim is not None:
            doc.key_values(
                [
                    ("quasi-static force limit", fmt(lim.quasi_static_force_N, "N")),
                    (
                        "transient force limit",
                        fmt(lim.transient_force_N, "N")
                        if lim.transient_permitted
                        else "none: transient contact not permitted",
                    ),
                    ("spring constant k", fmt(lim.spring_constant_N_per_m, "N/m")),
                    ("effective mass m_H", fmt(lim.effective_mass_kg, "kg")),
                    (
                        "pressure limit (quasi-static)",
                        fmt(lim.quasi_static_pressure_limit_N_per_cm2, "N/cm^2")
                        + f" ({lim.pressure_body_area})",
                    ),
                    ("Annex A speed limit v_max", fmt(lim.max_speed_m_s, "m/s")),
                ]
            )
        rows = []
        for ra, name in items:
            if ra.assessment is None:
                rows.append((name, "error", "-", "-", "-", "-", "-", "-", "-", "FAIL"))
                continue
            if not ra.assessment.episodes:
                rows.append((name, "no contact", "-", "-", "-", "-", "-", "-", "-", "PASS"))
            for e in ra.assessment.episodes:
                rows.append(
                    (
                        name,
                        "transient" if e.kind == TRANSIENT else "quasi-static",
                        f"{fmt(e.start_time_s)}-{fmt(e.end_time_s)}",
                        fmt(e.peak_force_N),
                        fmt(e.force_limit_N),
                        fmt(e.force_margin_N),
                        fmt(e.peak_pressure_N_per_cm2),
                        fmt(e.pressure_limit_N_per_cm2),
                        fmt(e.pressure_margin_N_per_cm2),
                        verdict(e.passed),
                    )
                )
        doc.table(
            (
                "run",
                "episode",
                "time [s]",
                "peak F [N]",
                "limit [N]",
                "margin [N]",
                "p [N/cm^2]",
                "p_lim [N/cm^2]",
                "p margin [N/cm^2]",
                "verdict",
            ),
            rows,
            align="lllrrrrrrl",
        )
        for ra, name in items:
            if ra.error:
                doc.paragraph(f"{name}: could not be assessed: {ra.error}", size=8)
            elif ra.assessment is not None:
                notes = [e.note for e in ra.assessment.episodes if e.note]
                v_max = ra.limits.max_speed_m_s
                doc.paragraph(
                    f"{name}: {verdict(ra.assessment.passed)} against {region}; task "
                    f"speed {fmt(ra.speed, 'm/s')} vs Annex A v_max {fmt(v_max, 'm/s')}: "
                    f"{verdict(v_max is not None and ra.speed <= v_max)} (region: {ra.basis})."
                    + (f" Notes: {'; '.join(notes)}." if notes else ""),
                    size=8,
                )


def add_annex_a_page(doc: Document, table: str, highlight: set[str]) -> None:
    """Add the Annex A limits of ``table``, the regions in ``highlight`` marked."""
    doc.new_page(f"{ANNEX_A}: {table}")
    limits = iso15066_limits.all_region_limits(table)
    m_r = limits[0].robot_effective_mass_kg if limits else None
    doc.paragraph(
        "Permissible force, relative speed and energy per body region from ISO/TS 15066 "
        "Annex A's two-body model: reduced mass mu = (1/m_H + 1/m_R)^-1, "
        "v_max = F_tr / sqrt(mu k), E_max = F_tr^2 / (2 k). Robot: Annex A "
        f"m_R = M/2 + m_L = {fmt(gen3.MOVING_MASS)}/2 + 0 = {fmt(m_r, 'kg')} (M: moving links "
        "of Kinova's GEN3_URDF_V12); v_max(m_u) uses instead the Drake operational-space mass "
        "at the flange along u = (0, 1, 0) at HOME_Q. p_lim: the most restrictive body area's "
        "quasi-static pressure. '-': transient contact not permitted. '*': region assessed "
        "in this report.",
        size=8,
    )
    doc.paragraph(f"Source: {table_source(table)}", size=7.5)
    rows = []
    for lim in limits:
        rows.append(
            (
                ("* " if lim.region in highlight else "  ") + lim.region,
                fmt(lim.quasi_static_force_N),
                fmt(lim.transient_force_N),
                fmt(lim.spring_constant_N_per_m / 1000.0),
                fmt(lim.effective_mass_kg),
                fmt(lim.reduced_mass_kg),
                fmt(lim.max_speed_m_s),
                fmt(lim.operational_max_speed_m_s),
                fmt(lim.energy_limit_J),
                fmt(lim.quasi_static_pressure_limit_N_per_cm2),
            )
        )
    doc.table(
        (
            "region",
            "F_qs [N]",
            "F_tr [N]",
            "k [N/mm]",
            "m_H [kg]",
            "mu [kg]",
            "v_max [m/s]",
            "v_max(m_u) [m/s]",
            "E_max [J]",
            "p_lim [N/cm^2]",
        ),
        rows,
    )
