"""Annex A inputs read off a simulated collision: shared by the collision tests."""

import numpy as np

from hrisafe.diagrams.human import tool_tip_jacobian, tool_tip_operational_mass
from hrisafe.models.gen3 import make_gen3_plant


def first_impact(result, u=(0.0, -1.0, 0.0), window=100):
    """(tool-tip speed along u just before contact [m/s], the robot's operational-space mass
    at the tool tip along u there [kg], the peak contact force in the next ``window`` log
    samples [N]) of a run's first contact."""
    log = result.log
    u = np.asarray(u, dtype=float)
    force = np.linalg.norm(log["contact_force"], axis=1)
    i0 = int(np.flatnonzero(force > 0)[0])
    plant, gen3 = make_gen3_plant(result.config.actuator)
    ctx = plant.CreateDefaultContext()
    x = log["robot_state"][i0 - 1]
    plant.SetPositionsAndVelocities(ctx, x)
    j_v = tool_tip_jacobian(plant, ctx, gen3)
    speed = float(u @ j_v @ x[7:])
    mass = tool_tip_operational_mass(plant, ctx, gen3, u)
    return speed, mass, float(np.max(force[i0 : i0 + window]))
