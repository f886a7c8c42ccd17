"""The PDF report: what a person signing off a collaborative application reads.

:func:`build_report` turns a design folder (``hrisafe optimize --out``) and run folders
(``hrisafe simulate --out``) into one PDF. Pages, in order (each title is in the page header;
long sections continue on pages titled ``<title> (continued)``):

1. ``Summary``: what was assessed (scenarios, body region, table, stop threshold and force
   limit, speed), the overall verdict and every check behind it.
2. ``Gain design`` (with a design): the gains, predicted beside verified, the verified numbers
   per scenario (with how long each run was simulated), the Pareto front
   (``pareto.csv``) as a plot with named axes and a table.
3. ``Certificates`` (with a design): each certificate, its verdict, margin and detail; the
   notes of the design and its verification (``design.json`` notes: shortened runs, re-runs).
4. ``Run: <scenario>`` per run: remarks a reviewer must not miss (a shortened run, a person left
   clamped after the stop, a sustained oscillation), the run's summary, and vector plots:
   positions as deviations from the start in mm with the tracking error; forces (the body
   region's own force behind the verdict, the contact truth, the estimate, the stop threshold
   and the force limit as two lines, the peak, the force held after a stop); joint torques, one
   panel per actuator size with its limit; the largest torque per joint against its limit.
5. ``ISO/TS 15066 assessment``: each run's contact force trace assessed against the run's body
   region with :func:`hrisafe.analysis.iso15066.assess_run` (per region, per contact episode,
   pass/fail), and the task speed against the region's Annex A speed limit.
6. ``Annex A limits: <table>`` per body-region table used: every region's force, speed, energy
   and pressure limits (:func:`hrisafe.analysis.iso15066.all_region_limits`), with the table's
   citation.
7. ``Appendix: configurations``: provenance (date, command, package versions, the sha256 of
   every resolved config), then every ``scenario.yaml`` and ``design.yaml`` with its numbers
   printed by :func:`hrisafe.reports.formatting.fmt`.

Numbers are taken from the files as they are (``summary.json``, ``design.json``,
``pareto.csv``), never retyped, and printed with the one formatter
:func:`hrisafe.reports.formatting.fmt`. The ISO/TS 15066 episodes are computed from each run's
``log.npz``, as ``assess_run`` does; everything else is read.

The overall verdict and every check behind it come from
:func:`hrisafe.analysis.assessment.assess`, the one function that decides PASS/FAIL for every
command; this module only lays them out.
"""

from __future__ import annotations

import os
import platform
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from hrisafe.analysis import assessment
from hrisafe.analysis.assessment import Check, RegionAssessment
from hrisafe.provenance import versions
from hrisafe.reports.document import Document
from hrisafe.reports.formatting import SIGNIFICANT, fmt, verdict
from hrisafe.reports.inputs import DESIGN_METRICS, DesignFolder, RunFolder

REPORT_TITLE = "hrisafe safety assessment: Kinova Gen3 admittance control"
#: Page titles (the run and table pages add their name after ": ").
SUMMARY = "Summary"
GAIN_DESIGN = "Gain design"
CERTIFICATES = "Certificates"
RUN = "Run"
ISO_ASSESSMENT = "ISO/TS 15066 assessment"
ANNEX_A = "Annex A limits"
APPENDIX = "Appendix: configurations"
#: Heights of the run plots on the page [pt] (vector graphics, hrisafe.diagrams.plots).
POSITIONS_HEIGHT = 330.0
FORCES_HEIGHT = 250.0
TORQUES_HEIGHT = 250.0
JOINT_TASK_HEIGHT = 300.0
#: The appendix's configuration text: font size [pt] and characters per column (two columns
#: fill the body width at this size in DejaVu Sans Mono).
APPENDIX_SIZE = 6.5
APPENDIX_COLUMN = 61
#: A body-region force left at the end of a stopped run above this is remarked on [N].
RESIDUAL_REMARK_N = 0.5
#: Summary keys shown on a run page, with their units (in the order shown).
RUN_KEYS = (
    ("scenario", None),
    ("task", None),
    ("human_mode", None),
    ("body_region", None),
    ("body_region_table", None),
    ("body_region_limit_N", "N"),
    ("sim_time_s", "s"),
    ("stop_threshold_N", "N"),
    ("force_limit_N", "N"),
    ("force_limit_source", None),
    ("peak_body_force_N", "N"),
    ("peak_body_force_time_s", "s"),
    ("within_force_limit", None),
    ("within_body_region_limit", None),
    ("impact_peak_body_force_N", "N"),
    ("impact_time_s", "s"),
    ("after_impact_peak_body_force_N", "N"),
    ("after_impact_peak_time_s", "s"),
    ("final_body_force_N", "N"),
    ("peak_contact_force_N", "N"),
    ("peak_estimated_force_N", "N"),
    ("contact_type", None),
    ("stopped", None),
    ("stop_time_s", "s"),
    ("final_position_error_m", "m"),
    ("max_tracking_error_m", "m"),
    ("max_admittance_deviation_m", "m"),
    ("settling_time_s", "s"),
    ("final_estimation_error_N", "N"),
    ("sustained_oscillation", None),
    ("oscillation_amplitude_rad_s", "rad/s"),
    ("diverged", None),
    ("message", None),
    ("wall_time_s", "s"),
)
#: Columns of the per-scenario verified table (those present are shown).
VERIFIED_RUN_KEYS = (
    ("peak_body_force_N", "body F [N]"),
    ("limit_N", "limit [N]"),
    ("within_design_limit", "within limit"),
    ("peak_contact_force_N", "F_ext [N]"),
    ("peak_estimated_force_N", "F_hat [N]"),
    ("steady_error_m", "steady err [m]"),
    ("settling_time_s", "settling [s]"),
    ("stopped", "stopped"),
    ("duration_s", "simulated [s]"),
    ("full_duration_s", "of [s]"),
)
#: Labels of design.json keys on the gain design page.
DESIGN_LABELS = {
    "within_limit": "verified peaks within their limits",
    "force_limit_N": "force limit",
    "speed_m_s": "task speed",
}
#: Axis labels of pareto.csv columns (the column name where none is listed).
PARETO_LABELS = {
    "force_limit_N": "force limit of the design [N]",
    "steady_error_m": "worst steady position error [m]",
    "peak_force_N": "predicted peak body force [N]",
    "damping_Ns_m": "damping B [N s/m]",
    "stiffness_N_m": "stiffness K [N/m]",
}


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
    """

    path: Path
    pages: int
    page_titles: list[str]
    passed: bool
    checks: list[Check] = field(default_factory=list)
    page_fill: list[float] = field(default_factory=list)


# ----------------------------------------------------------------------------------------------
# Environment


def package_versions() -> dict[str, str]:
    """Versions of the packages installed here (:func:`hrisafe.provenance.versions`) and of
    Python."""
    out = {name: version or "not installed" for name, version in versions().items()}
    out["python"] = platform.python_version()
    return out


# ----------------------------------------------------------------------------------------------
# Assessment


def assess_folders(design: DesignFolder | None, runs: Sequence[RunFolder]) -> assessment.Assessment:
    """The one verdict (:func:`hrisafe.analysis.assessment.assess`) over the folders read."""
    design_runs = {p.resolve() for p in design.run_dirs} if design is not None else set()
    evidence = [
        assessment.RunEvidence(
            r.name, r.summary, r.config, r.log, in_design=r.path.resolve() in design_runs
        )
        for r in runs
    ]
    if design is None:
        return assessment.assess(None, evidence)
    return assessment.assess(design.design, evidence, design_yaml_hash=design.config_hash)


# ----------------------------------------------------------------------------------------------
# Pages


def _summary_page(
    doc: Document,
    design: DesignFolder | None,
    runs: Sequence[RunFolder],
    assessments: Sequence[RegionAssessment],
    checks: Sequence[Check],
    passed: bool,
    generated: str,
) -> None:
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


def _provenance(
    doc: Document,
    design: DesignFolder | None,
    runs: Sequence[RunFolder],
    generated: str,
    command: str | None,
) -> None:
    doc.heading("Provenance")
    doc.key_values(
        [
            ("generated", generated),
            ("command", command or "-"),
            ("platform", platform.platform()),
        ]
    )
    mine = package_versions()
    theirs = (design.design.get("versions") or {}) if design is not None else {}
    header = ("package", "this report")
    rows = []
    names = list(mine) + [n for n in theirs if n not in mine]
    if theirs:
        header = ("package", "this report", "design (design.json versions)")
        rows = [(n, mine.get(n, "-"), str(theirs.get(n, "-"))) for n in names]
    else:
        rows = [(n, mine[n]) for n in names]
    doc.table(header, rows, align="l" * len(header))
    doc.heading("Resolved configurations (sha256 of the file text)")
    hashes = [(str(r.path / "scenario.yaml"), r.config_hash) for r in runs]
    if design is not None:
        hashes.append((str(design.path / "design.yaml"), design.config_hash))
    doc.table(("file", "sha256"), hashes, align="ll", size=6.5)


def _gain_design_pages(doc: Document, design: DesignFolder) -> None:
    d = design.design
    g = d["gains"]
    doc.new_page(GAIN_DESIGN)
    doc.paragraph(
        f"Admittance gains designed by hrisafe optimize ({design.path / 'design.json'}). "
        "Predicted: the reduced loop model the optimiser solves; verified: the Drake "
        "simulations of the verification scenarios.",
        size=8.5,
    )
    doc.heading("Gains per Cartesian axis")
    doc.table(
        ("gain", "x", "y", "z", "unit"),
        [
            ("mass M", *(fmt(v) for v in g["mass"]), "kg"),
            ("damping B", *(fmt(v) for v in g["damping"]), "N s/m"),
            ("stiffness K", *(fmt(v) for v in g["stiffness"]), "N/m"),
        ],
        align="lrrrl",
    )
    pairs = []
    for key, unit in (
        ("law", None),
        ("speed_m_s", "m/s"),
        ("force_limit_N", "N"),
        ("within_limit", None),
        ("region", None),
        ("table", None),
        ("iterations", None),
        ("redesigns", None),
        ("solve_time_s", "s"),
        ("verify_time_s", "s"),
    ):
        if key in d:
            pairs.append((DESIGN_LABELS.get(key, key), fmt(d[key], unit)))
    doc.key_values(pairs)
    doc.heading("Predicted beside verified")
    pred, ver = d["predicted"], d["verified"] or {}  # None: not verified in Drake
    shared = [
        k
        for k in pred
        if k in ver and k not in DESIGN_METRICS and _is_scalar(pred[k]) and _is_scalar(ver[k])
    ]
    doc.table(
        ("quantity", "predicted", "verified", "unit"),
        [(k, fmt(pred.get(k)), fmt(ver.get(k)), _unit(k)) for k in (*DESIGN_METRICS, *shared)],
        align="lrrl",
    )
    per_run = (d["verified"] or {}).get("runs") or {}
    if per_run:
        present = [
            (k, label)
            for k, label in VERIFIED_RUN_KEYS
            if any(isinstance(v, dict) and k in v for v in per_run.values())
        ]
        doc.heading("Verified per scenario (design.json verified.runs)")
        doc.table(
            ("scenario", *(label for _, label in present)),
            [
                (name, *(fmt(v.get(k)) for k, _ in present))
                for name, v in per_run.items()
                if isinstance(v, dict)
            ],
        )
    doc.heading("Pareto front (pareto.csv)")
    if not design.pareto_header:
        doc.paragraph(f"No pareto.csv in {design.path}: the Pareto front was not computed.")
        return
    header, rows = design.pareto_header, design.pareto_rows
    doc.table(header, [[fmt(v) for v in r] for r in rows])
    doc.plot(230.0, lambda fig, rect: _draw_pareto(fig, rect, header, rows, d))


def _design_notes(doc: Document, d: dict) -> None:
    notes = [str(n) for n in d.get("notes") or ()]
    if notes:
        doc.heading("Notes of the design and its verification (design.json notes)", size=10)
        for note in notes:
            doc.paragraph(f"- {note}", size=7.5)


def _is_scalar(value) -> bool:
    return value is None or (isinstance(value, int | float) and not isinstance(value, bool))


def _unit(key: str) -> str:
    """The unit a key's suffix names (``steady_error_m`` -> ``m``), else ``-``."""
    for suffix, unit in (("_m_s", "m/s"), ("_m", "m"), ("_N", "N"), ("_s", "s"), ("_J", "J")):
        if key.endswith(suffix):
            return unit
    return "-"


def _pareto_label(column: str) -> str:
    return PARETO_LABELS.get(column, column)


def _pareto_columns(header: Sequence[str]) -> tuple[int, int, int | None]:
    low = [h.lower() for h in header]

    def find(word, default):
        return next((i for i, h in enumerate(low) if word in h), default)

    x = find("limit", 0)
    err = find("error", 1 if len(header) > 1 else 0)
    peak = find("peak", None)
    return x, err, peak


def _draw_pareto(fig, rect, header, rows, design: dict) -> None:
    x_i, e_i, p_i = _pareto_columns(header)
    data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    left, bottom, width, height = rect
    ax = fig.add_axes((left + 0.08 * width, bottom + 0.17 * height, 0.38 * width, 0.75 * height))
    ax.plot(data[:, x_i], data[:, e_i], "o-", color="#1f77b4", label="front")
    limit = design.get("force_limit_N")
    err = design.get("predicted", {}).get("steady_error_m")
    if limit is not None and err is not None:
        ax.plot([limit], [err], "s", color="#d62728", ms=8, label="this design (predicted)")
    ys = data[:, e_i][np.isfinite(data[:, e_i])]
    if err is not None:
        ys = np.append(ys, err)
    if ys.size and np.ptp(ys) <= 1e-3 * np.max(np.abs(ys)):
        # A flat front: show it flat, not a 1e-12 spread under an offset label.
        mid = float(np.mean(ys))
        ax.set_ylim(mid - 0.05 * abs(mid) - 1e-12, mid + 0.05 * abs(mid) + 1e-12)
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_xlabel(_pareto_label(header[x_i]))
    ax.set_ylabel(_pareto_label(header[e_i]))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small")
    if p_i is not None:
        ax2 = fig.add_axes(
            (left + 0.6 * width, bottom + 0.17 * height, 0.38 * width, 0.75 * height)
        )
        ax2.plot(data[:, x_i], data[:, p_i], "o-", color="#2ca02c", label="peak force")
        lim = data[:, x_i]
        ax2.plot(lim, lim, "--", color="#444444", lw=1.0, label="limit")
        ax2.set_xlabel(_pareto_label(header[x_i]))
        ax2.set_ylabel(_pareto_label(header[p_i]))
        ax2.grid(True, alpha=0.3)
        ax2.legend(fontsize="x-small")
    for a in fig.axes[-2:]:
        a.tick_params(labelsize=7)
        a.xaxis.label.set_size(7.5)
        a.yaxis.label.set_size(7.5)


def _certificates_page(doc: Document, design: DesignFolder) -> None:
    certs = design.design["certificates"]
    doc.new_page(CERTIFICATES)
    doc.paragraph(
        "Certificates of the design (design.json certificates), computed by "
        "hrisafe.optimization.certificates with cvxpy + Clarabel and re-checked with numpy "
        "eigenvalues. Margins as that module defines them: robust_stability is the certified "
        "decay of a common quadratic Lyapunov function per 1 ms step over the body stiffness "
        "range [-]; passivity is the output-strict passivity index t of the admittance port "
        "F -> v [N s/m] (t > 0: passive).",
        size=8.5,
    )
    doc.table(
        ("certificate", "verdict", "margin"),
        [(n, verdict(bool(c["holds"])), fmt(c.get("margin"))) for n, c in certs.items()],
        align="llr",
    )
    for name, c in certs.items():
        doc.heading(name, size=10)
        doc.paragraph(str(c.get("detail") or "-"), size=8)
    _design_notes(doc, design.design)


def _run_pages(doc: Document, run: RunFolder, title: str) -> None:
    from hrisafe.diagrams import plots
    from hrisafe.diagrams.station import approach_direction
    from hrisafe.models.gen3 import EFFORT_LIMITS

    s = run.summary
    doc.new_page(title)
    u = approach_direction(run.config)
    doc.paragraph(
        f"Run folder {run.path} (summary.json, log.npz, scenario.yaml). The tool moves along "
        f"u = {fmt([float(x) for x in u])} (trajectory start -> goal); forces are magnitudes. "
        "The contact force is the simulated ground truth of every external force on the tool "
        "(a configured push included); the body-region force is the region's own part of it, "
        "which the force limit applies to; the estimate is what the arm's "
        "joint-torque-based observer reports and what the stop acts on. The stop threshold "
        "(stop_threshold_N) is what trips the stop; the force limit (force_limit_N, from "
        "force_limit_source) is what it protects; within_force_limit compares the peak "
        "body-region force with it. The ISO/TS 15066 page assesses every contact episode.",
        size=8,
    )
    for remark in run_remarks(run):
        doc.paragraph(remark, size=8, weight="bold")
    doc.key_values([(k, fmt(s[k], unit)) for k, unit in RUN_KEYS if k in s])
    log = run.log
    name = run.name
    if log["time"].size < 2:
        doc.paragraph("The log holds fewer than two samples: nothing to plot.")
        return
    if {"desired_position", "actual_position"} <= set(log):
        doc.figure(
            POSITIONS_HEIGHT,
            lambda fig: plots.plot_positions(log, title=f"{name}: tool position", fig=fig),
        )
    doc.figure(
        FORCES_HEIGHT,
        lambda fig: plots.plot_forces(
            log, title=f"{name}: force on the tool", fig=fig, **plots.force_plot_arguments(s)
        ),
    )
    doc.figure(
        TORQUES_HEIGHT,
        lambda fig: plots.plot_joint_torques(log, title=f"{name}: joint torques", fig=fig),
    )
    if s.get("task") == "joint_admittance" and "robot_state" in log:
        joint = int(run.config.joint_admittance.joint)
        doc.figure(
            JOINT_TASK_HEIGHT,
            lambda fig: plots.plot_joint_admittance(
                log, joint, title=f"{name}: joint {joint}", fig=fig
            ),
        )
    doc.heading("Largest joint torque against the actuator limit", size=10)
    tau = s["max_joint_torque_Nm"]
    doc.table(
        ("joint", "max |tau| [N m]", "limit [N m]", "share of limit [%]"),
        [
            (
                f"joint_{j + 1}",
                fmt(tau[j]),
                fmt(float(EFFORT_LIMITS[j])),
                fmt(100.0 * float(tau[j]) / float(EFFORT_LIMITS[j])),
            )
            for j in range(min(len(tau), len(EFFORT_LIMITS)))
        ],
    )
    doc.paragraph(
        "Limits: peak actuator torques of Kinova's GEN3_URDF_V12 (39 N m joints 1-4, 9 N m "
        "joints 5-7); max |tau| from summary.json max_joint_torque_Nm.",
        size=7.5,
    )


def run_remarks(run: RunFolder) -> list[str]:
    """What a reviewer must not miss about a run: a shortened simulation, a person left clamped
    after the stop, a sustained oscillation, a stop threshold above the limit it protects."""
    from hrisafe.config import builtin_scenarios, load_scenario

    s = run.summary
    out = []
    simulated = s.get("sim_time_s")
    if run.name in builtin_scenarios() and simulated is not None:
        full = load_scenario(run.name).duration
        if simulated < full - 1e-9:
            out.append(
                f"Shortened run: {fmt(simulated, 's')} simulated of the {run.name} scenario's "
                f"{fmt(full, 's')} (the verification ends a run once its outcome cannot change; "
                "see the design's notes)."
            )
    residual = s.get("final_body_force_N")
    if s.get("stopped") and residual is not None and residual > RESIDUAL_REMARK_N:
        out.append(
            f"After the stop at {fmt(s.get('stop_time_s'), 's')} the arm holds where it stopped "
            f"and the person stays clamped: {fmt(residual, 'N')} on the body region at the end "
            f"of the run ({fmt(simulated, 's')}). Nothing in the simulated stack backs the "
            "tool off; releasing the person is left to the application."
        )
    if s.get("sustained_oscillation"):
        how = "" if s.get("oscillation_resolved_in_log") else " (faster than the log resolves)"
        out.append(
            f"Sustained oscillation at the end of the run: joint {s.get('oscillation_joint')}, "
            f"{fmt(s.get('oscillation_amplitude_rad_s'), 'rad/s')}{how}. The run did not "
            "diverge, but the arm does not come to rest."
        )
    if s.get("stop_threshold_within_force_limit") is False:
        out.append(
            f"The stop threshold {fmt(s.get('stop_threshold_N'), 'N')} is above the force limit "
            f"{fmt(s.get('force_limit_N'), 'N')} it protects."
        )
    return out


def _iso_pages(doc: Document, assessments: Sequence[RegionAssessment]) -> None:
    from hrisafe.analysis.iso15066 import TRANSIENT

    doc.new_page(ISO_ASSESSMENT)
    doc.paragraph(
        "Each run's body-region force trace (log.npz contact_force - push_force: the simulated "
        "truth, without a configured push standing for a payload or a hand) is split "
        "into contact episodes, each classified transient or quasi-static (IFA definitions), "
        "and checked against the body region's limit for its kind: force, and the mean "
        "pressure under the spherical tool tip at the peak force (ISO/TS 15066 Annex A; "
        "hrisafe.analysis.iso15066.assess_run). Margin = limit - value; a run passes when every "
        "episode passes (also when there was no contact).",
        size=8,
    )
    groups: dict[tuple, list[RegionAssessment]] = {}
    for ra in assessments:
        groups.setdefault((ra.region, ra.table), []).append(ra)
    for (region, table), items in groups.items():
        if region is None:
            doc.heading("Runs without a body region", size=10)
            for ra in items:
                doc.paragraph(f"{ra.run.name}: {ra.basis}.", size=8)
            continue
        lim = next((ra.limits for ra in items if ra.limits is not None), None)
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
        for ra in items:
            if ra.assessment is None:
                rows.append((ra.run.name, "error", "-", "-", "-", "-", "-", "-", "-", "FAIL"))
                continue
            if not ra.assessment.episodes:
                rows.append((ra.run.name, "no contact", "-", "-", "-", "-", "-", "-", "-", "PASS"))
            for e in ra.assessment.episodes:
                rows.append(
                    (
                        ra.run.name,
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
                "p_lim",
                "p margin",
                "verdict",
            ),
            rows,
            align="lllrrrrrrl",
        )
        for ra in items:
            if ra.error:
                doc.paragraph(f"{ra.run.name}: could not be assessed: {ra.error}", size=8)
            elif ra.assessment is not None:
                notes = [e.note for e in ra.assessment.episodes if e.note]
                v_max = ra.limits.max_speed_m_s
                doc.paragraph(
                    f"{ra.run.name}: {verdict(ra.assessment.passed)} against {region}; task "
                    f"speed {fmt(ra.speed, 'm/s')} vs Annex A v_max {fmt(v_max, 'm/s')}: "
                    f"{verdict(v_max is not None and ra.speed <= v_max)} (region: {ra.basis})."
                    + (f" Notes: {'; '.join(notes)}." if notes else ""),
                    size=8,
                )


def _annex_a_page(doc: Document, table: str, highlight: set[str]) -> None:
    from hrisafe.analysis import iso15066
    from hrisafe.models import gen3
    from hrisafe.models.body_regions import table_source

    doc.new_page(f"{ANNEX_A}: {table}")
    limits = iso15066.all_region_limits(table)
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
            "v_max(m_u)",
            "E_max [J]",
            "p_lim [N/cm^2]",
        ),
        rows,
    )


def _appendix(
    doc: Document,
    design: DesignFolder | None,
    runs: Sequence[RunFolder],
    generated: str,
    command: str | None,
) -> None:
    doc.new_page(APPENDIX)
    _provenance(doc, design, runs, generated, command)
    doc.heading("Configurations")
    doc.paragraph(
        "The resolved configuration of every run (scenario.yaml as written by the run, "
        "loadable with hrisafe simulate) and the design (design.yaml, loadable with "
        "hrisafe simulate SCENARIO --config design.yaml). Numbers are shown with "
        f"{SIGNIFICANT} significant digits; the sha256 is that of the file as written, whose "
        "numbers are exact.",
        size=8,
    )
    files = []
    if design is not None:
        files.append((design.path / "design.yaml", design.design_yaml, design.config_hash))
    files += [(r.path / "scenario.yaml", r.scenario_text, r.config_hash) for r in runs]
    for path, text, digest in files:
        doc.heading(str(path), size=9.5)
        doc.paragraph(f"sha256 {digest}", size=7)
        lines = rounded_yaml(text).rstrip("\n").splitlines()
        doc.lines(two_columns(lines, APPENDIX_COLUMN), size=APPENDIX_SIZE)
        doc.space(8)


def two_columns(lines: Sequence[str], width: int, gap: int = 3) -> list[str]:
    """``lines`` set in two columns ``width`` characters wide (longer lines wrap with an
    indent), the first half on the left, read down then across."""
    cells: list[str] = []
    for line in lines:
        indent = " " * (len(line) - len(line.lstrip()) + 4)
        cells += textwrap.wrap(line, width, subsequent_indent=indent, drop_whitespace=False) or [""]
    half = (len(cells) + 1) // 2
    left, right = cells[:half], cells[half:]
    return [
        f"{a.rstrip():<{width}}{' ' * gap}{b.rstrip()}".rstrip()
        for a, b in zip(left, right + [""] * (half - len(right)), strict=True)
    ]


def rounded_yaml(text: str) -> str:
    """``text`` with every decimal number printed by :func:`fmt` (comments and keys kept)."""
    return _DECIMAL.sub(lambda m: fmt(float(m.group(0))), text)


#: A decimal number in YAML text (a digit and a point; not part of a word or a version).
_DECIMAL = re.compile(r"(?<![\w.])-?(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?(?![\w.])")


# ----------------------------------------------------------------------------------------------
# Entry point


def run_titles(runs: Sequence[RunFolder]) -> list[str]:
    """Page title of each run: ``Run: <name>``, numbered when a name repeats."""
    titles, seen = [], {}
    for r in runs:
        seen[r.name] = seen.get(r.name, 0) + 1
        titles.append(f"{RUN}: {r.name}" + (f" ({seen[r.name]})" if seen[r.name] > 1 else ""))
    return titles


def build_report(
    out: str | os.PathLike,
    design: DesignFolder | None = None,
    runs: Sequence[RunFolder] = (),
    *,
    now: datetime | None = None,
    command: str | None = None,
) -> ReportResult:
    """Write the PDF report of ``design`` and ``runs`` to ``out`` (atomically).

    Args:
        out: the PDF path.
        design: a design folder (:func:`hrisafe.reports.inputs.load_design`), or None.
        runs: run folders (:func:`hrisafe.reports.inputs.load_run`), in the order shown.
        now: the report's date (default: now, UTC).
        command: the command line that asked for the report (shown on the title page).

    Returns:
        :class:`ReportResult`.

    Raises:
        ConfigError: nothing to report (no design and no runs).
    """
    from hrisafe.errors import ConfigError

    if design is None and not runs:
        raise ConfigError("nothing to report: give a design (--design) or runs (--run, --scenario)")
    now = datetime.now(UTC) if now is None else now
    generated = now.strftime("%Y-%m-%d %H:%M:%S %Z").strip()
    verdict_ = assess_folders(design, runs)
    assessments, checks, passed = verdict_.regions, verdict_.checks, verdict_.passed
    anchor = design.config_hash if design is not None else runs[0].config_hash
    doc = Document(REPORT_TITLE, footer=f"{generated}; config sha256 {anchor[:16]}...")
    _summary_page(
        doc, design, runs, assessments, checks, passed, f"{generated} by {command or '-'}"
    )
    if design is not None:
        _gain_design_pages(doc, design)
        _certificates_page(doc, design)
    for run, title in zip(runs, run_titles(runs), strict=True):
        _run_pages(doc, run, title)
    if runs:
        _iso_pages(doc, assessments)
    tables: dict[str, set[str]] = {}
    for ra in assessments:
        if ra.table is not None:
            tables.setdefault(ra.table, set()).add(ra.region)
    if design is not None and design.design.get("table"):
        t = str(design.design["table"])
        tables.setdefault(t, set()).add(str(design.design.get("region")))
    for table, regions in tables.items():
        _annex_a_page(doc, table, regions)
    _appendix(doc, design, runs, generated, command)
    path = Path(out)
    pages = doc.save(
        path,
        metadata={
            "Subject": f"verdict {verdict(passed)}",
            "CreationDate": now,
            "Keywords": "ISO/TS 15066; Kinova Gen3; admittance control; hrisafe",
        },
    )
    return ReportResult(path, pages, doc.page_titles(), passed, list(checks), doc.page_fill())
