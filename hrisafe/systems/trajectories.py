"""Reference trajectories as Drake ``PiecewisePolynomial``s, served by C++ ``TrajectorySource``.

* :func:`trapezoidal_time_law`: the abscissa s(t) of a rest-to-rest move with a trapezoidal
  velocity profile (triangular when the distance is too short to reach the speed limit).
* :func:`joint_point_to_point`: the synchronised joint-space move of thesis eqs. 4.14-4.16,
  q(t) = q0 + s(t) (qf - q0), every joint starting and stopping together.
* :func:`cartesian_line`: the straight tool line at constant speed of thesis eqs. 6.2-6.3.

Every trajectory is exact piecewise polynomial data (quadratic blends, linear cruise), so its
derivative is exact too; ``TrajectorySource(traj, output_derivative_order=1)`` serves position
and velocity on one port. Drake evaluates a ``PiecewisePolynomial`` outside its time span at the
nearest end (value *and* derivative of the end segment); the moves here therefore start and end
with a segment of zero velocity, so a source holds still before and after the move.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.errors import require_positive, require_vector
from hrisafe.models.gen3 import NUM_JOINTS, VELOCITY_LIMITS

#: Default joint acceleration limits [rad/s^2]. ASSUMPTION: Kinova publishes no joint
#: acceleration limit in the sources this project holds (shared/reference/kinova_gen3_7dof.yaml);
#: 1 rad/s^2 reaches the 80 deg/s speed limit in 1.4 s, a gentle value for moves near people.
DEFAULT_ACCELERATION_LIMITS = np.full(NUM_JOINTS, 1.0)

#: Length [s] of the hold segments that bracket a Cartesian line (any positive value works:
#: outside the span Drake holds the end segment, whose velocity is zero).
_HOLD = 1.0


def trapezoidal_timing(distance: float, v_max: float, a_max: float) -> tuple[float, float, float]:
    """Blend time, total time and peak speed of a rest-to-rest trapezoidal move.

    Args:
        distance: path length D >= 0 (any unit u; 1 for a normalised abscissa).
        v_max: speed limit [u/s], > 0.
        a_max: acceleration limit [u/s^2], > 0.

    Returns:
        (t_blend, t_total, v_peak) [s, s, u/s]: trapezoidal when D >= v_max^2 / a_max
        (t_blend = v_max / a_max, t_total = D / v_max + v_max / a_max), otherwise triangular
        (t_blend = sqrt(D / a_max), t_total = 2 t_blend, v_peak = sqrt(D a_max)).
    """
    d = float(require_positive("distance", distance, allow_zero=True))
    v = float(require_positive("v_max", v_max))
    a = float(require_positive("a_max", a_max))
    if d >= v * v / a:
        return v / a, d / v + v / a, v
    t_blend = math.sqrt(d / a)
    return t_blend, 2.0 * t_blend, a * t_blend


def trapezoidal_time_law(distance: float = 1.0, v_max: float = 1.0, a_max: float = 1.0):
    """The abscissa s(t), 0 -> ``distance``, of a trapezoidal rest-to-rest move from t = 0.

    Args:
        distance: D >= 0 (1 for the normalised abscissa of eq. 4.14).
        v_max: speed limit [1/s], > 0.
        a_max: acceleration limit [1/s^2], > 0.

    Returns:
        A 1-row ``PiecewisePolynomial`` on [0, t_total] (a constant 0 on [0, 1] for D = 0), with
        s' = 0 at both ends, |s'| <= v_max and |s''| <= a_max.
    """
    t_blend, t_total, v_peak = trapezoidal_timing(distance, v_max, a_max)
    breaks, s, s_dot = _law_knots(float(distance), t_blend, t_total, v_peak)
    return PiecewisePolynomial.CubicHermite(breaks, s[np.newaxis, :], s_dot[np.newaxis, :])


def _law_knots(d, t_blend, t_total, v_peak):
    """Knots (t, s, s') of the law; a cubic Hermite through them is the exact quadratic/linear."""
    if d == 0.0:
        return np.array([0.0, 1.0]), np.zeros(2), np.zeros(2)
    s_blend = 0.5 * v_peak * t_blend
    if t_total - 2.0 * t_blend > 1e-12 * t_total:  # trapezoid: blend, cruise, blend
        return (
            np.array([0.0, t_blend, t_total - t_blend, t_total]),
            np.array([0.0, s_blend, d - s_blend, d]),
            np.array([0.0, v_peak, v_peak, 0.0]),
        )
    return (  # triangle
        np.array([0.0, t_blend, t_total]),
        np.array([0.0, 0.5 * d, d]),
        np.array([0.0, v_peak, 0.0]),
    )


def joint_point_to_point(q0, qf, v_max=None, a_max=None, t0: float = 0.0):
    """Synchronised joint move q(t) = q0 + s(t) (qf - q0) (thesis eqs. 4.14-4.16).

    s runs 0 -> 1 on a trapezoidal law whose limits come from the slowest joint:
    s'_max = min_i v_max_i / |dq_i| and s''_max = min_i a_max_i / |dq_i| over the moving joints,
    so |q_i'| = |s'| |dq_i| <= v_max_i and |q_i''| <= a_max_i (eqs. 4.15-4.16) for every joint.

    Args:
        q0, qf: start and goal [rad] (7 each).
        v_max: joint speed limits [rad/s], > 0 (7 or scalar); default the Gen3's
            ``VELOCITY_LIMITS`` (ros2_kortex: 80 deg/s joints 1-4, 70 deg/s joints 5-7).
        a_max: joint acceleration limits [rad/s^2], > 0 (7 or scalar); default
            ``DEFAULT_ACCELERATION_LIMITS`` (an ASSUMPTION, 1 rad/s^2).
        t0: start time of the move [s], >= 0; q = q0 before t0 and qf after the end.

    Returns:
        A 7-row ``PiecewisePolynomial`` on [t0, t0 + duration] with zero velocity at both ends
        (a constant q0 on [t0, t0 + 1] when qf = q0).
    """
    q0 = require_vector("q0", q0, NUM_JOINTS)
    qf = require_vector("qf", qf, NUM_JOINTS)
    v_lim = VELOCITY_LIMITS if v_max is None else v_max
    v_lim = require_positive(
        "v_max", require_vector("v_max", v_lim, NUM_JOINTS, broadcast_scalar=True)
    )
    a_lim = DEFAULT_ACCELERATION_LIMITS if a_max is None else a_max
    a_lim = require_positive(
        "a_max", require_vector("a_max", a_lim, NUM_JOINTS, broadcast_scalar=True)
    )
    t0 = float(require_positive("t0", t0, allow_zero=True))
    dq = qf - q0
    moving = np.abs(dq) > 0.0
    if not np.any(moving):
        breaks, s, s_dot = _law_knots(0.0, 0.0, 0.0, 0.0)
    else:
        s_dot_max = float(np.min(v_lim[moving] / np.abs(dq[moving])))
        s_ddot_max = float(np.min(a_lim[moving] / np.abs(dq[moving])))
        timing = trapezoidal_timing(1.0, s_dot_max, s_ddot_max)
        breaks, s, s_dot = _law_knots(1.0, *timing)
    q = q0[:, np.newaxis] + np.outer(dq, s)
    q_dot = np.outer(dq, s_dot)
    return PiecewisePolynomial.CubicHermite(breaks + t0, q, q_dot)


def cartesian_line(p0, pf, speed: float, t0: float = 0.0):
    """Straight line p0 -> pf at constant ``speed`` (thesis eqs. 6.2-6.3, eq. 6.3 corrected).

    v_i = (pf_i - p0_i) / d * speed (eq. 6.2) with d = sqrt(sum_i (pf_i - p0_i)^2). The thesis
    prints eq. 6.3 as d = sqrt(sum_i (pf_i - p0_i)) without the square: that is not a length
    (for its own move along -y the sum is negative and the root undefined); the Euclidean norm
    is what makes |v| = speed.

    Args:
        p0, pf: start and end points [m] (3 each).
        speed: speed along the line [m/s], > 0.
        t0: start time [s], >= 0.

    Returns:
        A 3-row piecewise-linear ``PiecewisePolynomial``: p0 (velocity 0) before t0 (a hold
        segment on [t0 - 1, t0] when t0 > 0), the line on [t0, t0 + d / speed], and pf
        (velocity 0) after it (a hold segment of 1 s). Zero distance gives the constant p0.
    """
    p0 = require_vector("p0", p0, 3)
    pf = require_vector("pf", pf, 3)
    speed = float(require_positive("speed", speed))
    t0 = float(require_positive("t0", t0, allow_zero=True))
    d = float(np.sqrt(np.sum((pf - p0) ** 2)))  # [m]
    if d == 0.0:
        return PiecewisePolynomial.FirstOrderHold([t0, t0 + _HOLD], np.column_stack([p0, p0]))
    t_end = t0 + d / speed
    breaks = [t0, t_end, t_end + _HOLD]
    points = [p0, pf, pf]
    if t0 > 0.0:
        breaks.insert(0, t0 - _HOLD)
        points.insert(0, p0)
    return PiecewisePolynomial.FirstOrderHold(breaks, np.column_stack(points))


def line_duration(p0, pf, speed: float) -> float:
    """Duration d / speed [s] of :func:`cartesian_line` (d the Euclidean distance [m])."""
    p0 = require_vector("p0", p0, 3)
    pf = require_vector("pf", pf, 3)
    speed = float(require_positive("speed", speed))
    return float(np.sqrt(np.sum((pf - p0) ** 2))) / speed
