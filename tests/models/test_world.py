"""The true arm against the nominal one: masses add up as configured, drive-train scales apply."""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from hrisafe.models.gen3 import MOVING_MASS, ActuatorModel, add_gen3
from hrisafe.models.world import WorldConfig, add_world_gen3, world_actuator


def _total_mass(world: WorldConfig | None) -> float:
    plant = MultibodyPlant(0.0)
    gen3 = add_world_gen3(plant, ActuatorModel(), world) if world else add_gen3(plant)
    plant.Finalize()
    bodies = plant.GetBodyIndices(gen3.model_instance)
    return sum(plant.get_body(b).default_mass() for b in bodies)


def test_link_mass_scale_and_payload_add_up():
    nominal = _total_mass(None)
    scale = [1.1, 0.9, 1.0, 1.2, 1.0, 0.8, 1.05]
    world = WorldConfig(link_mass_scale=scale, payload_mass=0.4)
    masses = [1.3773, 1.1636, 1.1636, 0.9302, 0.6781, 0.6781, 0.5006]  # [kg] GEN3_URDF_V12
    expected = nominal - MOVING_MASS + float(np.dot(scale, masses)) + 0.4
    assert abs(_total_mass(world) - expected) < 1e-9
    assert abs(_total_mass(WorldConfig()) - nominal) < 1e-12


def test_world_actuator_scales_the_nominal_drive_train():
    nominal = ActuatorModel()
    world = WorldConfig(gear_ratio_scale=[0.5] * 7, joint_damping_scale=[2.0] * 7)
    world.viscous_friction = [0.25] * 7
    true = world_actuator(nominal, world)
    np.testing.assert_allclose(true.reflected_inertia(), 0.25 * nominal.reflected_inertia())
    np.testing.assert_allclose(true.joint_damping, 2.0 * np.asarray(nominal.joint_damping) + 0.25)
