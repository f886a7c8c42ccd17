"""The joint task's loop (``task: joint_admittance``; thesis section 5.1).

Drake's C++ ``JointStiffnessController`` tracks the desired state of the
:class:`~hrisafe.systems.joint_admittance_controller.JointAdmittanceController` (joint 6
compliant, the others held); the person's torque on the joint enters the plant's applied
generalized force, and the estimator gives the controller the external joint torque.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.controllers import JointStiffnessController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.diagrams.station_parts import (
    Station,
    log_signal,
    log_tool_position,
    make_estimator,
    measured_state,
    measured_torque,
)
from hrisafe.models.gen3 import NUM_JOINTS, make_gen3_plant
from hrisafe.systems.joint_admittance_controller import JointAdmittanceController
from hrisafe.systems.robot_sample import RobotSampler

#: Joint task: gains of Drake's JointStiffnessController [N m/rad] and [N m s/rad].
#: ASSUMPTION: a stiff joint-space position loop (the thesis's "high-gain position controller"
#: of section 5.1); kd gives a damping ratio near 1 for the link inertias at home.
JOINT_KP = np.array([1000.0, 1000.0, 1000.0, 1000.0, 200.0, 200.0, 200.0])
JOINT_KD = np.array([40.0, 40.0, 40.0, 40.0, 5.0, 5.0, 5.0])


def wire_joint_task(builder: DiagramBuilder, station: Station) -> None:
    """Wire the joint task: stiffness controller, admittance, estimator, push and loggers."""
    cfg, plant, gen3 = station.config, station.plant, station.gen3
    j = cfg.joint_admittance
    control_plant, _ = make_gen3_plant(cfg.actuator)
    station.systems["control_plant"] = control_plant  # keep alive: the controller refers to it
    holder = builder.AddNamedSystem(
        "joint_controller", JointStiffnessController(control_plant, JOINT_KP, JOINT_KD)
    )
    admittance = builder.AddNamedSystem(
        "joint_admittance",
        JointAdmittanceController(
            joint=j.joint,
            q_ref=station.q0,
            inertia=j.inertia,
            damping=j.damping,
            stiffness=j.stiffness,
            min_stiffness=j.min_stiffness,
            softening_torque=j.softening_torque,
            recovery_rate=j.recovery_rate,
            time_step=cfg.controller.period,
        ),
    )
    x0 = np.concatenate([station.q0, np.zeros(NUM_JOINTS)])
    sampler = builder.AddNamedSystem(
        "sampler", RobotSampler(cfg.actuator, time_step=cfg.controller.period, initial_state=x0)
    )
    # The held joint-controller torque starts at zero (the torque_delay hold's initial value).
    estimator = builder.AddNamedSystem(
        "estimator", make_estimator(cfg, x0, initial_torque=np.zeros(NUM_JOINTS))
    )
    state = measured_state(builder, station)
    builder.Connect(state, holder.get_input_port_estimated_state())
    builder.Connect(state, sampler.GetInputPort("robot_state"))
    builder.Connect(
        admittance.GetOutputPort("desired_state"), holder.get_input_port_desired_state()
    )
    # One sample of delay between reading the state and applying the torque, as on the arm (and
    # as the Cartesian PD holds its command): the joint controller's output is held for a tick.
    delay = builder.AddNamedSystem("torque_delay", ZeroOrderHold(cfg.controller.period, NUM_JOINTS))
    builder.Connect(holder.get_output_port_actuation(), delay.get_input_port())
    applied = delay.get_output_port()
    builder.Connect(applied, plant.get_actuation_input_port(gen3.model_instance))
    builder.Connect(sampler.GetOutputPort("robot_sample"), estimator.GetInputPort("robot_sample"))
    builder.Connect(
        measured_torque(builder, station, applied, np.zeros(NUM_JOINTS)),
        estimator.GetInputPort("joint_torque"),
    )
    builder.Connect(
        estimator.GetOutputPort("external_joint_torque"),
        admittance.GetInputPort("external_joint_torque"),
    )
    # The person's torque on the joint: a zero-order-hold profile, C++ TrajectorySource.
    tau = np.zeros((plant.num_velocities(), 4))
    index = gen3.plant.GetJointByName(f"joint_{j.joint}", gen3.model_instance).velocity_start()
    tau[index, 1] = j.push_torque
    t_on, t_off = j.push_start, j.push_start + j.push_duration
    knots = [0.0, max(t_on, 1e-9), max(t_off, 2e-9), max(t_off, 2e-9) + 1.0]
    torque = builder.AddNamedSystem(
        "push_torque", TrajectorySource(PiecewisePolynomial.ZeroOrderHold(knots, tau))
    )
    station.generalized_forces.append(torque.get_output_port())
    station.systems.update(
        joint_controller=holder,
        joint_admittance=admittance,
        sampler=sampler,
        estimator=estimator,
        push_torque=torque,
    )
    start = builder.AddNamedSystem("desired_position", ConstantVectorSource(station.start_position))
    log_signal(builder, station, "desired_position", start.get_output_port())
    log_tool_position(builder, station, sampler.GetOutputPort("robot_sample"))
    log_signal(builder, station, "estimated_force", estimator.GetOutputPort("external_force"))
    log_signal(
        builder, station, "estimated_joint_torque", estimator.GetOutputPort("external_joint_torque")
    )
    log_signal(builder, station, "joint_torque", applied)
    log_signal(builder, station, "joint_desired_state", admittance.GetOutputPort("desired_state"))
    log_signal(builder, station, "joint_stiffness", admittance.GetOutputPort("stiffness"))
    log_signal(builder, station, "push_torque", torque.get_output_port())
