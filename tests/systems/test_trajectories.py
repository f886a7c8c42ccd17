"""Trajectories against hand-computed timings, limits and finite differences."""

import math

import numpy as np
import pytest
from pydrake.systems.primitives import TrajectorySource

from hrisafe.errors import HrisafeError
from hrisafe.models.gen3 import HOME_Q, VELOCITY_LIMITS
from hrisafe.systems.trajectories import (
    DEFAULT_ACCELERATION_LIMITS,
    cartesian_line,
    joint_point_to_point,
    line_duration,
    trapezoidal_time_law,
    trapezoidal_timing,
)

#: The thesis's move (section 6.2): p_home -> p_desired [m], at v_desired = 3 cm/s.
P_HOME = np.array([0.447, 0.003, 0.431])
P_DESIRED = np.array([0.447, -0.251, 0.431])
V_DESIRED = 0.03  # [m/s]


def samples(traj, n=4001, order=0):
    t = np.linspace(traj.start_time(), traj.end_time(), n)
    return t, np.column_stack([traj.EvalDerivative(ti, order) for ti in t])


def test_trapezoid_timing_by_hand():
    # D = 1, v = 0.5, a = 1: blend 0.5 s covering 0.125 each, cruise 0.75 / 0.5 = 1.5 s -> 2.5 s.
    assert trapezoidal_timing(1.0, 0.5, 1.0) == pytest.approx((0.5, 2.5, 0.5))
    s = trapezoidal_time_law(1.0, 0.5, 1.0)
    assert s.end_time() == pytest.approx(2.5)
    assert s.value(0.0)[0, 0] == 0.0 and s.value(2.5)[0, 0] == pytest.approx(1.0, abs=1e-15)
    assert s.value(0.5)[0, 0] == pytest.approx(0.125)  # a t^2 / 2
    assert s.value(1.25)[0, 0] == pytest.approx(0.5)  # midpoint by symmetry
    _, v = samples(s, order=1)
    _, acc = samples(s, order=2)
    assert np.max(np.abs(v)) == pytest.approx(0.5, abs=1e-12)
    assert np.max(np.abs(acc)) <= 1.0 + 1e-9
    assert s.EvalDerivative(0.0, 1)[0, 0] == 0.0 and s.EvalDerivative(2.5, 1)[0, 0] == 0.0


def test_triangle_when_the_distance_is_short():
    # D = 0.1 < v^2/a = 1: blend sqrt(0.1) = 0.3162 s, peak sqrt(0.1) = 0.3162 < v_max.
    t_blend, t_total, v_peak = trapezoidal_timing(0.1, 1.0, 1.0)
    assert t_blend == pytest.approx(math.sqrt(0.1))
    assert t_total == pytest.approx(2 * math.sqrt(0.1))
    assert v_peak == pytest.approx(math.sqrt(0.1))
    s = trapezoidal_time_law(0.1, 1.0, 1.0)
    _, v = samples(s, order=1)
    assert np.max(v) == pytest.approx(math.sqrt(0.1), rel=1e-9)
    assert s.value(s.end_time())[0, 0] == pytest.approx(0.1)


def test_joint_move_triangle_duration_by_hand():
    # Slowest joint 4 moves 1.0 rad: s'max = 1.3963, s''max = 1.0; 1 < 1.3963^2/1 -> triangle,
    # blend sqrt(1/1) = 1 s, total 2 s, joint 4 peaks at 1.0 rad/s.
    dq = np.array([0.5, -0.3, 0.0, 1.0, 0.0, 0.2, -0.4])
    traj = joint_point_to_point(HOME_Q, HOME_Q + dq)
    assert traj.start_time() == 0.0 and traj.end_time() == pytest.approx(2.0)
    np.testing.assert_allclose(traj.value(0.0).ravel(), HOME_Q)
    np.testing.assert_allclose(traj.value(2.0).ravel(), HOME_Q + dq, atol=1e-14)
    np.testing.assert_allclose(traj.EvalDerivative(1.0, 1).ravel(), dq * 1.0, atol=1e-12)


def test_joint_move_trapezoid_respects_every_limit_and_stays_synchronised():
    # Joint 4 moves 2 rad: s'max = 1.3963/2, s''max = 1/2, 1 > 0.6981^2/0.5 = 0.975 -> trapezoid
    # of duration 2/1.3963 + 1.3963/1 = 2.8287 s, joint 4 cruising at its limit 1.3963 rad/s.
    dq = np.array([0.5, -0.3, 0.0, 2.0, 0.1, 0.2, -0.4])
    t0 = 0.7
    traj = joint_point_to_point(HOME_Q, HOME_Q + dq, t0=t0)
    duration = 2.0 / VELOCITY_LIMITS[3] + VELOCITY_LIMITS[3] / DEFAULT_ACCELERATION_LIMITS[3]
    assert traj.end_time() - t0 == pytest.approx(duration, rel=1e-12)
    _, q = samples(traj)
    _, v = samples(traj, order=1)
    _, a = samples(traj, order=2)
    assert np.all(np.max(np.abs(v), axis=1) <= VELOCITY_LIMITS + 1e-9)
    assert np.max(np.abs(v[3])) == pytest.approx(VELOCITY_LIMITS[3], rel=1e-9)
    assert np.all(np.max(np.abs(a), axis=1) <= DEFAULT_ACCELERATION_LIMITS + 1e-9)
    # Eq. 4.14: every joint is at the same fraction s of its own displacement.
    s = (q - HOME_Q[:, None])[dq != 0] / dq[dq != 0][:, None]
    np.testing.assert_allclose(s, np.broadcast_to(s[0], s.shape), atol=1e-12)
    # Holds q0 before t0 and qf after the end, at rest.
    np.testing.assert_allclose(traj.value(0.0).ravel(), HOME_Q)
    np.testing.assert_allclose(traj.value(t0 + duration + 5.0).ravel(), HOME_Q + dq, atol=1e-14)
    np.testing.assert_array_equal(traj.EvalDerivative(0.0, 1).ravel(), 0.0)


@pytest.mark.parametrize("which", ["joint", "line"])
def test_derivative_matches_finite_difference(which):
    if which == "joint":
        traj = joint_point_to_point(HOME_Q, HOME_Q + 0.3, v_max=0.5, a_max=2.0)
    else:
        traj = cartesian_line(P_HOME, P_DESIRED, V_DESIRED, t0=0.5)
    h = 1e-6
    for t in np.linspace(traj.start_time() + 0.01, traj.end_time() - 0.01, 37):
        fd = (traj.value(t + h) - traj.value(t - h)) / (2 * h)
        np.testing.assert_allclose(traj.EvalDerivative(t, 1), fd, atol=1e-7)


def test_thesis_line_duration_and_velocity():
    # d = 0.003 + 0.251 = 0.254 m along -y; 0.254 / 0.03 = 8.4667 s.
    assert line_duration(P_HOME, P_DESIRED, V_DESIRED) == pytest.approx(8.46667, abs=1e-5)
    t0 = 1.0
    traj = cartesian_line(P_HOME, P_DESIRED, V_DESIRED, t0=t0)
    t_end = t0 + 0.254 / 0.03
    np.testing.assert_allclose(traj.value(t0).ravel(), P_HOME)
    np.testing.assert_allclose(traj.value(t_end).ravel(), P_DESIRED, atol=1e-15)
    for t in np.linspace(t0, t_end, 50, endpoint=False):
        np.testing.assert_allclose(traj.EvalDerivative(t, 1).ravel(), [0.0, -0.03, 0.0])
    # Held before and after, at rest, also through TrajectorySource [p; v].
    source = TrajectorySource(traj, output_derivative_order=1)
    ctx = source.CreateDefaultContext()
    for t, p in ((0.0, P_HOME), (0.5, P_HOME), (t_end, P_DESIRED), (t_end + 10.0, P_DESIRED)):
        ctx.SetTime(t)
        y = source.get_output_port().Eval(ctx)
        np.testing.assert_allclose(y, np.concatenate([p, np.zeros(3)]), atol=1e-15)
    ctx.SetTime(t0 + 4.0)
    np.testing.assert_allclose(source.get_output_port().Eval(ctx)[3:], [0.0, -0.03, 0.0])


def test_general_line_speed_is_the_requested_speed():
    p0, pf = np.array([0.1, 0.2, 0.3]), np.array([0.4, -0.2, 0.42])  # d = 0.5140 m
    traj = cartesian_line(p0, pf, 0.1)
    d = math.sqrt(0.3**2 + 0.4**2 + 0.12**2)
    assert line_duration(p0, pf, 0.1) == pytest.approx(d / 0.1)
    np.testing.assert_allclose(traj.value(d / 0.1).ravel(), pf, atol=1e-15)
    np.testing.assert_allclose(traj.value(0.5 * d / 0.1).ravel(), 0.5 * (p0 + pf), atol=1e-15)
    v = traj.EvalDerivative(1.0, 1).ravel()
    assert np.linalg.norm(v) == pytest.approx(0.1)
    np.testing.assert_allclose(v / np.linalg.norm(v), (pf - p0) / d)


def test_eq_6_3_without_the_square_gives_a_wrong_speed():
    """The thesis's printed d = sqrt(sum(pf - p0)) against the corrected Euclidean norm."""
    delta = P_DESIRED - P_HOME  # (0, -0.254, 0)
    with np.errstate(invalid="ignore"):
        d_printed = np.sqrt(np.sum(delta))  # sqrt(-0.254): undefined
    assert math.isnan(d_printed)
    d_abs = math.sqrt(abs(np.sum(delta)))  # 0.50398, the most charitable reading
    speed_abs = np.linalg.norm(delta / d_abs * V_DESIRED)  # eq. 6.2 with it: 0.01512 m/s
    assert speed_abs == pytest.approx(0.254 / 0.50398 * 0.03, rel=1e-4)
    assert speed_abs == pytest.approx(0.015120, abs=1e-6)  # half the requested 0.03 m/s
    # The corrected line runs at 0.03 m/s and takes 8.4667 s (16.80 s with d_abs).
    traj = cartesian_line(P_HOME, P_DESIRED, V_DESIRED)
    assert np.linalg.norm(traj.EvalDerivative(1.0, 1)) == pytest.approx(0.03)
    assert 0.254 / speed_abs == pytest.approx(16.799, abs=1e-3)


def test_zero_moves_are_constant():
    traj = cartesian_line(P_HOME, P_HOME, 0.03)
    for t in (0.0, 0.5, 10.0):
        np.testing.assert_array_equal(traj.value(t).ravel(), P_HOME)
        np.testing.assert_array_equal(traj.EvalDerivative(t, 1).ravel(), 0.0)
    q = joint_point_to_point(HOME_Q, HOME_Q)
    np.testing.assert_array_equal(q.value(3.0).ravel(), HOME_Q)
    np.testing.assert_array_equal(q.EvalDerivative(0.5, 1).ravel(), 0.0)
    assert trapezoidal_time_law(0.0).value(0.5)[0, 0] == 0.0


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda: cartesian_line(P_HOME, P_DESIRED, -0.03), ["speed", "> 0", "-0.03"]),
        (lambda: cartesian_line(P_HOME, P_DESIRED, 0.0), ["speed", "> 0"]),
        (lambda: cartesian_line([0.0, math.nan, 0.0], P_DESIRED, 0.03), ["p0", "finite"]),
        (lambda: cartesian_line(P_HOME, [0.0, 0.0], 0.03), ["pf", "length 3"]),
        (lambda: cartesian_line(P_HOME, P_DESIRED, 0.03, t0=-1.0), ["t0", ">= 0"]),
        (lambda: joint_point_to_point(HOME_Q, HOME_Q[:6]), ["qf", "length 7"]),
        (lambda: joint_point_to_point(HOME_Q, HOME_Q + 0.1, v_max=-1.0), ["v_max", "> 0"]),
        (lambda: joint_point_to_point(HOME_Q, HOME_Q + 0.1, a_max=math.nan), ["a_max", "finite"]),
        (lambda: trapezoidal_time_law(-1.0), ["distance", ">= 0"]),
        (lambda: trapezoidal_time_law(1.0, 1.0, 0.0), ["a_max", "> 0"]),
    ],
)
def test_bad_input_raises(call, words):
    with pytest.raises(HrisafeError) as info:
        call()
    for word in words:
        assert word in str(info.value)
