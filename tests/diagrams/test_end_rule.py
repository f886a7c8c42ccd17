"""The end rule (hrisafe.diagrams.end_rule) against the full run it shortens: an early-ended run
is the full run's log cut short, with the same peak body force and the same verdict."""

import dataclasses as dc
import math

import numpy as np
import pytest

from hrisafe.analysis.assessment import RunEvidence, assess
from hrisafe.config import load_scenario
from hrisafe.config.layers import builtin_scenarios
from hrisafe.diagrams.end_rule import inputs_end, motion_end
from hrisafe.diagrams.simulate import run_scenario


def _verdict(result) -> str:
    return assess(runs=[RunEvidence.from_run(result, in_design=False)]).verdict


def _pair(cfg):
    full = run_scenario(dc.replace(cfg, end_when_decided=False))
    early = run_scenario(dc.replace(cfg, end_when_decided=True))
    return full, early


def _same_outcome(full, early) -> None:
    """The early run is a prefix of the full one, and says the same about the person."""
    n = early.log["time"].size
    assert 0 < n <= full.log["time"].size
    for name, values in early.log.items():
        np.testing.assert_array_equal(values, full.log[name][:n], err_msg=name)
    f, e = full.summary, early.summary
    assert e.get("peak_body_force_N") == f.get("peak_body_force_N")  # None without a body
    assert e["stopped"] == f["stopped"] and e["stop_time_s"] == f["stop_time_s"]
    assert e["within_force_limit"] == f["within_force_limit"]
    # At rest the tool creeps less than the 1 mm settling band: its largest error may still grow.
    assert abs(e["max_tracking_error_m"] - f["max_tracking_error_m"]) < 1e-3
    assert e["sustained_oscillation"] == f["sustained_oscillation"]
    assert _verdict(early) == _verdict(full)
    if f["settling_time_s"] is not None:  # at rest: within the 1 mm settling band, for good
        assert np.linalg.norm(np.subtract(e["final_position_m"], f["final_position_m"])) < 1e-3


def test_input_and_motion_ends_by_hand():
    cfg = load_scenario("clamping")  # 0.254 m at 3 cm/s from 0.5 s
    assert motion_end(cfg) == pytest.approx(0.5 + 0.254 / 0.03)
    assert inputs_end(cfg) == 0.0  # no push, no fault
    push = load_scenario("static_push")  # an impulse from 0.5 s, 0.2 s wide
    assert inputs_end(push) == pytest.approx(0.7)
    faulted = dc.replace(cfg, faults=dc.replace(cfg.faults, missed_cycles=20, start_time=2.0))
    assert inputs_end(faulted) == pytest.approx(2.0 + 20 * cfg.controller.period)
    assert inputs_end(load_scenario("region_switch")) == math.inf  # perception: never early
    assert inputs_end(load_scenario("joint6_admittance")) == math.inf  # joint task: never


def test_a_short_clamp_ends_early_with_the_full_runs_outcome():
    cfg = load_scenario("clamping")
    short = dc.replace(
        cfg,
        duration=5.0,
        trajectory=dc.replace(cfg.trajectory, goal=[0.447, -0.06, 0.431]),
        human=dc.replace(cfg.human, position=[0.447, -0.04, 0.431]),
    )
    full, early = _pair(short)
    assert full.summary["peak_body_force_N"] > 1.0  # the tool pressed the person
    assert early.summary["ended_early"] is not None
    assert early.summary["sim_time_s"] < short.duration - 0.5
    assert full.summary["ended_early"] is None and full.summary["sim_time_s"] == 5.0
    _same_outcome(full, early)


@pytest.mark.slow
@pytest.mark.parametrize("name", builtin_scenarios())
def test_every_builtin_scenario_ends_with_the_full_runs_outcome(name):
    full, early = _pair(load_scenario(name))
    _same_outcome(full, early)
