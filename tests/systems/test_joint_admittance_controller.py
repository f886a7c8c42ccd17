"""JointAdmittanceController against the closed-form steady state and the rate limits."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrisafe.errors import HrisafeError
from hrisafe.models.gen3 import HOME_Q
from hrisafe.systems.joint_admittance_controller import JointAdmittanceController

H = 1e-3  # [s]


class Run:
    """Drive a controller tick by tick with a fixed torque per phase."""

    def __init__(self, ctrl):
        self.ctrl = ctrl
        self.ctx = ctrl.CreateDefaultContext()
        self.sim = Simulator(ctrl, self.ctx)
        self.sim.Initialize()
        self.ticks = 0

    def hold(self, torque, n):
        """Apply ``torque`` (7) for n ticks; return desired_state (n, 14), stiffness (n,)."""
        self.ctrl.get_external_joint_torque_input_port().FixValue(self.ctx, torque)
        X, K = [], []
        for _ in range(n):
            self.ticks += 1
            self.sim.AdvanceTo(self.ticks * H)
            X.append(self.ctrl.get_desired_state_output_port().Eval(self.ctx))
            K.append(self.ctrl.get_stiffness_output_port().Eval(self.ctx)[0])
        return np.array(X), np.array(K)


def torque_on(joint, tau):
    t = np.zeros(7)
    t[joint - 1] = tau
    return t


def k_target(tau, k0=40.0, kmin=10.0, tau_half=3.0):
    """The documented softening law, written out: K_min + (K_0 - K_min) / (1 + (tau/tau_half)^2)."""
    return kmin + (k0 - kmin) / (1.0 + (tau / tau_half) ** 2)


@pytest.mark.parametrize("tau", [2.0, -5.0, 9.0])
def test_steady_deflection_is_torque_over_adapted_stiffness(tau):
    ctrl = JointAdmittanceController()
    X, K = Run(ctrl).hold(torque_on(6, tau), 8000)  # slowest pole (K = 13): -3.6 /s
    # tau = 2: K = 10 + 30 / (1 + 4/9) = 30.769 N m/rad, deflection 0.0650 rad.
    expected_k = k_target(tau)
    assert K[-1] == pytest.approx(expected_k, rel=1e-12)
    assert X[-1, 5] - HOME_Q[5] == pytest.approx(tau / expected_k, rel=1e-9)
    assert X[-1, 7 + 5] == pytest.approx(0.0, abs=1e-9)
    assert math.copysign(1.0, X[-1, 5] - HOME_Q[5]) == math.copysign(1.0, tau)  # yields to it


def test_stiffness_falls_under_torque_and_recovers_at_the_rate_limit():
    ctrl = JointAdmittanceController(recovery_rate=20.0)
    run = Run(ctrl)
    _, K_push = run.hold(torque_on(6, 6.0), 500)
    assert K_push[0] == pytest.approx(k_target(6.0), rel=1e-12)  # immediate softening: 16
    _, K_free = run.hold(np.zeros(7), 1500)
    # Released: K rises 20 N m/rad/s * 1 ms = 0.02 per tick from 16 until it meets K_0 = 40.
    ramp_ticks = int(round((40.0 - 16.0) / (20.0 * H)))  # 1200
    np.testing.assert_allclose(np.diff(K_free[: ramp_ticks - 1]), 20.0 * H, rtol=1e-9)
    np.testing.assert_allclose(K_free[:ramp_ticks], 16.0 + 0.02 * np.arange(1, ramp_ticks + 1))
    np.testing.assert_allclose(K_free[ramp_ticks - 1 :], 40.0, rtol=1e-12)


def test_finite_softening_rate_limits_the_fall():
    ctrl = JointAdmittanceController(softening_rate=50.0)
    _, K = Run(ctrl).hold(torque_on(6, 6.0), 600)
    # 40 -> 16 at 50 N m/rad/s: 0.05 per tick for 480 ticks.
    np.testing.assert_allclose(K[:480], 40.0 - 0.05 * np.arange(1, 481))
    np.testing.assert_allclose(K[480:], 16.0, rtol=1e-12)


def test_matches_the_documented_recursion():
    """Hand recursion of the module docstring's update, with a push-and-release torque."""
    ctrl = JointAdmittanceController(joint=4, recovery_rate=30.0, softening_rate=200.0)
    run = Run(ctrl)
    X1, K1 = run.hold(torque_on(4, 4.0), 300)
    X2, K2 = run.hold(torque_on(4, -1.0), 300)
    X, K = np.vstack([X1, X2]), np.concatenate([K1, K2])
    I, D, h = 0.1, 4.0, H
    k, delta, v = 40.0, 0.0, 0.0
    for i in range(600):
        tau = 4.0 if i < 300 else -1.0
        k += min(max(k_target(tau) - k, -200.0 * h), 30.0 * h)
        a = (tau - D * v - k * delta) / I
        v += a * h
        delta += v * h
        assert K[i] == pytest.approx(k, rel=1e-12)
        assert X[i, 3] - HOME_Q[3] == pytest.approx(delta, rel=1e-9, abs=1e-14)
        assert X[i, 7 + 3] == pytest.approx(v, rel=1e-9, abs=1e-13)


def test_joint_returns_to_reference_after_release():
    ctrl = JointAdmittanceController()
    run = Run(ctrl)
    X_push, _ = run.hold(torque_on(6, 7.0), 1000)
    assert X_push[-1, 5] - HOME_Q[5] > 0.3  # pushed well away (7 / K(7) = 0.47 rad)
    X, K = run.hold(np.zeros(7), 5000)
    assert X[-1, 5] == pytest.approx(HOME_Q[5], abs=1e-6)
    assert X[-1, 12] == pytest.approx(0.0, abs=1e-6)
    assert K[-1] == pytest.approx(40.0)


def test_other_joints_references_never_move():
    q_ref = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7])
    ctrl = JointAdmittanceController(joint=6, q_ref=q_ref)
    run = Run(ctrl)
    rng = np.random.default_rng(7)
    X = np.vstack([run.hold(rng.normal(scale=5.0, size=7), 50)[0] for _ in range(20)])
    others = [0, 1, 2, 3, 4, 6]
    np.testing.assert_array_equal(X[:, others], np.broadcast_to(q_ref[others], (1000, 6)))
    np.testing.assert_array_equal(X[:, [7 + i for i in others]], 0.0)
    assert np.ptp(X[:, 5]) > 0.0  # while the controlled one moves


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        (dict(joint=0), ["joint", ">= 1", "0"]),
        (dict(joint=8), ["joint", "<= 7", "8"]),
        (dict(joint=6.0), ["joint", "integer"]),
        (dict(q_ref=np.zeros(6)), ["q_ref", "length 7"]),
        (dict(q_ref=[0, 0, 0, math.nan, 0, 0, 0]), ["q_ref", "finite"]),
        (dict(inertia=0.0), ["inertia", "> 0"]),
        (dict(damping=-1.0), ["damping", "> 0", "-1"]),
        (dict(min_stiffness=50.0), ["min_stiffness", "<= 40", "50"]),
        (dict(min_stiffness=0.0), ["min_stiffness", "> 0"]),
        (dict(softening_torque=-3.0), ["softening_torque", "> 0"]),
        (dict(recovery_rate=0.0), ["recovery_rate", "> 0"]),
        (dict(softening_rate=math.nan), ["softening_rate", "> 0"]),
        (dict(stiffness=1.0e6), ["stable", "4 * 0.1"]),
    ],
)
def test_bad_input_raises(kwargs, words):
    with pytest.raises(HrisafeError) as info:
        JointAdmittanceController(**kwargs)
    for word in words:
        assert word in str(info.value)
