"""The one verdict, on hand-written design records and runs: it is never more optimistic than its
parts. Truths: the tables' own limits (thesis Table 1, ISO/TS 15066 Table A.2), the sphere-on-
tissue pressure p = k / (pi (2R - F/k)) computed here by hand, the task's path length, the end of
the motion start_time + L / v."""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest

from hrisafe.analysis.assessment import assess, overall, require_permitted
from hrisafe.analysis.run_checks import RunEvidence
from hrisafe.config import load_scenario
from hrisafe.errors import InfeasibleError

PATH = 0.254  # [m] thesis section 6.2: p_home -> p_desired


def _record(**changes) -> dict:
    """A design record of the thesis's request that passes every request check."""
    record = {
        "gains": {"mass": [2.0] * 3, "damping": [124.5] * 3, "stiffness": [3955.0] * 3},
        "predicted": {
            "steady_error_m": 0.0031,
            "peak_force_clamping_N": 34.9,
            "peak_force_collision_N": 2.3,
        },
        "confirmed": None,
        "force_limit_N": 35.0,
        "force_limits_N": {"clamping": 35.0, "collision": 35.0},
        "certificates": {"robust_stability": {"holds": True, "margin": 1e-5, "detail": ""}},
        "spectral_radius": 0.999,
        "stop_threshold_N": 32.7,
        "region": "neck_front_larynx",
        "table": "thesis_table_1",
        "speed_m_s": 0.03,
        "path_length_m": PATH,
    }
    record.update(changes)
    return record


def _failed(result) -> list[str]:
    return [c.what for c in result.failures]


def test_the_thesis_request_passes_and_each_broken_part_fails_it():
    ok = assess(_record())
    assert ok.passed and ok.verdict == "PASS", ok.text()
    cert = {"robust_stability": {"holds": False, "margin": -1e-4, "detail": ""}}
    cases = {
        "certificate robust_stability holds": _record(certificates=cert),
        "spectral radius 1.0004 < 1": _record(spectral_radius=1.0004),
        # A stop at (or above) the limit cannot hold it: the force overshoots the threshold.
        "stop threshold 10 N below the force limit 4 N": _record(
            stop_threshold_N=10.0, force_limit_N=4.0, force_limits_N={}
        ),
        "predicted peaks within the design's limits: clamping 35.5 N (limit 35 N)": _record(
            predicted={**_record()["predicted"], "peak_force_clamping_N": 35.5}
        ),
        # Thesis Table 1: neck front/larynx is 35 N quasi-static; a 50 N limit is not permitted.
        "clamping 50 N (its quasi-static limit 35 N)": _record(
            force_limit_N=50.0, force_limits_N={}, stop_threshold_N=40.0
        ),
        "worst position error predicted 0.27667 m, smaller than the path 0.254 m": _record(
            predicted={**_record()["predicted"], "steady_error_m": 0.27667}
        ),
        # Over an uncertainty set free motion may make the estimate read up to the floor: a
        # threshold under it trips the stop with nobody there.
        "stop threshold 15 N in [false-stop floor 17.9 N, limit 35 N)": _record(
            stop_threshold_N=15.0, robustness={"floor_N": 17.9, "set_name": "gen3_realistic"}
        ),
    }
    for expected, record in cases.items():
        result = assess(record)
        assert not result.passed, expected
        assert any(expected in what for what in _failed(result)), (expected, _failed(result))
        assert result.reason().startswith("FAIL, not met: ")


def _margin(parameter: str, factor: float, stable: bool, edge: float, **extra) -> dict:
    return {
        "parameter": parameter,
        "factor": factor,
        "stable": stable,
        "edge_factor": edge,
        "searched_to": 100.0,
        **extra,
    }


def test_a_stability_margin_not_held_fails_unless_the_pd_alone_cannot_hold_it():
    # Designs are made to hold K x2, B x0.5, M x0.5 and the longer period: one not held fails.
    held = {
        "stiffness_x2": _margin("stiffness", 2.0, True, 56.2),
        "period_0.002s": _margin("period", 2.0, True, 3.09, pd_holds=True),
    }
    assert assess(_record(stability_margins=held)).passed
    k_broken = {**held, "stiffness_x2": _margin("stiffness", 2.0, False, 1.05)}
    result = assess(_record(stability_margins=k_broken))
    assert not result.passed
    assert "robustly stable with stiffness x2 (its edge x1.05)" in _failed(result)
    # The period where the PD alone is not stable against the region at the longer period:
    # no admittance gains would hold it; named beside the PASS, with the edge.
    pd_limited = {**held, "period_0.002s": _margin("period", 2.0, False, 1.04, pd_holds=False)}
    result = assess(_record(stability_margins=pd_limited))
    assert result.passed and "its edge x1.04" in result.reason()
    assert "the PD alone is not" in result.reason()
    # ... but where the PD holds it, the design should have: it fails.
    unheld = {**held, "period_0.002s": _margin("period", 2.0, False, 1.7, pd_holds=True)}
    assert not assess(_record(stability_margins=unheld)).passed


def test_a_design_not_robustly_stable_across_the_motion_fails():
    across = {"damping_N_s_per_m": 22.7, "stable": False}
    result = assess(_record(transverse_axes=across))
    assert not result.passed
    assert any("across the motion" in what for what in _failed(result))
    assert assess(_record(transverse_axes={**across, "stable": True})).passed
    # Where the PD alone is not robustly stable across the motion, no gains are: named, a PASS.
    limited = assess(_record(transverse_axes={**across, "pd_holds": False}))
    assert limited.passed and "across the motion (a controller limit)" in limited.reason()


def test_a_collision_with_the_face_fails_iso_ts_15066_permits_no_transient_contact():
    record = _record(
        region="face",
        table="iso_ts_15066",
        force_limit_N=65.0,
        force_limits_N={"clamping": 65.0, "collision": 65.0},
        stop_threshold_N=55.0,
    )
    result = assess(record)
    assert not result.passed
    assert any("permits no transient contact with face" in w for w in _failed(result))
    assert any("Annex A speed limit - of face" in w for w in _failed(result))
    with pytest.raises(InfeasibleError, match="no speed is permissible for a collision"):
        require_permitted("face", "iso_ts_15066")
    with pytest.raises(InfeasibleError, match="use at most 35 N"):
        require_permitted("neck_front_larynx", "thesis_table_1", 100.0)
    require_permitted("hand_finger", "thesis_table_1", 100.0)  # 135 N / 180 N: permitted


def test_tool_pressure_at_the_predicted_peak_is_checked_as_the_runs_are():
    # Thesis Table 1, hand/finger: PSP 60 N/cm^2, CC 75 N/mm. The sphere (R = 20 mm) pressed with
    # F into linear tissue k: p = k / (pi (2R - F/k)).
    from hrisafe.models.body_regions import load_region

    k = load_region("hand_finger", "thesis_table_1").spring_constant  # [N/m]
    R = 0.02  # [m]

    def pressure(force):  # [N/cm^2]
        return k / (math.pi * (2 * R - force / k)) / 1e4

    at_limit = k * (2 * R - k / (math.pi * 60.0 * 1e4))  # [N] p(F) = 60 N/cm^2: about 15.8 N
    low, high = at_limit - 2.0, at_limit + 2.0
    assert pressure(low) < 60.0 < pressure(high)  # the two cases straddle the limit
    base = dict(
        region="hand_finger",
        force_limit_N=100.0,
        force_limits_N={"clamping": 100.0, "collision": 100.0},
        stop_threshold_N=low - 5.0,
    )
    for force, passes in ((low, True), (high, False)):
        predicted = {"steady_error_m": 0.005, "peak_force_clamping_N": force}
        result = assess(_record(predicted=predicted, **base))
        assert result.passed is passes, result.text()
        line = next(c for c in result.checks if "predicted tool pressure" in c.what)
        assert f"quasi_static {pressure(force):.3f}"[:18] in line.what


def test_a_free_motion_run_that_ends_mid_motion_fails():
    # At 0.02 m/s the 254 mm line needs 12.7 s after the 0.5 s hold; the scenario's 12 s is not
    # enough, so its error would be taken mid-motion.
    cfg = load_scenario("move_to_position", None, ["trajectory.speed=0.02"])
    end = cfg.trajectory.start_time + PATH / 0.02
    summary = {"scenario": "move_to_position", "sim_time_s": 12.0, "diverged": False}
    short = RunEvidence("move_to_position", summary, cfg, None, in_design=True)
    result = assess(_record(speed_m_s=0.02), [short])
    assert not result.passed
    assert any(f"past the end of the motion at {end:.5g} s" in w for w in _failed(result))
    done = RunEvidence("move_to_position", {**summary, "sim_time_s": 14.0}, cfg, None, True)
    check = next(c for c in assess(_record(), [done]).checks if "end of the motion" in c.what)
    assert check.passed


def test_a_run_breaking_the_designs_limit_fails_from_its_log():
    cfg = dc.replace(load_scenario("clamping"), log_period=0.1)
    t = np.arange(0.0, 2.0, 0.1)
    body = np.zeros((t.size, 3))
    body[5:, 1] = -36.0  # [N] a held 36 N on the body (the design's limit: 35 N)
    push = np.tile([0.0, -2.0, 0.0], (t.size, 1))
    log = {"time": t, "contact_force": body + push, "push_force": push}
    summary = {"scenario": "clamping", "diverged": False, "body_region": "neck_front_larynx",
               "body_region_table": "thesis_table_1", "peak_body_force_N": 1.0}  # fmt: skip
    run = RunEvidence("clamping", summary, cfg, log, in_design=True)
    result = assess(_record(), [run])
    # Judged from the log (36 N), not the summary's stale number.
    assert "run clamping: peak body-region force 36 N within the design's clamping limit 35 N" in (
        _failed(result)
    )
    assert not result.passed


def test_nothing_applicable_is_not_a_pass():
    assert overall([]) is False
    assert not assess(None, []).passed


def test_a_pass_without_the_drake_verification_says_so():
    result = assess(_record())  # confirmed None: optimize --no-confirm
    assert result.passed and result.verdict == "PASS"
    assert result.reason() == "PASS (Drake confirmation: not run)"
    assert result.to_dict()["qualifiers"] == ["Drake confirmation: not run"]
