"""The link reactions in the loop: the residual stop, the null-space yield, both loop paths."""

import numpy as np
import pytest

from hrisafe import codegen
from hrisafe.analysis.link_reactions import compare_reactions
from hrisafe.config import load_scenario
from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.diagrams.simulate import run_scenario, simulate_station, summarize
from hrisafe.diagrams.station import build_station

#: The default design's admittance (docs/design.md) and the tool stop off: the link alone.
STIFF = ["admittance.stiffness=3955.4", "admittance.damping=124.52", "safety.stop=false"]
#: Thresholds the clamp does not reach in the first 3.5 s (the yield alone acts).
HIGH = "reaction.joint_threshold=[30,30,30,30,8,8,8]"


def _run(*overrides, kernels=None):
    cfg = load_scenario("link_clamping", overrides=[*STIFF, *overrides])
    if kernels is None:
        return run_scenario(cfg)
    station = build_station(cfg, kernels=kernels)
    log, info = simulate_station(station)
    return summarize(station, log, info), log


def test_the_residual_stop_latches_when_a_joint_passes_its_threshold():
    r = _run("duration=3.0", "reaction.mode=stop")
    log, cfg = r.log, r.config
    over = np.any(np.abs(log["estimated_joint_torque"]) > cfg.reaction.joint_threshold, axis=1)
    assert over.any()
    crossing = float(log["time"][over.argmax()])  # [s] first logged sample past a threshold
    stop = r.summary["stop_time_s"]
    # The latch reads the residual of the tick it updates on; a log sample shows the value
    # just before the updates at its time: within one log period and one tick.
    assert crossing - CONTROL_PERIOD <= stop <= crossing + cfg.log_period + CONTROL_PERIOD
    assert np.array_equal(log["link_stop"], log["stop"])  # the tool stop is off: this one
    # Held after the stop: the flange does not move on.
    i = int(np.searchsorted(log["time"], stop + 0.2))
    assert np.linalg.norm(log["actual_position"][-1] - log["actual_position"][i]) < 1e-3


def test_the_yield_unloads_the_link_while_the_tool_keeps_its_task():
    none = _run("duration=3.5", HIGH)
    yielding = _run("duration=3.5", HIGH, "reaction.mode=yield_then_stop")
    assert yielding.summary["stop_time_s"] is None  # the thresholds are not reached
    assert yielding.summary["peak_body_force_N"] < 0.7 * none.summary["peak_body_force_N"]
    assert yielding.summary["max_tracking_error_m"] <= none.summary["max_tracking_error_m"]
    tau = yielding.log["yield_torque"]
    assert np.abs(tau).max() > 1.0  # [N m] it acted
    assert np.abs(tau[yielding.log["time"] < 1.0]).max() == 0.0  # not before the contact


@pytest.mark.skipif(codegen.find_compiler() is None, reason="no C compiler on PATH")
def test_both_loop_paths_react_alike():
    overrides = ("duration=2.3", "reaction.mode=yield_then_stop")
    python = _run(*overrides, kernels="off")[1]
    kernel = _run(*overrides, kernels="on")[1]
    assert python.keys() == kernel.keys()
    for key, ref in python.items():
        scale = max(1.0, float(np.abs(ref).max()))
        # Rounding grows through the SAP contact's onset (as in test_loop_paths' full contact
        # runs): 1e-10 of each signal's scale, against ~2e-12 relative seen here.
        np.testing.assert_allclose(kernel[key], ref, atol=1e-10 * scale, rtol=0, err_msg=key)
    assert np.abs(kernel["yield_torque"]).max() > 0.1 and kernel["link_stop"].max() == 1.0


@pytest.mark.slow
def test_three_reactions_on_one_clamp():
    cfg = load_scenario("link_clamping", overrides=STIFF)
    rows = {r.reaction: r for r in compare_reactions(cfg)}
    none, stop, yielding = rows["none"], rows["stop"], rows["yield_then_stop"]
    assert none.peak_force_N > none.force_limit_N and none.verdict == "FAIL"
    assert stop.peak_force_N < stop.force_limit_N and stop.verdict == "PASS"
    assert yielding.peak_force_N <= stop.peak_force_N and yielding.verdict == "PASS"
    assert yielding.stop_time_s >= stop.stop_time_s  # the yield puts the stop off
    assert {r.isolated_part for r in rows.values()} == {"forearm_link"}
