"""Run plots: the drawn data are the logged signals (thesis colours), limits where they belong."""

import numpy as np
import pytest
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


def test_positions_are_deviations_in_mm_per_axis_in_thesis_colours():
    log = _log()
    fig = plots.plot_positions(log)
    axes = fig.get_axes()
    assert len(axes) == 4  # X, Y, Z and the tracking error
    start = log["actual_position"][0]
    for i, ax in enumerate(axes[:3]):
        lines = {line.get_label(): line for line in ax.get_lines()}
        assert to_hex(lines["desired"].get_color()) == plots.DESIRED_COLOR
        assert to_hex(lines["admittance"].get_color()) == plots.ADMITTANCE_COLOR
        assert to_hex(lines["real"].get_color()) == plots.ACTUAL_COLOR
        # Deviation from the real start, in mm (Y: -30 mm/s; X, Z: constant offsets).
        expected = 1000.0 * (log["actual_position"][:, i] - start[i])
        assert np.allclose(lines["real"].get_ydata(), expected)
        assert np.array_equal(lines["desired"].get_xdata(), T)
        assert ax.get_ylabel() == f"{plots.AXES[i]} - {1000.0 * start[i]:.1f}\n[mm]"
    assert np.allclose(
        lines["desired"].get_ydata(), 1000.0 * (log["desired_position"][:, 2] - start[2])
    )
    (err,) = axes[3].get_lines()
    assert np.allclose(err.get_ydata(), 1000.0 * np.hypot(0.006, 0.001))  # |real - desired|


def test_forces_show_the_body_force_the_threshold_and_the_limit_apart():
    log = _log()
    log["body_force"] = log["contact_force"] - [0.0, 2.0, 0.0]  # less a 2 N push along y
    fig = plots.plot_forces(
        log,
        stop_threshold=32.7,
        force_limit=35.0,
        limit_label="quasi-static",
        stop_time=1.25,
        impact=(0.5, 2.2),
    )
    (ax,) = fig.get_axes()
    lines = {line.get_label().split("\n")[0].split(" (")[0]: line for line in ax.get_lines()}
    assert np.allclose(lines["contact force"].get_ydata(), 5.0 * T)  # |(0, 3t, 4t)|
    assert np.allclose(lines["estimated force"].get_ydata(), np.hypot(2.9 * T, 4.0 * T))
    assert np.allclose(lines["body-region force"].get_ydata(), np.hypot(3.0 * T - 2.0, 4.0 * T))
    assert np.allclose(lines["stop threshold 32.7 N"].get_ydata(), 32.7)
    assert np.allclose(lines["force limit 35 N"].get_ydata(), 35.0)
    assert np.allclose(lines["stop at 1.250 s"].get_xdata(), 1.25)
    texts = [t.get_text() for t in ax.texts]
    peak = float(np.max(np.hypot(3.0 * T - 2.0, 4.0 * T)))
    assert f"peak body force {peak:.2f} N at 2.000 s" in texts
    assert "impact 2.20 N at 0.500 s" in texts  # the first contact, apart from the peak
    # Stopped with the body still pressed at the end: remarked on the plot.
    assert any(t.startswith("held after the stop:") for t in texts)


def test_each_actuator_size_has_its_own_labelled_limit():
    fig = plots.plot_joint_torques(_log())
    axes = fig.get_axes()
    assert len(axes) == 2  # GEN3_URDF_V12: 39 N m joints 1-4, 9 N m joints 5-7
    for ax, (limit, joints) in zip(axes, ([39.0, (1, 2, 3, 4)], [9.0, (5, 6, 7)]), strict=True):
        labels = [line.get_label() for line in ax.get_lines()]
        assert [f"joint {j}" for j in joints] == labels[: len(joints)]
        first, last = joints[0], joints[-1]
        assert f"limit +-{limit:g} N m (joints {first}-{last})" in labels
        ys = {float(line.get_ydata()[0]) for line in ax.get_lines()[len(joints) :]}
        assert ys == {limit, -limit}
        assert ax.get_ylim()[1] > limit  # the limit is inside the panel


def test_a_figure_can_be_drawn_into_a_given_subfigure():
    from matplotlib.figure import Figure

    page = Figure(figsize=(8, 11))
    sub = page.add_subfigure(page.add_gridspec(2, 1)[0])
    assert plots.plot_forces(_log(), stop_threshold=35.0, fig=sub) is sub
    assert len(sub.get_axes()) == 1 and sub.get_axes()[0].figure is sub


def test_save_run_plots_writes_the_applicable_files(tmp_path):
    summary = {"scenario": "x", "stop_threshold_N": 35.0, "stop_time_s": None, "task": "cartesian"}
    paths = plots.save_run_plots(_log(), summary, tmp_path)
    assert sorted(p.name for p in paths) == ["forces.png", "joint_torques.png", "positions.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def test_the_shares_of_a_run_draw_its_plots_once_and_the_same_bytes(tmp_path):
    summary = {"scenario": "x", "stop_threshold_N": 35.0, "stop_time_s": None, "task": "cartesian"}
    whole = {p.name: p.read_bytes() for p in plots.save_run_plots(_log(), summary, tmp_path / "a")}
    for parts in (2, 3):
        drawn = {}
        for part in range(parts):
            folder = tmp_path / f"{parts}-{part}"
            for path in plots.save_run_plots(_log(), summary, folder, share=(part, parts)):
                assert path.name not in drawn  # no figure in two shares
                drawn[path.name] = path.read_bytes()
        assert drawn == whole
    assert [p.name for p in plots.save_run_plots(_log(), summary, tmp_path, (0, 2))] == [
        "positions.png"
    ]
    for share in ((2, 2), (-1, 2), (0, 0)):
        with pytest.raises(ValueError, match="share"):
            plots.save_run_plots(_log(), summary, tmp_path, share)


def test_a_diverged_signal_is_not_drawn_past_a_kilometre():
    # A diverged admittance (kept in the log to the last finite sample) would overflow the
    # axis ticks in mm; what lies beyond 1e6 mm is left out, the rest is drawn.
    log = _log()
    log["admittance_position"][-5:, 1] = 1e300  # [m]
    fig = plots.plot_positions(log)
    lines = {line.get_label(): line for line in fig.get_axes()[1].get_lines()}
    y = lines["admittance"].get_ydata()
    assert np.all(np.isnan(y[-5:])) and np.all(np.isfinite(y[:-5]))


def test_the_impact_and_peak_labels_do_not_overprint_each_other():
    # A collision: a small impact mid-run, the peak late and a little higher (the demo's
    # collision: 2.19 N at 4.76 s, 2.57 N at 9.16 s of 10 s). The peak's label runs left from
    # the peak towards the impact's; drawn at the report's size, their boxes must not overlap.
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    t = np.linspace(0.0, 10.0, 1001)  # [s]
    body = np.where(t > 4.76, 2.19 + 0.087 * (t - 4.76), 0.0)  # [N], 2.57 N at 9.16 s
    body[t > 9.16] = 2.57
    log = _log() | {"time": t, "body_force": np.column_stack([0 * t, body, 0 * t])}
    log = {
        k: (v if k in ("time", "body_force") else v[:1].repeat(t.size, axis=0))
        for k, v in log.items()
    }
    from matplotlib.figure import Figure

    fig = Figure(figsize=(499.3 / 72, 250.0 / 72))  # the report's forces plot [in]
    plots.plot_forces(log, stop_threshold=29.68, force_limit=35.0, impact=(4.764, 2.19), fig=fig)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    (ax,) = fig.get_axes()
    boxes = [a.get_window_extent(canvas.get_renderer()) for a in ax.texts]
    assert len(boxes) == 2
    assert not boxes[0].overlaps(boxes[1]), [a.get_text() for a in ax.texts]
