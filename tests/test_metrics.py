"""Summary metrics against closed forms of simple signals."""

import math

import numpy as np
import pytest

from hrisafe import metrics
from hrisafe.errors import ParameterError

DT = 1e-3  # [s]
T = np.arange(0.0, 5.0 + DT / 2, DT)  # [s]


def test_settling_time_of_first_order_decay():
    # x(t) = x0 exp(-t / tau) enters the band b at t = tau ln(x0 / b).
    tau, x0, band = 0.4, 0.05, 1e-3  # [s], [m], [m]
    x = np.column_stack([x0 * np.exp(-T / tau), np.zeros_like(T), np.zeros_like(T)])
    expected = tau * math.log(x0 / band)  # 1.5648 s
    t_s = metrics.settling_time(T, x, target=[0.0, 0.0, 0.0], band=band)
    assert t_s == pytest.approx(expected, abs=DT)
    assert t_s >= expected  # the first sample inside the band


def test_settling_time_of_damped_oscillation_uses_the_last_exit():
    # y = 1 - exp(-t) cos(2 pi t): |y - 1| = exp(-t) |cos(2 pi t)|; the last sample outside a
    # 0.02 band is on the last lobe that still reaches it, near t = ln(50) = 3.91 s.
    y = 1 - np.exp(-T) * np.cos(2 * np.pi * T)
    t_s = metrics.settling_time(T, y, target=1.0, band=0.02, min_hold=0.5)
    err = np.exp(-T) * np.abs(np.cos(2 * np.pi * T))
    last_out = T[np.flatnonzero(err > 0.02)[-1]]
    assert t_s == pytest.approx(last_out + DT, abs=1e-12)
    # The envelope exp(-t) = 0.02 bounds it from above; the last lobe peak is at t = 3.5 s.
    assert 3.4 < t_s <= math.log(50) + DT


def test_settling_needs_to_hold_and_end_inside():
    y = np.where(T < 4.8, 0.0, 1.0)  # leaves the band 0.2 s before the end
    assert metrics.settling_time(T, y, target=0.0, band=0.1) is None
    y = np.where(T < 4.8, 1.0, 0.0)  # enters 0.2 s before the end: shorter than min_hold
    assert metrics.settling_time(T, y, target=0.0, band=0.1, min_hold=0.5) is None
    assert metrics.settling_time(T, y, target=0.0, band=0.1, min_hold=0.1) == pytest.approx(4.8)
    y = np.full_like(T, np.nan)
    assert metrics.settling_time(T, y, target=0.0) is None


def test_errors_peaks_and_crossings():
    # Two lines 3 mm and 4 mm apart on two axes: distance 5 mm everywhere.
    a = np.column_stack([T, 2 * T, np.zeros_like(T)])
    b = a + np.array([0.003, -0.004, 0.0])
    assert metrics.max_error(a, b) == pytest.approx(0.005, rel=1e-12)
    # Deviation of a circle of radius 0.1 around its centre.
    circle = np.column_stack([0.1 * np.cos(T), 0.1 * np.sin(T), np.ones_like(T)])
    assert metrics.max_deviation(circle, [0.0, 0.0, 1.0]) == pytest.approx(0.1, rel=1e-12)
    # F = 20 sin(pi t / 2) along z peaks at t = 1 s with 20 N; crosses 10 N at t = 1/3 s.
    force = np.column_stack([np.zeros_like(T), np.zeros_like(T), 20 * np.sin(np.pi * T / 2)])
    value, when = metrics.peak(T, force)
    assert value == pytest.approx(20.0, rel=1e-9) and when == pytest.approx(1.0, abs=DT)
    assert metrics.first_crossing(T, force, 10.0) == pytest.approx(1 / 3, abs=DT)
    assert metrics.first_crossing(T, force, 25.0) is None
    assert metrics.peak(T, np.zeros((T.size, 3))) == (0.0, None)


def test_bad_shapes_are_named():
    with pytest.raises(ParameterError, match="values"):
        metrics.peak(T, np.zeros((3, 3)))
    with pytest.raises(ParameterError, match="times"):
        metrics.settling_time(T[::-1], T, 0.0)
    with pytest.raises(ParameterError, match="band"):
        metrics.settling_time(T, T, 0.0, band=0.0)
    with pytest.raises(ParameterError, match="same shape"):
        metrics.max_error(np.zeros((4, 3)), np.zeros((5, 3)))


def _sampled(f, duration=4.0, dt=0.002):
    t = np.arange(0.0, duration + dt / 2, dt)
    q, v = f(t)
    return t, np.column_stack([q, np.zeros_like(q)]), np.column_stack([v, np.zeros_like(v)])


def test_sustained_oscillation_of_a_steady_sine():
    # q = (A / w) sin(w t), v = A cos(w t): a 2 Hz swing of 0.2 rad/s that never decays.
    a, w = 0.2, 2 * math.pi * 2.0
    t, q, v = _sampled(lambda t: (a / w * np.sin(w * t), a * np.cos(w * t)))
    osc = metrics.sustained_oscillation(t, q, v)
    assert osc.sustained and osc.resolved and osc.component == 0
    assert osc.amplitude == pytest.approx(a, rel=1e-3)
    assert osc.crossings == pytest.approx(2 * 2.0 * 2.0, abs=1)  # 2 per period, 2 Hz, 2 s


def test_a_ring_down_or_a_steady_motion_is_not_sustained():
    # exp(-t / 0.2 s) decay: the last quarter of the 2 s window swings < 1 % of the first.
    a, w, tau = 0.5, 2 * math.pi * 3.0, 0.2
    t, q, v = _sampled(
        lambda t: (np.zeros_like(t), a * np.exp(-(t - 2.0) / tau) * np.cos(w * t)), duration=4.0
    )
    q = np.cumsum(v, axis=0) * 0.002  # consistent positions
    assert not metrics.sustained_oscillation(t, q, v).sustained
    # Constant speed: no swing, positions move with the velocity.
    t, q, v = _sampled(lambda t: (0.3 * t, np.full_like(t, 0.3)))
    osc = metrics.sustained_oscillation(t, q, v)
    assert not osc.sustained and osc.amplitude == pytest.approx(0.0, abs=1e-12)


def test_a_chatter_faster_than_the_log_is_found():
    # A period-2 chatter of the 1 kHz loop (+-1.56 rad/s every 1 ms) logged every 2 ms reads
    # as a constant 1.56 rad/s while the joint does not move: unresolved, amplitude 1.56.
    t, q, v = _sampled(lambda t: (np.full_like(t, 0.7), np.full_like(t, 1.56)))
    osc = metrics.sustained_oscillation(t, q, v)
    assert osc.sustained and not osc.resolved
    assert osc.amplitude == pytest.approx(1.56, rel=1e-9)
    # Below the amplitude threshold it does not count.
    t, q, v = _sampled(lambda t: (np.full_like(t, 0.7), np.full_like(t, 0.01)))
    assert not metrics.sustained_oscillation(t, q, v).sustained
