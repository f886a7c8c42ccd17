"""A run's pages: the remarks a reviewer must not miss, its summary, and its plots.

One run folder (``hrisafe simulate --out``) per call: positions, forces, joint torques (and the
joint-admittance task where there is one) as vector plots, and the largest torque per joint
against its actuator limit.
"""

from __future__ import annotations

from collections.abc import Sequence

from hrisafe.config import builtin_scenarios, load_scenario
from hrisafe.diagrams import plots
from hrisafe.diagrams.placement import approach_direction
from hrisafe.formatting import fmt
from hrisafe.models.gen3 import EFFORT_LIMITS
from hrisafe.reports.document import Document
from hrisafe.reports.inputs import RunFolder

#: Page title (the run's name is added after ": ").
RUN = "Run"
#: A run's first page may be the one before when that is less full than this [-] (a few lines
#: spilled from the section before; a fuller page would split the run's plots over three).
RUN_PACK_FILL = 0.2
#: Heights of the run plots on the page [pt] (vector graphics, hrisafe.diagrams.plots).
POSITIONS_HEIGHT = 330.0
FORCES_HEIGHT = 290.0
TORQUES_HEIGHT = 250.0
JOINT_TASK_HEIGHT = 300.0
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
    ("completed", None),
    ("within_body_region_limit", None),
    ("impact_peak_body_force_N", "N"),
    ("impact_time_s", "s"),
    ("after_impact_peak_body_force_N", "N"),
    ("after_impact_peak_time_s", "s"),
    ("final_body_force_N", "N"),
    ("peak_contact_force_N", "N"),
    ("peak_push_force_N", "N"),
    ("peak_estimated_force_N", "N"),
    ("contact_type", None),
    ("stopped", None),
    ("stop_time_s", "s"),
    ("stop_enabled", None),
    ("stop_latched", None),
    ("stop_latch_time_s", "s"),
    ("final_position_error_m", "m"),
    ("max_tracking_error_m", "m"),
    ("max_admittance_deviation_m", "m"),
    ("settling_time_s", "s"),
    ("final_estimation_error_N", "N"),
    ("sustained_oscillation", None),
    ("oscillation_amplitude_rad_s", "rad/s"),
    ("diverged", None),
    ("failed", None),
    ("message", None),
    ("wall_time_s", "s"),
)


def numbered(names: Sequence[str]) -> list[str]:
    """The names, numbered from the second time one repeats: ``clamping``, ``clamping (2)``."""
    labels, seen = [], {}
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        labels.append(name + (f" ({seen[name]})" if seen[name] > 1 else ""))
    return labels


def run_labels(runs: Sequence[RunFolder]) -> list[str]:
    """Each run's name, numbered when a name repeats (:func:`numbered`)."""
    return numbered([r.name for r in runs])


def run_titles(runs: Sequence[RunFolder]) -> list[str]:
    """Page title of each run: ``Run: <name>``, numbered when a name repeats."""
    return [f"{RUN}: {label}" for label in run_labels(runs)]


def add_run_pages(doc: Document, run: RunFolder, title: str, lead: str | None = None) -> None:
    """Add the pages of one run, titled ``title`` (:func:`run_titles`); ``lead``: a paragraph
    first on its page (why the run is shown)."""
    s = run.summary
    # A run's figures are laid out from the top of a page, unless the page before holds only
    # the few lines the section before spilled onto it.
    doc.new_page(title, pack=True, pack_fill=RUN_PACK_FILL)
    if lead:
        doc.paragraph(lead, size=8.5)
    u = approach_direction(run.config)
    doc.paragraph(
        f"Run folder {run.path} (summary.json, log.npz, scenario.yaml). The tool moves along "
        f"u = {fmt([float(x) for x in u])} (trajectory start -> goal); forces are magnitudes. "
        "Both simulated truths: the body-region force is the force between the body region and "
        "the arm alone, which the force limit applies to; the contact force is the external "
        "force on the tool, the vector sum of the body-region force and a configured push "
        "(peak_push_force_N), so a push pressing the tool into the body makes the body-region "
        "force the larger; the estimate is what the arm's joint-torque-based observer reports "
        "of the contact force and what the stop acts on. The stop threshold "
        "(stop_threshold_N) is what trips the stop; the force limit (force_limit_N, from "
        "force_limit_source) is what it protects; within_force_limit compares the peak "
        "body-region force with it. The ISO/TS 15066 page assesses every contact episode.",
        size=8,
    )
    for remark in run_remarks(run):
        doc.paragraph(remark, size=8, weight="bold")
    doc.key_values([(k, fmt(s[k], unit)) for k, unit in RUN_KEYS if k in s], columns=2)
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
        size=8,
    )


def run_remarks(run: RunFolder) -> list[str]:
    """What a reviewer must not miss about a run: a shortened simulation, a person left clamped
    after the stop, a sustained oscillation, a stop threshold above the limit it protects."""

    s = run.summary
    out = []
    simulated = s.get("sim_time_s")
    if run.name in builtin_scenarios() and simulated is not None:
        full = load_scenario(run.name).duration
        if simulated < full - 1e-9:
            out.append(
                f"Shortened run: {fmt(simulated, 's')} simulated of the {run.name} scenario's "
                f"{fmt(full, 's')} (the confirmation ends a run once its outcome cannot change; "
                "see the design's notes)."
            )
    residual = s.get("final_body_force_N")
    if s.get("stopped") and residual is not None and residual > RESIDUAL_REMARK_N:
        out.append(
            f"After the stop at {fmt(s.get('stop_time_s'), 's')} the person stays clamped: "
            f"{fmt(residual, 'N')} on the body region at the end of the run "
            f"({fmt(simulated, 's')}). The hold did not back the tool off far enough "
            "(safety.retract_distance, 0: the hold keeps the stopped pose)."
        )
    if s.get("sustained_oscillation"):
        how = "" if s.get("oscillation_resolved_in_log") else " (faster than the log resolves)"
        out.append(
            f"Sustained oscillation at the end of the run: joint {s.get('oscillation_joint')}, "
            f"{fmt(s.get('oscillation_amplitude_rad_s'), 'rad/s')}{how}. The run did not "
            "diverge, but the arm does not come to rest."
        )
    threshold, limit = s.get("stop_threshold_N"), s.get("force_limit_N")
    below = s.get("stop_threshold_below_force_limit")
    if below is None and threshold is not None and limit is not None:
        below = threshold < limit  # a summary written before the key existed
    if below is False:
        out.append(
            f"The stop threshold {fmt(threshold, 'N')} is not below the force limit "
            f"{fmt(limit, 'N')} it protects: the force overshoots a stop, so a stop at the "
            "limit cannot hold it."
        )
    if s.get("stop_latched") and not s.get("stop_enabled", True):
        out.append(
            f"The stop was disabled (safety.stop false): its latch tripped at "
            f"{fmt(s.get('stop_latch_time_s'), 's')} and the arm did not stop."
        )
    if s.get("diverged") or s.get("failed"):
        what = "diverged" if s.get("diverged") else "failed"
        out.append(f"The run {what}: {s.get('message')} Its force verdicts are not judged.")
    return out
