"""Run plots: the drawn data are the logged signals (thesis colours), limits where they belong."""

import numpy as np
from matplotlib.colors import to_hex

from hrisafe.diagrams import plots

T = np.linspace(0.0, 2.0, 201)  # [s]


def _log():
    desired = np.column_stack([0.4 + 0 * T, 0.1 - 0.03 * T, 0.43 + 0 * T])  # [m]
    return {
        "time": T,
        "desired_position": desired,
        "admittance_position": desired + [0.0, 0.005, 0.0],
        "actual_position": desired + [0.0, 0.006, 0.001],
        "contact_force": np.column_stack([0 * T, 3.0 * T, 4.0 * T]),  # |F| = 5 t [N]
        "estimated_force": np.column_stack([0 * T, 2.9 * T, 4.0 * T]),
        "joint_torque": np.tile(np.arange(7.0), (T.size, 1)),
    }


def test_positions_are_drawn_per_axis_in_thesis_colours():
    log = _log()
    fig = plots.plot_positions(log)
    axes = fig.get_axes()
    assert len(axes) == 3
    for i, ax in enumerate(axes):
        lines = {line.get_label(): line for line in ax.get_lines()}
        assert to_hex(lines["desired"].get_color()) == plots.DESIRED_COLOR
        assert to_hex(lines["admittance"].get_color()) == plots.ADMITTANCE_COLOR
        assert to_hex(lines["real"].get_color()) == plots.ACTUAL_COLOR
        assert np.array_equal(lines["real"].get_ydata(), log["actual_position"][:, i])
        assert np.array_equal(lines["desired"].get_xdata(), T)


def test_forces_are_magnitudes_with_the_limit_and_stop():
    log = _log()
    fig = plots.plot_forces(log, force_limit=35.0, stop_time=1.25, region_limit=150.0)
    (ax,) = fig.get_axes()
    lines = {line.get_label().split(" (")[0]: line for line in ax.get_lines()}
    assert np.allclose(lines["contact force"].get_ydata(), 5.0 * T)  # |(0, 3t, 4t)|
    assert np.allclose(lines["estimated force"].get_ydata(), np.hypot(2.9 * T, 4.0 * T))
    assert np.allclose(lines["limit 35 N"].get_ydata(), 35.0)
    assert np.allclose(lines["region limit 150 N"].get_ydata(), 150.0)
    assert np.allclose(lines["stop at 1.250 s"].get_xdata(), 1.25)


def test_save_run_plots_writes_the_applicable_files(tmp_path):
    summary = {"scenario": "x", "force_limit_N": 35.0, "stop_time_s": None, "task": "cartesian"}
    paths = plots.save_run_plots(_log(), summary, tmp_path)
    assert sorted(p.name for p in paths) == ["forces.png", "joint_torques.png", "positions.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)
