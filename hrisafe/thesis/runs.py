"""The worker side of the reproduction: run one scenario, measure it, keep a light trace.

:class:`TraceRunner` is the runner handed to :func:`hrisafe.analysis.sweep.run_sweep`: in a
worker process it simulates a config with :func:`hrisafe.diagrams.simulate.run_scenario`, computes
the metrics the thesis comparison needs from the full-rate log (:func:`run_metrics`), writes a
decimated trace (``<key>.npz``, key = the sweep's config hash) for the figures, and returns the
metrics as the sweep row. Nothing in the row depends on wall-clock time except ``wall_time_s``.
"""

from __future__ import annotations

import dataclasses as dc
import hashlib
from pathlib import Path

import numpy as np

from hrisafe import metrics as mt
from hrisafe.config import ScenarioConfig, dump_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.io import write_npz, write_text
from hrisafe.models.gen3 import EFFORT_LIMITS, NUM_JOINTS, make_gen3_plant
from hrisafe.thesis import metrics as tm

#: Traces keep at most this many samples (the metrics use the full log) [-].
TRACE_SAMPLES = 2400
#: Length of the full-rate joint-torque window kept in a trace [s] (shows a loop-rate limit
#: cycle that decimation would alias away).
TORQUE_WINDOW = 0.06
#: Orientation error is computed by forward kinematics every this many seconds [s].
ORIENTATION_PERIOD = 0.01
#: Summary keys of ``run_scenario`` copied into the row.
SUMMARY_KEYS = (
    "scenario",
    "sim_time_s",
    "wall_time_s",
    "peak_contact_force_N",
    "peak_estimated_force_N",
    "stopped",
    "stop_time_s",
    "max_joint_torque_Nm",
    "diverged",
    "message",
)


def config_key(cfg: ScenarioConfig) -> str:
    """SHA-256 of the resolved config's YAML: the sweep's point key (hex)."""
    return hashlib.sha256(dump_scenario(cfg).encode()).hexdigest()


def line_timing(cfg: ScenarioConfig) -> tuple[float, float]:
    """(start, end) [s] of the desired line p_d (end = start when the tool does not move)."""
    t = cfg.trajectory
    d = float(np.linalg.norm(np.subtract(t.goal, t.start)))  # [m]
    return float(t.start_time), float(t.start_time + d / t.speed)


def _index_at(times: np.ndarray, t: float) -> int:
    return int(min(np.searchsorted(times, t - 1e-9), times.size - 1))


def _orientation_errors(cfg: ScenarioConfig, times: np.ndarray, state: np.ndarray) -> float:
    """Max angle [rad] between R_WE(t) and R_WE(0), by FK every ORIENTATION_PERIOD."""
    plant, gen3 = make_gen3_plant(cfg.actuator)
    ctx = plant.CreateDefaultContext()
    step = max(1, int(round(ORIENTATION_PERIOD / cfg.log_period)))
    worst = 0.0
    R0 = None
    for i in range(0, times.size, step):
        plant.SetPositions(ctx, state[i, :NUM_JOINTS])
        R = plant.CalcRelativeTransform(ctx, plant.world_frame(), gen3.end_effector_frame)
        R = R.rotation().matrix()
        if R0 is None:
            R0 = R
            continue
        c = (np.trace(R0.T @ R) - 1.0) / 2.0
        worst = max(worst, float(np.arccos(np.clip(c, -1.0, 1.0))))
    return worst


def _push_metrics(cfg: ScenarioConfig, log: dict) -> dict:
    """Release metrics along the push direction (hold_release pushes only)."""
    p = cfg.push
    force = np.asarray(p.force, dtype=float)
    axis = int(np.argmax(np.abs(force)))
    u = force / np.linalg.norm(force)
    t = log["time"]
    start = np.asarray(cfg.trajectory.start)
    t_release = float(p.start + p.duration)
    k_axis = float(cfg.admittance.stiffness[axis])
    out = {
        "push_axis": axis,
        "push_force_N": float(np.linalg.norm(force)),
        "push_start_s": float(p.start),
        "push_hold_s": float(p.duration),
        "release_time_s": t_release,
    }
    for tag, signal in (("adm", "admittance_position"), ("act", "actual_position")):
        d = (log[signal] - start) @ u  # [m] displacement along the push
        centre = 0.0 if k_axis > 0.0 else float(d[-1])
        osc = tm.oscillation_metrics(t, d, t_release, centre=centre)
        last = t >= t[-1] - 1.0
        out.update(
            {
                f"{tag}_reversals": osc["reversals"],
                f"{tag}_first_amplitude_m": osc["first_amplitude_m"],
                f"{tag}_last_amplitude_m": osc["last_amplitude_m"],
                f"{tag}_persistence": osc["persistence"],
                f"{tag}_final_displacement_m": float(abs(d[-1])),
                f"{tag}_max_displacement_m": float(np.max(np.abs(d), initial=0.0)),
                f"{tag}_drift_last_second_m": float(abs(d[-1] - d[last][0])),
                f"{tag}_signed_final_displacement_m": float(d[-1]),
            }
        )
    after = t > t_release
    gap = np.linalg.norm(log["actual_position"] - log["admittance_position"], axis=1)
    out["max_real_vs_admittance_after_release_m"] = float(np.max(gap[after], initial=0.0))
    out["max_real_vs_admittance_before_release_m"] = float(np.max(gap[~after], initial=0.0))
    return out


def run_metrics(cfg: ScenarioConfig, log: dict, summary: dict) -> dict:
    """The metrics of one Cartesian run (full-rate log), as a flat dict of plain values.

    Positions [m], forces [N], torques [N m], times [s], angles [rad]. ``goal`` is
    ``cfg.trajectory.goal``; "end of line" is the instant p_d reaches it (:func:`line_timing`).
    """
    t = log["time"]
    p = log["actual_position"]
    p_d = log["desired_position"]
    p_a = log["admittance_position"]
    goal = np.asarray(cfg.trajectory.goal, dtype=float)
    t0, t1 = line_timing(cfg)
    i_end = _index_at(t, t1)
    last = t >= t[-1] - 1.0
    tau = log["joint_torque"]
    at_limit = np.abs(tau) >= EFFORT_LIMITS - 1e-6
    step_rms = np.sqrt(np.mean(np.diff(tau, axis=0) ** 2, axis=0)) if t.size > 1 else np.zeros(7)
    force = mt.norms(log["contact_force"])
    window = t >= t[-1] - tm.QUASI_STATIC_WINDOW
    out = {
        "line_start_s": t0,
        "line_end_s": t1,
        "error_end_of_line_m": float(np.linalg.norm(p[i_end] - goal)),
        "error_end_of_line_xyz_m": (p[i_end] - goal).tolist(),
        "admittance_error_end_of_line_m": float(np.linalg.norm(p_a[i_end] - goal)),
        "tracking_error_end_of_line_m": float(np.linalg.norm(p[i_end] - p_a[i_end])),
        "final_error_m": float(np.linalg.norm(p[-1] - goal)),
        "final_error_xyz_m": (p[-1] - goal).tolist(),
        "final_admittance_error_m": float(np.linalg.norm(p_a[-1] - goal)),
        "max_error_to_desired_m": mt.max_error(p, p_d),
        "max_error_to_admittance_m": mt.max_error(p, p_a),
        "final_z_error_m": float(np.mean(p[last, 2] - goal[2])),
        "max_z_sag_m": float(np.max(p_d[:, 2] - p[:, 2], initial=0.0)),
        "overshoot_past_goal_m": _overshoot(cfg, p_a),
        "saturation_fraction": float(np.mean(np.any(at_limit, axis=1))),
        "saturation_fraction_per_joint": np.mean(at_limit, axis=0).tolist(),
        "torque_step_rms_Nm": float(np.max(step_rms, initial=0.0)),
        "torque_step_rms_per_joint_Nm": step_rms.tolist(),
        "peak_contact_time_s": float(t[int(np.argmax(force))]) if np.any(force > 0) else None,
        "quasi_static_force_N": float(np.mean(force[window])),
        "final_contact_force_N": float(force[-1]),
        "max_lateral_drift_m": float(np.max(np.abs(p[:, 0] - p[0, 0]), initial=0.0)),
        "max_joint_speed_rad_per_s": float(np.max(np.abs(log["robot_state"][:, 7:]), initial=0.0)),
        "max_orientation_error_rad": _orientation_errors(cfg, t, log["robot_state"]),
    }
    if cfg.push.profile == "hold_release":
        out.update(_push_metrics(cfg, log))
    out.update({k: summary.get(k) for k in SUMMARY_KEYS})
    return out


def _overshoot(cfg: ScenarioConfig, p_a: np.ndarray) -> float:
    """How far the admittance reference goes past the goal along the line [m] (0 if never)."""
    d = np.subtract(cfg.trajectory.goal, cfg.trajectory.start)
    n = float(np.linalg.norm(d))
    if n < 1e-12:
        return 0.0
    s = (p_a - np.asarray(cfg.trajectory.goal)) @ (d / n)
    return float(max(np.max(s, initial=0.0), 0.0))


def decimated_trace(cfg: ScenarioConfig, log: dict) -> dict:
    """The signals the figures need, at most TRACE_SAMPLES samples, plus a full-rate torque
    window of TORQUE_WINDOW seconds starting 1 s after the line starts (or at 1 s)."""
    t = log["time"]
    step = max(1, int(np.ceil(t.size / TRACE_SAMPLES)))
    keep = (
        "desired_position",
        "admittance_position",
        "actual_position",
        "contact_force",
        "estimated_force",
        "push_force",
        "stop",
    )
    trace = {"time": t[::step]}
    for name in keep:
        if name in log:
            trace[name] = log[name][::step]
    t_w = line_timing(cfg)[0] + 1.0
    i0 = _index_at(t, t_w)
    i1 = min(t.size, i0 + max(2, int(round(TORQUE_WINDOW / cfg.log_period))))
    trace["torque_window_time"] = t[i0:i1]
    trace["torque_window"] = log["joint_torque"][i0:i1]
    return trace


@dc.dataclass(frozen=True)
class TraceRunner:
    """Sweep runner: simulate, measure, write ``<trace_dir>/<config key>.npz`` and ``.yaml``.

    Picklable (a frozen dataclass of one string), so :func:`run_sweep` can send it to spawned
    worker processes.

    Attributes:
        trace_dir: folder for the traces (created).
    """

    trace_dir: str

    def __call__(self, cfg: ScenarioConfig) -> dict:
        result = run_scenario(cfg)
        key = config_key(cfg)
        folder = Path(self.trace_dir)
        row = run_metrics(cfg, result.log, result.summary) if result.log["time"].size > 1 else {}
        if not row:
            row = {k: result.summary.get(k) for k in SUMMARY_KEYS}
        write_npz(folder / f"{key[:16]}.npz", **decimated_trace(cfg, result.log))
        write_text(folder / f"{key[:16]}.yaml", dump_scenario(cfg))
        row["trace"] = f"{key[:16]}.npz"
        return row
