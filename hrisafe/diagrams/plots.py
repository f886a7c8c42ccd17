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
import textwrap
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
#: Head room above the traces, as a multiple of the range the data needs [-]: room for the
#: peak's label (the force plot's legend sits above the axes, off the data).
FORCE_HEADROOM = 1.2
TORQUE_HEADROOM = 1.75  # [-] top of a torque panel / its actuator limit
#: The position panels' lines: (log key, label, colour, width [pt], style, zorder). The
#: admittance reference lies on the desired path until a force acts; the desired line is drawn
#: dashed on top of it, so both stay visible where they coincide (the real position, on top of
#: the admittance one when it tracks, is thinner than both).
POSITION_SERIES = (
    ("desired_position", "desired", DESIRED_COLOR, 1.6, (0, (4, 2)), 3.0),
    ("admittance_position", "admittance", ADMITTANCE_COLOR, 2.4, "-", 2.0),
    ("actual_position", "real", ACTUAL_COLOR, 1.1, "-", 2.5),
)
#: A force plot shows its stop threshold and force limit when they lie within this multiple of
#: the traces' peak [-]; farther up they are named in the legend as above the axis, and the
#: axis spans the traces (a 2 N contact is not drawn on a 0-50 N axis).
REFERENCE_NEAR = 2.0
#: Characters per line of a long legend entry (a limit's source), so that two legend columns
#: fit the axes' width.
LEGEND_WIDTH = 40
#: An annotation of an instant within this share of the run's start is set to its right [-].
EARLY_SHARE = 0.15
#: Legends and annotations [pt]: the smallest text a report page sets (its figures are drawn
#: at their printed size, so points are points on the page).
SMALL_TEXT = 8.0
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
    for i, ax in enumerate(axes[:3]):
        for key, label, color, width, style, z in POSITION_SERIES:
            if key in log:
                ax.plot(
                    t,
                    _deviation_mm(log[key][:, i], start[i]),
                    color=color,
                    lw=width,
                    ls=style,
                    zorder=z,
                    label=label,
                )
        # Short: a label longer than its panel runs into the next one's.
        ax.set_ylabel(f"{AXES[i]} - {M_TO_MM * start[i]:.1f}\n[mm]", fontsize="small")
    # Above the top panel, right-aligned (the title is centred above it): off the data.
    axes[0].legend(
        loc="lower right", bbox_to_anchor=(1.0, 1.0), fontsize=SMALL_TEXT, ncol=3, frameon=False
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
    traces = []  # every plotted magnitude [N], for the axis's span
    if "contact_force" in log:
        traces.append(np.linalg.norm(log["contact_force"], axis=1))
        ax.plot(
            t,
            traces[-1],
            color=TRUTH_COLOR,
            lw=2.4,
            alpha=0.5,
            label="contact force (truth: body-region force + push)",
        )
    if body is not None:
        traces.append(body)
        ax.plot(
            t, body, color=BODY_COLOR, lw=1.4, label="body-region force (truth; the limit applies)"
        )
    if "estimated_force" in log:
        traces.append(np.linalg.norm(log["estimated_force"], axis=1))
        ax.plot(
            t,
            traces[-1],
            color=ACTUAL_COLOR,
            lw=1.0,
            ls="--",
            label="estimated force (the stop acts on it)",
        )
    peak = max([float(np.max(x)) for x in traces if x.size and np.all(np.isfinite(x))] or [0.0])
    top = force_axis_top(peak, stop_threshold, force_limit)
    refs = []  # the reference lines drawn within the axis [N]
    if stop_threshold is not None:
        label = f"stop threshold {stop_threshold:.4g} N" + _off_scale(stop_threshold, top)
        ax.axhline(stop_threshold, color=LIMIT_COLOR, ls="--", lw=1.0, label=label)
        refs.append(stop_threshold)
    if force_limit is not None:
        label = (
            f"force limit {force_limit:.4g} N"
            + _off_scale(force_limit, top)
            + ("\n" + textwrap.fill(f"({limit_label})", LEGEND_WIDTH) if limit_label else "")
        )
        ax.axhline(force_limit, color=ADMITTANCE_COLOR, ls="-.", lw=1.2, label=label)
        refs.append(force_limit)
    else:  # say so, rather than leave the reader looking for the line
        ax.plot([], [], " ", label="no force limit given for this run")
    ax.set_ylim(0.0, top)
    if stop_time is not None:
        ax.axvline(
            stop_time, color=ADMITTANCE_COLOR, ls=":", lw=1.2, label=f"stop at {stop_time:.3f} s"
        )
    refs = [r for r in refs if r < top]
    _legend_above(ax, fig)
    placed: list = []  # the labels' boxes so far (display units)
    if body is not None and np.any(body > 0):
        i = int(np.argmax(body))
        ax.plot([t[i]], [body[i]], "o", color=BODY_COLOR, ms=5)
        late = t[i] > t[0] + 0.6 * (t[-1] - t[0])  # label on the side with room for it
        side = ((-6, "right"), (6, "left")) if late else ((6, "left"), (-6, "right"))
        _annotate_clear(
            ax,
            f"peak body force {body[i]:.2f} N at {t[i]:.3f} s",
            (t[i], body[i]),
            refs,
            [(dx, dy, ha) for dy in (6, -14) for dx, ha in side],
            color=BODY_COLOR,
            placed=placed,
        )
        if impact is not None and None not in impact and abs(impact[0] - t[i]) > 1e-9:
            ax.plot([impact[0]], [impact[1]], "v", color=BODY_COLOR, ms=5)
            _annotate_clear(
                ax,
                f"impact {impact[1]:.2f} N at {impact[0]:.3f} s",
                impact,
                refs,
                # above the peak's label, which may run to the left; else beside it (to the
                # right of an impact early in the run, whose centred label would leave the axes)
                [(6, 8, "left"), (6, -14, "left"), (6, 22, "left")]
                if impact[0] < t[0] + EARLY_SHARE * (t[-1] - t[0])
                else [(0, 18, "center"), (6, 8, "left"), (6, -14, "left"), (0, -24, "center")],
                color=BODY_COLOR,
                placed=placed,
            )
        if stop_time is not None and body[-1] > RESIDUAL_FORCE:
            _annotate_clear(
                ax,
                f"held after the stop: {body[-1]:.2f} N at the end",
                (t[-1], body[-1]),
                refs,
                [(-4, 8, "right"), (-4, -14, "right")],
                placed=placed,
            )
        elif stop_time is not None and freed_time is not None:
            freed = stop_time + freed_time
            k = min(int(np.searchsorted(t, freed)), t.size - 1)
            ax.plot([t[k]], [body[k]], "^", color=BODY_COLOR, ms=5)
            ha = "left" if t[k] < t[0] + 0.6 * (t[-1] - t[0]) else "right"
            dx = 6 if ha == "left" else -6
            _annotate_clear(
                ax,
                f"freed {freed_time:.3f} s after the stop",
                (t[k], body[k]),
                refs,
                [(dx, 14, ha), (dx, -16, ha), (dx, 30, ha)],
                color=BODY_COLOR,
                placed=placed,
            )
    ax.set_ylabel("force magnitude [N]")
    _finish(fig, [ax], title)
    return fig


def _legend_above(ax, fig) -> None:
    """The axes' legend in two columns above it, under the title, the axes shortened from the
    top by the legend's height (its taller column's lines at :data:`SMALL_TEXT`), so that no
    legend covers the data."""
    handles, labels = ax.get_legend_handles_labels()
    half = (len(labels) + 1) // 2
    lines = max(
        sum(label.count("\n") + 1 for label in labels[:half]),
        sum(label.count("\n") + 1 for label in labels[half:]),
    )
    # Lines at 1.2 em, 0.5 em between entries, 0.4 em of border above and below [pt -> in].
    entries = max(half, len(labels) - half)
    height = ((1.2 * lines + 0.5 * max(entries - 1, 0) + 1.2) * SMALL_TEXT + 4.0) / 72.0
    _, fig_height = _size_in(fig)
    pos = ax.get_position()
    ax.set_position((pos.x0, pos.y0, pos.width, pos.height - height / fig_height))
    ax.legend(
        handles,
        labels,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        fontsize=SMALL_TEXT,
        ncol=2,
        frameon=False,
        borderaxespad=0.2,
    )


def force_axis_top(peak: float, *references: float | None) -> float:
    """Top of a force plot's axis [N]: :data:`FORCE_HEADROOM` times the largest of the traces'
    ``peak`` [N] and each reference (a threshold, a limit [N]) within :data:`REFERENCE_NEAR`
    times it (or within 1 N of 0 for traces at rest), at least 1 N."""
    near = max(REFERENCE_NEAR * peak, 1.0)
    shown = [float(r) for r in references if r is not None and float(r) <= near]
    return FORCE_HEADROOM * max([peak, *shown, 1.0 / FORCE_HEADROOM])


def _off_scale(value: float, top: float) -> str:
    return " (above the axis)" if value >= top else ""


def _annotate_clear(ax, text: str, xy, refs, offsets, color: str = "black", placed=None) -> None:
    """Annotate ``xy`` with ``text`` at the first of ``offsets`` ((dx, dy) [pt], ha) whose text
    box crosses none of the horizontal lines at ``refs`` [N] and overlaps none of the boxes in
    ``placed`` (display units; the chosen box is added to it); the first offset if none is
    clear. The box is estimated from the text's length (DejaVu Sans at :data:`SMALL_TEXT`)."""
    points = ax.figure.dpi / 72.0  # [display units / pt]
    x0, y0 = (float(v) for v in ax.transData.transform((xy[0], xy[1])))
    lines = [float(ax.transData.transform((xy[0], r))[1]) for r in refs]
    low, high = -0.35 * SMALL_TEXT, 1.1 * SMALL_TEXT  # the box about its baseline [pt]
    width = (0.58 * SMALL_TEXT * len(text) + 2.0) * points
    placed = [] if placed is None else placed

    def box(dx, dy, ha):
        left = x0 + dx * points - {"left": 0.0, "center": 0.5, "right": 1.0}[ha] * width
        return left, left + width, y0 + (dy + low) * points, y0 + (dy + high) * points

    def clear(b):
        crosses = any(b[2] - points <= y <= b[3] + points for y in lines)
        hits = any(b[0] < p[1] and p[0] < b[1] and b[2] < p[3] and p[2] < b[3] for p in placed)
        return not crosses and not hits

    chosen = next((o for o in offsets if clear(box(*o))), offsets[0])
    placed.append(box(*chosen))
    dx, dy, ha = chosen
    ax.annotate(
        text,
        xy,
        textcoords="offset points",
        xytext=(dx, dy),
        ha=ha,
        fontsize=SMALL_TEXT,
        bbox=LABEL_BOX,
        color=color,
    )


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
        ax.legend(loc="upper left", fontsize=SMALL_TEXT, ncol=len(joints) + 1)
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


def save_run_plots(
    log: dict, summary: dict, out_dir: str | os.PathLike, share: tuple[int, int] = (0, 1)
) -> list[Path]:
    """Write the run's plots into ``out_dir``; returns the paths written.

    ``positions.png`` and ``forces.png`` always; ``joint_torques.png`` when torques are logged;
    ``joint_admittance.png`` for the joint task (``summary["task"] == "joint_admittance"``);
    ``schedule.png`` when the gains follow a perceived region (:func:`plot_schedule`).

    ``share = (part, parts)`` writes only that part of them, for ``parts`` processes drawing
    one run: ``positions.png`` (four panels, the largest) is part 0's alone and the others are
    dealt in turn to parts 1 to ``parts - 1``; the default ``(0, 1)`` writes them all. Raises
    ValueError unless ``0 <= part < parts``.
    """
    part, parts = share
    if not 0 <= part < parts:
        raise ValueError(f"share must be (part, parts) with 0 <= part < parts; got {share!r}")
    out = Path(out_dir)
    name = summary.get("scenario", "run")
    where = _contact_words(summary)
    figures = [
        ("positions.png", lambda: plot_positions(log, title=f"{name}: tool position")),
        (
            "forces.png",
            lambda: plot_forces(
                log, title=f"{name}: force on {where}", **force_plot_arguments(summary)
            ),
        ),
    ]
    if "joint_torque" in log:
        figures.append(
            ("joint_torques.png", lambda: plot_joint_torques(log, f"{name}: joint torques"))
        )
    if summary.get("task") == "joint_admittance" and "robot_state" in log:
        joint = int(summary.get("joint", 6))
        figures.append(
            (
                "joint_admittance.png",
                lambda: plot_joint_admittance(log, joint, f"{name}: joint {joint}"),
            )
        )
    if "gain_set" in log:
        regions = summary.get("schedule_regions")
        figures.append(
            ("schedule.png", lambda: plot_schedule(log, regions, f"{name}: gain schedule"))
        )
    if parts > 1:
        figures = figures[:1] if part == 0 else figures[1:][part - 1 :: parts - 1]
    return [save_figure(draw(), out / filename, dpi=120) for filename, draw in figures]


def _contact_words(summary: dict) -> str:
    """What the force plot's title names: the tool, or the link the contact is on."""
    part = summary.get("contact_part") or "tool"
    return "the tool" if part == "tool" else f"the {part} (a link contact)"
