"""Single-joint adaptive admittance (thesis section 5.1: joint 6, "similar to a human elbow").

The thesis commands joint 6's position at 1 kHz from an admittance driven by the external torque
on that joint, with a stiffness that adapts to the applied torque (its Figures 19-20; it states
no law and no numbers). With the deflection delta = q - q_ref [rad] of the controlled joint::

    I delta'' + D delta' + K(t) delta = tau_ext
    K_target(tau) = K_min + (K_0 - K_min) / (1 + (tau / tau_half)^2)      (this project's law)

I [kg m^2], D [N m s/rad], K [N m/rad], tau [N m]. K(t) follows K_target at most at
``recovery_rate`` [N m/rad/s] upwards (a released joint stiffens back gradually) and at most at
``softening_rate`` downwards (default infinite). Per tick k, with h = ``time_step`` [s]::

    K_{k+1} = K_k + clip(K_target(tau_k) - K_k, -softening_rate h, recovery_rate h)
    a_k = (tau_k - D v_k - K_{k+1} delta_k) / I
    v_{k+1} = v_k + a_k h
    delta_{k+1} = delta_k + v_{k+1} h

Under a constant torque the joint settles at delta = tau / K_target(tau). The desired state
[q; v] goes to a joint-space position controller; the other six joints are held at their
reference with zero velocity. The constructor raises ``ParameterError`` unless
K_0 h^2 + 2 D h < 4 I, the frozen-K stability condition of the semi-implicit step (binding at
K_0 over [K_min, K_0]).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import Context, LeafSystem

from hrisafe.defaults import TIME_STEP
from hrisafe.errors import ParameterError, require_in_range, require_positive, require_vector
from hrisafe.models.gen3 import HOME_Q, NUM_JOINTS
from hrisafe.systems.admittance_filter import discrete_spectral_radius


class JointAdmittanceController(LeafSystem):
    """Adaptive admittance of one joint; the others held at their reference.

    .. pydrake_system::

        name: JointAdmittanceController
        input_ports:
        - external_joint_torque
        output_ports:
        - desired_state
        - stiffness

    Ports:
        external_joint_torque (7) [N m]: torque the environment exerts on each joint (positive
        along the joint axis); only the controlled joint's entry is used.
        desired_state (14) [rad; rad/s]: [q_ref with q_j = q_ref_j + delta; velocities, zero
        except v_j], served from state.
        stiffness (1) [N m/rad]: the current K(t), served from state.

    Args:
        joint: controlled joint, 1-based (default 6, the thesis's joint).
        q_ref: reference configuration [rad] (7); default the Kortex Home pose ``HOME_Q``.
        inertia: virtual inertia I [kg m^2], > 0.
        damping: virtual damping D [N m s/rad], > 0 (with D = 0 the joint would never settle).
        stiffness: unloaded stiffness K_0 [N m/rad], > 0.
        min_stiffness: K_min [N m/rad], 0 < K_min <= K_0.
        softening_torque: tau_half [N m], > 0: the torque that halves the softening.
        recovery_rate: largest rise of K [N m/rad/s], > 0.
        softening_rate: largest fall of K [N m/rad/s], > 0; ``math.inf`` = immediate.
        time_step: update period h [s], > 0.

    Defaults (ASSUMPTION: the thesis gives no values for section 5.1): I = 0.1 kg m^2,
    D = 4 N m s/rad, K_0 = 40 N m/rad, K_min = 10 N m/rad, tau_half = 3 N m, recovery
    20 N m/rad/s. Unloaded this is critically damped (D = 2 sqrt(K_0 I)); at joint 6's peak
    torque of 9 N m (GEN3_URDF_V12) K = 13 N m/rad and the deflection 0.69 rad.
    """

    def __init__(
        self,
        joint: int = 6,
        q_ref=None,
        inertia: float = 0.1,
        damping: float = 4.0,
        stiffness: float = 40.0,
        min_stiffness: float = 10.0,
        softening_torque: float = 3.0,
        recovery_rate: float = 20.0,
        softening_rate: float = math.inf,
        time_step: float = TIME_STEP,
    ):
        super().__init__()
        if isinstance(joint, bool) or not isinstance(joint, int | np.integer):
            raise ParameterError(f"joint must be an integer in [1, {NUM_JOINTS}]; got {joint!r}")
        require_in_range("joint", joint, lower=1, upper=NUM_JOINTS)
        q_ref = require_vector("q_ref", HOME_Q if q_ref is None else q_ref, NUM_JOINTS)
        self._I = float(require_positive("inertia", inertia))
        self._D = float(require_positive("damping", damping))
        self._K0 = float(require_positive("stiffness", stiffness))
        self._Kmin = float(
            require_in_range(
                "min_stiffness", min_stiffness, lower=0.0, upper=self._K0, lower_inclusive=False
            )
        )
        self._tau_half = float(require_positive("softening_torque", softening_torque))
        self._rise = float(require_positive("recovery_rate", recovery_rate))
        fall = float(np.asarray(softening_rate, dtype=float))
        if not fall > 0.0:  # inf allowed, NaN not
            raise ParameterError(
                f"softening_rate must be > 0 (inf allowed); got {softening_rate!r}"
            )
        self._h = float(require_positive("time_step", time_step))
        rho = discrete_spectral_radius(self._I, self._D, self._K0, self._h)
        if not rho < 1.0:
            raise ParameterError(
                "stiffness * time_step^2 + 2 * damping * time_step must be < 4 * inertia for a "
                f"stable discretisation; got {self._K0:g} * {self._h:g}^2 + 2 * {self._D:g} * "
                f"{self._h:g} vs 4 * {self._I:g} (spectral radius {rho:.6g})"
            )
        self._max_rise = self._rise * self._h  # [N m/rad] per tick
        self._max_fall = fall * self._h  # inf * h = inf
        self._j = int(joint) - 1
        self._q_ref = q_ref

        self._torque_port = self.DeclareVectorInputPort("external_joint_torque", NUM_JOINTS)
        x0 = np.concatenate([q_ref, np.zeros(NUM_JOINTS)])
        self._state_index = self.DeclareDiscreteState(x0)
        self._stiffness_index = self.DeclareDiscreteState(np.array([self._K0]))
        self._desired_state_port = self.DeclareStateOutputPort("desired_state", self._state_index)
        self._stiffness_port = self.DeclareStateOutputPort("stiffness", self._stiffness_index)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update
        )

    def target_stiffness(self, torque: float) -> float:
        """K_target(tau) = K_min + (K_0 - K_min) / (1 + (tau / tau_half)^2) [N m/rad]."""
        r = float(torque) / self._tau_half
        return self._Kmin + (self._K0 - self._Kmin) / (1.0 + r * r)

    def _update(self, context: Context, discrete_state) -> None:
        j = self._j
        tau = float(self._torque_port.Eval(context)[j])
        x = discrete_state.get_mutable_vector(0).get_mutable_value()
        k_vec = discrete_state.get_mutable_vector(1).get_mutable_value()
        k = float(k_vec[0])
        r = tau / self._tau_half
        dk = self._Kmin + (self._K0 - self._Kmin) / (1.0 + r * r) - k
        if dk > self._max_rise:
            dk = self._max_rise
        elif dk < -self._max_fall:
            dk = -self._max_fall
        k += dk
        delta = float(x[j]) - self._q_ref[j]
        v = float(x[NUM_JOINTS + j])
        v += (tau - self._D * v - k * delta) / self._I * self._h
        x[NUM_JOINTS + j] = v
        x[j] = self._q_ref[j] + delta + v * self._h
        k_vec[0] = k

    @property
    def joint(self) -> int:
        """The controlled joint, 1-based."""
        return self._j + 1

    @property
    def q_ref(self) -> np.ndarray:
        """Reference configuration [rad] (a copy)."""
        return self._q_ref.copy()

    def get_external_joint_torque_input_port(self):
        return self._torque_port

    def get_desired_state_output_port(self):
        return self._desired_state_port

    def get_stiffness_output_port(self):
        return self._stiffness_port
