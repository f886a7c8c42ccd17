"""End-to-end runs of every built-in scenario (durations cut with overrides) against closed forms.

Each test states its truth: the admittance's steady states (thesis law a = (F - B v - K e) / M),
the Jacobian-transpose PD's static compliance (e_p = f / Kp), the impulse-momentum balance of a
K = 0 admittance, energy conservation of a B = 0 admittance, Annex A's v sqrt(mu k), the series
springs of a clamped contact, and the estimator against the plant's ground truth.
"""

import math

import numpy as np
import pytest
from _impact import first_impact

from hrisafe.config import builtin_scenarios, load_scenario
from hrisafe.defaults import THESIS_KD_ORIENTATION_FACTOR
from hrisafe.diagrams.joint_task import JOINT_KP
from hrisafe.diagrams.simulate import SUMMARY_KEYS, run_scenario
from hrisafe.diagrams.station import build_station

REQUIRED = {
    "static_push",
    "static_push_b0",
    "static_push_k0",
    "static_push_k_sweep",
    "move_to_position",
    "joint6_admittance",
    "collision",
    "clamping",
}
P_HOME = np.array([0.447, 0.003, 0.431])  # [m] thesis section 6.2
KP = 1800.0  # [N/m] thesis section 6 (config default)


def _run(name, *overrides):
    return run_scenario(load_scenario(name, overrides=list(overrides)))


def _at(log, name, t):
    """Logged sample of ``name`` at time ``t`` (nearest sample)."""
    i = int(np.argmin(np.abs(log["time"] - t)))
    return log[name][i]


def test_builtin_library_holds_the_thesis_scenarios():
    assert REQUIRED <= set(builtin_scenarios())
    for name in builtin_scenarios():
        cfg = load_scenario(name)
        station = build_station(cfg)
        assert station.diagram is not None
        # The start configuration (IK near home) puts the flange on trajectory.start.
        if cfg.task == "cartesian":
            assert np.allclose(station.start_position, cfg.trajectory.start, atol=1e-6)


def test_move_to_position_lags_by_b_v_over_k():
    """Thesis law on a ramp: steady lag e = -B v / K (M e'' + B e' + K e = -B v)."""
    r = _run("move_to_position", "duration=1.6")
    log, s = r.log, r.summary
    assert set(SUMMARY_KEYS) <= set(s) and not s["diverged"]
    cfg = r.config
    direction = np.subtract(cfg.trajectory.goal, cfg.trajectory.start)
    direction /= np.linalg.norm(direction)
    t = 1.5
    # The desired line, closed form (eq. 6.2): p0 + v (t - t0) d.
    expected = P_HOME + cfg.trajectory.speed * (t - cfg.trajectory.start_time) * direction
    assert np.allclose(_at(log, "desired_position", t), expected, atol=1e-9)
    lag = (_at(log, "admittance_position", t) - _at(log, "desired_position", t)) @ direction
    b, k, v = cfg.admittance.damping[1], cfg.admittance.stiffness[1], cfg.trajectory.speed
    assert lag == pytest.approx(-b * v / k, rel=0.02)  # -5 mm, transient e^-6.2 gone
    # No contact: the estimate stays near zero; the flange follows the reference.
    assert s["peak_contact_force_N"] == 0.0 and s["peak_estimated_force_N"] < 0.05
    assert (
        np.linalg.norm(_at(log, "actual_position", t) - _at(log, "admittance_position", t)) < 2e-3
    )
    assert s["contact_type"] == "none" and not s["stopped"]


def test_constant_push_static_compliance_and_estimator():
    """Held push F: p_adm - p_home = F / K (admittance) and p - p_adm = F / Kp (PD)."""
    f, k = 10.0, 300.0  # [N], [N/m] (static_push_k_sweep's K)
    r = _run("static_push_k_sweep", "duration=2.5", "admittance.damping=40", "push.start=0.2")
    log, s = r.log, r.summary
    p_adm = _at(log, "admittance_position", 2.5)
    p = _at(log, "actual_position", 2.5)
    assert p_adm[1] - P_HOME[1] == pytest.approx(f / k, rel=0.01)
    assert p[1] - p_adm[1] == pytest.approx(f / KP, rel=0.03)
    assert abs(p[0] - P_HOME[0]) < 2e-4 and abs(p[2] - P_HOME[2]) < 2e-4
    # Estimator after settling against the applied force (ground truth).
    err = np.linalg.norm(log["estimated_force"] - log["contact_force"], axis=1)
    settled = log["time"] > 0.5
    assert np.max(err[settled]) < 0.01 * f
    assert s["contact_type"] == "quasi_static"


def test_impulse_push_is_seen_by_the_estimator():
    r = _run("static_push", "duration=1.4")
    log, s = r.log, r.summary
    assert s["peak_contact_force_N"] == pytest.approx(10.0, rel=1e-9)  # the profile's peak
    assert s["peak_estimated_force_N"] == pytest.approx(10.0, rel=0.05)
    # Impulse of the estimate equals that of the push (observer with unit DC gain), 2 F T / pi.
    dt = np.diff(log["time"])[0]
    impulse = np.sum(log["estimated_force"][:, 1]) * dt
    assert impulse == pytest.approx(2 * 10.0 * 0.2 / math.pi, rel=0.03)
    assert s["contact_type"] == "transient"


def test_k0_reference_stays_where_the_push_left_it():
    """K = 0: M x'' + B x' = F, so the reference moves by (integral of F dt) / B for good."""
    r = _run("static_push_k0", "duration=2.2")
    log = r.log
    b = r.config.admittance.damping[1]
    dt = np.diff(log["time"])[0]
    moved = _at(log, "admittance_position", 2.2)[1] - P_HOME[1]
    assert moved == pytest.approx(np.sum(log["estimated_force"][:, 1]) * dt / b, rel=0.01)
    assert moved == pytest.approx(5.0 * 0.6 / b, rel=0.03)  # the push: 5 N for 0.6 s
    # It never returns to p_home, but it comes to rest there: it settles, off the goal.
    assert r.summary["final_position_error_m"] == pytest.approx(abs(moved), rel=0.05)
    assert r.summary["settling_time_s"] is not None and r.summary["settling_time_s"] > 1.1


def test_b0_oscillation_is_conserved():
    """B = 0: released after half a period, the reference swings with amplitude 2F/K, undamped."""
    r = _run("static_push_b0", "duration=3.4")
    log = r.log
    t = log["time"]
    e = log["admittance_position"][:, 1] - P_HOME[1]
    period = 2 * math.pi * math.sqrt(2.0 / 150.0)  # [s] 0.726
    first = np.max(np.abs(e[(t > 1.0) & (t < 1.0 + period)]))
    last = np.max(np.abs(e[(t > 3.4 - period)]))
    assert last == pytest.approx(first, rel=0.02)  # symplectic Euler, |z| = 1: no decay
    assert first == pytest.approx(2 * 5.0 / 150.0, rel=0.05)


def test_joint6_deflection_matches_adaptive_stiffness():
    """Steady joint 6 deflection: tau / K_target(tau) (admittance) + tau / kp (joint loop)."""
    r = _run("joint6_admittance", "duration=2.4")
    cfg, log = r.config, r.log
    j = cfg.joint_admittance
    tau = j.push_torque  # [N m]
    k_target = j.min_stiffness + (j.stiffness - j.min_stiffness) / (
        1 + (tau / j.softening_torque) ** 2
    )  # [N m/rad], the controller's documented law
    q6 = _at(log, "robot_state", 2.4)[5] - build_station(cfg).q0[5]
    assert q6 == pytest.approx(tau / k_target + tau / JOINT_KP[5], rel=0.03)
    assert _at(log, "estimated_joint_torque", 2.4)[5] == pytest.approx(tau, rel=0.01)
    assert _at(log, "joint_stiffness", 2.4)[0] == pytest.approx(k_target, rel=0.01)


def test_collision_peak_follows_annex_a_with_the_controller():
    """Annex A: F = v sqrt(mu k), v the tool-tip speed along u just before contact."""
    k, m_h = 10e3, 1.2  # thesis_table_1 neck_front_larynx CC; ISO neck m_H
    r = _run(
        "collision",
        "duration=1.3",
        "trajectory.speed=0.1",
        "human.position=[0.447, -0.04, 0.431]",
        "safety.stop=false",
    )
    s = r.summary
    v, m_r, peak = first_impact(r)  # [m/s] speed before contact, [kg], [N] first-impact peak
    mu = 1 / (1 / m_h + 1 / m_r)
    assert v == pytest.approx(0.1, rel=0.05)
    assert peak == pytest.approx(v * math.sqrt(mu * k), rel=0.15)
    assert s["body_region"] == "neck_front_larynx" and s["force_limit_N"] == 35.0


def test_clamped_static_force_is_the_series_spring_law():
    """Clamped at the end of the line: F = K_adm d / (1 + K_adm/k + K_adm/Kp), d the travel the
    reference has left beyond first contact; the estimate matches the truth once settled."""
    k, k_adm = 10e3, 150.0
    r = _run(
        "clamping",
        "duration=3.0",
        "trajectory.speed=0.1",
        "trajectory.goal=[0.447, -0.1, 0.431]",
        "human.position=[0.447, -0.02, 0.431]",
    )
    log, s = r.log, r.summary
    contact_y = -0.02 + 0.02  # [m] flange y at first touch: face + tool-tip radius
    d = contact_y - (-0.1)  # [m]
    expected = k_adm * d / (1 + k_adm / k + k_adm / KP)  # [N] 13.66
    f_end = np.linalg.norm(log["contact_force"][-1])
    assert f_end == pytest.approx(expected, rel=0.02)
    assert s["contact_type"] == "quasi_static" and s["within_force_limit"] and not s["stopped"]
    err = np.linalg.norm(log["estimated_force"] - log["contact_force"], axis=1)
    assert np.max(err[log["time"] > 2.5]) < 0.01 * expected
    # External joint torques: estimate vs the plant's generalized contact force on the arm.
    tau_true = log["contact_joint_torque"][-1]
    assert np.allclose(
        log["estimated_joint_torque"][-1], tau_true, atol=1e-3 * np.linalg.norm(tau_true)
    )


def test_clamping_stop_latches_at_the_stop_threshold():
    limit = 8.0  # [N]
    r = _run(
        "clamping",
        "duration=2.5",
        "trajectory.speed=0.1",
        "human.position=[0.447, -0.02, 0.431]",
        f"safety.stop_threshold={limit}",
    )
    log, s = r.log, r.summary
    assert s["stopped"]
    t_truth = log["time"][np.flatnonzero(np.linalg.norm(log["contact_force"], axis=1) > limit)[0]]
    # The stop follows the estimate, a few ticks behind the truth (observer 1/K = 5 ms).
    assert t_truth <= s["stop_time_s"] <= t_truth + 0.02
    # The safe hold keeps the force near the limit instead of letting it ramp on.
    after = log["time"] > s["stop_time_s"] + 0.3
    assert np.max(np.linalg.norm(log["contact_force"][after], axis=1)) < 1.3 * limit
    assert s["stop_threshold_N"] == limit
    # The limit protected is the region's (thesis Table 1 row 1.4 CSF, 35 N), not the threshold.
    assert (s["force_limit_N"], s["body_region"]) == (35.0, "neck_front_larynx")
    assert s["within_force_limit"] is (s["peak_body_force_N"] <= 35.0)


def test_divergence_is_reported_and_the_log_kept():
    # K h^2 > 4 M: the semi-implicit admittance is unstable (admittance_filter docstring); with
    # an exact discretisation it is not, and the run must then finish.
    r = _run("static_push", "duration=1.5", "admittance.stiffness=10000000.0")
    s = r.summary
    if s["diverged"]:
        assert "diverged" in s["message"] and s["divergence"]["signal"] in s["message"]
        assert s["within_force_limit"] is None and s["completed"] is False
        assert r.log["time"][-1] <= s["divergence"]["time_s"] + 1e-9
    else:
        assert s["completed"] and s["sim_time_s"] == pytest.approx(1.5)
    assert all(np.all(np.isfinite(v)) for v in r.log.values())


def test_collision_summary_names_the_impact_and_what_came_after():
    # The body force of a free region: a 6 ms impact of 2.174 N at 4.13 s, then the region,
    # pushed along, presses 2.645 N at 9.64 s (IFA: > 0.5 s within 5 N, quasi-static).
    from hrisafe.diagrams.simulate import _body_force_summary

    t = np.arange(0.0, 12.0, 0.002)
    f = np.zeros_like(t)
    f[np.abs(t - 4.13) < 0.003] = 2.174
    ramp = (t > 8.0) & (t < 9.64)
    f[ramp] = 2.1 + 0.545 * (t[ramp] - 8.0) / 1.64
    f[np.abs(t - 9.64) < 0.001] = 2.645
    s = _body_force_summary(t, np.column_stack([np.zeros_like(f), f, np.zeros_like(f)]))
    assert s["impact_peak_body_force_N"] == pytest.approx(2.174)
    assert s["impact_time_s"] == pytest.approx(4.13, abs=0.003)
    assert s["after_impact_peak_body_force_N"] == pytest.approx(2.645)
    assert s["after_impact_peak_time_s"] == pytest.approx(9.64, abs=0.002)
    assert s["peak_body_force_N"] == pytest.approx(2.645)  # the overall peak is the later one
    assert s["final_body_force_N"] == 0.0


def test_a_chattering_arm_is_a_sustained_oscillation_not_a_quiet_run():
    # Below a gear ratio of ~35 the thesis's orientation gains chatter at the 1 kHz loop's
    # period 2 (docs/design.md, drive-train sensitivity): the run does not diverge, but joint 7
    # swings by more than a rad/s for good. The default drive train stays quiet.
    thesis_kd = f"cartesian_pd.kd_orientation={THESIS_KD_ORIENTATION_FACTOR * math.sqrt(200.0)}"
    r = _run(
        "static_push", "duration=2.5", "push.profile=none", "actuator.gear_ratio=30", thesis_kd
    )
    s = r.summary
    assert not s["diverged"]
    assert s["sustained_oscillation"] and s["oscillation_joint"] == 7
    assert s["oscillation_amplitude_rad_s"] > 1.0 and s["oscillation_resolved_in_log"] is False
    quiet = _run("static_push", "duration=2.5", "push.profile=none").summary
    assert not quiet["sustained_oscillation"] and quiet["oscillation_amplitude_rad_s"] < 1e-3


def test_a_static_push_that_settles_has_a_settling_time():
    # A held 10 N push against K = 150 N/m settles 10 / 150 = 6.7 cm off p_home: the response
    # settles (to its own rest point, not the goal).
    s = _run("static_push", "duration=3", "push.profile=constant").summary
    assert s["final_position_error_m"] == pytest.approx(10.0 / 150.0, rel=0.1)
    assert s["settling_time_s"] is not None and 0.5 < s["settling_time_s"] < 2.0
