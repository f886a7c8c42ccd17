"""The Gen3 model against independent truths: published masses and home pose, energy gradients,
finite differences of forward kinematics."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import (
    HOME_Q,
    JOINT_NAMES,
    ActuatorModel,
    make_gen3_plant,
)

# Link masses of GEN3_URDF_V12 [kg] (shared/reference/kinova_gen3_7dof.yaml), summed by hand:
# 1.697 + 1.3773 + 2 * 1.1636 + 0.9302 + 2 * 0.6781 + 0.5006 = 8.1885
PUBLISHED_TOTAL_MASS = 8.1885


@pytest.fixture(scope="module")
def gen3():
    plant, g = make_gen3_plant()
    return plant, g, plant.CreateDefaultContext()


def test_total_mass_matches_published_links(gen3):
    plant, g, _ = gen3
    total = sum(plant.get_body(b).default_mass() for b in plant.GetBodyIndices(g.model_instance))
    assert total == pytest.approx(PUBLISHED_TOTAL_MASS, abs=1e-9)


def test_end_effector_at_home_matches_reference(gen3):
    plant, g, ctx = gen3
    plant.SetPositions(ctx, HOME_Q)
    p = plant.CalcRelativeTransform(ctx, plant.world_frame(), g.end_effector_frame).translation()
    # Reference (kinova_gen3_7dof.yaml, checked with Drake there): about (0.4567, 0.0013, 0.4337).
    np.testing.assert_allclose(p, [0.4567, 0.0013, 0.4337], atol=1e-4)


def test_limits_are_the_operational_ones(gen3):
    plant, g, _ = gen3
    expected = {"joint_2": 2.24, "joint_4": 2.57, "joint_6": 2.09}
    for i, name in enumerate(JOINT_NAMES):
        joint = plant.GetJointByName(name, g.model_instance)
        lim = expected.get(name)
        if lim is None:
            assert np.isinf(joint.position_upper_limits()[0])
        else:
            assert joint.position_lower_limits()[0] == pytest.approx(-lim)
            assert joint.position_upper_limits()[0] == pytest.approx(lim)
        assert joint.velocity_upper_limits()[0] == pytest.approx(1.3963 if i < 4 else 1.2218)
    effort = [plant.get_joint_actuator(a).effort_limit() for a in plant.GetJointActuatorIndices()]
    np.testing.assert_allclose(effort, [39] * 4 + [9] * 3)


def _potential_energy(plant, ctx, q):
    plant.SetPositions(ctx, q)
    return plant.CalcPotentialEnergy(ctx)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gravity_torque_is_minus_gradient_of_potential(gen3, seed):
    plant, _, ctx = gen3
    q = HOME_Q + np.random.default_rng(seed).uniform(-0.5, 0.5, 7)
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, np.zeros(7))
    tau_g = plant.CalcGravityGeneralizedForces(ctx).copy()
    h = 1e-6
    grad = np.array(
        [
            (_potential_energy(plant, ctx, q + h * e) - _potential_energy(plant, ctx, q - h * e))
            / (2 * h)
            for e in np.eye(7)
        ]
    )
    # Drake's tau_g is the generalized gravity force: tau_g = -dV/dq.
    np.testing.assert_allclose(tau_g, -grad, atol=1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_translational_jacobian_matches_finite_differences(gen3, seed):
    plant, g, ctx = gen3
    q = HOME_Q + np.random.default_rng(seed).uniform(-0.3, 0.3, 7)

    def fk(qq):
        plant.SetPositions(ctx, qq)
        return plant.CalcRelativeTransform(ctx, plant.world_frame(), g.tool_tip_frame)

    plant.SetPositions(ctx, q)
    J = plant.CalcJacobianSpatialVelocity(
        ctx,
        JacobianWrtVariable.kV,
        g.tool_tip_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    h = 1e-6
    Jv = np.zeros((3, 7))
    Jw = np.zeros((3, 7))
    for i, e in enumerate(np.eye(7)):
        Xp, Xm = fk(q + h * e), fk(q - h * e)
        Jv[:, i] = (Xp.translation() - Xm.translation()) / (2 * h)
        dR = (Xp.rotation().matrix() - Xm.rotation().matrix()) / (2 * h)
        W = dR @ fk(q).rotation().matrix().T  # skew(omega)
        Jw[:, i] = [W[2, 1], W[0, 2], W[1, 0]]
    np.testing.assert_allclose(J[3:], Jv, atol=1e-6)
    np.testing.assert_allclose(J[:3], Jw, atol=1e-6)


def test_reflected_rotor_inertia_enters_mass_matrix():
    bare_plant, _ = make_gen3_plant(ActuatorModel.bare())
    plant, _ = make_gen3_plant(ActuatorModel())
    c0, c1 = bare_plant.CreateDefaultContext(), plant.CreateDefaultContext()
    bare_plant.SetPositions(c0, HOME_Q)
    plant.SetPositions(c1, HOME_Q)
    dM = plant.CalcMassMatrix(c1) - bare_plant.CalcMassMatrix(c0)
    # gear_ratio^2 * rotor_inertia: 100^2 * 1.5e-6 = 0.015, 100^2 * 1.928e-6 = 0.01928 [kg m^2]
    np.testing.assert_allclose(dM, np.diag([0.015] * 4 + [0.01928] * 3), atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"gear_ratio": [100.0] * 6}, "actuator.gear_ratio must have length 7"),
        ({"joint_damping": -1.0}, "actuator.joint_damping must be >= 0"),
        ({"rotor_inertia": [float("nan")] * 7}, "actuator.rotor_inertia must be finite"),
    ],
)
def test_actuator_model_rejects_bad_input(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        ActuatorModel(**kwargs)
