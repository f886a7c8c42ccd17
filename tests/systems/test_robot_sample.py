"""The robot sample bus against independent truths: published home pose, finite differences of
forward kinematics, the potential energy's gradient for the gravity force. (The mass matrix and
bias term left the bus; their checks moved to the estimator's inverse dynamics tests.)"""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from hrisafe.errors import ParameterError, UnknownNameError
from hrisafe.models.gen3 import HOME_Q, add_gen3, make_gen3_plant
from hrisafe.systems.robot_sample import SAMPLE, RobotSampler, fill_robot_sample


@pytest.fixture(scope="module")
def kin():
    plant, gen3 = make_gen3_plant()
    return plant, gen3, plant.CreateDefaultContext()


def _sample(kin, q, v):
    plant, gen3, ctx = kin
    out = np.full(SAMPLE.size, np.nan)
    fill_robot_sample(plant, ctx, plant.world_frame(), gen3.end_effector_frame, np.r_[q, v], out)
    return out


def _pose(kin, q):
    s = _sample(kin, q, np.zeros(7))
    return s[SAMPLE.p_WE].copy(), SAMPLE.view(s, "R_WE").copy()


def test_layout_is_contiguous_and_complete():
    stops = 0
    for name in SAMPLE.fields:
        sl = getattr(SAMPLE, name)
        assert sl.start == stops
        stops = sl.stop
    assert stops == SAMPLE.size == 7 + 7 + 3 + 9 + 6 + 42


def test_fills_every_entry_and_state(kin):
    q = HOME_Q + 0.1
    v = np.linspace(-0.3, 0.3, 7)
    s = _sample(kin, q, v)
    assert np.all(np.isfinite(s))
    np.testing.assert_array_equal(s[SAMPLE.q], q)
    np.testing.assert_array_equal(s[SAMPLE.v], v)


def test_home_flange_position_matches_reference(kin):
    # shared/reference/kinova_gen3_7dof.yaml: end_effector at about (0.4567, 0.0013, 0.4337) m.
    p, R = _pose(kin, HOME_Q)
    np.testing.assert_allclose(p, [0.4567, 0.0013, 0.4337], atol=1e-4)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_spatial_velocity_and_jacobian_match_finite_differences(kin, seed):
    rng = np.random.default_rng(seed)
    q = HOME_Q + rng.uniform(-0.4, 0.4, 7)
    v = rng.uniform(-1.0, 1.0, 7)
    s = _sample(kin, q, v)
    h = 1e-6
    p_plus, R_plus = _pose(kin, q + h * v)
    p_minus, R_minus = _pose(kin, q - h * v)
    v_fd = (p_plus - p_minus) / (2 * h)
    # R_dot R^T = [w]x
    _, R0 = _pose(kin, q)
    W = (R_plus - R_minus) / (2 * h) @ R0.T
    w_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(s[SAMPLE.V_WE], np.r_[w_fd, v_fd], atol=1e-6)
    np.testing.assert_allclose(SAMPLE.view(s, "J_WE") @ v, s[SAMPLE.V_WE], atol=1e-12)


def test_gravity_is_minus_gradient_of_potential(kin):
    plant, gen3, ctx = kin
    q = HOME_Q + 0.2
    s = np.full(SAMPLE.size + 7, np.nan)
    fill_robot_sample(
        plant,
        ctx,
        plant.world_frame(),
        gen3.end_effector_frame,
        np.r_[q, np.zeros(7)],
        s,
        with_gravity=True,
    )
    np.testing.assert_array_equal(s[: SAMPLE.size], _sample(kin, q, np.zeros(7)))
    h = 1e-6

    def V(qq):
        plant.SetPositions(ctx, qq)
        return plant.CalcPotentialEnergy(ctx)

    grad = np.array([(V(q + h * e) - V(q - h * e)) / (2 * h) for e in np.eye(7)])
    np.testing.assert_allclose(s[SAMPLE.size :], -grad, atol=1e-6)


def test_sampler_in_a_diagram_samples_the_state_the_plant_reached():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    add_gen3(plant)
    plant.Finalize()
    sampler = builder.AddSystem(RobotSampler())
    builder.Connect(plant.get_state_output_port(), sampler.get_robot_state_input_port())
    sim = Simulator(builder.Build())
    root = sim.get_mutable_context()
    q0 = HOME_Q + 0.05
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root), q0)
    sim.Initialize()
    bus = sampler.get_robot_sample_output_port().Eval(sampler.GetMyContextFromRoot(root))
    np.testing.assert_array_equal(bus[SAMPLE.q], q0)  # initialization event sampled x(0)
    sim.AdvanceTo(0.05)  # unactuated: the arm falls, so the state changes every tick
    bus = sampler.get_robot_sample_output_port().Eval(sampler.GetMyContextFromRoot(root))
    x = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(root))
    assert np.abs(x[7:]).max() > 1e-2
    np.testing.assert_allclose(bus[0:14], x, atol=0, rtol=0)
    np.testing.assert_allclose(bus, _sample_plantless(x), rtol=1e-12, atol=1e-12)


def _sample_plantless(x):
    plant, gen3 = make_gen3_plant()
    out = np.zeros(SAMPLE.size)
    ctx = plant.CreateDefaultContext()
    fill_robot_sample(plant, ctx, plant.world_frame(), gen3.end_effector_frame, x, out)
    return out


def test_bad_input():
    with pytest.raises(ParameterError, match="time_step"):
        RobotSampler(time_step=0.0)
    with pytest.raises(ParameterError, match="initial_state"):
        RobotSampler(initial_state=np.zeros(7))
    with pytest.raises(ParameterError, match="actuator"):
        RobotSampler(actuator="gen3")
    with pytest.raises(UnknownNameError, match="known: J_WE"):
        SAMPLE.view(np.zeros(SAMPLE.size), "jacobian")
