"""Full-length built-in scenarios (slow: `make test-all`), against the same closed forms as
tests/diagrams/test_scenarios.py but at the thesis's own durations and speeds."""

import math

import numpy as np
import pytest
from _impact import first_impact

from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import run_scenario

pytestmark = pytest.mark.slow

P_HOME = np.array([0.447, 0.003, 0.431])  # [m]
P_DESIRED = np.array([0.447, -0.251, 0.431])  # [m]
KP = 1800.0  # [N/m]


def _at(log, name, t):
    return log[name][int(np.argmin(np.abs(log["time"] - t)))]


def test_full_move_to_position():
    r = run_scenario(load_scenario("move_to_position"))
    s, log = r.summary, r.log
    assert not s["diverged"] and s["sim_time_s"] == pytest.approx(12.0)
    # Thesis law on the 3 cm/s ramp: steady lag B v / K = 25 * 0.03 / 150 = 5 mm.
    e = _at(log, "admittance_position", 8.0)[1] - _at(log, "desired_position", 8.0)[1]
    assert e == pytest.approx(25 * 0.03 / 150, rel=0.02)  # behind, i.e. on the +y side
    # No force at the end: K (p_adm - p_d) = 0, the flange reaches p_desired (< 1 mm).
    assert s["final_position_error_m"] < 1e-3
    assert s["settling_time_s"] is not None and 9.0 < s["settling_time_s"] < 11.5
    assert s["contact_type"] == "none" and not s["stopped"]


def test_full_clamping_settles_at_the_series_spring_force():
    r = run_scenario(load_scenario("clamping"))
    s, log = r.summary, r.log
    k, k_adm = 10e3, 150.0
    d = (-0.12 + 0.02) - P_DESIRED[1]  # [m] reference travel beyond first touch (flange y -0.10)
    expected = k_adm * d / (1 + k_adm / k + k_adm / KP)  # [N] 20.6
    f_end = float(np.linalg.norm(log["contact_force"][-1]))
    assert f_end == pytest.approx(expected, rel=0.02)
    err = np.linalg.norm(log["estimated_force"][-1] - log["contact_force"][-1])
    assert err < 0.01 * expected
    assert s["contact_type"] == "quasi_static" and s["within_force_limit"] and not s["stopped"]
    assert s["body_region"] == "neck_front_larynx"


def test_full_collision_first_impact_follows_annex_a():
    r = run_scenario(load_scenario("collision"))
    v, m_r, peak = first_impact(r)  # [m/s], [kg], [N]
    mu = 1 / (1 / 1.2 + 1 / m_r)
    assert v == pytest.approx(0.03, rel=0.1)
    assert peak == pytest.approx(v * math.sqrt(mu * 10e3), rel=0.15)
    s = r.summary
    assert s["within_force_limit"] and s["force_limit_N"] == 35.0  # Table 1 row 1.4 IMF
    # The impact is the first contact episode, named apart from any later push.
    assert s["impact_peak_body_force_N"] == pytest.approx(peak, rel=0.05)


def test_full_static_pushes():
    # 6.1.3: B = 250, K = 300, held 10 N: the reference settles at F / K (tau = B / K = 0.83 s).
    r = run_scenario(load_scenario("static_push_k_sweep"))
    assert _at(r.log, "admittance_position", 8.0)[1] - P_HOME[1] == pytest.approx(
        10.0 / 300.0, rel=0.01
    )
    # 6.1.1: B = 0 keeps oscillating with amplitude 2 F / K over the whole run.
    r = run_scenario(load_scenario("static_push_b0"))
    t, e = r.log["time"], r.log["admittance_position"][:, 1] - P_HOME[1]
    period = 2 * math.pi * math.sqrt(2.0 / 150.0)
    late = np.max(np.abs(e[t > 6.0 - period]))
    assert late == pytest.approx(2 * 5.0 / 150.0, rel=0.05)
    assert r.summary["settling_time_s"] is None
    # 6.1.2: K = 0 stays displaced by (F T) / B.
    r = run_scenario(load_scenario("static_push_k0"))
    assert _at(r.log, "admittance_position", 6.0)[1] - P_HOME[1] == pytest.approx(
        5.0 * 0.6 / 25.0, rel=0.03
    )
    # 6.1 impulse: back home within 1 mm.
    r = run_scenario(load_scenario("static_push"))
    assert r.summary["final_position_error_m"] < 1e-3 and r.summary["settling_time_s"] < 4.0


def test_full_joint6_returns_after_the_release():
    r = run_scenario(load_scenario("joint6_admittance"))
    q = r.log["robot_state"]
    q_ref = q[0, :7]
    assert np.max(np.abs(q[:, 5] - q_ref[5])) > 0.1  # it yielded to the 1.5 N m push
    assert abs(q[-1, 5] - q_ref[5]) < 2e-3  # and came back (stiffness recovered)
