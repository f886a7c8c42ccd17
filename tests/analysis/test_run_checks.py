"""The named run checks of hrisafe.analysis.run_checks, each made to fail on a hand-built run.

Truths: the definitions themselves (contact = body + push, sample by sample; a stop threshold
below its limit, the design's rule [floor, limit)); the missed-stop rule on force traces built
here (a ramp past the threshold that stays there, an impact shorter than the stop's detection
time, a stop that came); and, on full Drake runs, the issue's cases: the link clamping whose
true force passes the threshold with the estimate below it, the stop disabled, an aborted run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hrisafe.analysis.assessment import assess
from hrisafe.analysis.run_checks import (
    RunEvidence,
    body_contact_check,
    detection_time,
    finished_check,
    missed_stop,
    missed_stop_check,
    threshold_check,
)
from hrisafe.config import load_scenario
from hrisafe.defaults import THESIS_KD_ORIENTATION_FACTOR
from hrisafe.diagrams.simulate import KIND_WORDS, run_scenario

CLAMPING = load_scenario("clamping")
REGION = {"body_region": "neck_front_larynx", "body_region_table": "thesis_table_1"}


def _run(summary, log=None, cfg=CLAMPING):
    return RunEvidence("clamping", {"scenario": "clamping", **summary}, cfg, log)


def test_a_diverged_or_failed_run_fails_the_finished_check():
    assert finished_check(_run({"diverged": False, "failed": False})).passed
    diverged = finished_check(_run({"diverged": True, "message": "joint speed of joint_4 ..."}))
    assert diverged.passed is False and "joint speed of joint_4" in diverged.what
    failed = finished_check(_run({"diverged": False, "failed": True, "message": "no hydro"}))
    assert failed.passed is False and "failed: no hydro" in failed.what


def test_a_threshold_at_the_limit_fails_the_threshold_check():
    base = {"stop_threshold_N": 35.0, "force_limit_N": 35.0, "force_limit_source": "x"}
    assert (
        threshold_check(_run({**base, "stop_threshold_below_force_limit": False})).passed is False
    )
    assert threshold_check(_run(base)).passed is False  # an older summary: computed, 35 < 35 no
    assert threshold_check(_run({**base, "stop_threshold_N": 34.99})).passed is True
    assert threshold_check(_run({**base, "stop_threshold_N": None})).passed is None  # disabled


def _ramp_log(peak: float, t_end: float = 3.0):
    """A true force rising 10 N/s from 30 N at t = 0 to ``peak`` [N], then held, logged at 1 ms."""
    t = np.arange(0.0, t_end, 0.001)
    f = np.minimum(30.0 + 10.0 * t, peak)
    return {"time": t, "contact_force": np.column_stack([0 * f, -f, 0 * f])}


def test_a_true_force_past_the_threshold_without_a_stop_is_a_missed_stop():
    log = _ramp_log(38.0)  # passes 35 N at t = 0.5 s and stays there
    summary = {"stop_threshold_N": 35.0, "stopped": False, "stop_enabled": True}
    m = missed_stop(_run(summary, log))
    delay = detection_time(CLAMPING)
    assert delay == pytest.approx(3.0 / 200.0 + 0.001)  # three observer time constants + a tick
    assert m.missed and m.time == pytest.approx(0.501, abs=1e-3)
    assert m.overshoot == pytest.approx(10.0 * delay, abs=0.02)  # the ramp's rise over it
    check = missed_stop_check(_run(summary, log))
    assert check.passed is False and "never stopped" in check.what
    # The same force with the stop that came, or with the stop disabled: no missed stop.
    assert missed_stop_check(_run({**summary, "stopped": True}, log)).passed is True
    off = {**summary, "stop_enabled": False, "stop_threshold_N": None}
    assert missed_stop_check(_run(off, log)).passed is None


def test_an_impact_shorter_than_the_detection_time_is_not_a_missed_stop():
    t = np.arange(0.0, 1.0, 0.001)
    f = np.where(np.abs(t - 0.5) < 0.004, 50.0, 0.0)  # 8 ms above 35 N: shorter than 16 ms
    log = {"time": t, "contact_force": np.column_stack([0 * f, f, 0 * f])}
    summary = {"stop_threshold_N": 35.0, "stopped": False, "stop_enabled": True}
    assert missed_stop_check(_run(summary, log)).passed is True


def test_contact_that_is_not_body_plus_push_fails_the_consistency_check():
    t = np.arange(0.0, 1.0, 0.01)
    body = np.column_stack([0 * t, 33.0 * np.ones_like(t), 0 * t])
    push = np.tile([0.0, -2.0, 0.0], (t.size, 1))  # pressing the tool into the body
    summary = {**REGION, "peak_body_force_N": 33.0, "peak_contact_force_N": 31.0,
               "peak_push_force_N": 2.0}  # fmt: skip
    good = {"time": t, "body_force": body, "push_force": push, "contact_force": body + push}
    assert body_contact_check(_run(summary, good)).passed is True
    assert body_contact_check(_run(summary)).passed is True  # the summary alone: 33 <= 31 + 2
    bad = {**good, "contact_force": body}  # the push left out of the total
    assert body_contact_check(_run(summary, bad)).passed is False
    no_push = {**summary, "peak_push_force_N": 0.0}  # 33 N on the body, 31 N in all: no
    assert body_contact_check(_run(no_push)).passed is False


@pytest.mark.slow
def test_link_clamping_fails_as_a_missed_stop():
    # The case: the true force on the hand passes the 35 N threshold, the tool-frame
    # estimate of a link contact stays below it, the arm never stops.
    result = run_scenario(load_scenario("link_clamping"))
    s = result.summary
    assert not s["stopped"] and s["peak_contact_force_N"] > 35.0 > s["peak_estimated_force_N"]
    verdict = assess(runs=[RunEvidence.from_run(result, in_design=False)])
    assert not verdict.passed
    assert any("no missed stop" in c.what and "never stopped" in c.what for c in verdict.failures)


def test_with_the_stop_disabled_the_summary_does_not_say_stopped():
    result = run_scenario(
        load_scenario("clamping", overrides=["safety.stop=false", "safety.stop_threshold=10"])
    )
    s = result.summary
    assert s["stop_latched"] and s["stop_latch_time_s"] is not None  # the latch tripped ...
    assert not s["stopped"] and s["stop_time_s"] is None and not s["stop_enabled"]  # ... only
    assert s["stop_threshold_N"] is None and s["stop_threshold_below_force_limit"] is None


def test_an_aborted_run_is_not_within_the_limit():
    # Pure hydroelastic contact between geometries without hydroelastic properties: Drake
    # refuses the contact surface when the tool first meets the neck.
    result = run_scenario(load_scenario("clamping", overrides=["plant.contact_model=hydroelastic"]))
    s = result.summary
    assert s["failed"] and not s["diverged"] and not s["completed"] and not result.finished
    assert s["within_force_limit"] is None and s["within_body_region_limit"] is None
    assert "hydroelastic" in s["message"]
    verdict = assess(runs=[RunEvidence.from_run(result, in_design=False)])
    assert not verdict.passed and "failed" in verdict.reason()


def test_a_collision_names_one_contact_kind_and_its_limit():
    result = run_scenario(load_scenario("collision"))
    s = result.summary
    assert s["contact_type"] in KIND_WORDS
    assert s["force_limit_source"].startswith(KIND_WORDS[s["contact_type"]] + " limit")
    r = s["body_region_limit_N"]
    assert s["force_limit_N"] == r  # no safety.force_limit: the region's limit of that kind


def test_a_push_into_the_body_makes_the_body_force_the_larger():
    # Clamping with a constant 2 N push along the approach (-y, into the neck): the body force
    # is the contact force plus 2 N at the clamp, as contact = body + push says.
    cfg = load_scenario(
        "clamping",
        overrides=["push.profile=constant", "push.force=[0.0, -2.0, 0.0]", "push.start=0.0",
                   "push.duration=100.0", "safety.stop=false"],
    )  # fmt: skip
    result = run_scenario(cfg)
    s = result.summary
    assert s["peak_body_force_N"] == pytest.approx(s["peak_contact_force_N"] + 2.0, abs=0.05)
    assert body_contact_check(RunEvidence.from_run(result, in_design=False)).passed


@pytest.mark.parametrize("latency, oscillates", [(5, True), (3, False)])
def test_a_run_that_oscillates_at_latency_5_fails_its_oscillation_check(latency, oscillates):
    """From 4 samples of latency beyond the loop's own, the thesis's orientation PD (Kd = 0.4
    sqrt(Kp), eq. 5.10; hrisafe's default is half) makes the wrist ring in free motion; 3
    samples stay still."""
    thesis_kd = THESIS_KD_ORIENTATION_FACTOR * math.sqrt(200.0)  # [N m s/rad] 5.657
    overrides = ["duration=3.0", f"sensing.latency_steps={latency}"]
    cfg = load_scenario(
        "move_to_position", overrides=[*overrides, f"cartesian_pd.kd_orientation={thesis_kd}"]
    )
    result = run_scenario(cfg)
    verdict = assess(runs=[RunEvidence.from_run(result, in_design=False)])
    check = next(c for c in verdict.checks if "sustained oscillation" in c.what)
    assert check.passed is (not oscillates)
    assert verdict.passed is False if oscillates else check.passed
    # Independently of the detector: joint 7's speed over the last second swings by over
    # 0.5 rad/s (half peak to peak) when it oscillates, under the detector's 0.05 when not.
    t = result.log["time"]
    v7 = result.log["robot_state"][t > t[-1] - 1.0, 13]  # [rad/s]
    swing = 0.5 * float(np.ptp(v7))
    assert swing > 0.5 if oscillates else swing < 0.05


def test_a_clamped_person_not_freed_within_a_second_fails_the_freed_check():
    """After the stop on a clamp the body force must fall below 10 % of the limit within 1 s
    (summary freed_time_s, by the rule's definition); a run ending pressed fails; no stop or
    no clamp: not applicable."""
    from hrisafe.analysis.run_checks import freed_check

    base = {"human_mode": "clamping", "stopped": True, "stop_time_s": 5.9, "force_limit_N": 35}
    assert freed_check(_run({**base, "freed_time_s": 0.4})).passed is True
    late = freed_check(_run({**base, "freed_time_s": 1.5}))
    assert late.passed is False and "freed only after 1.5" in late.what
    pressed = freed_check(_run({**base, "freed_time_s": None, "final_body_force_N": 3.7}))
    assert pressed.passed is False and "still pressed" in pressed.what
    assert freed_check(_run({**base, "stopped": False, "freed_time_s": None})) is None
    assert freed_check(_run({**base, "human_mode": "collision", "freed_time_s": None})) is None
    checks = assess(runs=[_run({**base, "freed_time_s": None})]).failures
    assert any("person freed" in c.what for c in checks)
