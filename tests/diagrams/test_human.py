"""The body-region contact model against ISO/TS 15066 Annex A's two-body model.

Independent of the project's controllers: the arm is held (or left free, gravity compensated)
by Drake's C++ JointStiffnessController, so these tests check the contact model alone.
Truths: F = k * indentation with the indentation measured from the geometry (sphere centre and
face plane), and the Annex A energy balance 1/2 mu v^2 = F^2 / (2 k), i.e. F_peak = v sqrt(mu k),
with mu from m_H and the arm's operational-space mass at the tool tip computed from Drake's mass
matrix.
"""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import JointStiffnessController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.diagrams.human import (
    HumanRegionSpec,
    add_contact_force_output,
    add_human,
    tool_tip_operational_mass,
)
from hrisafe.errors import ParameterError, UnknownNameError
from hrisafe.models.gen3 import HOME_Q, TOOL_TIP_RADIUS, ActuatorModel, add_gen3, make_gen3_plant

U = np.array([0.0, -1.0, 0.0])  # approach direction of the thesis task (tool moves along -y)
K_LARYNX = 10e3  # [N/m] thesis Table 1, neck front / larynx, CC = 10 N/mm
M_NECK = 1.2  # [kg] ISO/TS 15066 Table A.3, neck


def _tool_tip_at_home(actuator):
    plant, arm = make_gen3_plant(actuator)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, HOME_Q)
    p = plant.CalcRelativeTransform(ctx, plant.world_frame(), arm.tool_tip_frame).translation()
    return plant, arm, ctx, p


def _station(mode, gap, kp, kd, desired, actuator, stiffness=K_LARYNX, mass=M_NECK):
    """Gen3 + region (face ``gap`` [m] ahead of the tool tip along U) + joint-space controller.

    ``desired`` is a PiecewisePolynomial of the desired joint positions (its derivative is the
    desired velocity).
    """
    control_plant, _, _, p_tip = _tool_tip_at_home(actuator)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    arm = add_gen3(plant, actuator)
    surface = p_tip + (TOOL_TIP_RADIUS + gap) * U
    spec = HumanRegionSpec(
        "neck_front_larynx", "thesis_table_1", stiffness, mass, mode, tuple(surface), tuple(U)
    )
    human = add_human(plant, scene_graph, arm, spec)
    plant.Finalize()
    ctrl = builder.AddSystem(JointStiffnessController(control_plant, kp, kd))
    builder.Connect(
        plant.get_state_output_port(arm.model_instance), ctrl.get_input_port_estimated_state()
    )
    builder.Connect(
        ctrl.get_output_port_actuation(), plant.get_actuation_input_port(arm.model_instance)
    )
    src = builder.AddSystem(TrajectorySource(desired, output_derivative_order=1))
    builder.Connect(src.get_output_port(), ctrl.get_input_port_desired_state())
    force = add_contact_force_output(builder, plant, human)
    logger = builder.AddSystem(VectorLogSink(3, 0.0))  # every publish: every plant step
    builder.Connect(force, logger.get_input_port())
    diagram = builder.Build()
    return diagram, plant, arm, human, logger


def test_only_the_tool_tip_can_touch_the_region():
    actuator = ActuatorModel()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    arm = add_gen3(plant, actuator)
    spec = HumanRegionSpec(
        "neck", "iso_ts_15066", 50e3, 1.2, "collision", (0.45, -0.1, 0.43), (0, -1, 0)
    )
    human = add_human(plant, scene_graph, arm, spec)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    arm_geometries = [
        g
        for b in plant.GetBodyIndices(arm.model_instance)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    ]
    assert human.tool_tip_geometry_id in arm_geometries
    for g in arm_geometries:
        filtered = inspector.CollisionFiltered(human.geometry_id, g)
        assert filtered == (g != human.tool_tip_geometry_id)
    # Series combination of the two point stiffnesses gives the region's k exactly.
    k1, k2 = human.region_stiffness, human.tool_tip_stiffness
    assert k1 * k2 / (k1 + k2) == pytest.approx(50e3, rel=1e-12)


def test_slow_quasi_static_press_force_is_k_times_indentation():
    """Clamping: the tool presses slowly (about 2 mm/s) into a region backed by a wall."""
    actuator = ActuatorModel()
    control_plant, arm0, ctx, _ = _tool_tip_at_home(actuator)
    from pydrake.multibody.tree import JacobianWrtVariable

    j_v = control_plant.CalcJacobianTranslationalVelocity(
        ctx,
        JacobianWrtVariable.kV,
        arm0.tool_tip_frame,
        np.zeros(3),
        control_plant.world_frame(),
        control_plant.world_frame(),
    )
    qdot = np.linalg.pinv(j_v) @ (0.002 * U)  # [rad/s] tool tip at 2 mm/s along U
    t_end = 3.0  # [s]: the reference goes 6 mm along U, 1 mm of it before the face
    desired = PiecewisePolynomial.FirstOrderHold(
        [0.0, t_end], np.column_stack([HOME_Q, HOME_Q + t_end * qdot])
    )
    kp = np.array([4000.0] * 4 + [1000.0] * 3)  # [N m/rad]
    kd = 0.5 * 2 * np.sqrt(kp * 0.05)  # [N m s/rad], moderate damping
    diagram, plant, arm, human, logger = _station("clamping", 0.001, kp, kd, desired, actuator)
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, arm.model_instance, HOME_Q)
    checked = 0
    for t in np.arange(0.5, t_end + 1e-9, 0.25):
        sim.AdvanceTo(t)
        indentation = human.indentation(plant, plant_context, arm.tool_tip_frame)  # [m]
        force = plant.get_generalized_contact_forces_output_port(human.model_instance).Eval(
            plant_context
        )[0]  # [N] on the region along U
        if indentation > 2e-4:
            # The contact force reported after a step belongs to the pose at its start; in a
            # slow press the pose changes by < 2 um per step, far below 2% of the indentation.
            assert force == pytest.approx(K_LARYNX * indentation, rel=0.02)
            checked += 1
    assert checked >= 9
    # The wall holds: under > 20 N for ~2.5 s the region moved by less than 1 um.
    assert abs(human.joint.get_translation(plant_context)) < 1e-6
    log = logger.FindLog(context)
    assert np.max(np.linalg.norm(log.data(), axis=0)) > 20.0  # it really pressed (> 20 N)


@pytest.mark.parametrize(
    ("speed", "stiffness", "mass"),
    [(0.1, K_LARYNX, M_NECK), (0.25, K_LARYNX, M_NECK), (0.1, 50e3, M_NECK)],
)
def test_collision_peak_follows_annex_a(speed, stiffness, mass):
    """A free arm (gravity compensated, no joint damping) hits a free region at ``speed``."""
    actuator = ActuatorModel(joint_damping=[0.0] * 7)
    control_plant, arm0, ctx, _ = _tool_tip_at_home(actuator)
    m_r = tool_tip_operational_mass(control_plant, ctx, arm0, U)  # [kg]
    mu = 1.0 / (1.0 / mass + 1.0 / m_r)  # [kg] Annex A reduced mass
    from pydrake.multibody.tree import JacobianWrtVariable

    j_v = control_plant.CalcJacobianTranslationalVelocity(
        ctx,
        JacobianWrtVariable.kV,
        arm0.tool_tip_frame,
        np.zeros(3),
        control_plant.world_frame(),
        control_plant.world_frame(),
    )
    mass_matrix = control_plant.CalcMassMatrix(ctx)
    # Dynamically consistent joint velocity: the motion an impulse along U would start; the tool
    # tip moves at `speed` along U.
    v0 = np.linalg.solve(mass_matrix, j_v.T @ U) * speed * m_r
    assert j_v @ v0 @ U == pytest.approx(speed, rel=1e-9)
    zero = np.zeros(7)  # kp = kd = 0: the controller only compensates gravity
    desired = PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.zeros((7, 2)))
    diagram, plant, arm, human, logger = _station(
        "collision", 0.0002, zero, zero, desired, actuator, stiffness, mass
    )
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, arm.model_instance, HOME_Q)
    plant.SetVelocities(plant_context, arm.model_instance, v0)
    sim.AdvanceTo(0.1)
    log = logger.FindLog(context)
    peak = float(np.max(np.linalg.norm(log.data(), axis=0)))  # [N]
    expected = speed * np.sqrt(mu * stiffness)  # [N] Annex A
    # SAP's implicit step removes some energy during the ~20 ms contact (about 10% of the peak
    # at 1 ms, omega dt ~ 0.15): within the 15% but not above the Annex A value.
    assert peak == pytest.approx(expected, rel=0.15)
    assert peak <= expected * 1.01


def test_spec_rejects_bad_input():
    good = dict(
        name="neck",
        table="iso_ts_15066",
        stiffness=5e4,
        mass=1.2,
        mode="collision",
        surface_point=(0.4, 0.0, 0.4),
        approach=(0, -1, 0),
    )
    with pytest.raises(UnknownNameError, match="human.mode"):
        HumanRegionSpec(**{**good, "mode": "squeeze"})
    with pytest.raises(ParameterError, match="stiffness"):
        HumanRegionSpec(**{**good, "stiffness": -1.0})
    with pytest.raises(ParameterError, match="human.position"):
        HumanRegionSpec(**{**good, "surface_point": (0.4, float("nan"), 0.4)})
    with pytest.raises(ParameterError, match="approach"):
        HumanRegionSpec(**{**good, "approach": (0, 0, 0)})
