"""Figures of the reproduction, in the thesis's colours (desired yellow, admittance red,
real blue; :mod:`hrisafe.diagrams.plots`).

Every function takes decimated traces (``{"time": (N,), signal: (N, k)}`` as written by
:mod:`hrisafe.thesis.runs`) and returns a matplotlib ``Figure``; the caller saves it
with ``hrisafe.io.save_figure``. Positions are plotted in metres, errors in millimetres.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from hrisafe.diagrams.plots import (
    ACTUAL_COLOR,
    ADMITTANCE_COLOR,
    DESIRED_COLOR,
    LIMIT_COLOR,
    TRUTH_COLOR,
)
from hrisafe.models.gen3 import EFFORT_LIMITS

AXES = ("X", "Y", "Z")
#: Line colours for several runs on one axis.
LINE_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2")
_CYCLE = LINE_COLOURS


def _fig(rows: int, cols: int = 1, height: float = 2.4, width: float = 8.0):
    fig = Figure(figsize=(width, 0.7 + height * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def plot_tracking(trace: dict, axis: int, title: str) -> Figure:
    """Desired / admittance / real position on one axis, and the errors to desired and to the
    admittance reference [mm] (thesis Figures 25-27 style)."""
    t = trace["time"]
    fig, axes = _fig(2)
    ax = axes[0, 0]
    ax.plot(
        t,
        trace["desired_position"][:, axis],
        color=DESIRED_COLOR,
        lw=2.0,
        label="desired",
    )
    ax.plot(
        t,
        trace["admittance_position"][:, axis],
        color=ADMITTANCE_COLOR,
        lw=1.3,
        label="admittance",
    )
    ax.plot(t, trace["actual_position"][:, axis], color=ACTUAL_COLOR, lw=1.1, label="real")
    ax.set_ylabel(f"{AXES[axis]} position [m]")
    ax.legend(loc="best", fontsize="small")
    ax = axes[1, 0]
    e_d = 1e3 * (trace["actual_position"][:, axis] - trace["desired_position"][:, axis])
    e_a = 1e3 * (trace["actual_position"][:, axis] - trace["admittance_position"][:, axis])
    ax.plot(t, e_d, color=DESIRED_COLOR, lw=1.4, label="real - desired")
    ax.plot(t, e_a, color=ADMITTANCE_COLOR, lw=1.1, label="real - admittance")
    ax.set_ylabel(f"{AXES[axis]} error [mm]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="best", fontsize="small")
    for a in axes[:, 0]:
        a.grid(True, alpha=0.3)
    fig.suptitle(title)
    return fig


def plot_error_overlay(traces: Sequence[dict], labels: Sequence[str], title: str) -> Figure:
    """|real - admittance| and |real - desired| [mm] of several runs on one figure."""
    fig, axes = _fig(2)
    for i, (tr, label) in enumerate(zip(traces, labels, strict=True)):
        t = tr["time"]
        colour = _CYCLE[i % len(_CYCLE)]
        e_a = 1e3 * np.linalg.norm(tr["actual_position"] - tr["admittance_position"], axis=1)
        e_d = 1e3 * np.linalg.norm(tr["actual_position"] - tr["desired_position"], axis=1)
        axes[0, 0].plot(t, e_a, color=colour, lw=1.1, label=label)
        axes[1, 0].plot(t, e_d, color=colour, lw=1.1, label=label)
    axes[0, 0].set_ylabel("|real - admittance| [mm]")
    axes[1, 0].set_ylabel("|real - desired| [mm]")
    axes[1, 0].set_xlabel("time [s]")
    for a in axes[:, 0]:
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize="small")
    fig.suptitle(title)
    return fig


def plot_table7(traces: Sequence[dict], labels: Sequence[str], title: str) -> Figure:
    """Per row: Y position (desired / admittance / real), Z error [mm], and a 60 ms full-rate
    window of the wrist torques (joints 5-7) that shows a loop-rate limit cycle."""
    n = len(traces)
    fig, axes = _fig(n, 3, height=2.3, width=13.0)
    for r, (tr, label) in enumerate(zip(traces, labels, strict=True)):
        t = tr["time"]
        ax = axes[r, 0]
        ax.plot(
            t,
            tr["desired_position"][:, 1],
            color=DESIRED_COLOR,
            lw=2.0,
            label="desired",
        )
        ax.plot(
            t,
            tr["admittance_position"][:, 1],
            color=ADMITTANCE_COLOR,
            lw=1.2,
            label="admittance",
        )
        ax.plot(t, tr["actual_position"][:, 1], color=ACTUAL_COLOR, lw=1.0, label="real")
        ax.set_ylabel("Y [m]")
        ax.set_title(label, fontsize="small", loc="left")
        ax = axes[r, 1]
        ax.plot(
            t,
            1e3 * (tr["actual_position"][:, 2] - tr["desired_position"][:, 2]),
            color=ACTUAL_COLOR,
            lw=1.0,
        )
        ax.set_ylabel("Z real - desired [mm]")
        ax = axes[r, 2]
        tw = tr["torque_window_time"]
        for j in (4, 5, 6):
            ax.plot(
                tw,
                tr["torque_window"][:, j],
                lw=0.9,
                marker=".",
                ms=2,
                label=f"joint {j + 1}",
            )
        ax.axhline(EFFORT_LIMITS[4], color=LIMIT_COLOR, ls="--", lw=0.8)
        ax.axhline(-EFFORT_LIMITS[4], color=LIMIT_COLOR, ls="--", lw=0.8)
        ax.set_ylabel("torque [N m]")
        for a in axes[r]:
            a.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="x-small")
    # Above the panel: a limit cycle fills the whole window, no corner of it is free.
    axes[0, 2].legend(
        loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, fontsize="x-small", frameon=False
    )
    for k in range(3):
        axes[-1, k].set_xlabel("time [s]")
    fig.suptitle(title)
    return fig


def plot_release(
    traces: Sequence[dict],
    labels: Sequence[str],
    axis: int,
    origin: float,
    release_times: Sequence[float],
    predicted: Sequence[float],
    predicted_label: str,
    title: str,
) -> Figure:
    """Displacement of the admittance reference (red) and the real tool (blue) after a push and
    release, one panel per run, with the closed-form level(s) dashed (thesis Figures 35-37)."""
    fig, axes = _fig(len(traces))
    for r, (tr, label) in enumerate(zip(traces, labels, strict=True)):
        ax = axes[r, 0]
        t = tr["time"]
        ax.plot(
            t,
            tr["desired_position"][:, axis] - origin,
            color=DESIRED_COLOR,
            lw=2.0,
            label="desired",
        )
        ax.plot(
            t,
            tr["admittance_position"][:, axis] - origin,
            color=ADMITTANCE_COLOR,
            lw=1.3,
            label="admittance",
        )
        ax.plot(
            t,
            tr["actual_position"][:, axis] - origin,
            color=ACTUAL_COLOR,
            lw=1.0,
            label="real",
        )
        ax.axvline(release_times[r], color=LIMIT_COLOR, ls=":", lw=1.0, label="release")
        for sign in (1.0, -1.0) if predicted_label.startswith("+-") else (1.0,):
            ax.axhline(
                sign * predicted[r],
                color=TRUTH_COLOR,
                ls="--",
                lw=1.0,
                label=predicted_label if sign > 0 else None,
            )
        ax.set_ylabel(f"{AXES[axis]} - home [m]")
        ax.set_title(label, fontsize="small", loc="left")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="x-small", ncol=3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title)
    return fig


def plot_force_vs_k(
    stiffness: Sequence[float],
    series: dict[str, Sequence[float]],
    capacity: float | None,
    limit: float | None,
    title: str,
) -> Figure:
    """Force [N] against the admittance stiffness K (log axis), one marker line per series."""
    fig, axes = _fig(1, height=3.6, width=7.5)
    ax = axes[0, 0]
    markers = ("s", "o", "^", "x", "d")
    for i, (name, values) in enumerate(series.items()):
        v = np.array([np.nan if x is None else x for x in values], dtype=float)
        ax.plot(stiffness, v, marker=markers[i % len(markers)], lw=1.2, label=name)
    if capacity is not None:
        label = f"static push capacity {capacity:.0f} N"
        ax.axhline(capacity, color=LIMIT_COLOR, ls="-.", lw=1.0, label=label)
    if limit is not None:
        ax.axhline(limit, color=ADMITTANCE_COLOR, ls="--", lw=1.0, label=f"{limit:g} N limit")
    _finish_axes(ax, "admittance stiffness K [N/m]", "force [N]", title, log_x=True)
    return fig


def plot_force_traces(
    traces: Sequence[dict],
    labels: Sequence[str],
    limit: float | None,
    title: str,
    styles: Sequence[dict] | None = None,
) -> Figure:
    """Ground-truth contact force magnitude [N] of several runs against time; ``styles`` are
    optional matplotlib line keywords per run (default: one colour per run)."""
    fig, axes = _fig(1, height=3.4)
    ax = axes[0, 0]
    for i, (tr, label) in enumerate(zip(traces, labels, strict=True)):
        style = {"color": LINE_COLOURS[i % len(LINE_COLOURS)], "lw": 1.2}
        if styles is not None:
            style.update(styles[i])
        ax.plot(
            tr["time"],
            np.linalg.norm(tr["contact_force"], axis=1),
            label=label,
            **style,
        )
    if limit is not None:
        ax.axhline(limit, color=LIMIT_COLOR, ls="--", lw=1.0, label=f"{limit:g} N")
    _finish_axes(ax, "time [s]", "contact force [N]", title)
    return fig


def plot_axis_positions(
    traces: Sequence[dict], labels: Sequence[str], axis: int, title: str
) -> Figure:
    """One axis of the real position for several runs, with the desired one (thesis Figures
    42-44: "X/Y/Z-Position by increasing K")."""
    fig, axes = _fig(1, height=3.4)
    ax = axes[0, 0]
    ax.plot(
        traces[0]["time"],
        traces[0]["desired_position"][:, axis],
        color=DESIRED_COLOR,
        lw=2.2,
        label="desired",
    )
    for i, (tr, label) in enumerate(zip(traces, labels, strict=True)):
        ax.plot(
            tr["time"],
            tr["actual_position"][:, axis],
            color=_CYCLE[i % len(_CYCLE)],
            lw=1.1,
            label=f"real, {label}",
        )
    _finish_axes(ax, "time [s]", f"{AXES[axis]} position [m]", title)
    return fig


def plot_final_position(trace: dict, axis: int, goal: float, t_arrive: float, title: str) -> Figure:
    """The admittance reference and the real tool near the goal [mm from the goal] (thesis
    Figure 41, the mass-spring-damper check of the analytic design), from 0.5 s before p_d
    reaches the goal at ``t_arrive`` [s]."""
    fig, axes = _fig(1, height=3.4)
    ax = axes[0, 0]
    t = trace["time"]
    ax.plot(
        t,
        1e3 * (trace["desired_position"][:, axis] - goal),
        color=DESIRED_COLOR,
        lw=2.0,
        label="desired",
    )
    ax.plot(
        t,
        1e3 * (trace["admittance_position"][:, axis] - goal),
        color=ADMITTANCE_COLOR,
        lw=1.3,
        label="admittance (mass-spring-damper)",
    )
    ax.plot(
        t,
        1e3 * (trace["actual_position"][:, axis] - goal),
        color=ACTUAL_COLOR,
        lw=1.0,
        label="real",
    )
    ax.axvline(t_arrive, color=LIMIT_COLOR, ls=":", lw=1.0, label="p_d reaches the goal")
    ax.set_xlim(t_arrive - 0.5, t[-1])
    ax.set_ylim(-1.5, 1.5)
    _finish_axes(ax, "time [s]", f"{AXES[axis]} - goal [mm]", title)
    return fig


def plot_classes(
    points: Sequence[tuple[str, float, float]],
    force_limit: float,
    error_limit: float,
    title: str,
) -> Figure:
    """Peak clamping force [N] against final position error [mm] for the K rows of Table 9, with
    the class thresholds as lines (lower-left: safe without error, etc.)."""
    fig, axes = _fig(1, height=3.8, width=7.0)
    ax = axes[0, 0]
    for i, (label, force, error) in enumerate(points):
        ax.plot(
            max(error * 1e3, 1e-4),
            force,
            marker="o",
            ms=7,
            color=_CYCLE[i % len(_CYCLE)],
            ls="",
            label=label,
        )
    label = f"safe: <= {force_limit:g} N"
    ax.axhline(force_limit, color=ADMITTANCE_COLOR, ls="--", lw=1.0, label=label)
    label = f"error: > {error_limit * 1e3:g} mm"
    ax.axvline(error_limit * 1e3, color=LIMIT_COLOR, ls="--", lw=1.0, label=label)
    xlabel = "final position error after the move [mm] (log)"
    _finish_axes(ax, xlabel, "peak clamping force [N]", title, log_x=True)
    return fig


def _finish_axes(ax, xlabel: str, ylabel: str, title: str, *, log_x: bool = False) -> None:
    """The axis labels, a grid (on the minor ticks too on a log x axis), the legend, the title."""
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3, which="both" if log_x else "major")
    ax.legend(loc="best", fontsize="small")
    ax.set_title(title)
