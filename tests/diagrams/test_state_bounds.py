"""The physical bounds of a run (hrisafe.diagrams.state_bounds) and the monitor that ends it.

Truths: the bounds are the cited numbers (Kinova's reach and speed, the model file's joint
limits); a state placed beyond one is caught at the first check, named, and dated; a coupled
loop driven past the edge :mod:`hrisafe.optimization.model.loop_stability` predicts (the filter
alone
stable: K h^2 << 4 M) leaves a bound and is reported as diverged.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from hrisafe.config import load_scenario
from hrisafe.config.sections import MAX_TOOL_SPEED, SHOULDER_POINT
from hrisafe.diagrams import state_bounds as sb
from hrisafe.diagrams.simulate import run_scenario, simulate_station, summarize
from hrisafe.diagrams.station import build_station
from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import MAX_REACH, VELOCITY_LIMITS
from hrisafe.systems.robot_sample import SAMPLE


def _station(name="move_to_position", *overrides):
    return build_station(load_scenario(name, overrides=["duration=0.2", *overrides]))


def test_bounds_are_the_cited_numbers():
    assert sb.TOOL_SPEED_BOUND == pytest.approx(4 * 0.5) and MAX_TOOL_SPEED == 0.5
    assert sb.COMMAND_REACH == pytest.approx(0.902 + 0.1) and MAX_REACH == 0.902
    bounds = {(b.signal, b.what): b for b in sb.station_bounds(_station("clamping"))}
    speed = bounds[("robot_state", "joint speed")]
    np.testing.assert_allclose(speed.upper, 3 * VELOCITY_LIMITS)
    np.testing.assert_allclose(speed.upper[:4], 3 * np.deg2rad(80.0), rtol=1e-4)  # ros2_kortex
    reach = bounds[("admittance_position", "commanded position's distance from the shoulder")]
    np.testing.assert_allclose(reach.centre, SHOULDER_POINT)
    assert {"robot_sample", "admittance_velocity", "estimated_force", "human_state"} <= {
        b.signal for b in bounds.values()
    }


def _gathered(station):
    """A gathered vector inside every bound: the start's state, at rest."""
    bounded = station.bounded
    v = np.zeros(bounded.system.get_output_port(0).size())
    off = bounded.offsets
    v[off["robot_state"] : off["robot_state"] + 7] = station.q0
    v[off["admittance_position"] : off["admittance_position"] + 3] = station.start_position
    return v


@pytest.mark.parametrize(
    ("entry", "value", "what"),
    [
        (("robot_sample", SAMPLE.V_WE.start + 4), 2.5, "tool speed"),
        (("robot_state", 7 + 4), 3.8, "joint speed"),  # joint 5: limit 1.2218 rad/s x 3
        (("admittance_position", 0), 5.0, "commanded position's distance from the shoulder"),
        (("admittance_velocity", 2), -3.0, "commanded speed"),
        (("estimated_force", 1), 2e4, "estimated contact force"),
        (("estimated_force", 1), np.nan, "estimated contact force"),
        (("robot_state", 1), np.inf, "joint position"),
    ],
)
def test_each_bound_is_named_when_left(entry, value, what):
    station = _station()
    monitor = sb.BoundMonitor(station.bounded, station.diagram.CreateDefaultContext())
    inside = _gathered(station)
    assert monitor.check(inside) is None  # the start is within every bound
    v = inside.copy()
    v[station.bounded.offsets[entry[0]] + entry[1]] = value
    violation = monitor.check(v, time_s=1.25)
    assert violation is not None and violation.what.startswith(what.split(" of ")[0])
    assert violation.signal == entry[0] and violation.time_s == 1.25
    assert violation.signal in violation.sentence() and "1.250 s" in violation.sentence()


def test_a_state_beyond_its_bound_ends_the_run_at_once():
    # A faked state: joint 4 (limit +-2.57 rad, the model file) starts 0.2 rad past its limit.
    station = _station()
    q = station.q0.copy()
    q[3] = -2.57 - 0.2
    station.plant.SetDefaultPositions(station.gen3.model_instance, q)
    log, info = simulate_station(station)
    assert info["diverged"] and not info["failed"]
    assert info["divergence"]["what"] == "joint position of joint_4"
    assert info["divergence"]["time_s"] == 0.0 and info["sim_time_s"] == 0.0
    s = summarize(station, log, info)
    assert s["within_force_limit"] is None and not s["completed"]


def test_a_loop_past_its_stable_edge_is_caught_as_diverged():
    # B 25 N s/m, pressed into the clamping region along x at K = 13.1 kN/m: half the coupled
    # loop's lower stable edge (26.2 kN/m, loop_check.predicted_limit); the filter alone is
    # stable there (K h^2 = 0.013 << 4 M = 8), so the run diverges through the loop, below
    # every validation bound.
    from hrisafe.optimization.model import loop_check as lc

    cfg = lc.stability_config(13090.0, 25.0, "clamping", "x")
    r = run_scenario(cfg)
    s = r.summary
    assert s["diverged"] and not s["completed"] and s["divergence"] is not None
    assert s["sim_time_s"] < cfg.duration
    assert s["divergence"]["what"] in s["message"]
    assert s["within_force_limit"] is None and s["within_body_region_limit"] is None
    # The run ends at the step a check after every step finds: a Simulator monitor here that
    # reads the gathered port itself and stops at the first step outside a bound.
    station = build_station(cfg)
    simulator = Simulator(station.diagram)
    root = simulator.get_mutable_context()
    port = station.bounded.system.get_output_port(0)
    per_step = sb.BoundMonitor(station.bounded, root)
    found = []

    def check_step(context):
        v = port.Eval(station.bounded.system.GetMyContextFromRoot(context))
        violation = per_step.check(v, context.get_time())
        if violation is None:
            return EventStatus.DidNothing()
        found.append(violation)
        return EventStatus.ReachedTermination(None, violation.sentence())

    simulator.set_monitor(check_step)
    simulator.Initialize()
    simulator.AdvanceTo(cfg.duration)
    assert found and root.get_time() == s["sim_time_s"] == found[0].time_s
    assert found[0].to_dict() == s["divergence"]
    assert r.log["time"][-1] <= s["sim_time_s"] < r.log["time"][-1] + cfg.log_period


def test_absurd_admittance_gains_are_refused_naming_the_key():
    with pytest.raises(ParameterError, match=r"admittance\.stiffness must be <= 1e\+09"):
        load_scenario("clamping", overrides=["admittance.stiffness=1e300"])
    load_scenario("clamping", overrides=["admittance.stiffness=1e9"])  # the bound itself


def test_a_scan_reads_the_steps_since_the_last_and_drops_them():
    # Every 1 ms step (and the initialisation) is recorded; a scan reads them and drops them,
    # so a run holds at most one check's steps.
    station = _station()
    simulator = Simulator(station.diagram)
    root = simulator.get_mutable_context()
    monitor = sb.BoundMonitor(station.bounded, root)
    simulator.Initialize()
    simulator.AdvanceTo(0.1)
    log = station.bounded.sink.FindLog(root)
    assert log.num_samples() == 101 and log.sample_times()[-1] == pytest.approx(0.1)
    assert monitor.scan() is None and log.num_samples() == 0
    simulator.AdvanceTo(0.15)
    assert log.num_samples() == 50 and log.sample_times()[0] == pytest.approx(0.101)
