"""Contact isolation from the joint-torque residual: the right link, the force, the point."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.models.gen3 import HOME_Q, TOOL_TIP_RADIUS, make_gen3_plant
from hrisafe.models.gen3.links import MOVING_LINKS, link_capsule
from hrisafe.systems.contact_isolation import ContactIsolator

#: A generic configuration (no joint at a singular or symmetric angle).
Q = HOME_Q + np.array([0.3, -0.2, 0.25, 0.2, -0.3, 0.25, 0.4])
FORCE = 30.0  # [N]


@pytest.fixture(scope="module")
def arm():
    plant, gen3 = make_gen3_plant()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, Q)
    return plant, gen3, context


@pytest.fixture(scope="module")
def isolator():
    return ContactIsolator()


def _torque(plant, context, frame, p_F, f_W) -> np.ndarray:
    """tau = J_p^T f for a force f_W [N] at the point p_F of ``frame``, by Drake's Jacobian."""
    J = plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, frame, p_F, plant.world_frame(), plant.world_frame()
    )
    return J.T @ f_W


def _pressed(plant, gen3, context, link, z_frac, phi):
    """A normal push of FORCE into the link's surface at (axial fraction, angle): the point in
    W, the force on the arm in W, the joint torques."""
    c = link_capsule(link)
    (p_L,), (n_L,) = c.surface_at(c.length * (z_frac - 0.5), phi)
    frame = plant.GetBodyByName(link, gen3.model_instance).body_frame()
    X = plant.CalcRelativeTransform(context, plant.world_frame(), frame)
    f_W = -FORCE * (X.rotation() @ n_L)
    return X @ p_L, f_W, _torque(plant, context, frame, p_L, f_W)


@pytest.mark.parametrize("link", MOVING_LINKS[2:])
@pytest.mark.parametrize("where", [(0.3, 0.7), (0.75, 3.9)])
def test_a_push_on_a_link_is_found_on_that_link(arm, isolator, link, where):
    plant, gen3, context = arm
    point, force, tau = _pressed(plant, gen3, context, link, *where)
    found = isolator.isolate(Q, tau)
    assert found.part == link
    assert found.magnitude == pytest.approx(FORCE, rel=0.05)
    assert np.linalg.norm(found.point - point) < 0.02  # [m]


def test_near_the_base_the_region_picks_among_the_points_that_fit(arm, isolator):
    """Two joints cannot place a point on the first half-arm; the region's position can."""
    plant, gen3, context = arm
    link = "half_arm_1_link"
    point, force, tau = _pressed(plant, gen3, context, link, 0.75, 3.9)
    region = point - 0.03 * force / FORCE  # [m] 3 cm out along the push: where the person is
    found = isolator.isolate(Q, tau, hint=region)
    assert found.part == link and found.last_joint == 2
    assert found.magnitude == pytest.approx(FORCE, rel=0.05)
    assert np.linalg.norm(found.point - point) < 0.02
    # Without the region it still finds the link, and a point and force that reproduce the
    # torques (here 6 cm away from the true point: the torques cannot tell).
    blind = isolator.isolate(Q, tau)
    assert blind.part == link
    frame = plant.GetBodyByName(link, gen3.model_instance).body_frame()
    p_F = plant.CalcRelativeTransform(context, frame, plant.world_frame()) @ blind.point
    assert np.allclose(_torque(plant, context, frame, p_F, blind.force), tau, atol=1e-6)


def test_a_radial_push_on_the_shoulder_is_a_blind_spot(arm, isolator):
    """The shoulder's cylinder is (within 2.4 degrees) coaxial with joint 1: a frictionless
    push on it passes (nearly) through the axis and no joint feels it."""
    plant, gen3, context = arm
    _, _, tau = _pressed(plant, gen3, context, "shoulder_link", 0.75, 3.9)
    assert np.max(np.abs(tau)) < 0.1 < isolator.threshold[0]  # [N m] of a 30 N push
    assert isolator.isolate(Q, tau).part is None


@pytest.mark.parametrize("direction", [(0.0, -1.0, 0.0), (0.6, 0.0, -0.8)])
def test_a_push_on_the_tool_tip_is_still_the_tool(arm, isolator, direction):
    plant, gen3, context = arm
    u = np.asarray(direction)
    f_W = FORCE * u  # the person pushes the tip along u: the contact is on the tip's -u side
    tip = gen3.tool_tip_frame
    centre = plant.CalcRelativeTransform(context, plant.world_frame(), tip).translation()
    tau = _torque(plant, context, tip, np.zeros(3), f_W)
    found = isolator.isolate(Q, tau)
    assert found.part == "tool"
    assert np.allclose(found.force, f_W, atol=1e-6 * FORCE)
    assert np.linalg.norm(found.point - (centre - TOOL_TIP_RADIUS * u)) < 1e-9


def test_no_significant_residual_is_no_contact(isolator):
    found = isolator.isolate(Q, np.full(7, 0.4 * isolator.threshold))
    assert found.part is None and found.last_joint == 0 and found.magnitude == 0.0
