"""Contact classification after the IFA definitions, on a force trace: no Drake, no state.

Definitions (IFA, thesis section 2.4): an impact (transient force) is a force whose peak differs
from the forces before and after it by more than 5 N (``spread``) within 0.5 s (``window``) or
less; a clamping (quasi-static) force is one whose spread stays within 5 N over more than 0.5 s.
Applied to a force magnitude signal |F|(t_k) [N]:

* a contact episode is a maximal run of samples with |F| > ``contact_threshold`` [N];
* an episode is quasi-static once it contains an interval longer than ``window`` over which
  max - min <= ``spread``; otherwise it is transient (the two kinds are exhaustive);
* an impact is confirmed on the episode's running peak p at t_p when a sample lower than
  p - spread exists within ``window`` before t_p and the force falls below p - spread within
  ``window`` after it. ASSUMPTION: exact for peaks above contact_threshold + spread (7 N); the
  rise of a smaller one may be missed, immaterial as such peaks are far below every limit.

The same step function (:func:`classify_step`) runs in :func:`classify_contact`, on a recorded
trace, and in the online ``ContactSafetyMonitor``, with its memory in the Drake context's
discrete state, at amortised O(1) per sample. It lives in ``models`` (the lowest layer) so that
both the monitor (``systems``) and the assessment (``analysis``) import it downward. How the
band and the rise are tracked: docs/derivations.md, section "Contact classification".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hrisafe.errors import ParameterError, require_positive

_EPS = 1e-9  # [s] slack on time comparisons (sample times are sums of floats)
_NONE = -math.inf  # time of "no such sample"

# Slots of the classifier's bookkeeping vector.
_COUNT = 0  # samples processed so far
_BAND_START = 1  # index of the first sample of the longest trailing band (spread <= spread)
_MAX_HEAD = 2  # monotonic deque of band-maximum candidates: head and tail counters
_MAX_TAIL = 3
_MIN_HEAD = 4  # same for the minimum
_MIN_TAIL = 5
_BRK_T = 6  # time of the sample just before the band, which broke it [s] (_NONE if unknown)
_BRK_F = 7  # its force [N]
_PREV_T = 8  # previous sample time [s]
_PREV_F = 9  # previous sample force [N]
IN_CONTACT = 10  # 0/1
_EP_START_T = 11  # current (or last) episode: first in-contact sample time [s]
_EP_END_T = 12  # last in-contact sample time [s] (set when the episode ends)
EP_PEAK = 13  # running peak [N]
_EP_PEAK_T = 14  # its time [s]
EP_QUASI = 15  # 0/1: a quasi-static interval was found
_EP_RISE = 16  # 0/1: the running peak rose by > spread within window
_EP_IMPACT = 17  # 0/1: an impact was confirmed on the running peak
_EP_PRE_T = 18  # time of the last sample before the episode [s] (_NONE at a trace's start)
_EP_PRE_F = 19  # its force [N]
BOOK_SIZE = 20

#: Event bits returned by :func:`classify_step`.
EVENT_START, EVENT_END, EVENT_QUASI_STATIC, EVENT_IMPACT = 1, 2, 4, 8


def initial_bookkeeping() -> list[float]:
    s = [0.0] * BOOK_SIZE
    s[_BRK_T] = _NONE
    s[_EP_PRE_T] = _NONE
    return s


def classify_step(s, ring_t, ring_f, dq_max, dq_min, capacity, t, f, threshold, window, spread):
    """Process one sample (t [s], f = |F| [N]); update ``s`` and the buffers in place.

    ``ring_t``/``ring_f`` hold the last ``capacity`` samples (sample i at slot i % capacity),
    ``dq_max``/``dq_min`` the monotonic deques (sample indices) of the band's maximum and
    minimum candidates, each a ring of ``capacity`` slots addressed by the head/tail counters in
    ``s``. ``capacity`` must hold more than ``window`` of samples: the band is truncated to
    the buffer, which changes no decision (a band that long is longer than the window).
    Returns the OR of the EVENT_* bits; on EVENT_END the ended episode's fields are still in
    ``s``. Amortised O(1): every sample enters and leaves each deque once.
    """
    n = int(s[_COUNT])
    ring_t[n % capacity] = t
    ring_f[n % capacity] = f
    events = 0
    # --- the longest trailing band [start, n] with max - min <= spread ---
    start = int(s[_BAND_START])
    max_head, max_tail = int(s[_MAX_HEAD]), int(s[_MAX_TAIL])
    min_head, min_tail = int(s[_MIN_HEAD]), int(s[_MIN_TAIL])
    if start < n - capacity + 1:  # truncate to the buffer: the true breaker is older than
        start = n - capacity + 1  # the window, and the deques keep at most `capacity` entries
        s[_BRK_T] = _NONE
        while max_head < max_tail and int(dq_max[max_head % capacity]) < start:
            max_head += 1
        while min_head < min_tail and int(dq_min[min_head % capacity]) < start:
            min_head += 1
    while max_tail > max_head and ring_f[int(dq_max[(max_tail - 1) % capacity]) % capacity] <= f:
        max_tail -= 1
    dq_max[max_tail % capacity] = n
    max_tail += 1
    while min_tail > min_head and ring_f[int(dq_min[(min_tail - 1) % capacity]) % capacity] >= f:
        min_tail -= 1
    dq_min[min_tail % capacity] = n
    min_tail += 1
    while True:
        while int(dq_max[max_head % capacity]) < start:
            max_head += 1
        while int(dq_min[min_head % capacity]) < start:
            min_head += 1
        i_max = int(dq_max[max_head % capacity])
        i_min = int(dq_min[min_head % capacity])
        if ring_f[i_max % capacity] - ring_f[i_min % capacity] <= spread:
            break
        j = i_max if i_max < i_min else i_min  # every valid band ending at n excludes j
        start = j + 1
        s[_BRK_T] = ring_t[j % capacity]
        s[_BRK_F] = ring_f[j % capacity]
    s[_BAND_START] = start
    s[_MAX_HEAD], s[_MAX_TAIL] = max_head, max_tail
    s[_MIN_HEAD], s[_MIN_TAIL] = min_head, min_tail
    # --- contact episodes ---
    in_contact = f > threshold
    was_in_contact = s[IN_CONTACT] > 0.5
    if in_contact:
        if not was_in_contact:
            events |= EVENT_START
            s[IN_CONTACT] = 1.0
            s[_EP_START_T] = t
            s[EP_QUASI] = 0.0
            if n > 0:
                s[_EP_PRE_T] = s[_PREV_T]
                s[_EP_PRE_F] = s[_PREV_F]
            else:
                s[_EP_PRE_T] = _NONE
            new_peak = True
        else:
            new_peak = f > s[EP_PEAK]
        if new_peak:
            s[EP_PEAK] = f
            s[_EP_PEAK_T] = t
            s[_EP_IMPACT] = 0.0
            low = f - spread
            earliest = t - window - _EPS
            rose = (s[_BRK_F] < low and s[_BRK_T] >= earliest) or (
                s[_EP_PRE_F] < low and s[_EP_PRE_T] >= earliest
            )
            s[_EP_RISE] = 1.0 if rose else 0.0
        if s[EP_QUASI] < 0.5:
            start_t = ring_t[start % capacity]
            if start_t < s[_EP_START_T]:
                start_t = s[_EP_START_T]
            if t - start_t > window + _EPS:
                s[EP_QUASI] = 1.0
                events |= EVENT_QUASI_STATIC
    if (
        (in_contact or was_in_contact)
        and s[EP_QUASI] < 0.5
        and s[_EP_IMPACT] < 0.5
        and s[_EP_RISE] > 0.5
        and f < s[EP_PEAK] - spread
        and t - s[_EP_PEAK_T] <= window + _EPS
    ):
        s[_EP_IMPACT] = 1.0
        events |= EVENT_IMPACT
    if was_in_contact and not in_contact:
        s[IN_CONTACT] = 0.0
        s[_EP_END_T] = s[_PREV_T]
        events |= EVENT_END
    s[_PREV_T] = t
    s[_PREV_F] = f
    s[_COUNT] = float(n + 1)
    return events


@dataclass(frozen=True)
class ContactEpisode:
    """One contact episode: a maximal interval with |F| > contact_threshold.

    Attributes:
        start_time: first sample in contact [s].
        end_time: last sample in contact [s].
        peak_time: time of the largest |F| in the episode [s] (the first, on ties).
        peak_force: largest |F| in the episode [N].
        kind: ``"quasi_static"`` if |F| stayed within ``spread`` for more than ``window``
            inside the episode, else ``"transient"``.
    """

    start_time: float
    end_time: float
    peak_time: float
    peak_force: float
    kind: str

    @property
    def duration(self) -> float:
        """end_time - start_time [s]."""
        return self.end_time - self.start_time


def check_classifier_parameters(contact_threshold, window, spread):
    threshold = float(require_positive("contact_threshold", contact_threshold, allow_zero=True))
    window = float(require_positive("window", window))
    spread = float(require_positive("spread", spread))
    return threshold, window, spread


def _episode(s, end_time) -> ContactEpisode:
    return ContactEpisode(
        start_time=float(s[_EP_START_T]),
        end_time=float(end_time),
        peak_time=float(s[_EP_PEAK_T]),
        peak_force=float(s[EP_PEAK]),
        kind="quasi_static" if s[EP_QUASI] > 0.5 else "transient",
    )


def classify_contact(
    times, forces, *, contact_threshold: float = 2.0, window: float = 0.5, spread: float = 5.0
) -> list[ContactEpisode]:
    """Split a recorded force trace into contact episodes and classify each (IFA definitions).

    Args:
        times: sample times [s], shape (N,), strictly increasing.
        forces: force magnitudes [N], shape (N,), or force vectors [N], shape (N, 3).
        contact_threshold: |F| above which the tool is in contact [N], >= 0.
        window: the definitions' time span [s], > 0 (0.5 s).
        spread: the definitions' force spread [N], > 0 (5 N).

    Returns:
        The episodes in time order; an episode still open at the last sample ends there.
    """
    threshold, window, spread = check_classifier_parameters(contact_threshold, window, spread)
    t = np.asarray(times, dtype=float)
    if t.ndim != 1:
        raise ParameterError(f"times must have shape (N,); got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ParameterError("times must be finite; got a NaN or infinite entry")
    if t.size > 1 and not np.all(np.diff(t) > 0.0):
        k = int(np.argmin(np.diff(t)))
        raise ParameterError(
            f"times must be strictly increasing; got times[{k}] = {t[k]:g} >= "
            f"times[{k + 1}] = {t[k + 1]:g}"
        )
    F = np.asarray(forces, dtype=float)
    if F.ndim == 2 and F.shape[1] == 3:
        magnitude = np.sqrt(np.sum(F * F, axis=1))
    elif F.ndim == 1:
        magnitude = np.abs(F)
    else:
        raise ParameterError(f"forces must have shape (N,) or (N, 3); got shape {F.shape}")
    if magnitude.shape[0] != t.shape[0]:
        raise ParameterError(
            f"forces must have one row per time (N = {t.shape[0]}); got {magnitude.shape[0]}"
        )
    if not np.all(np.isfinite(magnitude)):
        raise ParameterError("forces must be finite; got a NaN or infinite entry")
    n = t.shape[0]
    s = initial_bookkeeping()
    cap = max(n, 1)
    ring_t, ring_f, dq_max, dq_min = ([0.0] * cap for _ in range(4))
    episodes = []
    for ti, fi in zip(t.tolist(), magnitude.tolist(), strict=True):
        events = classify_step(
            s, ring_t, ring_f, dq_max, dq_min, cap, ti, fi, threshold, window, spread
        )
        if events & EVENT_END:
            episodes.append(_episode(s, s[_EP_END_T]))
    if s[IN_CONTACT] > 0.5:
        episodes.append(_episode(s, t[-1]))
    return episodes
