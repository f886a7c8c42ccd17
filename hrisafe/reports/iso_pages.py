"""The ISO/TS 15066 pages: each run's contact episodes against its body region, and Annex A.

The episodes come from :func:`hrisafe.analysis.iso15066_runs.assess_run` (through the one
assessment); the Annex A table of every body-region table used lists each region's force,
speed, energy and pressure limits with the table's citation.
"""

from __future__ import annotations

from collections.abc import Sequence

from hrisafe.analysis import iso15066, iso15066_limits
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


def pressure_model_text(spring_constant: float, force: float | None = None) -> str:
    """Why the pressures hardly follow the forces under the area model of
    :func:`hrisafe.analysis.iso15066.contact_area`, with its numbers for a region of spring
    constant ``spring_constant`` [N/m] under the tool tip, at ``force`` [N] when given."""
    k, r = float(spring_constant), float(gen3.TOOL_TIP_RADIUS)
    light = iso15066.contact_pressure(1e-9 * k * r, k, r)  # the limit F -> 0+ [N/cm^2]
    text = (
        "Pressure model (ASSUMPTION, hrisafe.analysis.iso15066.contact_area): the region is "
        "Annex A's linear spring k, so a force F presses the tool sphere of radius R in by "
        "d = F/k and the contact area is the sphere's cap at that depth, A = pi d (2R - d). "
        "The mean pressure p = F/A = k / (pi (2R - F/k)) starts at k / (2 pi R) and grows only "
        "as F/k approaches R: the area grows almost in proportion to the force, so the "
        "pressure barely follows the force (tool tip R = "
        f"{fmt(1e3 * r, 'mm')}, k = {fmt(k / 1e3, 'N/mm')}: {fmt(light, 'N/cm^2')} for a "
        "light touch"
    )
    if force is not None and force > 0.0:
        text += f", {fmt(iso15066.contact_pressure(force, k, r), 'N/cm^2')} at {fmt(force, 'N')}"
    return text + (
        "). A Hertzian contact, whose mean pressure grows as F^(1/3), is not modelled: it "
        "needs the tissue's elastic modulus, which Annex A does not give."
    )


def add_iso_pages(doc: Document, assessments: Sequence[RegionAssessment]) -> None:
    """Add the ISO/TS 15066 assessment: each run's episodes, grouped by body region."""
    doc.new_page(ISO_ASSESSMENT, pack=True)
    doc.paragraph(
        "Each run's body-region force trace (log.npz contact_force - push_force: the simulated "
        "truth, without a configured push standing for a payload or a hand) is split "
        "into contact episodes, each classified transient or quasi-static (IFA definitions), "
        "and checked against the body region's limit for its kind: force, and the mean "
        "pressure under the spherical tool tip (a link: a sphere of its capsule's radius) at "
        "the peak force (ISO/TS 15066 Annex A; "
        "hrisafe.analysis.iso15066_runs.assess_run). Margin = limit - value; a run passes when "
        "every episode passes; a run without contact is not applicable ('-').",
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
        if lim is not None:
            peaks = [
                e.peak_force_N for ra, _ in items if ra.assessment for e in ra.assessment.episodes
            ]
            doc.paragraph(
                pressure_model_text(lim.spring_constant_N_per_m, max(peaks, default=None)), size=8
            )
        forces, pressures = [], []
        for ra, name in items:
            if ra.assessment is None:
                forces.append((name, "error", "-", "-", "-", "-", "FAIL"))
                continue
            if not ra.assessment.episodes:
                forces.append((name, "no contact", "-", "-", "-", "-", "-"))
            for e in ra.assessment.episodes:
                kind = "transient" if e.kind == TRANSIENT else "quasi-static"
                when = f"{fmt(e.start_time_s)}-{fmt(e.end_time_s)}"
                forces.append(
                    (
                        name,
                        kind,
                        when,
                        fmt(e.peak_force_N),
                        fmt(e.force_limit_N),
                        fmt(e.force_margin_N),
                        verdict(e.passed),
                    )
                )
                pressures.append(
                    (
                        name,
                        kind,
                        when,
                        fmt(e.peak_pressure_N_per_cm2),
                        fmt(e.pressure_limit_N_per_cm2),
                        fmt(e.pressure_margin_N_per_cm2),
                    )
                )
        # Two tables (one would be too wide to read): the force with the episode's verdict
        # (force and pressure), then the pressure.
        doc.table(
            ("run", "episode", "time [s]", "peak F [N]", "limit [N]", "margin [N]", "verdict"),
            forces,
            align="lllrrrl",
        )
        if pressures:
            doc.table(
                ("run", "episode", "time [s]", "p [N/cm^2]", "p_lim [N/cm^2]", "p margin [N/cm^2]"),
                pressures,
                align="lllrrr",
            )
        for ra, name in items:
            if ra.error:
                doc.paragraph(f"{name}: could not be assessed: {ra.error}", size=8)
            elif ra.assessment is not None:
                notes = [e.note for e in ra.assessment.episodes if e.note]
                v_max = ra.limits.max_speed_m_s
                judged = (
                    f"{verdict(ra.assessment.passed)} against {region}"
                    if ra.assessment.episodes
                    else f"no contact with {region}: not applicable"
                )
                doc.paragraph(
                    f"{name}: {judged}; task "
                    f"speed {fmt(ra.speed, 'm/s')} vs Annex A v_max {fmt(v_max, 'm/s')}: "
                    f"{verdict(v_max is not None and ra.speed <= v_max)} (region: {ra.basis})."
                    + (f" Notes: {'; '.join(notes)}." if notes else ""),
                    size=8,
                )


def add_annex_a_page(doc: Document, table: str, highlight: set[str]) -> None:
    """Add the Annex A limits of ``table``, the regions in ``highlight`` marked."""
    doc.new_page(f"{ANNEX_A}: {table}", pack=True)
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
    doc.paragraph(f"Source: {table_source(table)}", size=8)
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
