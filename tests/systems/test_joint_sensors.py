"""The joint sensors against hand-computed readings: bias and quantization, dropped samples
holding the last reading, counter-based reproducibility, and the latency line's shift."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.diagrams.sensing import delay_line, linear_reading
from hrisafe.errors import ParameterError
from hrisafe.systems.joint_sensors import SampledSignalSensor, dropped_ticks

DT = 1e-3  # [s]


def _run(system_factory, ticks: int = 40):
    """Feed u_k = [k, -2k] (a ramp sampled at the ticks) through a system; log it at the ticks."""
    builder = DiagramBuilder()
    times = np.arange(ticks + 1) * DT
    ramp = PiecewisePolynomial.FirstOrderHold(times, np.vstack([times / DT, -2 * times / DT]))
    source = builder.AddSystem(TrajectorySource(ramp))
    system = builder.AddSystem(system_factory())
    log = builder.AddSystem(VectorLogSink(2, DT))
    builder.Connect(source.get_output_port(), system.get_input_port())
    builder.Connect(system.get_output_port(), log.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo((ticks - 1) * DT + DT / 2)
    return log.FindLog(sim.get_context()).data().T  # (ticks, 2)


def test_bias_and_resolution_give_the_rounded_reading():
    y = _run(lambda: SampledSignalSensor(2, bias=[0.3, 0.0], resolution=[1.0, 4.0]))
    k = np.arange(y.shape[0])
    np.testing.assert_array_equal(y[:, 0], np.round(k + 0.3))
    np.testing.assert_array_equal(y[:, 1], 4.0 * np.round(-2 * k / 4.0))


def test_the_gain_scales_the_true_signal_before_the_bias():
    # y_k = s u_k + b, per entry: [1.02 k + 0.1, -2 (0.97) k - 0.2].
    y = _run(lambda: SampledSignalSensor(2, scale=[1.02, 0.97], bias=[0.1, -0.2]))
    k = np.arange(y.shape[0])
    np.testing.assert_allclose(y[:, 0], 1.02 * k + 0.1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(y[:, 1], 0.97 * (-2 * k) - 0.2, rtol=0, atol=1e-12)


def test_a_torque_gain_outside_its_bounds_names_the_key():
    from hrisafe.config import load_scenario

    with pytest.raises(ParameterError, match=r"sensing.torque_scale must be <= 1.5; got"):
        load_scenario("clamping", overrides=["sensing.torque_scale=[1,1,1,1,1,1,1.6]"])
    with pytest.raises(ParameterError, match=r"sensing.torque_scale must .*length 7"):
        load_scenario("clamping", overrides=["sensing.torque_scale=[1,1]"])


def test_dropped_samples_hold_the_last_reading():
    seed, rate = 3, 0.3
    y = _run(lambda: SampledSignalSensor(2, drop_rate=rate, seed=seed))
    dropped = dropped_ticks(seed, rate)
    expected = []
    last = None
    for k in range(y.shape[0]):
        last = float(k) if last is None or not dropped(k) else last
        expected.append(last)
    assert 3 <= sum(dropped(k) for k in range(1, y.shape[0])) <= 25  # some, not all, dropped
    np.testing.assert_array_equal(y[:, 0], expected)


def test_noise_depends_only_on_seed_and_tick():
    a = _run(lambda: SampledSignalSensor(2, noise_std=0.5, seed=7))
    b = _run(lambda: SampledSignalSensor(2, noise_std=0.5, seed=7), ticks=20)
    c = _run(lambda: SampledSignalSensor(2, noise_std=0.5, seed=8), ticks=20)
    np.testing.assert_array_equal(a[:20], b)
    assert not np.allclose(b, c)
    k = np.arange(a.shape[0])
    noise = a - np.column_stack([k, -2 * k])
    assert 0.3 < noise.std() < 0.7


def test_noise_statistics_are_white_gaussian_of_the_stated_std():
    # Read the sensor at given ticks (the context's time) with a zero signal: y_k = n_k.
    sigma, ticks = 0.5, 6000
    sensor = SampledSignalSensor(7, noise_std=sigma, seed=7, time_step=DT)
    context = sensor.CreateDefaultContext()
    sensor.get_signal_input_port().FixValue(context, np.zeros(7))

    def reading(system, ctx, k):
        ctx.SetTime(k * DT)
        return system.get_measured_output_port().Eval(ctx).copy()

    n = np.array([reading(sensor, context, k) for k in range(ticks)])
    # 42,000 draws: the mean within 5 standard errors, the std within 2 % (~6 standard errors).
    assert abs(n.mean()) < 5 * sigma / np.sqrt(n.size)
    assert n.std() == pytest.approx(sigma, rel=0.02)
    # Consecutive ticks uncorrelated (white): |rho_1| within 5 standard errors of 0.
    rho = np.mean(n[1:] * n[:-1]) / n.var()
    assert abs(rho) < 5 / np.sqrt(n.size)
    # Tick 4321's draw is the same in a fresh sensor that read nothing before it.
    fresh = SampledSignalSensor(7, noise_std=sigma, seed=7, time_step=DT)
    fresh_context = fresh.CreateDefaultContext()
    fresh.get_signal_input_port().FixValue(fresh_context, np.zeros(7))
    np.testing.assert_array_equal(reading(fresh, fresh_context, 4321), n[4321])


def test_delay_line_shifts_by_whole_samples_and_starts_at_its_seed():
    y = _run(lambda: delay_line(np.array([9.0, 9.0]), 3, DT))
    np.testing.assert_array_equal(y[:3, 0], [9.0, 9.0, 9.0])
    np.testing.assert_array_equal(y[3:, 0], np.arange(y.shape[0] - 3))


def test_bad_sensor_arguments_name_the_parameter():
    with pytest.raises(ParameterError, match="drop_rate"):
        SampledSignalSensor(2, drop_rate=0.7)
    with pytest.raises(ParameterError, match="resolution"):
        SampledSignalSensor(2, resolution=-1.0)


@pytest.mark.parametrize(
    "sensor",
    [
        {"noise_std": [0.3, 0.05], "scale": [1.02, 0.97], "bias": [0.1, -0.2]},
        {"noise_std": 0.0, "scale": 1.0, "bias": [0.4, 0.0]},
        {"noise_std": 0.2, "scale": [1.0, 1.01], "bias": 0.0},
    ],
)
def test_the_linear_reading_in_cpp_is_the_sensor_reading_bit_for_bit(sensor):
    # linear_reading (C++ Gain, bias, noise table, Adder) against SampledSignalSensor on one
    # ramp, every tick across a block of draws' boundary (tick 1024), seed 11.
    ticks, seed = 1500, 11
    builder = DiagramBuilder()
    times = np.arange(ticks + 1) * DT
    ramp = PiecewisePolynomial.FirstOrderHold(times, np.vstack([times / DT, -2 * times / DT]))
    source = builder.AddSystem(TrajectorySource(ramp)).get_output_port()
    python = builder.AddSystem(SampledSignalSensor(2, seed=seed, time_step=DT, **sensor))
    builder.Connect(source, python.get_signal_input_port())
    cpp = linear_reading(
        builder, source, name="t", sensor=sensor, seed=seed, time_step=DT, ticks=ticks + 2
    )
    logs = []
    for port in (python.get_measured_output_port(), cpp):
        logs.append(builder.AddSystem(VectorLogSink(2, DT)))
        builder.Connect(port, logs[-1].get_input_port())
    sim = Simulator(builder.Build())
    sim.AdvanceTo((ticks - 1) * DT + DT / 2)
    a, b = (log.FindLog(sim.get_context()).data() for log in logs)
    assert a.shape == (2, ticks)
    np.testing.assert_array_equal(a, b)
    if not np.any(sensor["noise_std"]):  # by hand: y_k = u_k + b (the ramp's k within 1e-9)
        np.testing.assert_allclose(a[0], np.arange(ticks) + 0.4, rtol=0, atol=1e-9)
