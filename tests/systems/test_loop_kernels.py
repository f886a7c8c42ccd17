"""The compiled Cartesian loop against the Python PD controller and wrench estimator it
replaces: the same diagram, tick for tick, to rounding (1e-12), with each estimator option on,
the safe hold latched, and bad input refused."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    ExternallyAppliedSpatialForce,
    MultibodyPlantConfig,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantValueSource,
    ConstantVectorSource,
    Demultiplexer,
    TrajectorySource,
    VectorLogSink,
)
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.diagrams.ik import flange_pose
from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import HOME_Q, ActuatorModel, add_gen3
from hrisafe.systems.admittance_law import AdmittanceLaw
from hrisafe.systems.cartesian_pd_controller import CartesianPdController, PdGains
from hrisafe.systems.external_wrench_estimator import ExternalWrenchEstimator
from hrisafe.systems.joint_sensors import SampledSignalSensor
from hrisafe.systems.loop_kernels import CartesianLoop, EstimatorSettings

needs_compiler = pytest.mark.needs_compiler

DT = 1e-3  # [s]
F_APPLIED = np.array([6.0, -9.0, 14.0])  # [N] at the flange, in W
TOL = 1e-12


def _run(kind, *, seconds=0.4, estimator=None, stop_at=None, offset=(0.0, 0.02, -0.03), gains=None):
    """Plant + the loop (``python`` or ``kernel``) holding home + offset, pushed at the flange;
    returns the logs and the loop's handles. ``estimator``: the estimator's settings, and under
    ``sensor`` a torque sensor's (``SampledSignalSensor``) between the command and the estimate;
    ``gains``: keywords of ``PdGains.resolve``."""
    gains = {} if gains is None else gains
    actuator = ActuatorModel()
    estimator = {} if estimator is None else dict(estimator)
    sensor = estimator.pop("sensor", None)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=DT), builder)
    gen3 = add_gen3(plant, actuator)
    plant.Finalize()
    p0, R0 = flange_pose(HOME_Q, actuator)
    quat = RotationMatrix(R0).ToQuaternion().wxyz()
    if kind == "python":
        loop = builder.AddSystem(CartesianPdController(actuator, **gains))
        est = builder.AddSystem(ExternalWrenchEstimator(actuator, **estimator))
        builder.Connect(loop.get_robot_sample_output_port(), est.get_robot_sample_input_port())
        command, measured_in = loop.get_joint_torque_output_port(), est.GetInputPort("joint_torque")
    else:
        loop = est = builder.AddSystem(
            CartesianLoop(
                actuator,
                gains=PdGains.resolve(**gains),
                estimator=EstimatorSettings(**estimator),
            )
        )
        command, measured_in = (
            loop.GetOutputPort("joint_torque"),
            loop.GetInputPort("measured_joint_torque"),
        )
    if sensor is not None:
        reading = builder.AddSystem(SampledSignalSensor(7, time_step=DT, **sensor))
        builder.Connect(command, reading.get_signal_input_port())
        command = reading.get_measured_output_port()
    builder.Connect(command, measured_in)
    # The same port names on both: the PD's on ``loop``, the estimate's on ``est``.
    names = ("robot_state", "desired_orientation", "stop")
    inputs = {n: loop.GetInputPort(n) for n in names}
    outputs = {
        "tau": loop.GetOutputPort("joint_torque"),
        "bus": loop.GetOutputPort("robot_sample"),
        "r": est.GetOutputPort("external_joint_torque"),
        "wrench": est.GetOutputPort("external_wrench"),
        "force": est.GetOutputPort("external_force"),
        "commanded_force": loop.GetOutputPort("commanded_force"),
    }
    builder.Connect(plant.get_state_output_port(), inputs["robot_state"])
    builder.Connect(outputs["tau"], plant.get_actuation_input_port())
    # A desired path moving through the window, so the twist and the velocity error act.
    path = PiecewisePolynomial.FirstOrderHold(
        [0.0, seconds], np.column_stack([p0, p0 + np.asarray(offset)])
    )
    traj = builder.AddSystem(TrajectorySource(path, output_derivative_order=1))
    if kind == "python":
        split = builder.AddSystem(Demultiplexer([3, 3]))
        builder.Connect(traj.get_output_port(), split.get_input_port(0))
        builder.Connect(split.get_output_port(0), loop.GetInputPort("desired_position"))
        builder.Connect(split.get_output_port(1), loop.GetInputPort("desired_velocity"))
    else:  # no admittance filter: the reference is the PD's desired motion
        builder.Connect(traj.get_output_port(), loop.GetInputPort("reference"))
    builder.Connect(
        builder.AddSystem(ConstantVectorSource(quat)).get_output_port(),
        inputs["desired_orientation"],
    )
    stop = PiecewisePolynomial.ZeroOrderHold(
        [0.0, stop_at or 2 * seconds, 3 * seconds], np.array([[0.0, 1.0, 1.0]])
    )
    builder.Connect(builder.AddSystem(TrajectorySource(stop)).get_output_port(), inputs["stop"])
    F = ExternallyAppliedSpatialForce()
    F.body_index = gen3.end_effector_frame.body().index()
    F.p_BoBq_B = gen3.end_effector_frame.GetFixedPoseInBodyFrame().translation()
    F.F_Bq_W = SpatialForce(np.zeros(3), F_APPLIED)
    src = builder.AddSystem(ConstantValueSource(AbstractValue.Make([F])))
    builder.Connect(src.get_output_port(), plant.get_applied_spatial_force_input_port())
    sinks = {}
    for name, port in outputs.items():
        sinks[name] = builder.AddSystem(VectorLogSink(port.size(), DT))
        builder.Connect(port, sinks[name].get_input_port())
    sinks["x"] = builder.AddSystem(VectorLogSink(14, DT))
    builder.Connect(plant.get_state_output_port(), sinks["x"].get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(sim.get_mutable_context()), HOME_Q)
    sim.Initialize()
    sim.AdvanceTo(seconds)
    ctx = sim.get_context()
    logs = {k: s.FindLog(ctx).data() for k, s in sinks.items()}
    return logs, loop, loop.GetMyContextFromRoot(ctx)


def _assert_same(a, b, tol=TOL):
    for key in a:
        scale = max(1.0, float(np.abs(a[key]).max()))
        np.testing.assert_allclose(b[key], a[key], atol=tol * scale, rtol=0, err_msg=key)


OPTIONS = {
    "plain": {},
    "sensor_bias_gain": {
        "sensor": {"bias": [0.3, -0.2, 0.1, 0.0, 0.05, -0.05, 0.02]},
        "gain": 80.0,
    },
    "deadband": {"deadband": 4.0},
    "low_pass_deadband": {"cutoff_hz": 20.0, "deadband": 3.0},
    "sensor_noise": {"sensor": {"noise_std": 0.2, "seed": 3}},
}


@needs_compiler
@pytest.mark.parametrize("name", list(OPTIONS))
def test_kernel_loop_reproduces_the_python_systems(name):
    python, _, _ = _run("python", estimator=OPTIONS[name])
    kernel, _, _ = _run("kernel", estimator=OPTIONS[name])
    _assert_same(python, kernel)
    # And the estimate is a real one: the applied force, within the filter's settling.
    if name == "plain":
        np.testing.assert_allclose(kernel["force"][:, -1], F_APPLIED, atol=0.05)


@needs_compiler
def test_kernel_loop_latches_the_same_hold():
    python, pd, pd_ctx = _run("python", stop_at=0.15)
    kernel, loop, loop_ctx = _run("kernel", stop_at=0.15)
    _assert_same(python, kernel)
    assert pd.is_holding(pd_ctx) and loop.is_holding(loop_ctx)
    for a, b in zip(pd.hold_pose(pd_ctx), loop.hold_pose(loop_ctx), strict=True):
        np.testing.assert_allclose(b, a, atol=TOL)
    # The hold is the flange position of the sample taken at the stop (t = 0.15 s).
    p_hold, _ = loop.hold_pose(loop_ctx)
    gap = np.abs(kernel["bus"][14:17] - p_hold[:, None]).max(axis=0)
    tick = int(np.argmin(gap))
    assert gap[tick] == 0.0
    assert abs(tick * DT - 0.15) <= 2 * DT


@needs_compiler
def test_kernel_loop_caps_and_retracts_as_the_python_systems():
    """A 6 N cap (the offset's pull reaches ~65 N) and a 1 cm retraction after the stop at
    0.15 s, against the PD's commanded force of the tick before."""
    gains = {"force_cap": 6.0, "retract_distance": 0.01}
    python, pd, pd_ctx = _run("python", stop_at=0.15, gains=gains)
    kernel, loop, loop_ctx = _run("kernel", stop_at=0.15, gains=gains)
    _assert_same(python, kernel)
    norms = np.linalg.norm(kernel["commanded_force"], axis=0)
    assert norms.max() == pytest.approx(6.0, abs=1e-12)  # the cap acted and held
    for a, b in zip(pd.hold_pose(pd_ctx), loop.hold_pose(loop_ctx), strict=True):
        np.testing.assert_allclose(b, a, atol=TOL)
    # The hold's target: the latched flange position (the bus of the stop's tick) + 1 cm
    # against the force the PD commanded on the tick before (capped, 6 N).
    target, _ = loop.hold_pose(loop_ctx)
    force = kernel["commanded_force"]
    away = -0.01 * force[:, :-1] / np.linalg.norm(force[:, :-1], axis=0)
    gap = np.abs(kernel["bus"][14:17, 1:] + away - target[:, None]).max(axis=0)
    k = int(np.argmin(gap)) + 1  # the latch's tick, whose bus and the force before it match
    assert abs(k * DT - 0.15) <= 2 * DT and gap.min() < 1e-12
    assert np.linalg.norm(force[:, k - 1]) == pytest.approx(6.0, abs=1e-9)  # capped


def _unit(v):
    return np.asarray(v) / np.linalg.norm(v)


@needs_compiler
def test_kernel_loop_refuses_a_zero_quaternion():
    loop = CartesianLoop()
    sim = Simulator(loop)
    ctx = sim.get_mutable_context()
    for name, value in (
        ("robot_state", np.r_[HOME_Q, np.zeros(7)]),
        ("reference", np.zeros(6)),
        ("desired_orientation", np.zeros(4)),
        ("stop", [0.0]),
        ("measured_joint_torque", np.zeros(7)),
    ):
        loop.GetInputPort(name).FixValue(ctx, value)
    with pytest.raises(ParameterError, match="desired_orientation"):
        sim.Initialize()


def test_an_admittance_law_of_another_period_is_refused():
    law = AdmittanceLaw(2.0, 25.0, 150.0, period=2e-3)
    with pytest.raises(ParameterError, match=r"admittance.period .* 0.001 s; got 0.002 s"):
        CartesianLoop(admittance=law, time_step=1e-3)


def test_estimator_settings_are_checked():
    with pytest.raises(ParameterError, match="gain"):
        CartesianLoop(estimator=EstimatorSettings(gain=0.0))
    with pytest.raises(ParameterError, match="deadband"):
        CartesianLoop(estimator=EstimatorSettings(deadband=-1.0))
    with pytest.raises(ParameterError, match="kp_position"):
        PdGains.resolve(kp_position=-1.0)
