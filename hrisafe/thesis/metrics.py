"""Closed forms, run metrics and behaviour classes of the reproduction (numpy, scipy).

The thesis (chapters 5.3.1 and 6) describes its experiments in words
("oscillations", "non-controlled error in position", "safety condition"). This module turns
simulated runs into those words with **stated thresholds**, and gives the closed forms the
reduced cases obey, so that a derived class can be checked against what the model predicts.

Closed forms (admittance law of thesis eq. 5.6, ``M a = F - B v - K (p - p_d)``, per axis):

* B = 0, a push F held for T from rest, then released: the reference swings about p_d with
  amplitude ``2 F / K |sin(omega T / 2)|``, omega = sqrt(K / M), and never decays (the
  discrete filter has |z| = 1 when B = 0; see :mod:`hrisafe.systems.admittance_law`).
* K = 0, any push of impulse J = integral F dt: the reference ends ``J / B`` away, at rest
  (integrate M dv = (F - B v) dt from rest to rest: B * displacement = J).
* Three springs in series (admittance K, Cartesian PD Kp, human k_H), the reference driven a
  depth delta past the first touch: quasi-static force ``delta / (1/K + 1/Kp + 1/k_H)``
  (ISO/TS 15066 Annex A's quasi-static contact, F = k x, with the robot side as two springs).
* Ramp p_d at speed v from rest, then hold: the thesis law lags by ``B v / K`` while moving and
  relaxes afterwards with the poles of M s^2 + B s + K; :func:`thesis_law_error` is the exact
  continuous solution (matrix exponential).
* Static push capacity along a horizontal direction: joint 1 (axis = base z) alone balances the
  z-moment of a horizontal tool force, so ``|F| <= tau_1,max / lever`` (lever = horizontal
  distance of the contact point from the base axis).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from hrisafe.defaults import FORCE_LIMIT
from hrisafe.errors import ParameterError, require_positive
from hrisafe.thesis.constants import (
    FOLLOW_BAD,
    FOLLOW_GOOD,
    GRAVITY_OK,
    GRAVITY_SAG,
    OSCILLATION,
    RETURNS,
    SAFE_WITH_ERROR,
    SAFE_WITHOUT_ERROR,
    UNCONTROLLED,
    UNSAFE_WITH_ERROR,
    UNSAFE_WITHOUT_ERROR,
)

#: Velocity reversals count as oscillation only where |displacement| exceeds this [m].
#: ASSUMPTION: 1 mm, the thesis's position accuracy (section 6.2.1).
OSCILLATION_AMPLITUDE = 1e-3
#: At least this many such reversals after the release make an oscillation [-] (1.5 cycles).
OSCILLATION_MIN_REVERSALS = 3
#: ... and the amplitude in the last second must keep this fraction of the first one [-].
#: ASSUMPTION: 0.5; a damped response (B > 0) loses far more over a few periods.
OSCILLATION_PERSISTENCE = 0.5
#: A final position error above this is an "error in position" [m] (thesis 6.2.1: 1 mm).
POSITION_ERROR_THRESHOLD = 1e-3
#: A peak contact force at or below this is a "safety condition" [N] (thesis 6.2.2: 35 N).
SAFE_FORCE = FORCE_LIMIT
#: A displacement that keeps more than this fraction of its peak did "not return" [-].
NO_RETURN_FRACTION = 0.5
#: Quasi-static force: the mean contact force over the last this many seconds of a run [s].
QUASI_STATIC_WINDOW = 0.5
#: Table 7 words. "Difficulty moving along the path" when a joint saturates for more than
#: SATURATION_FRACTION of the ticks, or the torque command changes tick to tick by more than
#: CHATTER_RMS [N m] RMS on some joint (a limit cycle at the loop rate), or the flange strays
#: more than FOLLOW_TOLERANCE [m] from its admittance reference. ASSUMPTION: the thesis gives
#: no numbers; these separate a smooth run from a buzzing or lagging one.
SATURATION_FRACTION = 0.01
CHATTER_RMS = 1.0
FOLLOW_TOLERANCE = 5e-3
#: "Gravity completely compensated" when the final z error at rest is within this [m].
#: ASSUMPTION: half the thesis's 1 mm accuracy.
GRAVITY_SAG_TOLERANCE = 0.5e-3


# ----------------------------------------------------------------------------------------------
# Closed forms


def b0_release_amplitude(force: float, stiffness: float, mass: float, hold: float) -> float:
    """Amplitude [m] of the undamped reference after a push ``force`` [N] held ``hold`` [s].

    ``2 F / K |sin(omega T / 2)|`` with omega = sqrt(K / M) (module docstring; B = 0, K > 0).
    """
    require_positive("stiffness", stiffness)
    require_positive("mass", mass)
    require_positive("hold", hold)
    omega = math.sqrt(stiffness / mass)  # [rad/s]
    return 2.0 * abs(force) / stiffness * abs(math.sin(0.5 * omega * hold))


def k0_displacement(impulse: float, damping: float) -> float:
    """Final displacement [m] of the K = 0 reference after a push of ``impulse`` [N s]: J / B."""
    require_positive("damping", damping)
    return impulse / damping


def series_force(depth: float, stiffness: float, kp: float, human_stiffness: float) -> float:
    """Quasi-static force [N] of three springs in series pressed ``depth`` [m]: admittance K,
    Cartesian PD Kp and the body region k_H [N/m each]."""
    for name, value in (
        ("stiffness", stiffness),
        ("kp", kp),
        ("human_stiffness", human_stiffness),
    ):
        require_positive(name, value)
    return max(depth, 0.0) / (1.0 / stiffness + 1.0 / kp + 1.0 / human_stiffness)


def ramp_lag(damping: float, speed: float, stiffness: float) -> float:
    """Steady lag [m] of the thesis law behind a ramp at ``speed`` [m/s]: B v / K."""
    require_positive("stiffness", stiffness)
    return damping * speed / stiffness


def thesis_law_error(
    mass: float,
    damping: float,
    stiffness: float,
    distance: float,
    speed: float,
    elapsed: float,
) -> float:
    """Reference error p_adm - p_d [m] along a line, ``elapsed`` [s] after the line starts.

    The reference starts at rest on p_d; p_d moves ``distance`` [m] at ``speed`` [m/s], then
    holds. Exact solution of M e'' = -B (e' + v_d) - K e (the thesis law with e = p_adm - p_d,
    v_d the desired speed, piecewise constant) by matrix exponentials. Negative = behind.
    """
    require_positive("mass", mass)
    require_positive("damping", damping, allow_zero=True)
    require_positive("stiffness", stiffness, allow_zero=True)
    require_positive("speed", speed)
    require_positive("distance", distance, allow_zero=True)
    A = np.array([[0.0, 1.0], [-stiffness / mass, -damping / mass]])

    def advance(x, v_d, dt):
        Z = np.zeros((3, 3))
        Z[:2, :2] = A
        Z[:2, 2] = [0.0, -damping * v_d / mass]
        E = expm(Z * dt)
        return E[:2, :2] @ x + E[:2, 2]

    t_line = distance / speed  # [s]
    x = np.array([0.0, -speed])  # e = 0; e' = -v (p_adm at rest, p_d moving)
    x = advance(x, speed, min(max(elapsed, 0.0), t_line))
    if elapsed > t_line:
        x = x + np.array([0.0, speed])  # p_d stops: e' jumps by +v
        x = advance(x, 0.0, elapsed - t_line)
    return float(x[0])


def push_capacity(torque_limit: float, lever: float) -> float:
    """Largest static horizontal tool force [N] joint 1 can balance: tau_1,max / lever."""
    require_positive("torque_limit", torque_limit)
    require_positive("lever", lever)
    return torque_limit / lever


# ----------------------------------------------------------------------------------------------
# Metrics of a logged signal


def extrema(times, values) -> tuple[np.ndarray, np.ndarray]:
    """Sample times [s] and values of the local extrema of a 1-D signal (velocity reversals).

    A reversal is where the sign of the first difference changes (plateaus are skipped).
    """
    t = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ParameterError(
            f"times and values must be 1-D of one length; got {t.shape}, {y.shape}"
        )
    dy = np.diff(y)
    nz = np.flatnonzero(dy != 0.0)
    if nz.size < 2:
        return np.zeros(0), np.zeros(0)
    s = np.sign(dy[nz])
    flips = np.flatnonzero(s[1:] != s[:-1])
    idx = nz[flips] + 1  # sample where the previous run of differences ended
    return t[idx], y[idx]


def oscillation_metrics(
    times, displacement, t_release: float, centre: float = 0.0, window: float = 1.0
) -> dict:
    """How a displacement [m] oscillates about ``centre`` [m] after ``t_release`` [s].

    An extremum after the release *counts* when it lies more than OSCILLATION_AMPLITUDE from the
    centre and the swing from the previous extremum (or from the value at the release) is more
    than OSCILLATION_AMPLITUDE too (so numerical ripple on a plateau does not count).

    Returns a dict:
        ``reversals``: number of extrema that count;
        ``first_amplitude_m``: |d - centre| at the first extremum that counts (0 if none);
        ``last_amplitude_m``: max |d - centre| over the last ``window`` [s];
        ``persistence``: last / first amplitude (0 when first is 0).
    """
    t = np.asarray(times, dtype=float)
    d = np.asarray(displacement, dtype=float) - centre
    after = t > t_release
    _, de = extrema(t[after], d[after])
    previous = float(d[after][0]) if np.any(after) else 0.0
    counted = []
    for value in de:
        if abs(value) > OSCILLATION_AMPLITUDE and abs(value - previous) > OSCILLATION_AMPLITUDE:
            counted.append(abs(float(value)))
        previous = float(value)
    first = counted[0] if counted else 0.0
    last_mask = t >= t[-1] - window
    last = float(np.max(np.abs(d[last_mask]), initial=0.0))
    return {
        "reversals": len(counted),
        "first_amplitude_m": first,
        "last_amplitude_m": last,
        "persistence": last / first if first > 0.0 else 0.0,
    }


# ----------------------------------------------------------------------------------------------
# Behaviour classes (the words of the thesis's Tables 7 and 9, in hrisafe.thesis.constants)


def is_oscillating(reversals: int, persistence: float) -> bool:
    """Persistent oscillation: >= OSCILLATION_MIN_REVERSALS big reversals, persistence >= 0.5."""
    return reversals >= OSCILLATION_MIN_REVERSALS and persistence >= OSCILLATION_PERSISTENCE


def classify_release(
    reversals: int,
    persistence: float,
    final_displacement: float,
    max_displacement: float,
) -> str:
    """Class of a push-and-release run: oscillation, non-controlled error, or return.

    Args:
        reversals, persistence: from :func:`oscillation_metrics` (about the home position).
        final_displacement: |d| at the end of the run [m].
        max_displacement: max |d| over the run [m].
    """
    if is_oscillating(reversals, persistence):
        return OSCILLATION
    kept = final_displacement / max_displacement if max_displacement > 0.0 else 0.0
    if final_displacement > POSITION_ERROR_THRESHOLD and kept > NO_RETURN_FRACTION:
        return UNCONTROLLED
    return RETURNS


def classify_stiffness(peak_force: float, final_error: float) -> tuple[bool, bool, str]:
    """(safe, error, class) of a K row: safe = peak <= SAFE_FORCE; error = final > 1 mm."""
    safe = bool(peak_force <= SAFE_FORCE)
    error = bool(final_error > POSITION_ERROR_THRESHOLD)
    label = {
        (True, True): SAFE_WITH_ERROR,
        (False, False): UNSAFE_WITHOUT_ERROR,
        (True, False): SAFE_WITHOUT_ERROR,
        (False, True): UNSAFE_WITH_ERROR,
    }[(safe, error)]
    return safe, error, label


def table7_words(
    saturation_fraction: float,
    chatter_rms: float,
    max_error_to_admittance: float,
    final_z_error: float,
    diverged: bool = False,
) -> tuple[str, str]:
    """(following word, gravity word) of a Table 7 run (thresholds in the module constants)."""
    bad = (
        diverged
        or saturation_fraction > SATURATION_FRACTION
        or chatter_rms > CHATTER_RMS
        or max_error_to_admittance > FOLLOW_TOLERANCE
    )
    gravity = GRAVITY_OK if abs(final_z_error) <= GRAVITY_SAG_TOLERANCE else GRAVITY_SAG
    return (FOLLOW_BAD if bad else FOLLOW_GOOD), gravity
