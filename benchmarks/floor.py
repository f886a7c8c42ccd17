"""The floor a tick is measured against: the Gen3 plant held in C++ alone.

The station's plant at HOME_Q held by Drake's ``JointStiffnessController``, 1 ms steps, nothing
of hrisafe's loop in it (``floor_cost``); ``benchmarks/run.py`` and
``benchmarks/campaign_rate.py`` quote their figures as multiples or fractions of it.
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import JointStiffnessController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.diagrams.joint_task import JOINT_KD, JOINT_KP
from hrisafe.models.gen3 import HOME_Q, NUM_JOINTS, ActuatorModel, add_gen3, make_gen3_plant


@dc.dataclass(frozen=True)
class Cost:
    """Time per 1 ms tick [s]: wall clock, and this process's CPU time, which the other load on
    a shared machine changes far less (it waits for no core; caches are still shared)."""

    wall: float
    cpu: float


class Stopwatch:
    """Wall clock and process CPU time from its creation."""

    def __init__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def per_tick(self, simulated: float) -> Cost:
        """The cost per tick of ``simulated`` seconds run since the start."""
        ticks = simulated / CONTROL_PERIOD
        return Cost(
            (time.perf_counter() - self.wall) / ticks, (time.process_time() - self.cpu) / ticks
        )


def floor_cost(seconds: float = 3.0, pressed: bool = False) -> Cost:
    """Cost per 1 ms tick of the floor: the station's plant held at HOME_Q in C++.

    With ``pressed`` the plant also holds the clamping scenario's region (thesis_table_1
    neck_front_larynx, k = 10 N/mm) with its face 2 mm inside the tool tip: the same C++-only
    loop with one SAP contact.
    """
    actuator = ActuatorModel()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=CONTROL_PERIOD, contact_model="point"), builder
    )
    gen3 = add_gen3(plant, actuator)
    if pressed:
        from hrisafe.diagrams.human import HumanRegionSpec, add_human
        from hrisafe.diagrams.ik import flange_pose
        from hrisafe.models.gen3 import TOOL_TIP_OFFSET, TOOL_TIP_RADIUS

        p, R = flange_pose(HOME_Q, actuator)
        u = np.array([0.0, -1.0, 0.0])
        face = p + R @ [0.0, 0.0, TOOL_TIP_OFFSET] + (TOOL_TIP_RADIUS - 0.002) * u
        spec = HumanRegionSpec(
            "neck_front_larynx", "thesis_table_1", 10e3, 1.2, "clamping", tuple(face), tuple(u)
        )
        add_human(plant, scene_graph, gen3, spec)
    plant.Finalize()
    plant.SetDefaultPositions(gen3.model_instance, HOME_Q)
    control_plant, _ = make_gen3_plant(actuator)
    holder = builder.AddSystem(JointStiffnessController(control_plant, JOINT_KP, JOINT_KD))
    builder.Connect(
        plant.get_state_output_port(gen3.model_instance), holder.get_input_port_estimated_state()
    )
    builder.Connect(
        holder.get_output_port_actuation(), plant.get_actuation_input_port(gen3.model_instance)
    )
    desired = builder.AddSystem(ConstantVectorSource(np.r_[HOME_Q, np.zeros(NUM_JOINTS)]))
    builder.Connect(desired.get_output_port(), holder.get_input_port_desired_state())
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    simulator.AdvanceTo(0.05)
    clock = Stopwatch()
    simulator.AdvanceTo(0.05 + seconds)
    return clock.per_tick(seconds)
