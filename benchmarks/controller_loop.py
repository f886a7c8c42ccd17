"""Per-tick cost of the 1 kHz control loop: the C++ floor, + Cartesian PD, + wrench estimator,
each as Python systems or compiled kernels.

Run ``python benchmarks/controller_loop.py`` (figures printed, never asserted). Each
configuration simulates the Gen3 (1 ms SAP plant) holding HOME_Q for ``seconds`` of simulated
time, three times, interleaved; the median wall time gives the realtime factor and the
microseconds per tick, and the ratio to the floor (the plant held by Drake's C++
``JointStiffnessController``) measured in the same run. Configurations (:data:`CONFIGS`):

* ``floor``: the plant and the C++ controller only.
* ``pd``, ``pd+estimator``: the Python ``CartesianPdController`` (and ``ExternalWrenchEstimator``:
  C++ residual chain, Python wrench map).
* ``pd kernel+estimator``: the PD as a compiled kernel system, the same estimator.
* ``separate kernels``: the PD and the estimator each a compiled kernel system.
* ``fused kernel``: :class:`~hrisafe.systems.loop_kernels.CartesianLoop`, one kernel for both
  (what the station uses).

``--stability`` instead runs the stability study of the thesis's gains (Kp 1800 / 200,
Kd 67.9 / 5.66): default ActuatorModel, the bare link model with the orientation damping applied
explicitly, and a bisection on the gear ratio for the smallest reflected inertia at which the
gains stay stable.
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import JointStiffnessController
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, Multiplexer

from hrisafe.codegen import compile_kernel
from hrisafe.models.gen3 import HOME_Q, NUM_JOINTS, ActuatorModel, add_gen3, make_gen3_plant
from hrisafe.systems import kernel_laws as kl
from hrisafe.systems import loop_kernels as lk
from hrisafe.systems.cartesian_pd_controller import CartesianPdController, PdGains
from hrisafe.systems.external_wrench_estimator import ExternalWrenchEstimator
from hrisafe.systems.loop_kernels import CartesianLoop

TIME_STEP = 1e-3  # [s]
CONFIGS = (
    "floor",
    "pd",
    "pd+estimator",
    "pd kernel+estimator",
    "separate kernels",
    "fused kernel",
)


def home_pose(actuator: ActuatorModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Flange position [m] and orientation quaternion wxyz at HOME_Q."""
    plant, gen3 = make_gen3_plant(actuator)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, HOME_Q)
    X = plant.CalcRelativeTransform(ctx, plant.world_frame(), gen3.end_effector_frame)
    return X.translation().copy(), X.rotation().ToQuaternion().wxyz().copy()


def build(
    config: str,
    actuator: ActuatorModel | None = None,
    *,
    offset=(0.0, 0.0, 0.0),
    controller_kwargs: dict | None = None,
):
    """A diagram for ``config`` in :data:`CONFIGS`; returns (simulator, plant, controller)."""
    actuator = ActuatorModel() if actuator is None else actuator
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=TIME_STEP), builder)
    add_gen3(plant, actuator)
    plant.Finalize()
    if config == "floor":
        robot, _ = make_gen3_plant(actuator)
        ctrl = builder.AddSystem(
            JointStiffnessController(robot, np.full(NUM_JOINTS, 100.0), np.full(NUM_JOINTS, 20.0))
        )
        builder.Connect(plant.get_state_output_port(), ctrl.get_input_port_estimated_state())
        src = builder.AddSystem(ConstantVectorSource(np.r_[HOME_Q, np.zeros(NUM_JOINTS)]))
        builder.Connect(src.get_output_port(), ctrl.get_input_port_desired_state())
        builder.Connect(ctrl.get_output_port_actuation(), plant.get_actuation_input_port())
    elif config not in CONFIGS:
        from hrisafe.errors import UnknownNameError

        raise UnknownNameError("benchmark config", config, CONFIGS)
    else:
        loop = _add_loop(builder, config, actuator, controller_kwargs or {})
        ctrl = loop.controller
        p, quat = home_pose(actuator)
        builder.Connect(plant.get_state_output_port(), loop.robot_state)
        builder.Connect(loop.joint_torque, plant.get_actuation_input_port())
        for port, value in (
            (loop.desired_position, p + np.asarray(offset)),
            (loop.desired_velocity, np.zeros(3)),
            (loop.desired_orientation, quat),
            (loop.stop, [0.0]),
        ):
            builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(), port)
    simulator = Simulator(builder.Build())
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), HOME_Q)
    simulator.Initialize()
    return simulator, plant, ctrl


@dataclass(frozen=True)
class LoopPorts:
    """The controller side of a benchmark diagram: its ports and the PD-like system."""

    controller: object
    robot_state: InputPort
    desired_position: InputPort
    desired_velocity: InputPort
    desired_orientation: InputPort
    stop: InputPort
    joint_torque: OutputPort


def _add_loop(builder, config: str, actuator: ActuatorModel, kwargs: dict) -> LoopPorts:
    if config == "fused kernel":
        loop = builder.AddSystem(CartesianLoop(actuator, gains=PdGains.resolve(**kwargs)))
        builder.Connect(
            loop.GetOutputPort("joint_torque"), loop.GetInputPort("measured_joint_torque")
        )
        # The reference [p_d; v_d] gathered from the two desired inputs (no admittance filter).
        reference = builder.AddSystem(Multiplexer([3, 3]))
        builder.Connect(reference.get_output_port(0), loop.GetInputPort("reference"))
        names = ("robot_state", "desired_orientation", "stop")
        state, orientation, stop = (loop.GetInputPort(n) for n in names)
        return LoopPorts(
            loop,
            state,
            reference.get_input_port(0),
            reference.get_input_port(1),
            orientation,
            stop,
            loop.GetOutputPort("joint_torque"),
        )
    if config in ("pd", "pd+estimator"):
        ctrl = builder.AddSystem(CartesianPdController(actuator, **kwargs))
        ports = _ports(ctrl, ctrl, ctrl.GetOutputPort("joint_torque"))
        bus = ctrl.GetOutputPort("robot_sample")
    else:
        ports, bus = _pd_kernel_system(builder, actuator, kwargs)
    if config == "pd":
        return ports
    if config == "separate kernels":
        _add_estimator_kernel(builder, actuator, bus, ports.joint_torque)
    else:
        est = builder.AddSystem(ExternalWrenchEstimator(actuator))
        builder.Connect(bus, est.get_robot_sample_input_port())
        builder.Connect(ports.joint_torque, est.get_joint_torque_input_port())
    return ports


def _ports(controller, inputs, joint_torque) -> LoopPorts:
    """The ports of ``inputs`` (a system with named inputs, or a multiplexer in PD_INPUT order)."""
    names = ("robot_state", "desired_position", "desired_velocity", "desired_orientation", "stop")
    if isinstance(inputs, Multiplexer):
        ports = [inputs.get_input_port(i) for i in range(len(names))]
    else:
        ports = [inputs.GetInputPort(n) for n in names]
    return LoopPorts(controller, *ports, joint_torque)


def _pd_kernel_system(builder, actuator, kwargs):
    """The PD as its own kernel system: (ports, bus output)."""
    gains = PdGains.resolve(**kwargs)
    memory0 = lk.initial_memory(actuator, gains, None)[: kl.PD_MEMORY.size]
    kernel = builder.AddSystem(
        lk.KernelSystem(
            compile_kernel(kl.pd_kernel_function()),
            memory0,
            gains.vector(TIME_STEP),
            TIME_STEP,
            initialize=True,
        )
    )
    gather = builder.AddSystem(Multiplexer(kl.PD_INPUT.sizes()))
    builder.Connect(gather.get_output_port(0), kernel.get_input_port(0))
    split = builder.AddSystem(Demultiplexer(kl.PD_MEMORY.sizes()))
    builder.Connect(kernel.get_output_port(0), split.get_input_port(0))
    field = kl.PD_MEMORY.fields.index
    ports = _ports(kernel, gather, split.get_output_port(field("tau")))
    return ports, split.get_output_port(field("bus"))


def _add_estimator_kernel(builder, actuator, bus, joint_torque) -> None:
    settings = lk.EstimatorSettings()
    start = kl.PD_MEMORY.size  # the loop's memory: the PD's, then the estimator's
    memory0 = lk.initial_memory(actuator, PdGains.resolve(), None)[
        start : start + kl.EST_MEMORY.size
    ]
    kernel = builder.AddSystem(
        lk.KernelSystem(
            compile_kernel(kl.estimator_kernel_function()),
            memory0,
            settings.vector(actuator, TIME_STEP),
            TIME_STEP,
            initialize=False,
        )
    )
    gather = builder.AddSystem(Multiplexer(kl.EST_INPUT.sizes()))
    builder.Connect(bus, gather.get_input_port(0))
    builder.Connect(joint_torque, gather.get_input_port(1))
    builder.Connect(gather.get_output_port(0), kernel.get_input_port(0))


def _time_once(config: str, seconds: float) -> float:
    simulator, _, _ = build(config)
    simulator.AdvanceTo(0.05)  # warm-up
    t0 = time.perf_counter()
    simulator.AdvanceTo(0.05 + seconds)
    return time.perf_counter() - t0


def measure(seconds: float = 3.0, repeats: int = 3) -> dict[str, dict[str, float]]:
    """Median wall time of ``repeats`` runs per config, interleaved; figures per config (the
    ratio to the floor is the median of the rounds' ratios).

    Returns:
        ``{config: {"us_per_tick", "realtime_factor", "ratio_to_floor", "over_floor_us"}}``.
    """
    walls: dict[str, list[float]] = {c: [] for c in CONFIGS}
    for _ in range(repeats):
        for config in CONFIGS:
            walls[config].append(_time_once(config, seconds))
    ticks = seconds / TIME_STEP
    out = {}
    floor = statistics.median(walls["floor"])
    for config in CONFIGS:
        wall = statistics.median(walls[config])
        # The ratio is the median of each round's ratio: a shared machine's load drifts
        # between rounds far more than within one.
        ratios = [w / f for w, f in zip(walls[config], walls["floor"], strict=True)]
        out[config] = {
            "us_per_tick": wall / ticks * 1e6,
            "realtime_factor": seconds / wall,
            "ratio_to_floor": statistics.median(ratios),
            "over_floor_us": (wall - floor) / ticks * 1e6,
        }
    return out


def hold_divergence(
    actuator: ActuatorModel,
    *,
    seconds: float = 1.0,
    offset=(0.0, 0.0, 0.0),
    controller_kwargs: dict | None = None,
) -> float:
    """Max |v| [rad/s] over the last 0.2 s of a hold (inf on NaN): ~0 stable, large unstable."""
    simulator, plant, _ = build("pd", actuator, offset=offset, controller_kwargs=controller_kwargs)
    ctx = plant.GetMyContextFromRoot(simulator.get_context())
    peak = 0.0
    t = 0.0
    try:
        while t < seconds - 1e-9:
            t = min(seconds, t + 0.01)
            simulator.AdvanceTo(t)
            v = plant.GetVelocities(ctx)
            if not np.all(np.isfinite(v)):
                return float("inf")
            if t > seconds - 0.2:
                peak = max(peak, float(np.abs(v).max()))
    except RuntimeError:
        return float("inf")
    return peak


def stability(seconds: float = 1.0) -> None:
    """Print the stability study of the thesis's gains (see the module docstring)."""
    offset = (0.0, 0.0, 0.05)
    cases = {
        "default ActuatorModel": ActuatorModel(),
        "bare (no rotor inertia, no damping)": ActuatorModel.bare(),
        "no rotor inertia, damping 1 N m s/rad": ActuatorModel(gear_ratio=0.0),
    }
    for name, act in cases.items():
        peak = hold_divergence(act, seconds=seconds, offset=offset)
        print(f"{name:40s} max|v| last 0.2 s = {peak:.3g} rad/s")
    # Bisection on a common gear ratio N (reflected inertia N^2 * rotor inertia), damping kept.
    lo, hi = 0.0, 100.0
    for _ in range(7):
        mid = 0.5 * (lo + hi)
        peak = hold_divergence(ActuatorModel(gear_ratio=mid), seconds=seconds, offset=offset)
        stable = peak < 1e-2
        verdict = "stable" if stable else "unstable"
        print(f"  gear ratio {mid:7.3f}: max|v| = {peak:.3g} rad/s ({verdict})")
        lo, hi = (lo, mid) if stable else (mid, hi)
    refl = np.square(hi) * np.asarray(ActuatorModel().rotor_inertia)
    print(
        f"smallest stable gear ratio ~{hi:.2f}: "
        f"reflected inertia {refl.min():.2e}..{refl.max():.2e} kg m^2"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds per run")
    parser.add_argument("--stability", action="store_true", help="run the stability study")
    args = parser.parse_args(argv)
    if args.stability:
        stability()
        return 0
    results = measure(args.seconds)
    print(f"{'config':22s} {'us/tick':>9s} {'x realtime':>11s} {'x floor':>8s} {'+us/tick':>9s}")
    for config, r in results.items():
        print(
            f"{config:22s} {r['us_per_tick']:9.1f} {r['realtime_factor']:11.1f} "
            f"{r['ratio_to_floor']:8.2f} {r['over_floor_us']:9.1f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
