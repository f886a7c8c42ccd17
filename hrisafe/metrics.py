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
* first crossing: the first time |F(t)| > threshold.
"""

from __future__ import annotations

import numpy as np

from hrisafe.errors import ParameterError, require_positive

#: Default settling band [m]: thesis section 6.2.1, "maximum permissible error in position (1mm)".
SETTLING_BAND = 1e-3
#: Default time a signal must stay in the band before the log ends to count as settled [s].
#: ASSUMPTION: 0.5 s, the IFA's shortest quasi-static duration (thesis section 2.4).
SETTLING_HOLD = 0.5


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


def final_value(values) -> np.ndarray:
    """The last row of a signal."""
    a = np.asarray(values, dtype=float)
    return a[-1].copy()
