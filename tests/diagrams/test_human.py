"""The body-region contact model against ISO/TS 15066 Annex A's two-body model.

Independent of the project's controllers: the arm is held (or left free, gravity compensated)
by Drake's C++ JointStiffnessController, so these tests check the contact model alone.
Truths: F = k * indentation with the indentation measured from the geometry (sphere centre and
face plane), and the Annex A energy balance 1/2 mu v^2 = F^2 / (2 k), i.e. F_peak = v sqrt(mu k),
with mu from m_H and the arm's operational-space mass at the tool tip computed from Drake's mass
matrix.
"""

from dataclasses import dataclass

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import JointStiffnessController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.diagrams.human import (
    RETURN_DAMPING,
    RETURN_STIFFNESS,
    HumanRegionSpec,
    add_contact_force_output,
    add_human,
    tool_tip_jacobian,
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


#: Joint stiffness and damping of the slow presses [N m/rad], [N m s/rad] (moderate damping).
PRESS_KP = np.array([4000.0] * 4 + [1000.0] * 3)
PRESS_KD = 0.5 * 2 * np.sqrt(PRESS_KP * 0.05)


def _press_reference(actuator, speed, t_end):
    """Desired joint positions moving the tool tip at ``speed`` [m/s] along U for ``t_end`` [s]
    (first order in the joints: the tip's speed is exact at the start)."""
    control_plant, arm0, ctx, _ = _tool_tip_at_home(actuator)
    qdot = np.linalg.pinv(tool_tip_jacobian(control_plant, ctx, arm0)) @ (speed * U)  # [rad/s]
    return PiecewisePolynomial.FirstOrderHold(
        [0.0, t_end], np.column_stack([HOME_Q, HOME_Q + t_end * qdot])
    )


@dataclass
class Rig:
    """The test station: its diagram, the plant and the handles, and two loggers (every step):
    the force on the tool [N] (3) and the region's joint state (2)."""

    diagram: object
    plant: object
    arm: object
    human: object
    force_logger: object
    region_logger: object


def _station(mode, gap, kp, kd, desired, actuator, stiffness=K_LARYNX, mass=M_NECK, wall_gap=0.0):
    """Gen3 + region (face ``gap`` [m] ahead of the tool tip along U, its wall ``wall_gap`` [m]
    behind the face) + joint-space controller.

    ``desired`` is a PiecewisePolynomial of the desired joint positions (its derivative is the
    desired velocity).
    """
    control_plant, _, _, p_tip = _tool_tip_at_home(actuator)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    arm = add_gen3(plant, actuator)
    surface = p_tip + (TOOL_TIP_RADIUS + gap) * U
    spec = HumanRegionSpec(
        "neck_front_larynx",
        "thesis_table_1",
        stiffness,
        mass,
        mode,
        tuple(surface),
        tuple(U),
        wall_gap=wall_gap,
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
    region_logger = builder.AddSystem(VectorLogSink(2, 0.0))  # [s [m], ds/dt [m/s]]
    builder.Connect(
        plant.get_state_output_port(human.model_instance), region_logger.get_input_port()
    )
    return Rig(builder.Build(), plant, arm, human, logger, region_logger)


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
    t_end = 3.0  # [s]: the reference goes 6 mm along U, 1 mm of it before the face
    desired = _press_reference(actuator, 0.002, t_end)
    rig = _station("clamping", 0.001, PRESS_KP, PRESS_KD, desired, actuator)
    plant, arm, human, logger = rig.plant, rig.arm, rig.human, rig.force_logger
    sim = Simulator(rig.diagram)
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


def test_clamping_gap_region_moves_freely_then_is_pinned_by_its_wall():
    """A clamping region 2 mm in front of its wall: the same slow press first pushes it along
    (Newton's law on the region: only the tool's force, the weak return spring and damping act),
    then the wall pins it at s = wall_gap and the force is k times the indentation."""
    actuator = ActuatorModel()
    wall_gap = 0.002  # [m]
    desired = _press_reference(actuator, 0.002, 3.0)  # 6 mm of reference, 1 mm before the face
    rig = _station("clamping", 0.001, PRESS_KP, PRESS_KD, desired, actuator, wall_gap=wall_gap)
    sim = Simulator(rig.diagram)
    context = sim.get_mutable_context()
    plant_context = rig.plant.GetMyMutableContextFromRoot(context)
    rig.plant.SetPositions(plant_context, rig.arm.model_instance, HOME_Q)
    sim.AdvanceTo(3.5)
    forces = rig.force_logger.FindLog(context)
    on_region = -(forces.data().T @ U)  # [N] the tool's force on the region along u
    s, v = rig.region_logger.FindLog(context).data()  # [m], [m/s]
    dt = 1e-3  # [s] the plant step

    # Free phase (clear of the wall's constraint): the force logged after step n -> n+1 is that
    # step's; SAP's momentum balance m (v_n+1 - v_n) / dt = f - b v_n+1 - k s_n+1.
    free = np.flatnonzero(s[1:] < 0.95 * wall_gap)
    acceleration_force = M_NECK * np.diff(v)[free] / dt  # [N]
    applied = on_region[1:][free] - RETURN_DAMPING * v[1:][free] - RETURN_STIFFNESS * s[1:][free]
    assert np.max(np.abs(on_region[1:][free])) > 0.05  # the tool did push it
    assert np.max(np.abs(acceleration_force - applied)) < 1e-3
    # It was pushed along, not pressed: half way to the wall the force is under 1 N (pinned
    # from the start, the same tool travel presses k * 1 mm = 10 N).
    half = np.flatnonzero(s > 0.5 * wall_gap)[0]
    assert on_region[half] < 1.0

    # Pinned: the region sits on its wall and F = k * indentation (geometry) to 0.1%.
    assert rig.human.joint.get_translation(plant_context) == pytest.approx(wall_gap, abs=2e-8)
    indentation = rig.human.indentation(rig.plant, plant_context, rig.arm.tool_tip_frame)
    assert indentation > 1e-3  # [m] the press went 1 mm past the wall's reach
    assert on_region[-1] == pytest.approx(K_LARYNX * indentation, rel=1e-3)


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
    j_v = tool_tip_jacobian(control_plant, ctx, arm0)
    mass_matrix = control_plant.CalcMassMatrix(ctx)
    # Dynamically consistent joint velocity: the motion an impulse along U would start; the tool
    # tip moves at `speed` along U.
    v0 = np.linalg.solve(mass_matrix, j_v.T @ U) * speed * m_r
    assert j_v @ v0 @ U == pytest.approx(speed, rel=1e-9)
    zero = np.zeros(7)  # kp = kd = 0: the controller only compensates gravity
    desired = PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.zeros((7, 2)))
    rig = _station("collision", 0.0002, zero, zero, desired, actuator, stiffness, mass)
    plant, arm, logger = rig.plant, rig.arm, rig.force_logger
    sim = Simulator(rig.diagram)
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
    with pytest.raises(ParameterError, match=r"human.wall_gap \[m\].*needs human.mode 'clamp"):
        HumanRegionSpec(**{**good, "wall_gap": 0.01})
    with pytest.raises(ParameterError, match=r"human.wall_gap \[m\].*0.5"):
        HumanRegionSpec(**{**good, "mode": "clamping", "wall_gap": 0.6})
