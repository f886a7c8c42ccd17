"""The external wrench estimator against independent truths: a known wrench applied to the
plant at the flange, the closed-form first-order step response, free motion with no contact,
a torque sensor's bias and noise (the sensing layer's, in front of the estimator) seen through
it, and closed forms of the deadband and low-pass."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    ExternallyAppliedSpatialForce,
    MultibodyPlantConfig,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource, VectorLogSink

from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import HOME_Q, ActuatorModel, add_gen3, make_gen3_plant
from hrisafe.systems.cartesian_pd_controller import CartesianPdController
from hrisafe.systems.external_wrench_estimator import ExternalWrenchEstimator
from hrisafe.systems.joint_sensors import SampledSignalSensor
from hrisafe.systems.robot_sample import SAMPLE

DT = 1e-3  # [s]
F_APPLIED = np.array([3.0, -5.0, 8.0])  # [N], on the tool, in W


def _build(
    *,
    actuator=None,
    force=None,
    generalized_force=None,
    offset=(0.0, 0.0, 0.0),
    estimators=({},),
    controller_kwargs=None,
    log=False,
):
    """Plant + PD holding (home + offset) + estimators; optional constant force at E's origin.

    Each entry of ``estimators`` is the estimator's keyword arguments; its optional ``sensor``
    entry puts a ``SampledSignalSensor`` with those arguments between the PD's torque and the
    estimator (the joint torque sensors, as the sensing layer wires them)."""
    actuator = ActuatorModel() if actuator is None else actuator
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=DT), builder)
    gen3 = add_gen3(plant, actuator)
    plant.Finalize()
    ctrl = builder.AddSystem(CartesianPdController(actuator, **(controller_kwargs or {})))
    builder.Connect(plant.get_state_output_port(), ctrl.get_robot_state_input_port())
    builder.Connect(ctrl.get_joint_torque_output_port(), plant.get_actuation_input_port())
    kin, kgen3 = make_gen3_plant(actuator)
    kctx = kin.CreateDefaultContext()
    kin.SetPositions(kctx, HOME_Q)
    X = kin.CalcRelativeTransform(kctx, kin.world_frame(), kgen3.end_effector_frame)
    for port, value in (
        (ctrl.get_desired_position_input_port(), X.translation() + np.asarray(offset)),
        (ctrl.get_desired_velocity_input_port(), np.zeros(3)),
        (ctrl.get_desired_orientation_input_port(), X.rotation().ToQuaternion().wxyz()),
        (ctrl.get_stop_input_port(), [0.0]),
    ):
        builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(), port)
    if force is not None:
        F = ExternallyAppliedSpatialForce()
        F.body_index = gen3.end_effector_frame.body().index()
        F.p_BoBq_B = gen3.end_effector_frame.GetFixedPoseInBodyFrame().translation()
        F.F_Bq_W = SpatialForce(np.zeros(3), np.asarray(force, dtype=float))
        src = builder.AddSystem(ConstantValueSource(AbstractValue.Make([F])))
        builder.Connect(src.get_output_port(), plant.get_applied_spatial_force_input_port())
    if generalized_force is not None:
        src = builder.AddSystem(ConstantVectorSource(generalized_force))
        builder.Connect(src.get_output_port(), plant.get_applied_generalized_force_input_port())
    ests, logs = [], []
    for kwargs in estimators:
        kwargs = dict(kwargs)
        sensor = kwargs.pop("sensor", None)
        est = builder.AddSystem(ExternalWrenchEstimator(actuator, **kwargs))
        builder.Connect(ctrl.get_robot_sample_output_port(), est.get_robot_sample_input_port())
        torque = ctrl.get_joint_torque_output_port()
        if sensor is not None:
            reading = builder.AddSystem(SampledSignalSensor(7, time_step=DT, **sensor))
            builder.Connect(torque, reading.get_signal_input_port())
            torque = reading.get_measured_output_port()
        builder.Connect(torque, est.get_joint_torque_input_port())
        ests.append(est)
        if log:
            sinks = {}
            for name, port in (
                ("tau", est.get_external_joint_torque_output_port()),
                ("wrench", est.get_external_wrench_output_port()),
                ("force", est.get_external_force_output_port()),
            ):
                sink = builder.AddSystem(VectorLogSink(port.size(), DT))
                builder.Connect(port, sink.get_input_port())
                sinks[name] = sink
            logs.append(sinks)
    sample_log = None
    if log:
        sample_log = builder.AddSystem(VectorLogSink(SAMPLE.size, DT))
        builder.Connect(ctrl.get_robot_sample_output_port(), sample_log.get_input_port())
    sim = Simulator(builder.Build())
    plant.SetPositions(plant.GetMyMutableContextFromRoot(sim.get_mutable_context()), HOME_Q)
    sim.Initialize()
    return sim, plant, ctrl, ests, logs, sample_log


def _out(est, sim, name):
    port = {
        "tau": est.get_external_joint_torque_output_port(),
        "wrench": est.get_external_wrench_output_port(),
        "force": est.get_external_force_output_port(),
    }[name]
    return port.Eval(est.GetMyContextFromRoot(sim.get_context()))


# ASSUMPTION for the no-rotor-inertia case: the thesis's orientation damping is unstable there
# (see the controller's docstring), so the arm is held with Kd_o dt / I_wrist < 1.
_SOFT_ORIENTATION = {"kp_orientation": 20.0, "kd_orientation": 0.5}


@pytest.mark.parametrize(
    ("actuator", "controller_kwargs"),
    [(ActuatorModel(), None), (ActuatorModel(gear_ratio=0.0), _SOFT_ORIENTATION)],
    ids=["rotor_inertia", "no_rotor_inertia"],
)
def test_estimates_a_known_force_applied_at_the_flange(actuator, controller_kwargs):
    sim, _, _, (est,), _, _ = _build(
        actuator=actuator, force=F_APPLIED, controller_kwargs=controller_kwargs
    )
    sim.AdvanceTo(1.0)
    f = _out(est, sim, "force")
    w = _out(est, sim, "wrench")
    # Tolerance: 0.2 % of |F| (the observer is exact for the discrete plant up to SAP's
    # solver tolerance; the DLS damping adds < 1e-5 relative).
    np.testing.assert_allclose(f, F_APPLIED, atol=2e-3 * np.linalg.norm(F_APPLIED))
    np.testing.assert_allclose(w[3:], f)
    np.testing.assert_allclose(w[:3], 0.0, atol=2e-3)  # the force acts at E's origin: no moment


def test_residual_step_response_has_time_constant_one_over_gain():
    gain = 50.0  # [1/s]
    tau_ext = np.array([1.0, -2.0, 0.5, 1.5, -0.3, 0.2, 0.1])  # [N m], a constant step from t = 0
    sim, plant, _, (est,), (logs,), _ = _build(
        generalized_force=tau_ext, estimators=({"gain": gain},), log=True
    )
    sim.AdvanceTo(0.2)
    tau = logs["tau"].FindLog(sim.get_context()).data()
    rho = tau / tau_ext[:, None]
    first = int(np.argmax(np.abs(rho[0]) > 1e-12))  # the first tick with a processed step
    n = np.arange(rho.shape[1] - first)
    closed = 1.0 - np.exp(-gain * DT * (n + 1))  # r(t) = (1 - exp(-K t)) tau_ext at the samples
    np.testing.assert_allclose(
        rho[:, first:], np.broadcast_to(closed, rho[:, first:].shape), atol=1e-6
    )
    # The time constant: 63.2 % reached after 1/K = 20 ticks.
    np.testing.assert_allclose(rho[:, first + 19], 1.0 - np.exp(-1.0), atol=1e-6)


def test_free_motion_reads_no_wrench():
    # A 10 cm move: Coriolis, gravity and inertia all change; with no contact the estimate stays 0.
    sim, _, _, (est,), (logs,), sample_log = _build(offset=(0.0, 0.10, -0.05), log=True)
    sim.AdvanceTo(0.8)
    ctx = sim.get_context()
    x = sample_log.FindLog(ctx).data()[0:14]
    v = x[SAMPLE.v]
    # The bus no longer carries the bias term; Drake's C v at the logged states instead.
    kin, _ = make_gen3_plant()
    kctx = kin.CreateDefaultContext()
    bias = []
    for k in range(0, x.shape[1], 10):
        kin.SetPositionsAndVelocities(kctx, x[:, k])
        bias.append(kin.CalcBiasTerm(kctx))
    assert np.abs(v).max() > 0.3  # [rad/s]: a real motion
    assert np.abs(bias).max() > 0.05  # [N m]: Coriolis/centripetal terms are not negligible
    f = logs["force"].FindLog(ctx).data()
    assert np.abs(f).max() < 1e-2  # [N]
    assert np.abs(logs["tau"].FindLog(ctx).data()).max() < 5e-3  # [N m]


def _inverse_dynamics(actuator, q, v, a):
    plant, _ = make_gen3_plant(actuator)
    ids = InverseDynamics(plant)
    ctx = ids.CreateDefaultContext()
    ids.get_input_port_estimated_state().FixValue(ctx, np.r_[q, v])
    ids.get_input_port_desired_acceleration().FixValue(ctx, a)
    return ids.get_output_port_generalized_force().Eval(ctx).copy()


def test_inverse_dynamics_includes_reflected_inertia_and_joint_damping():
    # What the estimator's C++ InverseDynamics contains, against the ActuatorModel's own numbers:
    # with the arm at rest, the difference to the bare link model is exactly N^2 I_rotor a on
    # the diagonal; at rest with a = 0 both give -tau_g, and with v the damped model adds D v.
    act = ActuatorModel()
    rng = np.random.default_rng(5)
    a = rng.uniform(-2.0, 2.0, 7)  # [rad/s^2]
    zero = np.zeros(7)
    d_inertia = _inverse_dynamics(act, HOME_Q, zero, a) - _inverse_dynamics(
        ActuatorModel(joint_damping=0.0, rotor_inertia=0.0), HOME_Q, zero, a
    )
    np.testing.assert_allclose(d_inertia, act.reflected_inertia() * a, atol=1e-12)
    v = rng.uniform(-1.0, 1.0, 7)  # [rad/s]
    d_damping = _inverse_dynamics(act, HOME_Q, v, a) - _inverse_dynamics(
        ActuatorModel(joint_damping=0.0), HOME_Q, v, a
    )
    np.testing.assert_allclose(d_damping, np.asarray(act.joint_damping) * v, atol=1e-12)


def test_inverse_dynamics_bias_follows_lagrange_from_the_mass_matrix():
    # ID(q, v, 0) + tau_g(q) - D v = C(q, v) v = M_dot v - dT/dq with T = 1/2 v^T M(q) v, both
    # by central differences of Drake's M; tau_g from the potential energy's gradient.
    act = ActuatorModel()
    plant, _ = make_gen3_plant(act)
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    q = HOME_Q + rng.uniform(-0.3, 0.3, 7)
    v = rng.uniform(-1.0, 1.0, 7)
    h = 1e-6

    def M(qq):
        plant.SetPositions(ctx, qq)
        return plant.CalcMassMatrix(ctx)

    def V(qq):
        plant.SetPositions(ctx, qq)
        return plant.CalcPotentialEnergy(ctx)

    Mdot = (M(q + h * v) - M(q - h * v)) / (2 * h)
    dT = np.array([0.5 * v @ ((M(q + h * e) - M(q - h * e)) / (2 * h)) @ v for e in np.eye(7)])
    tau_g = -np.array([(V(q + h * e) - V(q - h * e)) / (2 * h) for e in np.eye(7)])
    Cv = _inverse_dynamics(act, q, v, np.zeros(7)) + tau_g - np.asarray(act.joint_damping) * v
    np.testing.assert_allclose(Cv, Mdot @ v - dT, atol=1e-6)


def test_sensor_bias_shifts_the_estimate_by_minus_the_bias():
    bias = np.array([0.2, -0.1, 0.05, 0.3, 0.0, -0.02, 0.01])  # [N m]
    sim, _, _, (plain, biased), _, _ = _build(
        force=F_APPLIED, estimators=({}, {"sensor": {"bias": bias}})
    )
    sim.AdvanceTo(0.5)
    # A sensor reading tau + b makes the observer attribute -b to the environment.
    np.testing.assert_allclose(_out(biased, sim, "tau") - _out(plain, sim, "tau"), -bias, atol=1e-6)


def test_deadband_is_a_soft_threshold_on_the_force():
    d_small, d_big = 4.0, 12.0  # [N]; |F_APPLIED| = 9.90 N
    sim, _, _, (plain, small, big), _, _ = _build(
        force=F_APPLIED, estimators=({}, {"deadband": d_small}, {"deadband": d_big})
    )
    sim.AdvanceTo(0.5)
    f = _out(plain, sim, "force")
    np.testing.assert_allclose(
        _out(small, sim, "force"), f * (1.0 - d_small / np.linalg.norm(f)), atol=1e-9
    )
    np.testing.assert_array_equal(_out(big, sim, "force"), np.zeros(3))
    np.testing.assert_allclose(_out(small, sim, "wrench")[:3], _out(plain, sim, "wrench")[:3])


def test_low_pass_is_the_discrete_first_order_filter_of_the_raw_estimate():
    fc = 5.0  # [Hz]
    sim, _, _, _, (raw, filt), _ = _build(
        force=F_APPLIED, estimators=({}, {"cutoff_hz": fc}), log=True
    )
    sim.AdvanceTo(0.3)
    ctx = sim.get_context()
    x = raw["wrench"].FindLog(ctx).data()
    y = filt["wrench"].FindLog(ctx).data()
    beta = 1.0 - np.exp(-2 * np.pi * fc * DT)
    ref = np.zeros_like(x)
    state = np.zeros(6)
    for k in range(x.shape[1]):
        if np.any(x[:, k] != 0.0):
            state = state + beta * (x[:, k] - state)
        ref[:, k] = state
    np.testing.assert_allclose(y, ref, atol=1e-9)
    # and it lags: after 1/(2 pi fc) = 32 ms the filtered force is well below the raw one.
    k = int(np.argmin(np.abs(raw["wrench"].FindLog(ctx).sample_times() - 0.035)))
    assert np.linalg.norm(y[3:, k]) < 0.75 * np.linalg.norm(x[3:, k])


def test_sensor_noise_reaches_the_estimate_reproducibly():
    # Same seed, same outputs; another seed, other outputs; the noise does reach the estimate.
    sim, _, _, (a, b, c), _, _ = _build(
        estimators=(
            {"sensor": {"noise_std": 0.5, "seed": 1}},
            {"sensor": {"noise_std": 0.5, "seed": 1}},
            {"sensor": {"noise_std": 0.5, "seed": 2}},
        )
    )
    sim.AdvanceTo(0.1)
    np.testing.assert_array_equal(_out(a, sim, "wrench"), _out(b, sim, "wrench"))
    assert not np.array_equal(_out(a, sim, "wrench"), _out(c, sim, "wrench"))
    assert np.abs(_out(a, sim, "tau")).max() > 1e-3


def test_bad_input():
    with pytest.raises(ParameterError, match="gain"):
        ExternalWrenchEstimator(gain=0.0)
    with pytest.raises(ParameterError, match="cutoff_hz"):
        ExternalWrenchEstimator(cutoff_hz=-5.0)
    with pytest.raises(ParameterError, match="deadband"):
        ExternalWrenchEstimator(deadband=-0.1)
    # The torque sensors' imperfections are the sensing layer's, not the estimator's.
    with pytest.raises(TypeError, match="noise_std"):
        ExternalWrenchEstimator(noise_std=0.1)
    with pytest.raises(ParameterError, match="time_step"):
        ExternalWrenchEstimator(time_step=0.0)
    with pytest.raises(ParameterError, match="actuator"):
        ExternalWrenchEstimator(actuator="bare")
