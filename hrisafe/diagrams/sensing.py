"""Between the world and the controllers: what the arm measures, and the friction it does not.

The controllers and the estimator see only measured signals:

* the joint state [q; v] the controllers read is the plant's state through
  :func:`measured_signal`: a delay line of ``sensing.latency_steps`` samples (a C++
  ``LinearSystem`` shift register, seeded with the initial state) and, when the encoders are
  imperfect or samples are dropped, a :class:`~hrisafe.systems.joint_sensors.SampledSignalSensor`
  (position quantized to ``encoder_resolution``; velocity as the drive reports it);
* the joint torque the estimator reads is the torque applied to the arm through the same delay
  line (so each measured torque stays paired with the measured state it was applied from) and a
  sensor with the torque sensors' gain, bias, noise and resolution: without quantization or
  drops, the same reading as C++ systems (:func:`linear_reading`).

Where the torque is measured: at the actuator's output, before the joint friction. Friction
(:class:`~hrisafe.models.world.WorldConfig`) therefore reaches neither the reading nor the
estimator's nominal model, and shows up in the estimate as an external torque, as it does on an
arm whose friction model is imperfect. :func:`add_joint_friction` applies it to the plant as a
C++ ``SymbolicVectorSystem`` on the true state.

With the ideal sensing and world (the defaults) none of these systems is added.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import MakeVectorVariable, tanh
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Gain,
    LinearSystem,
    SymbolicVectorSystem,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.models.gen3 import NUM_JOINTS, Gen3
from hrisafe.models.sensing import SensingConfig
from hrisafe.models.world import WorldConfig
from hrisafe.systems.joint_sensors import SampledSignalSensor, noise_table


def delay_line(initial: np.ndarray, steps: int, time_step: float) -> LinearSystem:
    """A discrete shift register: y_k = u_{k - steps}, seeded with ``initial`` before any sample.

    State [u_{k-1}; ...; u_{k-steps}] (``steps`` >= 1), output its last block; a C++ system.
    """
    x0 = np.asarray(initial, dtype=float)
    m = x0.size
    n = m * steps
    A = np.zeros((n, n))
    A[m:, :-m] = np.eye(n - m)
    B = np.zeros((n, m))
    B[:m, :] = np.eye(m)
    C = np.zeros((m, n))
    C[:, n - m :] = np.eye(m)
    system = LinearSystem(A, B, C, np.zeros((m, m)), time_step)
    system.configure_default_state(np.tile(x0, steps))
    return system


def measured_signal(
    builder: DiagramBuilder,
    port: OutputPort,
    *,
    name: str,
    initial: np.ndarray,
    sensing: SensingConfig,
    sensor: dict | None,
    seed: int,
    time_step: float,
    ticks: int,
) -> OutputPort:
    """``port`` as measured: delayed by ``sensing.latency_steps``, then corrupted by a sensor.

    A reading without quantization or dropped samples is :func:`linear_reading` (C++ systems);
    any other is a :class:`SampledSignalSensor`. Both give the same numbers.

    Args:
        name: prefix of the added systems' names (``<name>_latency``, ``<name>_sensor``).
        initial: the signal's value before the first sample (what the delay line holds).
        sensor: keyword arguments of :class:`SampledSignalSensor` (noise, scale, bias,
            resolution) or ``None`` for an exact reading; the drop rate comes from ``sensing``.
        ticks: samples the run reads, from tick 0 (:func:`linear_reading`'s noise table).

    Returns:
        The measured signal's port (``port`` itself when the measurement is exact).
    """
    out = port
    if sensing.latency_steps > 0:
        line = builder.AddNamedSystem(
            f"{name}_latency", delay_line(initial, sensing.latency_steps, time_step)
        )
        builder.Connect(out, line.get_input_port())
        out = line.get_output_port()
    linear = sensor is not None and not np.any(sensor.get("resolution", 0.0))
    if linear and sensing.drop_rate == 0.0:
        return linear_reading(
            builder, out, name=name, sensor=sensor, seed=seed, time_step=time_step, ticks=ticks
        )
    if sensor is not None or sensing.drop_rate > 0.0:
        system = builder.AddNamedSystem(
            f"{name}_sensor",
            SampledSignalSensor(
                port.size(),
                drop_rate=sensing.drop_rate,
                seed=seed,
                time_step=time_step,
                **(sensor or {}),
            ),
        )
        builder.Connect(out, system.get_signal_input_port())
        out = system.get_measured_output_port()
    return out


def linear_reading(
    builder: DiagramBuilder,
    port: OutputPort,
    *,
    name: str,
    sensor: dict,
    seed: int,
    time_step: float,
    ticks: int,
) -> OutputPort:
    """The reading y_k = s u_k + b + sigma n_k of :class:`SampledSignalSensor` without
    quantization or drops, as C++ systems: a ``Gain`` (when s is not 1), the bias, and the
    noise as a table of tick n's draw n (``noise_table``, the sensor's own counter-based draws,
    ``ticks`` rows) held over (n - 1/2, n + 1/2) periods, summed by one ``Adder`` in the
    sensor's order ((s u + b) + sigma n, the same rounding).

    Returns:
        The reading's port (``<name>_sensor``, the Adder's output).
    """
    size = port.size()
    scale = np.broadcast_to(np.asarray(sensor.get("scale", 1.0), dtype=float), (size,))
    bias = np.broadcast_to(np.asarray(sensor.get("bias", 0.0), dtype=float), (size,))
    noise_std = np.broadcast_to(np.asarray(sensor.get("noise_std", 0.0), dtype=float), (size,))
    terms = [port]
    if np.any(scale != 1.0):
        gain = builder.AddNamedSystem(f"{name}_scale", Gain(np.array(scale)))
        builder.Connect(port, gain.get_input_port())
        terms = [gain.get_output_port()]
    terms.append(
        builder.AddNamedSystem(
            f"{name}_bias", ConstantVectorSource(np.array(bias))
        ).get_output_port()
    )
    if np.any(noise_std):
        rows = noise_std * noise_table(seed, size, ticks)  # [ticks, size], sigma n per tick
        breaks = (np.arange(rows.shape[0] + 1) - 0.5) * time_step
        held = PiecewisePolynomial.ZeroOrderHold(breaks, np.vstack([rows, rows[-1:]]).T)
        noise = builder.AddNamedSystem(f"{name}_noise", TrajectorySource(held))
        terms.append(noise.get_output_port())
    adder = builder.AddNamedSystem(f"{name}_sensor", Adder(len(terms), size))
    for i, term in enumerate(terms):
        builder.Connect(term, adder.get_input_port(i))
    return adder.get_output_port()


def exact_state(sensing: SensingConfig) -> bool:
    """Whether the measured joint state is the plant's state itself (no latency, exact
    encoders, no dropped samples): :func:`measured_signal` then adds nothing."""
    return (
        sensing.latency_steps == 0
        and encoder_sensor(sensing) is None
        and (sensing.drop_rate == 0.0)
    )


def encoder_sensor(sensing: SensingConfig) -> dict | None:
    """Sensor keywords of the joint state [q; v]: q quantized to the encoder resolution."""
    if sensing.encoder_resolution <= 0.0:
        return None
    resolution = np.zeros(2 * NUM_JOINTS)
    resolution[:NUM_JOINTS] = sensing.encoder_resolution
    return {"resolution": resolution}


def torque_sensor(sensing: SensingConfig) -> dict | None:
    """Sensor keywords of the joint torques: gain, bias, white noise and resolution."""
    exact = (
        not np.any(sensing.torque_noise_std)
        and not np.any(sensing.torque_bias)
        and np.all(np.asarray(sensing.torque_scale) == 1.0)
        and sensing.torque_resolution == 0.0
    )
    if exact:
        return None
    return {
        "noise_std": np.asarray(sensing.torque_noise_std, dtype=float),
        "scale": np.asarray(sensing.torque_scale, dtype=float),
        "bias": np.asarray(sensing.torque_bias, dtype=float),
        "resolution": sensing.torque_resolution,
    }


def joint_friction_system(world: WorldConfig, velocity_indices, num_velocities: int):
    """The Coulomb friction of ``world`` as a C++ system: arm state (14) -> generalized force.

    tau_f,i = -f_i tanh(v_i / v_s) on the arm's velocity ``velocity_indices[i]`` of a plant with
    ``num_velocities`` velocities, zero elsewhere (:data:`hrisafe.models.world.FRICTION_VELOCITY`).
    """
    x = MakeVectorVariable(2 * NUM_JOINTS, "x")
    output = [0.0 * x[0]] * num_velocities
    for i, index in enumerate(velocity_indices):
        f = float(world.coulomb_friction[i])  # [N m]
        output[index] = -f * tanh(x[NUM_JOINTS + i] / world.friction_velocity)
    return SymbolicVectorSystem(input=x, output=output)


def add_joint_friction(builder: DiagramBuilder, gen3: Gen3, world: WorldConfig) -> OutputPort:
    """Add the joint friction on ``gen3``'s true state; returns its generalized-force port."""
    plant = gen3.plant
    indices = [
        plant.GetJointByName(f"joint_{i + 1}", gen3.model_instance).velocity_start()
        for i in range(NUM_JOINTS)
    ]
    friction = builder.AddNamedSystem(
        "joint_friction", joint_friction_system(world, indices, plant.num_velocities())
    )
    builder.Connect(plant.get_state_output_port(gen3.model_instance), friction.get_input_port())
    return friction.get_output_port()
