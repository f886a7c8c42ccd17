"""Plots of a sweep's table: each metric against the first grid key, one line per other value.

One figure per metric of :data:`PLOT_METRICS` present in the rows, ``plot_<metric>.png``. Each
figure is drawn by :func:`plot_metric` alone, so a command can draw them on its worker pool.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from matplotlib.figure import Figure

from hrisafe.analysis.batch.tables import cell_text
from hrisafe.io import save_figure

#: Summary keys plotted against the first grid key (when present and numeric), with their axis
#: labels.
METRIC_LABELS = {
    "peak_contact_force_N": "peak contact force [N]",
    "peak_estimated_force_N": "peak estimated force [N]",
    "final_position_error_m": "final position error [m]",
    "max_tracking_error_m": "max tracking error [m]",
    "max_admittance_deviation_m": "max admittance deviation [m]",
    "settling_time_s": "settling time [s]",
}
PLOT_METRICS = tuple(METRIC_LABELS)
#: Units of common grid keys, for axis labels (hrisafe.config's field comments).
KEY_UNITS = {
    "admittance.mass": "kg",
    "admittance.damping": "N s/m",
    "admittance.stiffness": "N/m",
    "cartesian_pd.kp_position": "N/m",
    "cartesian_pd.kp_orientation": "N m/rad",
    "cartesian_pd.kd_position": "N s/m",
    "cartesian_pd.kd_orientation": "N m s/rad",
    "trajectory.speed": "m/s",
    "push.force": "N",
    "push.duration": "s",
    "safety.stop_threshold": "N",
    "safety.force_limit": "N",
    "estimator.gain": "1/s",
    "estimator.cutoff_hz": "Hz",
    "duration": "s",
}
#: Metrics whose plot shows the force limit as a line.
_LIMIT_METRICS = ("peak_contact_force_N", "peak_estimated_force_N")


def metrics_present(rows: Sequence[Mapping]) -> list[str]:
    """The metrics of :data:`PLOT_METRICS` with a finite number in at least one row."""
    return [m for m in PLOT_METRICS if any(_is_number(row.get(m)) for row in rows)]


def plot_sweep(
    rows: Sequence[Mapping], grid_keys: Sequence[str], out_dir: str | os.PathLike
) -> dict[str, Path]:
    """One PNG per metric of :func:`metrics_present`; ``{metric: path}`` of those written."""
    return {m: plot_metric(rows, grid_keys, out_dir, m) for m in metrics_present(rows)}


def plot_metric(
    rows: Sequence[Mapping], grid_keys: Sequence[str], out_dir: str | os.PathLike, metric: str
) -> Path:
    """``out_dir/plot_<metric>.png``: ``metric`` against the first grid key.

    x: the first grid key (numeric axis if every value is a number, log-scaled when the values
    span a factor of 20 or more; otherwise one tick per value). One line per combination of the
    other grid keys' values. A null (e.g. never settled) or failed point leaves a gap. Peak
    forces show the force limit when every row has the same one.
    """
    x_key, other_keys = grid_keys[0], list(grid_keys[1:])
    x_values = _unique(row[x_key] for row in rows)
    numeric = all(_is_number(v) for v in x_values)
    positions = {_hashable(v): (float(v) if numeric else i) for i, v in enumerate(x_values)}
    groups: dict[tuple, list[Mapping]] = {}
    for row in rows:
        groups.setdefault(tuple(_hashable(row[k]) for k in other_keys), []).append(row)
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.subplots()
    for group_key, group_rows in groups.items():
        pts = sorted(
            (positions[_hashable(r[x_key])], _float_or_nan(r.get(metric))) for r in group_rows
        )
        label = ", ".join(
            f"{k}={cell_text(list(v) if isinstance(v, tuple) else v)}"
            for k, v in zip(other_keys, group_key, strict=True)
        )
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label or None)
    limit = _constant(rows, "force_limit_N")
    if metric in _LIMIT_METRICS and limit is not None:
        ax.axhline(limit, color="red", linestyle="--", linewidth=1.0, label="force limit")
    if numeric:
        finite = [float(v) for v in x_values]
        if min(finite) > 0 and max(finite) / min(finite) >= 20.0:
            ax.set_xscale("log")
    else:
        ax.set_xticks(range(len(x_values)), [cell_text(v) for v in x_values])
    unit = KEY_UNITS.get(x_key)
    ax.set_xlabel(f"{x_key} [{unit}]" if unit else x_key)
    ax.set_ylabel(METRIC_LABELS.get(metric, metric))
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small")
    scenario = _constant(rows, "scenario")
    ax.set_title(f"{scenario + ': ' if isinstance(scenario, str) else ''}{metric} vs {x_key}")
    return save_figure(fig, Path(out_dir) / f"plot_{metric}.png", dpi=110)


def _unique(values: Iterable) -> list:
    seen, out = set(), []
    for v in values:
        h = _hashable(v)
        if h not in seen:
            seen.add(h)
            out.append(v)
    return out


def _hashable(value):
    return tuple(_hashable(v) for v in value) if isinstance(value, list) else value


def _is_number(value) -> bool:
    return (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )


def _float_or_nan(value) -> float:
    return float(value) if _is_number(value) else math.nan


def _constant(rows: Sequence[Mapping], column: str):
    values = {_hashable(row.get(column)) for row in rows if row.get(column) is not None}
    return values.pop() if len(values) == 1 else None
