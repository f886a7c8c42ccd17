"""Summary metrics of a simulated run, computed from its logs (plain numpy, no Drake).

Every function takes sample times [s] and signals as arrays with one row per sample
((N,) or (N, k)); vectors are compared by their Euclidean norm. Definitions:

* tracking error: max_t |a(t) - b(t)| (e.g. actual vs desired position) [m];
* deviation from a point: max_t |a(t) - p| [m];
* settling time: the earliest time t_s after which |a(t) - target| <= band holds for every later
  sample, provided it holds for at least ``min_hold`` [s] before the end of the log and at the
  last sample; ``None`` if it never settles. Default band 1 mm: the largest position error the
  thesis accepts (section 6.2.1);
* peak: max_t |F(t)| and its time;
* first crossing: the first time |F(t)| > threshold;
* sustained oscillation: in the final window of the log, some component swings about its mean
  by more than an amplitude, crosses that mean at least ``min_crossings`` times, and swings in
  the window's second half at least ``sustain_ratio`` times as much as in its first (a decaying
  ring-down is not sustained).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrisafe.errors import ParameterError, require_positive

#: Default settling band [m]: thesis section 6.2.1, "maximum permissible error in position (1mm)".
SETTLING_BAND = 1e-3
#: Default time a signal must stay in the band before the log ends to count as settled [s].
#: ASSUMPTION: 0.5 s, the IFA's shortest quasi-static duration (thesis section 2.4).
SETTLING_HOLD = 0.5
#: Final window in which a sustained oscillation is looked for [s], and the amplitude above which
#: a joint's speed swing counts [rad/s]. ASSUMPTION: 2 s holds several periods of the slowest
#: admittance mode (about 1.4 Hz with the thesis's gains); 0.05 rad/s is ~1/20 of the Gen3's
#: operational joint speed limits and well above the swing of a settled arm (< 1e-3 rad/s).
OSCILLATION_WINDOW = 2.0
OSCILLATION_AMPLITUDE = 0.05


def _times(times) -> np.ndarray:
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size < 1:
        raise ParameterError(f"times must be a non-empty 1-D array; got shape {t.shape}")
    if t.size > 1 and np.any(np.diff(t) <= 0):
        raise ParameterError("times must be strictly increasing")
    return t


def _rows(name: str, value, n: int) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n:
        raise ParameterError(f"{name} must have {n} rows (one per sample); got shape {a.shape}")
    return a


def norms(values) -> np.ndarray:
    """Row-wise Euclidean norm of (N,) or (N, k) ``values``."""
    a = np.asarray(values, dtype=float)
    return np.abs(a) if a.ndim == 1 else np.linalg.norm(a, axis=1)


def max_error(a, b) -> float:
    """max_t |a(t) - b(t)| over the rows of two equally shaped signals (0 for none)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ParameterError(f"signals must have the same shape; got {a.shape} and {b.shape}")
    return float(np.max(norms(a - b), initial=0.0))


def max_deviation(a, point) -> float:
    """max_t |a(t) - point| (0 for an empty signal)."""
    a = np.asarray(a, dtype=float)
    return float(np.max(norms(a - np.asarray(point, dtype=float)), initial=0.0))


def peak(times, values) -> tuple[float, float | None]:
    """(max_t |F(t)|, the time of that maximum) [units of F, s]; (0, None) for an all-zero F."""
    t = _times(times)
    n = norms(_rows("values", values, t.size))
    i = int(np.argmax(n))
    return (float(n[i]), float(t[i]) if n[i] > 0 else None)


def first_crossing(times, values, threshold: float) -> float | None:
    """The first sample time with |F(t)| > ``threshold``, or ``None``."""
    t = _times(times)
    n = norms(_rows("values", values, t.size))
    above = np.flatnonzero(n > threshold)
    return float(t[above[0]]) if above.size else None


def settling_time(
    times,
    values,
    target,
    band: float = SETTLING_BAND,
    min_hold: float = SETTLING_HOLD,
) -> float | None:
    """Earliest time after which |values(t) - target| <= ``band`` for good (module docstring).

    Args:
        times: sample times [s], (N,).
        values: the signal, (N,) or (N, k).
        target: the value it should settle to, scalar or (k,), or (N, k) for a moving target.
        band: half-width of the band, in the signal's unit, > 0.
        min_hold: how long [s] it must stay in the band up to the last sample, >= 0.

    Returns:
        t_s [s] (the first sample of the final in-band stretch), or ``None``.
    """
    t = _times(times)
    a = _rows("values", values, t.size)
    require_positive("band", band)
    require_positive("min_hold", min_hold, allow_zero=True)
    err = norms(a - np.asarray(target, dtype=float))
    outside = np.flatnonzero(~(err <= band))  # NaN counts as outside
    if outside.size == 0:
        first = 0
    elif outside[-1] == t.size - 1:
        return None
    else:
        first = int(outside[-1]) + 1
    if t[-1] - t[first] < min_hold:
        return None
    return float(t[first])


@dataclass(frozen=True)
class Oscillation:
    """What :func:`sustained_oscillation` found in the final window of a log.

    Attributes:
        sustained: some component oscillates without decaying (module docstring).
        amplitude: in the last quarter of the window, the swing (half peak-to-peak) of a
            resolved oscillation or the RMS of an unresolved one; for no oscillation, the largest
            swing [unit of the velocity signal, e.g. rad/s].
        component: index of that component (0-based).
        crossings: how often its velocity crosses its window mean (resolved oscillations).
        resolved: False when the oscillation is faster than the log can show: the logged
            velocity swings while the logged positions do not move with it (a period-2 chatter of
            the 1 kHz loop sampled every 2 ms reads as a constant velocity).
    """

    sustained: bool
    amplitude: float
    component: int
    crossings: int
    resolved: bool


def sustained_oscillation(
    times,
    positions,
    velocities,
    *,
    window: float = OSCILLATION_WINDOW,
    amplitude: float = OSCILLATION_AMPLITUDE,
    min_crossings: int = 4,
    sustain_ratio: float = 0.5,
) -> Oscillation:
    """Does some component oscillate, without decaying, in the final ``window`` [s] of the log?

    The window is cut in four quarters; an oscillation is sustained when its amplitude exceeds
    ``amplitude`` in every quarter and the last quarter's is at least ``sustain_ratio`` times
    the first's (a stop's or an impact's ring-down dies out within the window and fails this).
    Resolved oscillations are measured on the velocity's swing (half the peak-to-peak) and must
    also cross the window mean ``min_crossings`` times; unresolved ones on the part of the
    logged velocity that the positions' central difference does not show (its RMS: a period-2
    chatter sampled at the same phase every time reads as a constant, its amplitude).

    Args:
        times: sample times [s], (N,).
        positions: (N, k), e.g. joint angles [rad].
        velocities: (N, k), their logged derivatives (e.g. [rad/s]).
        window: length of the final window [s] (the whole log if shorter), > 0.
        amplitude: smallest amplitude that counts, in the velocity's unit, > 0.
        min_crossings: mean crossings a resolved oscillation needs (4: two periods).
        sustain_ratio: last-quarter / first-quarter amplitude needed, in (0, 1].
    """
    t = _times(times)
    q = _rows("positions", positions, t.size)
    v = _rows("velocities", velocities, t.size)
    require_positive("window", window)
    require_positive("amplitude", amplitude)
    idx = np.flatnonzero(t >= t[-1] - window)
    idx = idx[(idx > 0) & (idx < t.size - 1)]  # central differences need both neighbours
    if idx.size < 16:
        return Oscillation(False, 0.0, 0, 0, True)
    w = v[idx]
    quarters = np.array_split(np.arange(idx.size), 4)
    # Resolved: the velocity's own swing, per quarter.
    swing = np.array([0.5 * np.ptp(w[k], axis=0) for k in quarters])  # (4, k)
    # Unresolved: logged velocity minus the positions' central difference, per quarter.
    dq = (q[idx + 1] - q[idx - 1]) / (t[idx + 1] - t[idx - 1])[:, None]
    residual = w - dq
    hidden = np.array([np.sqrt(np.mean(residual[k] ** 2, axis=0)) for k in quarters])
    found = []
    for amp, resolved in ((swing, True), (hidden, False)):
        ok = np.all(amp > amplitude, axis=0) & (amp[-1] >= sustain_ratio * amp[0])
        for j in np.flatnonzero(ok):
            signs = np.sign(w[:, j] - np.mean(w[:, j]))
            signs = signs[signs != 0]
            crossings = int(np.count_nonzero(signs[1:] != signs[:-1]))
            if resolved and crossings < min_crossings:
                continue
            found.append(Oscillation(True, float(amp[-1, j]), int(j), crossings, resolved))
    if found:
        return max(found, key=lambda o: o.amplitude)
    j = int(np.argmax(swing[-1]))
    return Oscillation(False, float(swing[-1, j]), j, 0, True)
