"""Truth and model apart: the simulated world differs from the controllers' model, and the
estimate shows exactly what the model does not know.

Truths: the estimator's residual is exact for the nominal arm, so whatever the world adds that
the model lacks appears in the estimate: unmodelled Coulomb friction as -f sign(v), an unknown
payload at rest as its weight m g, white torque noise as the first-order filter's stationary
variance alpha sigma^2 / (2 - alpha), a torque bias as -b; latency of n samples delays the stop
by n samples, so the clamping peak grows by dF/dt n dt.
"""

import numpy as np
import pytest

from hrisafe.config import load_scenario
from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.diagrams.station import build_station
from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import make_gen3_plant
from hrisafe.systems.external_wrench_estimator import DLS_DAMPING
from hrisafe.systems.robot_sample import SAMPLE, fill_robot_sample

G = 9.81  # [m/s^2] Drake's default gravity


def _at_rest(*overrides):
    """move_to_position with the goal at the start: the arm holds still (no contact)."""
    cfg = load_scenario(
        "move_to_position",
        overrides=["trajectory.goal=[0.447, 0.003, 0.431]", "log_period=0.001", *overrides],
    )
    return run_scenario(cfg)


def _dls_force(q: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """The damped least-squares tool force of joint torques tau at q [N], computed here."""
    plant, gen3 = make_gen3_plant()
    bus = np.zeros(SAMPLE.size)
    state = np.concatenate([q, np.zeros(7)])
    ctx = plant.CreateDefaultContext()
    fill_robot_sample(plant, ctx, plant.world_frame(), gen3.end_effector_frame, state, bus)
    J = bus[SAMPLE.J_WE].reshape(6, 7)
    return np.linalg.solve(J @ J.T + DLS_DAMPING**2 * np.eye(6), J @ tau)[3:]


def test_coulomb_friction_appears_as_minus_f_sign_v():
    friction = np.array([0.5, 0.0, 0.0, 0.0, 0.3, 0.0, 0.4])  # [N m] joints 1, 5, 7
    cfg = load_scenario(
        "move_to_position",
        overrides=[
            "trajectory.speed=0.1",
            "trajectory.start_time=0.2",
            "duration=2.6",
            "log_period=0.001",
            f"world.coulomb_friction={friction.tolist()}",
        ],
    )
    run = run_scenario(cfg)
    t, v = run.log["time"], run.log["robot_state"][:, 7:]
    tau_hat = run.log["estimated_joint_torque"]
    window = (t > 0.8) & (t < 2.5)  # the cruise: joints 1, 5, 7 faster than 0.14 rad/s
    moving = friction > 0
    assert np.all(np.abs(v[window][:, moving]) > 0.14)
    expected = -friction * np.sign(v[window])
    # tanh(0.14 / 0.03) is 1 - 2e-4: the smoothing is below 1e-4 N m; the filter's lag on a
    # torque that no longer changes is nil.
    np.testing.assert_allclose(tau_hat[window], expected, atol=2e-3)
    # ... and the tool force is its damped least-squares image.
    k = np.flatnonzero(window)[len(np.flatnonzero(window)) // 2]
    q = run.log["robot_state"][k, :7]
    np.testing.assert_allclose(run.log["estimated_force"][k], _dls_force(q, tau_hat[k]), atol=2e-3)
    assert np.max(np.abs(run.log["contact_force"])) == 0.0  # nobody touched the arm


def test_unknown_payload_at_rest_reads_as_its_weight():
    m = 0.5  # [kg]
    run = _at_rest(f"world.payload_mass={m}", "world.payload_com=[0.0, 0.01, 0.04]", "duration=2")
    f_hat = run.log["estimated_force"][-1]
    np.testing.assert_allclose(f_hat, [0.0, 0.0, -m * G], atol=1e-3 * m * G)
    # The controller does not know it: the arm sags under it (admittance + PD give way).
    start = np.asarray(run.summary["start_position_m"])
    assert start[2] - run.summary["final_position_m"][2] > 0.01


def test_torque_noise_variance_and_bias_match_the_first_order_filter():
    """Each joint's own noise (sensing.torque_noise_std per joint, one joint silent) and bias,
    through the estimator's first-order filter: each joint's stationary variance is the
    closed form's for its own sigma."""
    sigma = np.array([0.05, 0.08, 0.0, 0.05, 0.03, 0.05, 0.06])  # [N m]
    bias = np.array([0.2, -0.1, 0.0, 0.05, 0.0, -0.2, 0.1])  # [N m]
    run = _at_rest(
        f"sensing.torque_noise_std={sigma.tolist()}",
        f"sensing.torque_bias={bias.tolist()}",
        "duration=2",
    )
    tau_hat = run.log["estimated_joint_torque"][run.log["time"] > 0.2]
    cfg = run.config
    alpha = 1.0 - np.exp(-cfg.estimator.gain * CONTROL_PERIOD)
    variance = alpha * sigma**2 / (2.0 - alpha)  # stationary variance of r = (1-a) r + a n
    residual = tau_hat + bias  # the estimate sees -(b + n) through the filter
    measured = np.mean(residual**2, axis=0)
    # 1800 samples per joint with a correlation time of ~5 samples: ~10 % sampling error each.
    noisy = sigma > 0
    np.testing.assert_allclose(measured[noisy], variance[noisy], rtol=0.35)
    np.testing.assert_allclose(np.mean(measured[noisy] / variance[noisy]), 1.0, rtol=0.15)
    assert measured[~noisy].max() < 1e-6 * variance.max()  # the silent joint reads its bias
    np.testing.assert_allclose(tau_hat.mean(axis=0), -bias, atol=4 * np.sqrt(variance.max() / 150))


def _clamping_peak(latency: int):
    """Clamping with a near-rigid admittance (K = 1e5 N/m, B = 2000 N s/m): the reference does
    not yield to the estimate, so the force rises at the same rate whatever the latency (with a
    yielding admittance the delayed estimate also changes the rise itself: at K = 1000 N/m the
    growth measured 2/3 of dF/dt n dt for n = 1..3)."""
    cfg = load_scenario(
        "clamping",
        overrides=[
            "admittance.stiffness=1e5",
            "admittance.damping=2000",
            "trajectory.start_time=0.1",
            "human.contact_offset=[0, 0.09, 0]",
            "duration=1.6",
            "log_period=0.001",
            f"sensing.latency_steps={latency}",
        ],
    )
    run = run_scenario(cfg)
    assert run.summary["stopped"], "the 35 N stop must trip for this test"
    t, force = run.log["time"], np.linalg.norm(run.log["body_force"], axis=1)
    return run, t, force


def test_latency_grows_the_clamping_overshoot_by_dfdt_n_dt():
    n = 3
    _, t, force = _clamping_peak(0)
    _, _, force_n = _clamping_peak(n)
    crossing = np.argmax(force > 35.0)
    rate = (force[crossing] - force[crossing - 20]) / (t[crossing] - t[crossing - 20])  # [N/s]
    growth = force_n.max() - force.max()
    # The stop trips on a 1 ms tick, so the peak moves in steps of rate * dt: one tick of slack
    # (measured: +0.112 N against 3 x 0.045 N).
    assert rate > 20.0
    assert abs(growth - rate * n * CONTROL_PERIOD) <= rate * CONTROL_PERIOD


def test_ideal_world_adds_no_system():
    names = {s.get_name() for s in build_station(load_scenario("clamping")).diagram.GetSystems()}
    assert not names & {"joint_friction", "state_latency", "torque_latency", "torque_sensor"}
    cfg = load_scenario(
        "clamping",
        overrides=[
            "sensing.latency_steps=2",
            "sensing.torque_noise_std=0.1",
            "world.coulomb_friction=0.2",
        ],
    )
    names = {s.get_name() for s in build_station(cfg).diagram.GetSystems()}
    assert {"joint_friction", "state_latency", "torque_latency", "torque_sensor"} <= names


@pytest.mark.parametrize(
    "override, key",
    [
        ("sensing.latency_steps=-1", "sensing.latency_steps"),
        ("sensing.drop_rate=0.9", "sensing.drop_rate"),
        ("world.payload_mass=-1", "world.payload_mass"),
        ("world.link_mass_scale=0", "world.link_mass_scale"),
        ("human.stiffness_scale=0", "human.stiffness_scale"),
        ("human.approach_angle=2", "human.approach_angle"),
    ],
)
def test_bad_world_and_sensing_keys_name_themselves(override, key):
    with pytest.raises(ParameterError, match=key.replace(".", r"\.")):
        load_scenario("clamping", overrides=[override])
