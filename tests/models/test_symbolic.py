"""The CasADi arm against Drake's own plant at random states: pose, Jacobian, gravity, mass
matrix and the InverseDynamics system (reflected inertia and joint damping included)."""

import casadi as ca
import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.controllers import InverseDynamics

from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import NUM_JOINTS, ActuatorModel, make_gen3_plant
from hrisafe.models.gen3.symbolic import arm_from_plant, symbolic_arm

TOL = 1e-12  # rounding of ~1e3 flops on O(1-10) numbers

ACTUATORS = {
    "default": ActuatorModel(),
    "bare": ActuatorModel.bare(),
    "custom": ActuatorModel(rotor_inertia=3e-6, gear_ratio=[80.0] * 7, joint_damping=2.5),
}


def _functions(actuator):
    arm = symbolic_arm(actuator)
    q, v, a = (ca.SX.sym(n, NUM_JOINTS) for n in "qva")
    pose = arm.pose(q)
    return ca.Function(
        "arm",
        [q, v, a],
        [pose.p, pose.R, arm.jacobian(q), arm.gravity(q), arm.inverse_dynamics(q, v, a)]
        + [arm.mass_matrix(q)],
    )


@pytest.mark.parametrize("name", list(ACTUATORS))
def test_symbolic_arm_matches_drake_at_random_states(name):
    actuator = ACTUATORS[name]
    f = _functions(actuator)
    plant, gen3 = make_gen3_plant(actuator)
    ctx = plant.CreateDefaultContext()
    inverse_dynamics = InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics)
    id_ctx = inverse_dynamics.CreateDefaultContext()
    W, E = plant.world_frame(), gen3.end_effector_frame
    rng = np.random.default_rng(42)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, NUM_JOINTS)  # [rad]
        v = rng.uniform(-1.5, 1.5, NUM_JOINTS)  # [rad/s]
        a = rng.uniform(-10.0, 10.0, NUM_JOINTS)  # [rad/s^2]
        p, R, J, tau_g, tau, M = (np.asarray(x) for x in f(q, v, a))
        plant.SetPositionsAndVelocities(ctx, np.r_[q, v])
        X_WE = plant.CalcRelativeTransform(ctx, W, E)
        J_ref = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, E, np.zeros(3), W, W)
        inverse_dynamics.get_input_port_estimated_state().FixValue(id_ctx, np.r_[q, v])
        inverse_dynamics.get_input_port_desired_acceleration().FixValue(id_ctx, a)
        tau_ref = inverse_dynamics.get_output_port_generalized_force().Eval(id_ctx)
        np.testing.assert_allclose(p.ravel(), X_WE.translation(), atol=TOL, rtol=0)
        np.testing.assert_allclose(R, X_WE.rotation().matrix(), atol=TOL, rtol=0)
        np.testing.assert_allclose(J, J_ref, atol=TOL, rtol=0)
        np.testing.assert_allclose(
            tau_g.ravel(), plant.CalcGravityGeneralizedForces(ctx), atol=TOL, rtol=0
        )
        np.testing.assert_allclose(tau.ravel(), tau_ref, atol=TOL * 10, rtol=0)
        np.testing.assert_allclose(M, plant.CalcMassMatrix(ctx), atol=TOL, rtol=0)


def test_drive_train_terms_are_the_actuator_model():
    # ID(q, v, a) - rigid ID = I_r a + D v: the reflected inertia and damping, read from the
    # ActuatorModel, not from the links.
    actuator = ACTUATORS["custom"]
    arm = symbolic_arm(actuator)
    q, v, a = np.full(7, 0.3), np.linspace(-1, 1, 7), np.linspace(2, -2, 7)
    extra = ca.evalf(arm.inverse_dynamics(q, v, a) - arm.rigid_inverse_dynamics(q, v, a))
    expected = actuator.reflected_inertia() * a + np.asarray(actuator.joint_damping) * v
    np.testing.assert_allclose(np.asarray(extra).ravel(), expected, atol=1e-13)
    np.testing.assert_allclose(actuator.reflected_inertia(), 80.0**2 * 3e-6)


def test_jacobian_is_the_derivative_of_the_pose():
    # Independent of Drake: the linear rows are d p_WE / dq (central differences).
    arm = symbolic_arm()
    q = ca.SX.sym("q", 7)
    f = ca.Function("p", [q], [arm.pose(q).p, arm.jacobian(q)])
    q0 = np.array([0.1, 0.4, -0.3, -1.2, 0.2, 0.9, 1.3])
    _, J = f(q0)
    h = 1e-6
    fd = np.column_stack(
        [
            (np.asarray(f(q0 + h * e)[0]) - np.asarray(f(q0 - h * e)[0])).ravel() / (2 * h)
            for e in np.eye(7)
        ]
    )
    np.testing.assert_allclose(np.asarray(J)[3:], fd, atol=1e-8)


def test_arm_from_plant_needs_a_finalized_plant():
    from pydrake.multibody.plant import MultibodyPlant

    with pytest.raises(ParameterError, match="finalized"):
        arm_from_plant(MultibodyPlant(0.0), "end_effector", np.zeros(7), np.zeros(7))
