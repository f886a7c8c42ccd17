"""The Cartesian task's loop (thesis sections 6.1-6.2): admittance filter, PD, estimator, stop.

Two paths compute the same laws with the same states and update times: the compiled kernel
(:class:`~hrisafe.systems.loop_kernels.CartesianLoop`) and the Python/C++ systems it is checked
against; :func:`wire_cartesian` picks one and wires the trajectory, the optional online monitor,
the person's push and the loggers around it (data flow: :mod:`hrisafe.diagrams.station`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.symbolic import MakeVectorVariable, if_then_else
from pydrake.symbolic import max as symbolic_max
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Demultiplexer,
    MatrixGain,
    Multiplexer,
    SymbolicVectorSystem,
    TrajectorySource,
)

from hrisafe.config import ScenarioConfig
from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.diagrams.faults import (
    estimate_fault,
    fault_tick,
    late_commands,
    late_fractions,
    missed_cycles_hold,
)
from hrisafe.diagrams.gain_schedule import (
    GainSchedule,
    ScheduledParts,
    add_gain_schedule,
    fallback_admittance,
    scheduled,
    scheduled_parts,
)
from hrisafe.diagrams.reaction import LinkReaction
from hrisafe.diagrams.station_parts import (
    Station,
    estimator_settings,
    log_signal,
    log_tool_position,
    make_estimator,
    measured_state,
    measured_torque,
)
from hrisafe.models.body_regions import load_region
from hrisafe.models.gen3 import NUM_JOINTS, TOOL_TIP_OFFSET
from hrisafe.systems.admittance_filter import AdmittanceFilter, linear_admittance
from hrisafe.systems.admittance_law import AdmittanceLaw
from hrisafe.systems.cartesian_pd_controller import CartesianPdController, PdGains
from hrisafe.systems.contact_safety_monitor import ContactSafetyMonitor
from hrisafe.systems.human_push import HumanPush
from hrisafe.systems.loop_kernels import CartesianLoop, EstimatorSettings, loop_parameters
from hrisafe.systems.robot_sample import SAMPLE, tool_tip_velocity
from hrisafe.systems.trajectories import cartesian_line

#: Entries of the robot sample the speed supervision reads (R_WE, V_WE).
TIP_KINEMATICS_SIZE = SAMPLE.tip_kinematics.stop - SAMPLE.tip_kinematics.start


def add_push(builder: DiagramBuilder, station: Station):
    """The person's push on the tool tip (``cfg.push``), logged; None without one."""
    p = station.config.push
    if p.profile == "none":
        return None
    ee_body = station.gen3.end_effector_frame.body()
    push = builder.AddNamedSystem(
        "push",
        HumanPush(
            p.profile,
            p.force,
            p.start,
            p.duration,
            ee_body.index(),
            p_BoBq_B=[0.0, 0.0, TOOL_TIP_OFFSET],
            time_step=station.config.plant.time_step,  # the world's force, at the plant's step
        ),
    )
    builder.Connect(
        push.spatial_forces_output, station.plant.get_applied_spatial_force_input_port()
    )
    station.systems["push"] = push
    log_signal(builder, station, "push_force", push.force_output)
    return push


def stop_latch(
    stop_threshold: float | None,
    time_step: float = CONTROL_PERIOD,
    max_tool_speed: float | None = None,
) -> SymbolicVectorSystem:
    """The thesis's force stop, with the speed supervision, as a C++ system:
    s_{k+1} = max(s_k, [|F_k| > stop_threshold or |v_tip,k| > max_tool_speed]).

    The same law as ``ContactSafetyMonitor``'s ``stop`` output (latched 0/1 the first tick the
    force magnitude passes ``stop_threshold`` [N], served from discrete state), without a Python
    callback on the 1 kHz loop. Input: the force (3) [N]; with ``stop_threshold`` None the
    threshold [N] as the next entry (a scheduled threshold); with ``max_tool_speed`` [m/s] the
    robot sample's ``tip_kinematics`` (15: R_WE, V_WE, from the encoders) last, whose
    :func:`tool_tip_velocity` is supervised. Output: stop (1).
    """
    stop = MakeVectorVariable(1, "stop")
    scheduled_limit = stop_threshold is None
    speed = max_tool_speed is not None
    size = 3 + (1 if scheduled_limit else 0) + (TIP_KINEMATICS_SIZE if speed else 0)
    u = MakeVectorVariable(size, "u")  # [force [N]; threshold [N]; tip kinematics]
    limit2 = u[3] * u[3] if scheduled_limit else float(stop_threshold) ** 2  # [N^2]
    norm2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2]  # [N^2]
    tripped = if_then_else(norm2 > limit2, 1.0, 0.0)
    if speed:
        tip = tool_tip_velocity(u[size - TIP_KINEMATICS_SIZE :])
        speed2 = tip[0] * tip[0] + tip[1] * tip[1] + tip[2] * tip[2]  # [m^2/s^2]
        limit_v2 = float(max_tool_speed) ** 2
        tripped = symbolic_max(tripped, if_then_else(speed2 > limit_v2, 1.0, 0.0))
    latch = symbolic_max(stop[0], tripped)
    return SymbolicVectorSystem(
        state=stop, input=u, dynamics=[latch], output=stop, time_period=time_step
    )


def tip_kinematics(builder: DiagramBuilder, robot_sample: OutputPort, name: str) -> OutputPort:
    """The robot sample's R_WE and V_WE (``SAMPLE.tip_kinematics``, 15 entries) as a C++
    ``MatrixGain`` named ``name``: what the speed supervision reads."""
    pick = np.zeros((TIP_KINEMATICS_SIZE, SAMPLE.size))
    pick[:, SAMPLE.tip_kinematics] = np.eye(TIP_KINEMATICS_SIZE)
    kin = builder.AddNamedSystem(name, MatrixGain(pick))
    builder.Connect(robot_sample, kin.get_input_port())
    return kin.get_output_port()


@dataclass(frozen=True)
class _CartesianLoop:
    """The ports of the Cartesian loop (admittance filter, PD, estimator, stop latch), whichever
    systems compute them.

    Attributes:
        robot_state: the measured [q; v] input.
        stop: the PD's stop input still to be wired (``None`` when it obeys the latch inside).
        joint_torque, robot_sample: the PD's command and bus.
        external_force, external_joint_torque: the estimator's outputs.
        admittance_position, admittance_velocity: the admittance filter's p [m] and v [m/s].
        latch: the stop latch's output (0/1).
        commanded_force: the PD's translational force after the cap [N].
        systems: handles for :attr:`Station.systems`.
    """

    robot_state: InputPort
    stop: InputPort | None
    joint_torque: OutputPort
    robot_sample: OutputPort
    external_force: OutputPort
    external_joint_torque: OutputPort
    admittance_position: OutputPort
    admittance_velocity: OutputPort
    latch: OutputPort
    commanded_force: OutputPort
    systems: dict


@dataclass(frozen=True)
class _LoopInputs:
    """What the loop tracks: the trajectory's [p_d; v_d], the desired orientation, the
    admittance law and the thesis law's initial admittance position [m] (None for the tracking
    law), the initial state (14), whether the PD obeys the stop latch, a torque added to its command
    (the link reaction's yield; None: none), and in a scheduled run the scheduler's parameter
    vector and, where the Python systems or the online monitor read them, its scheduled parts
    (None: the gains are the filter's and the config's)."""

    reference: OutputPort
    orientation: OutputPort
    admittance: AdmittanceLaw
    admittance_start: np.ndarray | None
    x0: np.ndarray
    obey_latch: bool
    extra_torque: OutputPort | None = None
    params: OutputPort | None = None
    scheduled: ScheduledParts | None = None


def _applied_torque(
    builder: DiagramBuilder, station: Station, command: OutputPort, extra: OutputPort | None
) -> tuple[OutputPort, OutputPort]:
    """(applied, measured): the torque the plant gets, the loop's command plus ``extra`` (both
    held in discrete state), and that torque as the joint torque sensors read it, so the
    estimator takes the extra torque as applied, not as contact. With ``faults.missed_cycles``
    the arm holds the last torque it received over the burst (:func:`missed_cycles_hold`); with
    ``world.command_jitter`` each tick's command arrives late (:func:`late_commands`): the
    sensors read what it applies."""
    faults, jitter = station.config.faults, station.config.world.command_jitter
    period = station.config.controller.period  # [s]
    if extra is None and faults.missed_cycles == 0 and jitter == 0.0:
        return command, measured_torque(builder, station, command)
    initial = command.Eval(command.get_system().CreateDefaultContext())  # extra starts at 0
    applied = command
    if extra is not None:
        adder = builder.AddNamedSystem("applied_torque", Adder(2, NUM_JOINTS))
        builder.Connect(command, adder.get_input_port(0))
        builder.Connect(extra, adder.get_input_port(1))
        applied = adder.get_output_port()
    if faults.missed_cycles > 0:
        start = fault_tick(faults.start_time, period)
        hold = builder.AddNamedSystem(
            "missed_cycles", missed_cycles_hold(faults.missed_cycles, start, period, initial)
        )
        builder.Connect(applied, hold.get_input_port())
        applied = hold.get_output_port()
    if jitter > 0.0:
        cfg = station.config
        fractions = late_fractions(jitter, period, cfg.duration, cfg.seed)
        applied = late_commands(builder, applied, fractions, period, initial)
    return applied, measured_torque(builder, station, applied, initial=initial)


def _faulted_estimate(builder: DiagramBuilder, station: Station, force: OutputPort) -> OutputPort:
    """The force estimate the filter and the stop read: ``force`` itself, or under
    ``faults.estimate`` the C++ :func:`estimate_fault` of it (the Python path; the kernel
    applies the same law inside)."""
    faults = station.config.faults
    if faults.estimate == "none":
        return force
    period = station.config.controller.period  # [s]
    start = fault_tick(faults.start_time, period)
    fault = builder.AddNamedSystem("estimate_fault", estimate_fault(faults.estimate, start, period))
    builder.Connect(force, fault.get_input_port())
    return fault.get_output_port()


def _pd_gains(cfg: ScenarioConfig, q_posture: np.ndarray) -> dict:
    pd_cfg = cfg.cartesian_pd
    return dict(
        kp_position=pd_cfg.kp_position,
        kp_orientation=pd_cfg.kp_orientation,
        kd_position=pd_cfg.kd_position,
        kd_orientation=pd_cfg.kd_orientation,
        nullspace=pd_cfg.nullspace,
        q_posture=q_posture,
        force_cap=pd_cfg.force_cap,
        retract_distance=cfg.safety.retract_distance,
    )


def _add_python_loop(
    builder: DiagramBuilder, station: Station, inputs: _LoopInputs
) -> _CartesianLoop:
    """The reference: the admittance ``LinearSystem`` (or, with scheduled gains, the
    ``AdmittanceFilter`` reading its matrices from the scheduler), the Python
    ``CartesianPdController``, the ``ExternalWrenchEstimator`` (its dynamics in C++; it reads
    the PD's command as its measured torque) and the C++ :func:`stop_latch`."""
    cfg = station.config
    admittance = _python_admittance(builder, inputs)
    pd = builder.AddNamedSystem(
        "controller",
        CartesianPdController(
            actuator=cfg.actuator,
            time_step=cfg.controller.period,
            initial_state=inputs.x0,
            **_pd_gains(cfg, station.q0),
        ),
    )
    builder.Connect(admittance.position, pd.GetInputPort("desired_position"))
    builder.Connect(admittance.velocity, pd.GetInputPort("desired_velocity"))
    builder.Connect(inputs.orientation, pd.GetInputPort("desired_orientation"))
    # The PD starts with the gravity compensation at x0, the estimator's default torque.
    estimator = builder.AddNamedSystem("estimator", make_estimator(cfg, inputs.x0))
    builder.Connect(pd.GetOutputPort("robot_sample"), estimator.GetInputPort("robot_sample"))
    applied, measured = _applied_torque(
        builder, station, pd.GetOutputPort("joint_torque"), inputs.extra_torque
    )
    builder.Connect(measured, estimator.GetInputPort("joint_torque"))
    force_hat = _faulted_estimate(builder, station, estimator.GetOutputPort("external_force"))
    builder.Connect(force_hat, admittance.force)
    latch = _python_latch(
        builder,
        force_hat,
        cfg.safety.stop_threshold,
        inputs.scheduled,
        cfg.controller.period,
        pd.GetOutputPort("robot_sample"),
        cfg.safety.max_tool_speed,
    )
    stop = pd.GetInputPort("stop")
    if inputs.obey_latch:
        builder.Connect(latch.get_output_port(), stop)
    return _CartesianLoop(
        robot_state=pd.GetInputPort("robot_state"),
        stop=None if inputs.obey_latch else stop,
        joint_torque=applied,
        robot_sample=pd.GetOutputPort("robot_sample"),
        external_force=force_hat,
        external_joint_torque=estimator.GetOutputPort("external_joint_torque"),
        admittance_position=admittance.position,
        admittance_velocity=admittance.velocity,
        latch=latch.get_output_port(),
        commanded_force=pd.get_commanded_force_output_port(),
        systems={
            "admittance": admittance.system,
            "controller": pd,
            "estimator": estimator,
            "monitor": latch,
        },
    )


@dataclass(frozen=True)
class _PythonAdmittance:
    """The Python path's admittance filter: its force input, its p [m] and v [m/s] outputs."""

    force: InputPort
    position: OutputPort
    velocity: OutputPort
    system: object


def _python_admittance(builder: DiagramBuilder, inputs: _LoopInputs) -> _PythonAdmittance:
    """The filter's ``LinearSystem`` (C++, fixed gains), or with scheduled gains the
    ``AdmittanceFilter`` itself, its ``matrices`` input fed by the scheduler."""
    if inputs.scheduled is None:
        linear = builder.AddNamedSystem(
            "admittance", linear_admittance(inputs.admittance, inputs.admittance_start)
        )
        mux = builder.AddNamedSystem("admittance_input", Multiplexer([6, 3]))
        demux = builder.AddNamedSystem("admittance_output", Demultiplexer([3, 3, 3]))
        builder.Connect(inputs.reference, mux.get_input_port(0))
        builder.Connect(mux.get_output_port(0), linear.get_input_port())
        builder.Connect(linear.get_output_port(), demux.get_input_port(0))
        position, velocity = demux.get_output_port(0), demux.get_output_port(1)
        return _PythonAdmittance(mux.get_input_port(1), position, velocity, linear)
    filt = builder.AddNamedSystem(
        "admittance",
        AdmittanceFilter(inputs.admittance, inputs.admittance_start, matrices_input=True),
    )
    reference = builder.AddNamedSystem("admittance_reference", Demultiplexer([3, 3]))
    builder.Connect(inputs.reference, reference.get_input_port(0))
    builder.Connect(reference.get_output_port(0), filt.get_desired_position_input_port())
    builder.Connect(reference.get_output_port(1), filt.get_desired_velocity_input_port())
    builder.Connect(inputs.scheduled.admittance, filt.get_matrices_input_port())
    return _PythonAdmittance(
        filt.get_external_force_input_port(),
        filt.get_admittance_position_output_port(),
        filt.get_admittance_velocity_output_port(),
        filt,
    )


def _python_latch(
    builder: DiagramBuilder,
    force: OutputPort,
    threshold: float,
    schedule: ScheduledParts | None,
    period: float,
    robot_sample: OutputPort,
    max_tool_speed: float | None,
):
    """The C++ :func:`stop_latch` on ``force`` updated every ``period`` [s]: at ``threshold``
    [N], or at the scheduled one; with ``max_tool_speed`` [m/s] also on the tool tip's speed
    from ``robot_sample`` (the PD's bus of the last tick, as the kernel reads it)."""
    latch = builder.AddNamedSystem(
        "monitor", stop_latch(None if schedule is not None else threshold, period, max_tool_speed)
    )
    parts = [(force, 3)]
    if schedule is not None:
        parts.append((schedule.stop_threshold, 1))
    if max_tool_speed is not None:
        parts.append(
            (tip_kinematics(builder, robot_sample, "monitor_tip_kinematics"), TIP_KINEMATICS_SIZE)
        )
    if len(parts) == 1:
        builder.Connect(force, latch.get_input_port())
        return latch
    terms = builder.AddNamedSystem("monitor_input", Multiplexer([n for _, n in parts]))
    for i, (port, _) in enumerate(parts):
        builder.Connect(port, terms.get_input_port(i))
    builder.Connect(terms.get_output_port(0), latch.get_input_port())
    return latch


def _add_loop_kernel(
    builder: DiagramBuilder, station: Station, inputs: _LoopInputs
) -> _CartesianLoop:
    """The same laws as :func:`_add_python_loop` in one compiled kernel (``CartesianLoop``);
    its measured joint torque is its own command, as the Python estimator reads it."""
    cfg = station.config
    gains = PdGains.resolve(**_pd_gains(cfg, station.q0))
    estimator = EstimatorSettings(**estimator_settings(cfg))
    loop = builder.AddNamedSystem(
        "loop",
        CartesianLoop(
            cfg.actuator,
            gains=gains,
            estimator=estimator,
            admittance=inputs.admittance,
            admittance_start=inputs.admittance_start,
            stop_threshold=cfg.safety.stop_threshold,
            max_tool_speed=cfg.safety.max_tool_speed,
            stop_from_latch=inputs.obey_latch,
            time_step=cfg.controller.period,
            initial_state=inputs.x0,
            params_input=inputs.params is not None,
            **_kernel_faults(cfg),
        ),
    )
    if inputs.params is not None:
        builder.Connect(inputs.params, loop.GetInputPort("params"))
    builder.Connect(inputs.reference, loop.GetInputPort("reference"))
    builder.Connect(inputs.orientation, loop.GetInputPort("desired_orientation"))
    applied, measured = _applied_torque(
        builder, station, loop.GetOutputPort("joint_torque"), inputs.extra_torque
    )
    builder.Connect(measured, loop.GetInputPort("measured_joint_torque"))
    stop = loop.GetInputPort("stop")
    if inputs.obey_latch:  # the stop input is not read; it still needs a value
        idle = builder.AddNamedSystem("stop_input_unused", ConstantVectorSource(np.zeros(1)))
        builder.Connect(idle.get_output_port(), stop)
    adm = builder.AddNamedSystem("admittance_output", Demultiplexer([3, 3, 3]))
    builder.Connect(loop.GetOutputPort("admittance_output"), adm.get_input_port(0))
    return _CartesianLoop(
        robot_state=loop.GetInputPort("robot_state"),
        stop=None if inputs.obey_latch else stop,
        joint_torque=applied,
        robot_sample=loop.GetOutputPort("robot_sample"),
        external_force=loop.GetOutputPort("external_force"),
        external_joint_torque=loop.GetOutputPort("external_joint_torque"),
        admittance_position=adm.get_output_port(0),
        admittance_velocity=adm.get_output_port(1),
        latch=loop.GetOutputPort("stop"),
        commanded_force=loop.GetOutputPort("commanded_force"),
        systems={"admittance": loop, "controller": loop, "estimator": loop, "monitor": loop},
    )


def _kernel_faults(cfg: ScenarioConfig) -> dict:
    """The compiled loop's fault arguments of ``cfg.faults`` (the estimate fault)."""
    return dict(
        estimate_fault=cfg.faults.estimate,
        fault_tick=fault_tick(cfg.faults.start_time, cfg.controller.period),
    )


def _add_schedule(builder: DiagramBuilder, station: Station, obey_latch: bool) -> GainSchedule:
    """The perception and the gain scheduler, each set's loop parameters from
    :func:`loop_parameters` with the run's PD gains and estimator settings."""
    cfg = station.config
    gains = PdGains.resolve(**_pd_gains(cfg, station.q0))
    estimator = EstimatorSettings(**estimator_settings(cfg))

    def parameters(admittance, threshold):
        return loop_parameters(
            cfg.actuator,
            gains,
            estimator,
            admittance,
            threshold,
            obey_latch,
            cfg.controller.period,
            max_tool_speed=cfg.safety.max_tool_speed,
            **_kernel_faults(cfg),
        )

    return add_gain_schedule(builder, station, parameters)


def wire_cartesian(
    builder: DiagramBuilder,
    station: Station,
    R0: np.ndarray,
    online_monitor: bool,
    use_kernels: bool,
) -> None:
    """Wire the Cartesian task: trajectory, loop (kernel or Python), stop and loggers."""
    cfg, plant, gen3 = station.config, station.plant, station.gen3
    t = cfg.trajectory
    line = cartesian_line(t.start, t.goal, t.speed, t.start_time)
    traj = builder.AddNamedSystem("trajectory", TrajectorySource(line, output_derivative_order=1))
    a = fallback_admittance(cfg) if scheduled(cfg) else cfg.admittance
    start = t.start if a.law == "thesis" else None  # tracking: starts on the line (offset 0)
    admittance = AdmittanceLaw.from_config(a, cfg.controller.period)
    quat = RotationMatrix(R0).ToQuaternion()
    orientation = builder.AddNamedSystem(
        "desired_orientation",
        ConstantVectorSource(np.array([quat.w(), quat.x(), quat.y(), quat.z()])),
    )
    reaction = LinkReaction.add(builder, station)
    obey_latch = cfg.safety.stop and not online_monitor and not cfg.reaction.stops
    schedule = _add_schedule(builder, station, obey_latch) if scheduled(cfg) else None
    inputs = _LoopInputs(
        reference=traj.get_output_port(),
        orientation=orientation.get_output_port(),
        admittance=admittance,
        admittance_start=None if start is None else np.asarray(start, dtype=float),
        x0=np.concatenate([station.q0, np.zeros(NUM_JOINTS)]),
        obey_latch=obey_latch,
        extra_torque=reaction.torque,
        params=None if schedule is None else schedule.params,
        # The compiled loop reads the whole vector; the Python systems and the monitor, parts.
        scheduled=(
            scheduled_parts(builder, schedule)
            if schedule is not None and (online_monitor or not use_kernels)
            else None
        ),
    )
    loop = (_add_loop_kernel if use_kernels else _add_python_loop)(builder, station, inputs)
    state = measured_state(builder, station)
    builder.Connect(state, loop.robot_state)
    reaction.connect(builder, state, loop.external_joint_torque)
    builder.Connect(loop.joint_torque, plant.get_actuation_input_port(gen3.model_instance))
    force_hat = loop.external_force
    station.systems.update(trajectory=traj, **loop.systems)

    stop_port = loop.latch
    if online_monitor:
        region = None
        if cfg.human.mode != "none":
            region = load_region(cfg.human.region, cfg.human.table)
        monitor = builder.AddNamedSystem(
            "monitor_online",
            ContactSafetyMonitor(
                stop_threshold=cfg.safety.stop_threshold,
                region=region,
                time_step=cfg.controller.period,
                threshold_input=inputs.scheduled is not None,
                max_tool_speed=cfg.safety.max_tool_speed,
            ),
        )
        builder.Connect(force_hat, monitor.GetInputPort("contact_force"))
        if cfg.safety.max_tool_speed is not None:
            tip = tip_kinematics(builder, loop.robot_sample, "monitor_online_tip_kinematics")
            builder.Connect(tip, monitor.GetInputPort("tip_kinematics"))
        if inputs.scheduled is not None:
            builder.Connect(inputs.scheduled.stop_threshold, monitor.GetInputPort("threshold"))
        stop_port = monitor.GetOutputPort("stop")
        station.systems["monitor"] = monitor
        log_signal(builder, station, "monitor_contact_type", monitor.GetOutputPort("contact_type"))
        log_signal(builder, station, "monitor_within_limit", monitor.GetOutputPort("within_limit"))
    if loop.stop is not None:
        obeyed = reaction.stop_with(builder, stop_port if cfg.safety.stop else None)
        if obeyed is not None:
            builder.Connect(obeyed, loop.stop)
            stop_port = obeyed
        else:  # the latch still shows (in the log) when the stop would have come
            never = builder.AddNamedSystem("no_stop", ConstantVectorSource(np.zeros(1)))
            builder.Connect(never.get_output_port(), loop.stop)

    desired = builder.AddNamedSystem("desired_split", Demultiplexer([3, 3]))
    builder.Connect(traj.get_output_port(), desired.get_input_port(0))
    log_signal(builder, station, "desired_position", desired.get_output_port(0))
    log_signal(builder, station, "admittance_position", loop.admittance_position)
    station.ports["admittance_velocity"] = loop.admittance_velocity  # bounded, not logged
    log_tool_position(builder, station, loop.robot_sample)
    log_signal(builder, station, "estimated_force", force_hat)
    log_signal(builder, station, "estimated_joint_torque", loop.external_joint_torque)
    log_signal(builder, station, "joint_torque", loop.joint_torque)
    log_signal(builder, station, "commanded_force", loop.commanded_force)
    log_signal(builder, station, "stop", stop_port)
