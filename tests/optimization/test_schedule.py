"""Gain schedule: per-region designs within each region's own limits, ISO/TS 15066's
not-permitted regions listed with their reason and a protective stop, fallback gains that keep
every region's limits (re-simulated here on the reduced model against each region's Table A.2
limits), and a verdict that fails when the fallback or the switching certificate does."""

import copy

import pytest

from hrisafe.analysis.assessment import assess
from hrisafe.models.body_regions import load_region
from hrisafe.optimization.design import design_problem as dp
from hrisafe.optimization.design.design_problem import rest_position
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.optimization.schedule import schedule as sc
from hrisafe.optimization.schedule.schedule_io import schedule_record

REGIONS = ("hand_finger", "lower_arm_wrist", "chest", "face")


@pytest.fixture(scope="module")
def schedule():
    return sc.design_schedule(REGIONS, "iso_ts_15066")


def test_entries_follow_the_table(schedule):
    assert schedule.region_names == ["hand_fingers", "lower_arm_wrist", "chest", "face"]
    face = schedule.entry("face")
    assert face.status == sc.NOT_PERMITTED and face.action == sc.PROTECTIVE_STOP
    assert "permits no transient contact" in face.reason and face.design is None
    for e in schedule.designed:
        r = load_region(e.region, "iso_ts_15066")  # Table A.2
        d = e.design
        assert d.stop_threshold < r.quasi_static_force
        assert d.peak_force_clamping <= r.quasi_static_force
        assert d.peak_force_collision <= r.transient_force
        assert e.record["assessment"]["passed"]
    # The forearm's and the hand's limits (160 N, 140 N) are above what the arm presses with
    # (~65.6 N along the motion): the threshold of both is the reachable one, under that press
    # less the estimate's error (issue 18: a threshold the arm cannot reach is never returned).
    for name in ("lower_arm_wrist", "hand_fingers"):
        d = schedule.entry(name).design
        problem = dp.make_problem(d.spec)
        reach = problem.reachable_threshold()
        assert reach < problem.capacity - problem.robust.bias_axis
        assert d.stop_threshold == pytest.approx(reach, rel=1e-6)


def test_fallback_keeps_every_region_limit(schedule):
    c = schedule.conservative
    assert c.safe_for_all
    fallback = schedule.entry(c.region).design
    for e in schedule.designed:
        r = load_region(e.region, "iso_ts_15066")
        loop = rm.LoopParams(
            mass=fallback.mass,
            damping=fallback.damping,
            stiffness=fallback.stiffness,
            human_stiffness=r.spring_constant,
            human_mass=r.effective_mass,
            stop_threshold=fallback.stop_threshold,
        )
        clamp = rm.simulate(loop, "clamping", 0.0)
        coll = rm.simulate(loop, "collision", rest_position(loop) + 0.5 * rm.PATH_LENGTH)
        assert clamp.peak_force <= r.quasi_static_force
        assert coll.peak_force <= r.transient_force


def test_schedule_verdict(schedule):
    record = schedule_record(schedule)
    assert record["assessment"]["passed"], record["assessment"]["reason"]
    assert record["switching"]["holds"]
    broken = copy.deepcopy(record)
    broken["switching"]["holds"] = False
    assert not assess(broken).passed
    unsafe = copy.deepcopy(record)
    unsafe["conservative"]["safe_for_all"] = False
    assert not assess(unsafe).passed
    failing = copy.deepcopy(record)
    failing["regions"][0]["record"]["stop_threshold_N"] = 200.0  # above the hand's 140 N
    verdict = assess(failing)
    assert not verdict.passed and "hand_fingers" in verdict.reason()


def test_no_region_designed_fails():
    s = sc.design_schedule(["face", "neck"], "iso_ts_15066")
    assert not s.designed and s.switching is None
    assert not assess(schedule_record(s)).passed  # nothing applicable was checked
