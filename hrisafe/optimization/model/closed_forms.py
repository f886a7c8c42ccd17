"""Closed forms of the reduced admittance loop (derived here, tested against its simulation).

* Free-motion steady error under F_d (series springs). At rest, the estimator reads F_hat = F_d;
  the filter settles where ``K (p_adm - p_d) = F_d``; the PD holds the tool where
  ``Kp (p_adm - x) + F_d = 0`` i.e. ``x - p_adm = F_d / Kp``. The two offsets add like two
  springs in series carrying the same force: ``e = x - p_d = F_d (1/K + 1/Kp)``.
* Ramp lag of the thesis law: at constant reference speed v, a = 0 and v_adm = v, so
  ``K (p_d - p_adm) = B v``: the reference lags by ``B v / K`` (at the sampling instants too: the
  discrete law follows p_d's ramp over each period). The tool lags the filter by a further
  ``b_u v / Kp`` (the PD must push against the joint damping). The tracking law has no B-lag
  (B multiplies v_adm - v_d = 0).
* Quasi-static clamping force, reference a depth delta = p_d - s_c past the contact (F_d = 0):
  filter, PD and body are three springs in series carrying f:
  ``f = delta / (1/K + 1/Kp + 1/k_H)``; with F_d: ``f = (delta + F_d (1/K + 1/Kp)) / c_total``.
* The same with the estimate reading e low (the filter sees F_hat = F_d - f + e and yields
  e / K less): ``f = (delta + F_d (1/K + 1/Kp) + e / K) / c_total``.
* Admittance filter: ``omega_n = sqrt(K / M)`` [rad/s], ``zeta = B / (2 sqrt(K M))``.
* Two-body transient peak (free tool of mass m_R at speed v hitting a free body mass m_H behind
  k_H): energy balance ``1/2 mu v^2 = f^2 / (2 k_H)`` with ``mu = (1/m_H + 1/m_R)^-1``, so
  ``f_peak = v sqrt(mu k_H)`` (ISO/TS 15066 Annex A, eq. A.5 rearranged).
"""

from __future__ import annotations

from hrisafe.defaults import CONTROL_PERIOD, KP_POSITION

#: Generalised-momentum observer bandwidth [1/s] (hrisafe.config.EstimatorConfig.gain).
ESTIMATOR_GAIN = 200.0


def natural_frequency(stiffness, mass):
    """sqrt(K / M) [rad/s] of the admittance filter (works on floats and CasADi symbols)."""
    return (stiffness / mass) ** 0.5


def damping_ratio(damping, stiffness, mass):
    """B / (2 sqrt(K M)) [-] of the admittance filter."""
    return damping / (2.0 * (stiffness * mass) ** 0.5)


def steady_error(disturbance, stiffness, kp=KP_POSITION):
    """Free-motion steady position error [m] under a constant force: F_d (1/K + 1/Kp)."""
    return disturbance * (1.0 / stiffness + 1.0 / kp)


def ramp_lag(damping, speed, stiffness, law="thesis", kp=KP_POSITION, arm_damping=0.0):
    """Tool lag behind a reference moving at constant ``speed`` [m] (no disturbance).

    Thesis law: ``B v / K + b_u v / Kp``; tracking law: ``b_u v / Kp``.
    """
    lag = arm_damping * speed / kp
    return lag + damping * speed / stiffness if law == "thesis" else lag


def clamping_force(depth, stiffness, human_stiffness, kp=KP_POSITION, disturbance=0.0):
    """Quasi-static clamping force [N] with the reference ``depth`` [m] past the contact.

    ``(depth + F_d (1/K + 1/Kp)) / (1/K + 1/Kp + 1/k_H)`` (three springs in series).
    """
    c_ctrl = 1.0 / stiffness + 1.0 / kp
    return (depth + disturbance * c_ctrl) / (c_ctrl + 1.0 / human_stiffness)


def compliance_force(
    over_travel, stiffness, human_stiffness, kp=KP_POSITION, disturbance=0.0, estimate_error=0.0
):
    """Quasi-static clamp force [N] with the stop failed, the reference ``over_travel`` [m] past
    the contact and the estimate reading ``estimate_error`` [N] low (the filter yields
    ``estimate_error / K`` less): ``clamping_force`` plus ``(e / K) / (1/K + 1/Kp + 1/k_H)``."""
    c_total = 1.0 / stiffness + 1.0 / kp + 1.0 / human_stiffness
    base = clamping_force(over_travel, stiffness, human_stiffness, kp, disturbance)
    return base + estimate_error / (stiffness * c_total)


def compliance_stiffness(limit, over_travel, human_stiffness, kp=KP_POSITION, disturbance=0.0):
    """Largest K [N/m] whose :func:`compliance_force` (no estimate error) is ``limit`` [N]:
    ``1/K = (delta + F_d / Kp - limit (1/Kp + 1/k_H)) / (limit - F_d)``; inf if any K holds,
    0 if none does (the limit at or under F_d)."""
    if limit <= disturbance:
        return 0.0
    inv_k = (over_travel + disturbance / kp - limit * (1.0 / kp + 1.0 / human_stiffness)) / (
        limit - disturbance
    )
    return float("inf") if inv_k <= 0.0 else 1.0 / inv_k


def reduced_mass(m_h, m_r):
    """Two-body reduced mass (1/m_H + 1/m_R)^-1 [kg] (ISO/TS 15066 Annex A)."""
    return 1.0 / (1.0 / m_h + 1.0 / m_r)


def transient_peak(speed, m_h, m_r, human_stiffness):
    """Two-body transient peak force v sqrt(mu k_H) [N] (ISO/TS 15066 Annex A)."""
    return speed * (reduced_mass(m_h, m_r) * human_stiffness) ** 0.5


def detection_delay(estimator_gain=ESTIMATOR_GAIN, dt=CONTROL_PERIOD) -> float:
    """Time [s] from a ramping contact force crossing the threshold to the held stop torque.

    The first-order lag sees a ramp 1/(g dt) samples late (= 1/g); the monitor latches one
    sample later, the controller acts on the next sample, and its torque is applied one sample
    after that.
    """
    return 1.0 / estimator_gain + 3.0 * dt
