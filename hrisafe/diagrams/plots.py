"""Plots of a simulated run in the thesis's style (PNG files; vector panels in the report).

The thesis plots the desired position in yellow, the admittance position in red and the real
(actual) position in blue against time (its Figures 35-37 and 42-44); :func:`plot_positions`
does the same per axis, as the deviation from the start in mm (the motion of interest is
millimetres on top of positions of ~0.4 m), with the tracking error below.
:func:`plot_forces` shows the force the verdict is about, the body region's own force, beside
the total contact force and the estimate the stop acts on, with the stop threshold and the
force limit it protects as two labelled lines, the peak and the force left after a stop;
:func:`plot_joint_torques` the torque commands, one panel per actuator size with that size's
limit drawn and labelled; :func:`plot_joint_admittance` the joint task (thesis section 5.1).

Every function takes the run's ``log`` dict (``{"time": (N,), signal: (N, k)}``, see
:mod:`hrisafe.diagrams.simulate`). With ``fig=None`` it returns a new matplotlib ``Figure``
(fixed margins in inches, for the PNG files); given a ``Figure`` or ``SubFigure`` it draws into it
with fixed margins (the report places them as vector graphics on its pages).
:func:`save_run_plots` writes the applicable PNGs with ``hrisafe.io.save_figure`` (atomic).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure, FigureBase

from hrisafe.diagrams.schedule_plots import plot_schedule
from hrisafe.io import save_figure
from hrisafe.models.gen3 import EFFORT_LIMITS

#: Thesis colours: desired yellow, admittance red, real blue.
DESIRED_COLOR = "#e6b800"
ADMITTANCE_COLOR = "#d62728"
ACTUAL_COLOR = "#1f77b4"
TRUTH_COLOR = "#2ca02c"
BODY_COLOR = "#9467bd"
LIMIT_COLOR = "#444444"
AXES = ("X", "Y", "Z")
M_TO_MM = 1000.0  # [mm/m]
#: Figure width of the PNG files [in]; panel height per row [in].
FIG_WIDTH = 8.0
ROW_HEIGHT = 2.2
#: Fixed margins of the PNG files [in]: room for two-line y labels and their ticks on the
#: left, the suptitle on top, the time axis below; the panels' spacing as a fraction of a panel.
#: (A constrained layout costs ~40 % of drawing and saving a figure, measured on a run's plots.)
PNG_MARGINS = {"left": 0.95, "right": 0.2, "top": 0.45, "bottom": 0.5}
PNG_HSPACE = 0.12
SUBFIGURE_HSPACE = 0.3  # [-] the report's panels: room for a legend between them
#: Head room above the traces for a legend drawn inside the axes, as a multiple of the range
#: the data needs [-]: the legend then sits above the data, not on it.
FORCE_HEADROOM = 1.45
TORQUE_HEADROOM = 1.75  # [-] top of a torque panel / its actuator limit
#: Behind an annotation: a white box, so that it reads over the lines it crosses.
LABEL_BOX = {"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8}
#: A body force left after the stop above this is remarked on the force plot [N].
RESIDUAL_FORCE = 0.5
#: Deviations beyond this are not drawn (a diverged signal, kept in the log) [mm].
MAX_DEVIATION_MM = 1e6


def _panels(fig: FigureBase | None, rows: int, height: float = ROW_HEIGHT):
    """(figure, axes): a new figure, or ``fig`` (a report's sub-figure), with the axes inside
    :data:`PNG_MARGINS` [in], so that labels and tick labels stay inside the figure's area
    whatever its size."""
    if fig is None:
        fig = Figure(figsize=(FIG_WIDTH, 0.7 + height * rows))  # [in]
        hspace = PNG_HSPACE
    else:
        hspace = SUBFIGURE_HSPACE
    width, fig_height = _size_in(fig)
    m = PNG_MARGINS
    grid = fig.add_gridspec(
        rows,
        1,
        left=m["left"] / width,
        right=1.0 - m["right"] / width,
        bottom=m["bottom"] / fig_height,
        top=1.0 - m["top"] / fig_height,
        hspace=hspace,
    )
    first = fig.add_subplot(grid[0])
    axes = [first] + [fig.add_subplot(grid[i], sharex=first) for i in range(1, rows)]
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    return fig, axes


def _size_in(fig: FigureBase) -> tuple[float, float]:
    """(width, height) of a figure or sub-figure [in]."""
    return fig.bbox.width / fig.dpi, fig.bbox.height / fig.dpi


def _finish(fig, axes, title: str | None) -> None:
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title, fontsize="medium")


def plot_positions(log: dict, title: str | None = None, fig: FigureBase | None = None):
    """Per axis: desired (yellow), admittance (red), real (blue) tool position as the deviation
    from the real start position [mm]; last panel: the tracking error |real - desired| [mm]."""
    t = log["time"]
    fig, axes = _panels(fig, 4, height=1.7)
    start = log["actual_position"][0] if "actual_position" in log else log["desired_position"][0]
    series = (
        ("desired_position", "desired", DESIRED_COLOR, 2.0),
        ("admittance_position", "admittance", ADMITTANCE_COLOR, 1.4),
        ("actual_position", "real", ACTUAL_COLOR, 1.1),
    )
    for i, ax in enumerate(axes[:3]):
        for key, label, color, width in series:
            if key in log:
                ax.plot(
                    t, _deviation_mm(log[key][:, i], start[i]), color=color, lw=width, label=label
                )
        # Short: a label longer than its panel runs into the next one's.
        ax.set_ylabel(f"{AXES[i]} - {M_TO_MM * start[i]:.1f}\n[mm]", fontsize="small")
    # Above the top panel, right-aligned (the title is centred above it): off the data.
    axes[0].legend(
        loc="lower right", bbox_to_anchor=(1.0, 1.0), fontsize="x-small", ncol=3, frameon=False
    )
    if {"actual_position", "desired_position"} <= set(log):
        err = np.linalg.norm(log["actual_position"] - log["desired_position"], axis=1)
        axes[3].plot(
            t, _deviation_mm(err, 0.0), color=ACTUAL_COLOR, lw=1.1, label="|real - desired|"
        )
    axes[3].set_ylabel("tracking\nerror [mm]", fontsize="small")  # |real - desired|
    _finish(fig, axes, title)
    return fig


def _deviation_mm(values, origin: float) -> np.ndarray:
    """``values - origin`` in mm [m -> mm], NaN (not drawn) beyond :data:`MAX_DEVIATION_MM`."""
    with np.errstate(over="ignore", invalid="ignore"):
        out = M_TO_MM * (np.asarray(values, dtype=float) - origin)
    out[~(np.abs(out) <= MAX_DEVIATION_MM)] = np.nan
    return out


def plot_forces(
    log: dict,
    *,
    stop_threshold: float | None = None,
    force_limit: float | None = None,
    limit_label: str | None = None,
    stop_time: float | None = None,
    impact: tuple[float, float] | None = None,
    freed_time: float | None = None,
    title: str | None = None,
    fig: FigureBase | None = None,
):
    """Force magnitudes [N]: the body region's own force (truth; what its limit applies to), the
    contact force on the tool (truth: the vector sum of the body-region force and the person's
    push, so with a push into the body it lies below the body line), the estimate (what the
    stop acts on); the stop threshold
    (dashed) and the force limit it protects (dash-dotted), the stop instant, the peak body
    force and the body force left after a stop, or when the person was freed (``freed_time``
    [s] after the stop, the summary's ``freed_time_s``); ``impact`` (time [s], force [N]), the
    first contact's peak, is marked when it is not the overall peak."""
    t = log["time"]
    fig, (ax,) = _panels(fig, 1, height=3.0)
    body = np.linalg.norm(log["body_force"], axis=1) if "body_force" in log else None
    if "contact_force" in log:
        ax.plot(
            t,
            np.linalg.norm(log["contact_force"], axis=1),
            color=TRUTH_COLOR,
            lw=2.4,
            alpha=0.5,
            label="contact force (truth: body-region force + push)",
        )
    if body is not None:
        ax.plot(
            t, body, color=BODY_COLOR, lw=1.4, label="body-region force (truth; the limit applies)"
        )
    if "estimated_force" in log:
        ax.plot(
            t,
            np.linalg.norm(log["estimated_force"], axis=1),
            color=ACTUAL_COLOR,
            lw=1.0,
            ls="--",
            label="estimated force (the stop acts on it)",
        )
    if stop_threshold is not None:
        label = f"stop threshold {stop_threshold:.4g} N"
        ax.axhline(stop_threshold, color=LIMIT_COLOR, ls="--", lw=1.0, label=label)
    if force_limit is not None:
        label = f"force limit {force_limit:.4g} N" + (f"\n({limit_label})" if limit_label else "")
        ax.axhline(force_limit, color=ADMITTANCE_COLOR, ls="-.", lw=1.2, label=label)
    else:  # say so, rather than leave the reader looking for the line
        ax.plot([], [], " ", label="no force limit given for this run")
    if stop_time is not None:
        ax.axvline(
            stop_time, color=ADMITTANCE_COLOR, ls=":", lw=1.2, label=f"stop at {stop_time:.3f} s"
        )
    if body is not None and np.any(body > 0):
        i = int(np.argmax(body))
        ax.plot([t[i]], [body[i]], "o", color=BODY_COLOR, ms=5)
        late = t[i] > t[0] + 0.6 * (t[-1] - t[0])  # label on the side with room for it
        ax.annotate(
            f"peak body force {body[i]:.2f} N at {t[i]:.3f} s",
            (t[i], body[i]),
            textcoords="offset points",
            xytext=(-6, 6) if late else (6, -10),
            ha="right" if late else "left",
            fontsize="x-small",
            bbox=LABEL_BOX,
            color=BODY_COLOR,
        )
        if impact is not None and None not in impact and abs(impact[0] - t[i]) > 1e-9:
            ax.plot([impact[0]], [impact[1]], "v", color=BODY_COLOR, ms=5)
            ax.annotate(
                f"impact {impact[1]:.2f} N at {impact[0]:.3f} s",
                impact,
                textcoords="offset points",
                xytext=(0, 18),  # above the peak's label, which may run to the left
                ha="center",
                fontsize="x-small",
                bbox=LABEL_BOX,
                color=BODY_COLOR,
            )
        if stop_time is not None and body[-1] > RESIDUAL_FORCE:
            ax.annotate(
                f"held after the stop: {body[-1]:.2f} N at the end",
                (t[-1], body[-1]),
                textcoords="offset points",
                xytext=(-4, 8),
                ha="right",
                fontsize="x-small",
                bbox=LABEL_BOX,
            )
        elif stop_time is not None and freed_time is not None:
            freed = stop_time + freed_time
            k = min(int(np.searchsorted(t, freed)), t.size - 1)
            ax.plot([t[k]], [body[k]], "^", color=BODY_COLOR, ms=5)
            ax.annotate(
                f"freed {freed_time:.3f} s after the stop",
                (t[k], body[k]),
                textcoords="offset points",
                xytext=(6, 14),
                ha="left" if t[k] < t[0] + 0.6 * (t[-1] - t[0]) else "right",
                fontsize="x-small",
                bbox=LABEL_BOX,
                color=BODY_COLOR,
            )
    top = max([*ax.get_ylim(), 1.0])
    ax.set_ylim(0.0, FORCE_HEADROOM * top)  # head room for the legend above the traces
    ax.set_ylabel("force magnitude [N]")
    ax.legend(loc="upper left", fontsize="x-small", ncol=2)
    _finish(fig, [ax], title)
    return fig


def torque_groups() -> list[tuple[float, list[int]]]:
    """(limit [N m], 0-based joints) per actuator size of the Gen3 (Kinova's GEN3_URDF_V12)."""
    out: dict[float, list[int]] = {}
    for j, limit in enumerate(EFFORT_LIMITS):
        out.setdefault(float(limit), []).append(j)
    return list(out.items())


def plot_joint_torques(log: dict, title: str | None = None, fig: FigureBase | None = None):
    """Torque command per joint [N m], one panel per actuator size with its peak torque (the
    actuator limit) drawn and labelled."""
    t = log["time"]
    tau = log["joint_torque"]
    groups = torque_groups()
    fig, axes = _panels(fig, len(groups), height=1.9)
    colors = [f"C{j}" for j in range(tau.shape[1])]
    for ax, (limit, joints) in zip(axes, groups, strict=True):
        for j in joints:
            ax.plot(t, tau[:, j], lw=1.0, color=colors[j], label=f"joint {j + 1}")
        names = (
            f"joints {joints[0] + 1}-{joints[-1] + 1}"
            if len(joints) > 1
            else f"joint {joints[0] + 1}"
        )
        for sign in (1.0, -1.0):
            ax.axhline(
                sign * limit,
                color=LIMIT_COLOR,
                ls="--",
                lw=1.0,
                label=f"limit +-{limit:g} N m ({names})" if sign > 0 else None,
            )
        ax.set_ylim(-1.15 * limit, TORQUE_HEADROOM * limit)  # the legend above the limit
        ax.set_ylabel("torque [N m]")
        ax.legend(loc="upper left", fontsize="x-small", ncol=len(joints) + 1)
    _finish(fig, axes, title)
    return fig


def plot_joint_admittance(
    log: dict, joint: int, title: str | None = None, fig: FigureBase | None = None
):
    """Joint task: joint angle (desired red, actual blue), stiffness, and the torques."""
    t = log["time"]
    j = joint - 1
    fig, axes = _panels(fig, 3)
    if "joint_desired_state" in log:
        axes[0].plot(
            t,
            log["joint_desired_state"][:, j],
            color=ADMITTANCE_COLOR,
            lw=1.4,
            label="admittance (desired)",
        )
    axes[0].plot(t, log["robot_state"][:, j], color=ACTUAL_COLOR, lw=1.2, label="real")
    axes[0].set_ylabel(f"q{joint} [rad]")
    axes[0].legend(loc="best", fontsize="small")
    if "joint_stiffness" in log:
        axes[1].plot(t, log["joint_stiffness"][:, 0], color=DESIRED_COLOR, lw=1.6)
    axes[1].set_ylabel("stiffness [N m/rad]")
    if "push_torque" in log:
        axes[2].plot(
            t, log["push_torque"][:, j], color=TRUTH_COLOR, lw=1.6, label="applied (truth)"
        )
    if "estimated_joint_torque" in log:
        axes[2].plot(
            t, log["estimated_joint_torque"][:, j], color=ACTUAL_COLOR, lw=1.0, label="estimated"
        )
    axes[2].set_ylabel(f"external torque, joint {joint} [N m]")
    axes[2].legend(loc="best", fontsize="small")
    _finish(fig, axes, title)
    return fig


def force_plot_arguments(summary: dict) -> dict:
    """The :func:`plot_forces` keywords a run's ``summary.json`` gives."""
    return dict(
        stop_threshold=summary.get("stop_threshold_N"),
        force_limit=summary.get("force_limit_N"),
        limit_label=summary.get("force_limit_source"),
        stop_time=summary.get("stop_time_s"),
        impact=(summary.get("impact_time_s"), summary.get("impact_peak_body_force_N")),
        freed_time=summary.get("freed_time_s"),
    )


def save_run_plots(log: dict, summary: dict, out_dir: str | os.PathLike) -> list[Path]:
    """Write the run's plots into ``out_dir``; returns the paths written.

    ``positions.png`` and ``forces.png`` always; ``joint_torques.png`` when torques are logged;
    ``joint_admittance.png`` for the joint task (``summary["task"] == "joint_admittance"``);
    ``schedule.png`` when the gains follow a perceived region (:func:`plot_schedule`).
    """
    out = Path(out_dir)
    name = summary.get("scenario", "run")
    part = summary.get("contact_part") or "tool"
    where = "the tool" if part == "tool" else f"the {part} (a link contact)"
    paths = []
    figures = [
        ("positions.png", plot_positions(log, title=f"{name}: tool position")),
        (
            "forces.png",
            plot_forces(log, title=f"{name}: force on {where}", **force_plot_arguments(summary)),
        ),
    ]
    if "joint_torque" in log:
        figures.append(("joint_torques.png", plot_joint_torques(log, f"{name}: joint torques")))
    if summary.get("task") == "joint_admittance" and "robot_state" in log:
        joint = int(summary.get("joint", 6))
        figures.append(
            ("joint_admittance.png", plot_joint_admittance(log, joint, f"{name}: joint {joint}"))
        )
    if "gain_set" in log:
        regions = summary.get("schedule_regions")
        figures.append(("schedule.png", plot_schedule(log, regions, f"{name}: gain schedule")))
    for filename, fig in figures:
        paths.append(save_figure(fig, out / filename, dpi=120))
    return paths
