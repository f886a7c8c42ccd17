"""Injected faults (``faults`` section): each has the effect it claims, on both loop paths, and
the compiled loop and the Python systems run the same faulted run.

Truths: a fault changes nothing before its tick (the run equals the intact one there); from its
tick the estimate is exactly 0 (``zero``) or exactly its value on that tick (``frozen``); a lost
joint's reading is 0 while the others equal the applied torque (exact sensing), so that joint's
residual filters the whole torque the arm applies there (the residual is ID - tau_meas, and ID
equals the applied torque in the nominal world before a contact); over a burst of missed
cycles the applied torque is the command of the tick before the burst.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import VectorLogSink

from hrisafe import codegen
from hrisafe.config import load_scenario
from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.diagrams.faults import fault_tick
from hrisafe.diagrams.station import build_station
from hrisafe.errors import ParameterError

HAVE_COMPILER = codegen.find_compiler() is not None
PATHS = ("off", "on") if HAVE_COMPILER else ("off",)
TOL = 1e-12  # relative to each signal's largest magnitude (as tests/diagrams/test_loop_paths)
#: A lost joint with the stop off: the admittance reference runs off; the two paths' rounding
#: grows with it (measured 1.7e-12); still far below any change of law.
TOL_RUNAWAY = 1e-10
#: A short clamping: the region just ahead of the tool, met at 0.39 s, a 3 N stop.
BASE = [
    "duration=1.2",
    "human.position=[0.447, -0.02, 0.431]",
    "trajectory.start_time=0.1",
    "log_period=0.001",
    "safety.stop_threshold=3.0",
]


def _run(kernels: str, *overrides, log_measured_torque: bool = False):
    cfg = load_scenario("clamping", overrides=[*BASE, *overrides])
    sinks = {}

    def prebuild(builder, station):
        if log_measured_torque:
            lost = next(s for s in builder.GetSystems() if s.get_name() == "lost_torque_signal")
            sink = builder.AddSystem(VectorLogSink(7, cfg.log_period))
            builder.Connect(lost.get_output_port(), sink.get_input_port())
            sinks["measured_torque"] = sink

    station = build_station(cfg, kernels=kernels, prebuild=prebuild)
    sim = Simulator(station.diagram)
    sim.Initialize()
    sim.AdvanceTo(cfg.duration)
    context = sim.get_context()
    logs = {k: s.FindLog(context).data().T for k, s in station.loggers.items()}
    logs.update({k: s.FindLog(context).data().T for k, s in sinks.items()})
    logs["time"] = station.loggers["stop"].FindLog(context).sample_times()
    return logs


def _same(reference: dict, other: dict, tol: float = TOL) -> None:
    assert reference.keys() == other.keys()
    for key, ref in reference.items():
        scale = max(1.0, float(np.abs(ref).max()))
        np.testing.assert_allclose(other[key], ref, atol=tol * scale, rtol=0, err_msg=key)


@pytest.fixture(scope="module")
def intact():
    return {mode: _run(mode) for mode in PATHS}


def test_the_intact_run_trips_the_stop(intact):
    """The reference the faults are measured against: the 3 N stop trips on the contact."""
    for logs in intact.values():
        assert logs["stop"].max() == 1.0


@pytest.mark.parametrize("start", [0.0, 0.35])
def test_a_zero_estimate_reads_zero_and_never_stops(intact, start):
    fault = ("faults.estimate=zero", f"faults.start_time={start}")
    runs = {mode: _run(mode, *fault) for mode in PATHS}
    for mode, logs in runs.items():
        t = logs["time"]
        on = t >= start - 1e-9
        assert np.all(logs["estimated_force"][on] == 0.0)
        assert logs["stop"].max() == 0.0  # the stop never trips
        before = ~on
        np.testing.assert_array_equal(
            logs["estimated_force"][before], intact[mode]["estimated_force"][before]
        )
        # the filter gets no force, so the arm presses on: more force than the intact run
        assert np.abs(logs["body_force"]).max() > np.abs(intact[mode]["body_force"]).max()
    if len(runs) == 2:
        _same(runs["off"], runs["on"])


def test_a_frozen_estimate_keeps_its_value_on_the_fault_tick(intact):
    start = 0.4  # [s] just after the contact's onset: a non-zero value to freeze
    fault = ("faults.estimate=frozen", f"faults.start_time={start}")
    runs = {mode: _run(mode, *fault) for mode in PATHS}
    for mode, logs in runs.items():
        t = logs["time"]
        k = int(np.argmax(t >= start - 1e-9))
        frozen = intact[mode]["estimated_force"][k]  # the intact estimate on the fault's tick
        assert np.linalg.norm(frozen) > 0.1  # [N] the contact has begun
        np.testing.assert_array_equal(logs["estimated_force"][k:], np.tile(frozen, (t.size - k, 1)))
        np.testing.assert_array_equal(
            logs["estimated_force"][:k], intact[mode]["estimated_force"][:k]
        )
        assert np.linalg.norm(frozen) < 3.0 and logs["stop"].max() == 0.0  # frozen below 3 N
    if len(runs) == 2:  # the frozen force drives the filter on into the contact: the paths'
        _same(runs["off"], runs["on"], TOL_RUNAWAY)  # rounding grows to 4e-11 (measured)


@pytest.mark.parametrize("joint", [2, 6])
def test_a_lost_joint_reads_zero_and_its_residual_takes_the_whole_torque(intact, joint):
    start = 0.3  # [s] before the contact (0.39 s), the arm moving
    runs = {
        mode: _run(
            mode,
            f"faults.lost_joint={joint}",
            f"faults.start_time={start}",
            "safety.stop=false",
            log_measured_torque=True,
        )
        for mode in PATHS
    }
    j = joint - 1
    for logs in runs.values():
        t = logs["time"]
        on = t >= start - 1e-9
        sensed, applied = logs["measured_torque"], logs["joint_torque"]
        assert np.all(sensed[on, j] == 0.0)
        assert np.abs(applied[on, j]).max() > 0.05  # [N m] the joint does carry a torque
        others = np.arange(7) != j
        np.testing.assert_array_equal(sensed[:, others], applied[:, others])
        np.testing.assert_array_equal(sensed[~on, j], applied[~on, j])
        # Before the contact the nominal world's residual is exact (the others stay at
        # rounding), so the joint's unfiltered residual is the torque its sensor missed: the
        # filter r_k = (1 - alpha) r_(k-1) + alpha tau, tau the applied torque the held pair
        # carries (logged two samples back: the log shows the state before each tick).
        alpha = 1.0 - np.exp(-200.0 * CONTROL_PERIOD)  # estimator.gain 200 [1/s]
        k = np.flatnonzero((t > start + 0.01) & (t < 0.38))
        r = logs["estimated_joint_torque"]
        missed = (r[k, j] - (1.0 - alpha) * r[k - 1, j]) / alpha
        np.testing.assert_allclose(missed, applied[k - 2, j], rtol=0, atol=1e-9)
        assert np.abs(r[k][:, others]).max() < 1e-9  # [N m]
    if len(runs) == 2:  # the missing torque reads as a push: the filter runs off (1.3 m), and
        _same(runs["off"], runs["on"], TOL_RUNAWAY)  # the paths' rounding grows with it


@pytest.mark.parametrize("start", [0.0, 0.4])
def test_missed_cycles_hold_the_torque_over_the_burst(intact, start):
    count = 20
    runs = {
        mode: _run(mode, f"faults.missed_cycles={count}", f"faults.start_time={start}")
        for mode in PATHS
    }
    k0 = fault_tick(start, CONTROL_PERIOD)
    for mode, logs in runs.items():
        t, tau = logs["time"], logs["joint_torque"]
        assert np.allclose(np.diff(t), CONTROL_PERIOD)  # one log sample per tick
        k = int(np.argmax(t >= start - 1e-9))
        assert k == k0
        # the command received before the burst (from tick 0: the one the loop starts with)
        last = tau[k - 1] if k > 0 else tau[0]
        np.testing.assert_array_equal(tau[k : k + count], np.tile(last, (count, 1)))
        assert np.abs(tau[k + count] - last).max() > 1e-6  # the commands arrive again
        np.testing.assert_array_equal(tau[:k], intact[mode]["joint_torque"][:k])
    if len(runs) == 2:
        _same(runs["off"], runs["on"])


def test_missed_cycles_at_a_2ms_period_count_its_ticks():
    """At controller.period 2 ms a burst of 20 cycles holds the torque for 20 of its ticks
    (40 ms), on both paths alike."""
    period, count, start = 0.002, 20, 0.4
    fault = (f"controller.period={period}", f"log_period={period}")
    fault += (f"faults.missed_cycles={count}", f"faults.start_time={start}")
    runs = {mode: _run(mode, *fault) for mode in PATHS}
    k0 = fault_tick(start, period)
    for logs in runs.values():
        t, tau = logs["time"], logs["joint_torque"]
        assert np.allclose(np.diff(t), period)  # one log sample per tick
        assert int(np.argmax(t >= start - 1e-9)) == k0 == 200
        np.testing.assert_array_equal(tau[k0 : k0 + count], np.tile(tau[k0 - 1], (count, 1)))
        assert np.abs(tau[k0 + count] - tau[k0 - 1]).max() > 1e-6
    if len(runs) == 2:
        _same(runs["off"], runs["on"])


def test_the_joint_task_refuses_a_fault():
    with pytest.raises(ParameterError, match="faults"):
        load_scenario("joint6_admittance", overrides=["faults.estimate=zero"])


def test_fault_tick_rounds_up_to_the_next_tick():
    assert fault_tick(0.0, 1e-3) == 0
    assert fault_tick(0.9, 1e-3) == 900  # 0.9 / 1e-3 is 900.0000000000001 in floating point
    assert fault_tick(0.9004, 1e-3) == 901
