"""The Cartesian PD controller against independent truths: closed-form orientation errors, Drake's
inverse dynamics, the published effort limits, and simulated holds/steps on a discrete plant."""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.defaults import KD_ORIENTATION_FACTOR
from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import EFFORT_LIMITS, HOME_Q, ActuatorModel, add_gen3, make_gen3_plant
from hrisafe.systems.cartesian_pd_controller import (
    CartesianPdController,
    orientation_error,
    orientation_error_map,
    orientation_error_vee,
)
from hrisafe.systems.robot_sample import SAMPLE

DT = 1e-3  # [s]


def _home_pose():
    plant, gen3 = make_gen3_plant()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, HOME_Q)
    return plant.CalcRelativeTransform(ctx, plant.world_frame(), gen3.end_effector_frame)


def _build(p_d, R_d, *, stop=None, actuator=None, log_period=None, **kwargs):
    """Plant (1 ms, SAP) + controller with constant targets; ``stop`` a ZOH PiecewisePolynomial."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=DT), builder)
    add_gen3(plant, actuator)
    plant.Finalize()
    ctrl = builder.AddSystem(CartesianPdController(actuator, **kwargs))
    builder.Connect(plant.get_state_output_port(), ctrl.get_robot_state_input_port())
    builder.Connect(ctrl.get_joint_torque_output_port(), plant.get_actuation_input_port())
    quat = RotationMatrix(R_d).ToQuaternion().wxyz()
    for port, value in (
        (ctrl.get_desired_position_input_port(), p_d),
        (ctrl.get_desired_velocity_input_port(), np.zeros(3)),
        (ctrl.get_desired_orientation_input_port(), quat),
    ):
        builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(), port)
    if stop is None:
        stop_src = builder.AddSystem(ConstantVectorSource([0.0]))
    else:
        stop_src = builder.AddSystem(TrajectorySource(stop))
    builder.Connect(stop_src.get_output_port(), ctrl.get_stop_input_port())
    logs = {}
    if log_period is not None:
        for name, port in (
            ("torque", ctrl.get_joint_torque_output_port()),
            ("sample", ctrl.get_robot_sample_output_port()),
        ):
            sink = builder.AddSystem(VectorLogSink(port.size(), log_period))
            builder.Connect(port, sink.get_input_port())
            logs[name] = sink
    sim = Simulator(builder.Build())
    root = sim.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root), HOME_Q)
    sim.Initialize()
    return sim, plant, ctrl, logs


def _pose_error(ctrl, sim, p_d, R_d):
    bus = ctrl.get_robot_sample_output_port().Eval(ctrl.GetMyContextFromRoot(sim.get_context()))
    R = SAMPLE.view(bus, "R_WE")
    angle = RotationMatrix(R_d @ R.T).ToAngleAxis().angle()
    return np.linalg.norm(bus[SAMPLE.p_WE] - p_d), angle, bus


# --- orientation error ---------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_orientation_error_forms_agree_and_match_axis_angle(seed):
    rng = np.random.default_rng(seed)
    R = RotationMatrix(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3))).matrix()
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    theta = rng.uniform(0.05, 2.5)  # [rad]
    # R_d = Rot(axis, theta) R: the rotation from R to R_d, expressed in W, is (axis, theta).
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    Rot = np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K  # Rodrigues
    R_d = Rot @ R
    e_cross = orientation_error(R, R_d)
    np.testing.assert_allclose(e_cross, np.sin(theta) * axis, atol=1e-12)  # closed form
    np.testing.assert_allclose(orientation_error_vee(R, R_d), e_cross, atol=1e-12)
    np.testing.assert_allclose(orientation_error_map(R_d) @ R.reshape(-1), e_cross, atol=1e-12)


def test_default_damping_follows_eq_5_9_and_half_eq_5_10():
    # Position: the thesis's eq. 5.9. Orientation: half its eq. 5.10 (0.2 instead of 0.4), the
    # factor hrisafe's wrist tolerates measurement latency with (tests/diagrams/
    # test_orientation_latency.py).
    c = CartesianPdController()
    np.testing.assert_allclose(c.kd_position, 1.6 * np.sqrt(1800.0))  # eq. 5.9: 67.88
    np.testing.assert_allclose(c.kd_orientation, 0.2 * np.sqrt(200.0))  # 2.828
    assert c.kd_position[0] == pytest.approx(67.88, abs=0.01)
    assert c.kd_orientation[0] == pytest.approx(2.828, abs=0.001)


# --- one update, no simulation -------------------------------------------------------------


def _one_update(ctrl, x, p_d, quat, v_d=(0, 0, 0), stop=0.0):
    ctx = ctrl.CreateDefaultContext()
    ctrl.get_robot_state_input_port().FixValue(ctx, x)
    ctrl.get_desired_position_input_port().FixValue(ctx, p_d)
    ctrl.get_desired_velocity_input_port().FixValue(ctx, v_d)
    ctrl.get_desired_orientation_input_port().FixValue(ctx, quat)
    ctrl.get_stop_input_port().FixValue(ctx, [stop])
    values = ctrl.EvalUniquePeriodicDiscreteUpdate(ctx)
    ctx.SetDiscreteState(values)
    return ctrl.get_joint_torque_output_port().Eval(ctx), ctx


def _updates(ctrl, ctx, n):
    """``n`` more updates in ``ctx``; the commanded force after each (n, 3) [N]."""
    forces = []
    for _ in range(n):
        ctx.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(ctx))
        forces.append(ctrl.get_commanded_force_output_port().Eval(ctx).copy())
    return np.array(forces)


def _home_jacobian():
    plant, gen3 = make_gen3_plant()
    pctx = plant.CreateDefaultContext()
    plant.SetPositions(pctx, HOME_Q)
    from pydrake.multibody.tree import JacobianWrtVariable

    return plant.CalcJacobianSpatialVelocity(
        pctx,
        JacobianWrtVariable.kV,
        gen3.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )


def test_gravity_compensation_equals_inverse_dynamics_at_rest():
    plant, gen3 = make_gen3_plant()
    pctx = plant.CreateDefaultContext()
    q = HOME_Q + np.array([0.3, -0.2, 0.1, 0.2, -0.3, 0.1, 0.2])
    plant.SetPositions(pctx, q)
    X = plant.CalcRelativeTransform(pctx, plant.world_frame(), gen3.end_effector_frame)
    # Inverse dynamics with v = 0, v_dot = 0: the torque that holds the arm still against gravity.
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(pctx, forces)  # gravity
    tau_id = plant.CalcInverseDynamics(pctx, np.zeros(7), forces)
    ctrl = CartesianPdController(q_posture=q)  # no pose error, no posture error
    tau, _ = _one_update(
        ctrl, np.r_[q, np.zeros(7)], X.translation(), X.rotation().ToQuaternion().wxyz()
    )
    np.testing.assert_allclose(tau, tau_id, atol=1e-9)
    assert np.abs(tau_id).max() > 1.0  # the test is not trivially zero


def test_task_wrench_is_jacobian_transpose_of_pd_law():
    # Offsets in position and velocity, no null-space: tau + tau_g = J^T [Kp_o e_o - Kd_o w; ...].
    plant, gen3 = make_gen3_plant()
    pctx = plant.CreateDefaultContext()
    x = np.r_[HOME_Q, np.linspace(-0.2, 0.2, 7)]
    plant.SetPositionsAndVelocities(pctx, x)
    X = plant.CalcRelativeTransform(pctx, plant.world_frame(), gen3.end_effector_frame)
    from pydrake.multibody.tree import JacobianWrtVariable

    J = plant.CalcJacobianSpatialVelocity(
        pctx,
        JacobianWrtVariable.kV,
        gen3.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    V = J @ x[7:]
    p_d = X.translation() + [0.003, -0.002, 0.001]
    v_d = np.array([0.01, 0.0, -0.02])
    R_d = RotationMatrix(RollPitchYaw(0.01, -0.005, 0.002)).matrix() @ X.rotation().matrix()
    ctrl = CartesianPdController(nullspace=False)
    tau, _ = _one_update(ctrl, x, p_d, RotationMatrix(R_d).ToQuaternion().wxyz(), v_d=v_d)
    e_o = orientation_error(X.rotation().matrix(), R_d)
    F = np.r_[
        200.0 * e_o - KD_ORIENTATION_FACTOR * np.sqrt(200) * V[:3],
        1800.0 * (p_d - X.translation()) + 1.6 * np.sqrt(1800) * (v_d - V[3:]),
    ]
    expected = J.T @ F - plant.CalcGravityGeneralizedForces(pctx)
    np.testing.assert_allclose(tau, expected, atol=1e-9)


def test_force_cap_scales_the_translational_force_and_keeps_its_direction():
    # 0.1 m of error: Kp e = 180 N uncapped; the cap keeps 20 N of it along e; the torque is
    # J^T [Kp_o e_o; F_capped] - tau_g (the orientation part is not capped).
    X = _home_pose()
    x = np.r_[HOME_Q, np.zeros(7)]
    p_d = X.translation() + np.array([0.06, -0.08, 0.0])
    R_d = RotationMatrix(RollPitchYaw(0.01, 0.0, 0.0)).matrix() @ X.rotation().matrix()
    quat = RotationMatrix(R_d).ToQuaternion().wxyz()
    ctrl = CartesianPdController(nullspace=False, force_cap=20.0)
    tau, ctx = _one_update(ctrl, x, p_d, quat)
    F_free = 1800.0 * (p_d - X.translation())  # at rest: Kp e [N]
    F_cap = ctrl.get_commanded_force_output_port().Eval(ctx)
    np.testing.assert_allclose(F_cap, 20.0 * F_free / np.linalg.norm(F_free), atol=1e-9)
    plant, _ = make_gen3_plant()
    pctx = plant.CreateDefaultContext()
    plant.SetPositions(pctx, HOME_Q)
    F = np.r_[200.0 * orientation_error(X.rotation().matrix(), R_d), F_cap]
    expected = _home_jacobian().T @ F - plant.CalcGravityGeneralizedForces(pctx)
    assert np.all(np.abs(expected) < EFFORT_LIMITS)  # not saturated
    np.testing.assert_allclose(tau, expected, atol=1e-9)


def test_force_cap_above_the_force_changes_nothing():
    X = _home_pose()
    x = np.r_[HOME_Q, np.linspace(-0.1, 0.1, 7)]
    p_d = X.translation() + np.array([0.002, -0.003, 0.001])
    quat = X.rotation().ToQuaternion().wxyz()
    free_ctrl = CartesianPdController()
    free, free_ctx = _one_update(free_ctrl, x, p_d, quat)
    F = free_ctrl.get_commanded_force_output_port().Eval(free_ctx)
    capped_ctrl = CartesianPdController(force_cap=1.001 * np.linalg.norm(F))
    capped, ctx = _one_update(capped_ctrl, x, p_d, quat)
    np.testing.assert_array_equal(capped, free)  # bit for bit
    np.testing.assert_array_equal(capped_ctrl.get_commanded_force_output_port().Eval(ctx), F)


def _hold_forces(retract_distance, contact_force, n=260, **kwargs):
    """The commanded force over ``n`` updates after the stop, the arm at rest at home: one
    update pressing with F_p = -``contact_force`` (the desired position Kp^-1 F_p past the
    flange: the reaction of a body pushing the tool with ``contact_force``), then the stop with
    no pose error (so the force is the hold target's pull alone); the latched position and the
    final hold target."""
    X = _home_pose()
    ctrl = CartesianPdController(nullspace=False, retract_distance=retract_distance, **kwargs)
    x = np.r_[HOME_Q, np.zeros(7)]
    quat = X.rotation().ToQuaternion().wxyz()
    press = X.translation() - np.asarray(contact_force) / ctrl.kp_position  # [m]
    _, ctx = _one_update(ctrl, x, press, quat)
    ctrl.get_desired_position_input_port().FixValue(ctx, X.translation())
    ctrl.get_stop_input_port().FixValue(ctx, [1.0])
    ctx.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(ctx))
    first = ctrl.get_commanded_force_output_port().Eval(ctx).copy()
    forces = np.vstack([first, _updates(ctrl, ctx, n)])
    return forces, X.translation(), ctrl.hold_pose(ctx)[0]


def test_hold_retracts_against_the_commanded_force_over_a_smooth_step():
    from hrisafe.systems.cartesian_pd_controller import RETRACT_TIME

    d, f = 0.01, np.array([3.0, 24.0, -4.0])  # [m], [N]
    n_hat = f / np.linalg.norm(f)
    forces, p_latch, target = _hold_forces(d, f)
    np.testing.assert_allclose(target - p_latch, d * n_hat, atol=1e-15)
    # Tick k: s = k dt / T; F = Kp d sigma(s) + Kd d sigma'(s) along n (the arm at rest).
    s = np.minimum(1.0, np.arange(forces.shape[0]) * DT / RETRACT_TIME)
    kp, kd = 1800.0, 1.6 * np.sqrt(1800.0)
    along = kp * d * (3 * s**2 - 2 * s**3) + kd * d * 6 * s * (1 - s) / RETRACT_TIME
    # (along[0] = 0: on the latch tick the target is the old hold's, no jump.)
    np.testing.assert_allclose(forces, along[:, None] * n_hat, atol=1e-9)
    np.testing.assert_allclose(forces[-1], kp * d * n_hat, atol=1e-9)  # the ramp is done


def test_hold_does_not_retract_without_a_force_or_distance_and_stays_capped():
    from hrisafe.systems.cartesian_pd_controller import RETRACT_FORCE_FLOOR

    weak = np.array([0.0, 0.9 * RETRACT_FORCE_FLOOR, 0.0])
    for d, f in ((0.01, weak), (0.0, np.array([0.0, 30.0, 0.0]))):
        forces, p_latch, target = _hold_forces(d, f, n=20)
        np.testing.assert_array_equal(target, p_latch)  # the old hold
        assert np.abs(forces).max() < 1e-9
    # The cap holds in the hold: 1 cm at Kp 1800 pulls 18 N, capped to 5 N.
    forces, _, _ = _hold_forces(0.01, np.array([0.0, 30.0, 0.0]), force_cap=5.0)
    assert np.linalg.norm(forces, axis=1).max() == pytest.approx(5.0, abs=1e-12)


def test_nullspace_torque_makes_no_flange_wrench():
    # With J^T (J J^T)^-1 J removed, the posture torque's least-squares wrench is ~0
    # (exactly lambda^2-damped): compare on/off difference against J^T's range.
    q_post = HOME_Q + 0.3
    x = np.r_[HOME_Q, np.zeros(7)]
    X = _home_pose()
    quat = X.rotation().ToQuaternion().wxyz()
    on, _ = _one_update(CartesianPdController(q_posture=q_post), x, X.translation(), quat)
    off, _ = _one_update(CartesianPdController(nullspace=False), x, X.translation(), quat)
    tau_ns = on - off
    plant, gen3 = make_gen3_plant()
    pctx = plant.CreateDefaultContext()
    plant.SetPositions(pctx, HOME_Q)
    from pydrake.multibody.tree import JacobianWrtVariable

    J = plant.CalcJacobianSpatialVelocity(
        pctx,
        JacobianWrtVariable.kV,
        gen3.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    t0 = 10.0 * (q_post - HOME_Q)
    assert np.linalg.norm(tau_ns) > 0.1 * np.linalg.norm(t0) * 0.1
    # The null-space of J is 1-D: tau_ns must be parallel to it, J tau_ns ~ 0 in the J^T sense.
    n = np.linalg.svd(J)[2][-1]
    proj = n * (n @ t0)  # Moore-Penrose projection (I - J^+ J) t0
    np.testing.assert_allclose(tau_ns, proj, atol=2e-3 * np.linalg.norm(t0))


# --- simulations ---------------------------------------------------------------------------


def test_holds_home_under_gravity():
    X = _home_pose()
    p_d, R_d = X.translation(), X.rotation().matrix()
    sim, plant, ctrl, _ = _build(p_d, R_d)
    sim.AdvanceTo(1.0)
    dp, angle, bus = _pose_error(ctrl, sim, p_d, R_d)
    assert dp < 1e-3  # [m]
    assert angle < 1e-3  # [rad]
    assert np.abs(bus[SAMPLE.v]).max() < 1e-4  # [rad/s]


def test_converges_to_a_target_5cm_and_0p1rad_away():
    X = _home_pose()
    p_d = X.translation() + np.array([0.03, -0.03, np.sqrt(0.05**2 - 2 * 0.03**2)])  # 0.05 m
    R_d = RotationMatrix(RollPitchYaw(0.0577, 0.0577, 0.0577)).matrix() @ X.rotation().matrix()
    start_angle = RotationMatrix(R_d @ X.rotation().matrix().T).ToAngleAxis().angle()
    assert start_angle == pytest.approx(0.1, abs=2e-3)
    assert np.linalg.norm(p_d - X.translation()) == pytest.approx(0.05, abs=1e-4)
    sim, plant, ctrl, _ = _build(p_d, R_d)
    sim.AdvanceTo(2.0)
    dp, angle, bus = _pose_error(ctrl, sim, p_d, R_d)
    assert dp < 1e-3
    assert angle < 2e-3
    assert np.abs(bus[SAMPLE.v]).max() < 1e-2


def test_never_commands_more_than_the_effort_limits():
    X = _home_pose()
    p_d = X.translation() + np.array([-0.3, 0.4, -0.2])  # far: saturates at once
    R_d = RotationMatrix(RollPitchYaw(0.8, -0.6, 0.5)).matrix() @ X.rotation().matrix()
    sim, plant, ctrl, logs = _build(p_d, R_d, log_period=DT)
    sim.AdvanceTo(0.3)
    tau = logs["torque"].FindLog(sim.get_context()).data()
    assert np.all(np.abs(tau) <= EFFORT_LIMITS[:, None] * (1 + 1e-12))
    saturated = np.isclose(np.abs(tau), EFFORT_LIMITS[:, None])
    assert saturated.any(axis=1).sum() >= 2  # at least two joints hit their limits


def test_stop_latches_a_hold_where_it_rose():
    X = _home_pose()
    p_d = X.translation() + np.array([0.0, 0.10, 0.0])
    R_d = X.rotation().matrix()
    # stop rises at 0.05 s and falls again at 0.5 s; the hold must survive the fall.
    stop = PiecewisePolynomial.ZeroOrderHold([0.0, 0.05, 0.5, 2.0], [[0.0, 1.0, 0.0, 0.0]])
    sim, plant, ctrl, logs = _build(p_d, R_d, stop=stop, log_period=DT)
    sim.AdvanceTo(0.045)
    cctx = ctrl.GetMyContextFromRoot(sim.get_context())
    assert not ctrl.is_holding(cctx)
    sim.AdvanceTo(1.2)
    assert ctrl.is_holding(cctx)
    p_hold, R_hold = ctrl.hold_pose(cctx)
    log = logs["sample"].FindLog(sim.get_context())
    t, data = log.sample_times(), log.data()
    # stop reads 1 at the update at t = 0.05 s. The plant has just stepped to its state at
    # 0.051 s (sampled output ports: the plant steps first), and that is the sample the controller
    # latches; the logger records it at 0.051 s. Exact equality: the same numbers.
    k = int(np.argmin(np.abs(t - 0.051)))
    assert t[k] == pytest.approx(0.051)
    np.testing.assert_array_equal(data[SAMPLE.p_WE, k], p_hold)
    np.testing.assert_array_equal(data[SAMPLE.R_WE, k].reshape(3, 3), R_hold)
    assert np.linalg.norm(data[SAMPLE.p_WE, k - 1] - p_hold) > 1e-4  # the arm was moving
    # The arm was moving then (it had not reached p_d), and ends at the hold, not at p_d.
    assert np.linalg.norm(p_hold - p_d) > 0.02
    dp, angle, bus = _pose_error(ctrl, sim, p_hold, R_hold)
    assert dp < 1e-3 and angle < 1e-3
    assert np.abs(bus[SAMPLE.v]).max() < 1e-2


@pytest.mark.slow
def test_thesis_gains_diverge_on_the_bare_model_and_hold_with_rotor_inertia():
    X = _home_pose()
    p_d = X.translation() + np.array([0.0, 0.0, 0.05])
    R_d = X.rotation().matrix()
    for actuator, stable in ((ActuatorModel(), True), (ActuatorModel.bare(), False)):
        sim, plant, ctrl, _ = _build(p_d, R_d, actuator=actuator)
        try:
            sim.AdvanceTo(1.0)
            v = plant.GetVelocities(plant.GetMyContextFromRoot(sim.get_context()))
            peak = np.abs(v).max() if np.all(np.isfinite(v)) else np.inf
        except RuntimeError:
            peak = np.inf
        assert (peak < 1e-2) == stable, (actuator, peak)


def test_bad_input():
    with pytest.raises(ParameterError, match="kp_position"):
        CartesianPdController(kp_position=-1.0)
    with pytest.raises(ParameterError, match="kd_orientation"):
        CartesianPdController(kd_orientation=[1.0, 2.0])
    with pytest.raises(ParameterError, match="torque_limits"):
        CartesianPdController(torque_limits=np.zeros(7))
    with pytest.raises(ParameterError, match="q_posture"):
        CartesianPdController(q_posture=np.zeros(6))
    with pytest.raises(ParameterError, match="time_step"):
        CartesianPdController(time_step=-1e-3)
    with pytest.raises(ParameterError, match="nullspace_stiffness"):
        CartesianPdController(nullspace_stiffness=-1.0)
    with pytest.raises(ParameterError, match="force_cap"):
        CartesianPdController(force_cap=0.0)
    with pytest.raises(ParameterError, match="retract_distance"):
        CartesianPdController(retract_distance=-0.01)
    with pytest.raises(ParameterError, match="desired_orientation"):
        _one_update(
            CartesianPdController(), np.r_[HOME_Q, np.zeros(7)], [0.4, 0, 0.4], [0, 0, 0, 0]
        )


def test_saturation_scales_the_task_torque_and_keeps_gravity_compensated():
    from hrisafe.systems.cartesian_pd_controller import _scale_into_limits

    rng = np.random.default_rng(3)
    room = np.zeros(7)
    alphas = np.linspace(0.0, 1.0, 20001)
    for _ in range(300):
        task = rng.normal(0.0, 40.0, 7)  # [N m], often beyond the 39 / 9 N m limits
        tau_g = rng.uniform(-0.9, 0.9, 7) * EFFORT_LIMITS  # gravity within the limits
        tau = task.copy()
        _scale_into_limits(tau, tau_g, EFFORT_LIMITS, room)
        # Independent truth: the largest alpha on a fine grid with |alpha task - tau_g| <= L.
        ok = np.all(np.abs(alphas[:, None] * task - tau_g) <= EFFORT_LIMITS, axis=1)
        best = alphas[ok].max()
        np.testing.assert_allclose(tau, best * task - tau_g, atol=np.abs(task).max() * 5e-5)
        assert np.all(np.abs(tau) <= EFFORT_LIMITS * (1 + 1e-12))
        # The task part keeps its direction (what per-joint clipping would not do).
        part = tau + tau_g
        if np.linalg.norm(part) > 1e-9:
            cos = part @ task / (np.linalg.norm(part) * np.linalg.norm(task))
            assert cos == pytest.approx(1.0, abs=1e-12)
