"""Plots of a simulated run in the thesis's style (PNG; reused by the report builder).

The thesis plots the desired position in yellow, the admittance position in red and the real
(actual) position in blue against time (its Figures 35-37 and 42-44); :func:`plot_positions`
does the same per axis. :func:`plot_forces` shows the ground-truth contact force and the
estimated force (magnitudes) with the stop limit as a dashed line and the stop instant;
:func:`plot_joint_torques` the torque commands against the actuator limits;
:func:`plot_joint_admittance` the joint task (thesis section 5.1).

Every function takes the run's ``log`` dict (``{"time": (N,), signal: (N, k)}``, see
:mod:`hrisafe.diagrams.simulate`) and returns a matplotlib ``Figure``; :func:`save_run_plots`
writes the applicable ones with ``hrisafe.io.save_figure`` (atomic).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from hrisafe.io import save_figure
from hrisafe.models.gen3 import EFFORT_LIMITS

#: Thesis colours: desired yellow, admittance red, real blue.
DESIRED_COLOR = "#e6b800"
ADMITTANCE_COLOR = "#d62728"
ACTUAL_COLOR = "#1f77b4"
TRUTH_COLOR = "#2ca02c"
LIMIT_COLOR = "#444444"
AXES = ("X", "Y", "Z")


def _figure(rows: int, height: float = 2.4) -> tuple[Figure, list]:
    fig = Figure(figsize=(8.0, 0.6 + height * rows), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def plot_positions(log: dict, title: str | None = None) -> Figure:
    """Desired (yellow), admittance (red) and actual (blue) tool position per axis [m]."""
    t = log["time"]
    fig, axes = _figure(3)
    for i, ax in enumerate(axes):
        if "desired_position" in log:
            ax.plot(t, log["desired_position"][:, i], color=DESIRED_COLOR, lw=2.0, label="desired")
        if "admittance_position" in log:
            ax.plot(
                t,
                log["admittance_position"][:, i],
                color=ADMITTANCE_COLOR,
                lw=1.4,
                label="admittance",
            )
        if "actual_position" in log:
            ax.plot(t, log["actual_position"][:, i], color=ACTUAL_COLOR, lw=1.2, label="real")
        ax.set_ylabel(f"{AXES[i]} position [m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    return fig


def plot_forces(
    log: dict,
    force_limit: float | None = None,
    stop_time: float | None = None,
    title: str | None = None,
    region_limit: float | None = None,
    region_name: str | None = None,
) -> Figure:
    """Contact (ground truth) and estimated force magnitudes [N], the limit and the stop.

    ``force_limit`` is the stop threshold (dashed); ``region_limit`` the body region's own limit
    for the contact kind (dash-dotted), drawn when it differs.
    """
    t = log["time"]
    fig, (ax,) = _figure(1, height=3.2)
    if "contact_force" in log:
        ax.plot(
            t,
            np.linalg.norm(log["contact_force"], axis=1),
            color=TRUTH_COLOR,
            lw=2.6,
            alpha=0.7,
            label="contact force (simulated truth)",
        )
    if "estimated_force" in log:
        ax.plot(
            t,
            np.linalg.norm(log["estimated_force"], axis=1),
            color=ACTUAL_COLOR,
            lw=1.2,
            ls="--",
            label="estimated force",
        )
    if force_limit is not None:
        ax.axhline(
            force_limit, color=LIMIT_COLOR, ls="--", lw=1.2, label=f"limit {force_limit:g} N"
        )
    if region_limit is not None and region_limit != force_limit:
        ax.axhline(
            region_limit,
            color=LIMIT_COLOR,
            ls="-.",
            lw=1.0,
            label=f"{region_name or 'region'} limit {region_limit:g} N",
        )
    if stop_time is not None:
        ax.axvline(
            stop_time, color=ADMITTANCE_COLOR, ls=":", lw=1.2, label=f"stop at {stop_time:.3f} s"
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force magnitude [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title)
    return fig


def plot_joint_torques(log: dict, title: str | None = None) -> Figure:
    """Torque command per joint [N m] with the actuators' peak torques (dashed)."""
    t = log["time"]
    fig, (ax,) = _figure(1, height=3.2)
    tau = log["joint_torque"]
    for j in range(tau.shape[1]):
        (line,) = ax.plot(t, tau[:, j], lw=1.0, label=f"joint {j + 1}")
        ax.axhline(EFFORT_LIMITS[j], color=line.get_color(), ls="--", lw=0.6, alpha=0.5)
        ax.axhline(-EFFORT_LIMITS[j], color=line.get_color(), ls="--", lw=0.6, alpha=0.5)
    lim = 1.2 * max(float(np.max(np.abs(tau), initial=0.0)), 1.0)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint torque [N m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="x-small", ncol=4)
    if title:
        ax.set_title(title)
    return fig


def plot_joint_admittance(log: dict, joint: int, title: str | None = None) -> Figure:
    """Joint task: joint angle (desired red, actual blue), stiffness, and the torques."""
    t = log["time"]
    j = joint - 1
    fig, axes = _figure(3)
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
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


def save_run_plots(log: dict, summary: dict, out_dir: str | os.PathLike) -> list[Path]:
    """Write the run's plots into ``out_dir``; returns the paths written.

    ``positions.png`` and ``forces.png`` always; ``joint_torques.png`` when torques are logged;
    ``joint_admittance.png`` for the joint task (``summary["task"] == "joint_admittance"``).
    """
    out = Path(out_dir)
    name = summary.get("scenario", "run")
    paths = []
    figures = [
        ("positions.png", plot_positions(log, title=f"{name}: tool position")),
        (
            "forces.png",
            plot_forces(
                log,
                summary.get("force_limit_N"),
                summary.get("stop_time_s"),
                title=f"{name}: force on the tool",
                region_limit=summary.get("body_region_limit_N"),
                region_name=summary.get("body_region"),
            ),
        ),
    ]
    if "joint_torque" in log:
        figures.append(("joint_torques.png", plot_joint_torques(log, f"{name}: joint torques")))
    if summary.get("task") == "joint_admittance" and "robot_state" in log:
        joint = int(summary.get("joint", 6))
        figures.append(
            ("joint_admittance.png", plot_joint_admittance(log, joint, f"{name}: joint {joint}"))
        )
    for filename, fig in figures:
        paths.append(save_figure(fig, out / filename, dpi=120))
    return paths
