"""Cartesian PD control of the Gen3's flange through the Jacobian transpose, with gravity
compensation, torque saturation, a null-space posture term, a force cap and a latched safe hold.

Control law (thesis section 4.5, corrected: its eq. 4.9 swaps the gains), angular first::

    F   = Kp e + Kd e_dot,            e = [e_o; e_p],  e_dot = [w_d - w; v_d - v]
    tau = sat( J_WE^T F - tau_g + tau_ns )

* ``e_p = p_d - p_WE`` [m] (eq. 4.10); ``e_o = 1/2 (n x n_d + s x s_d + a x a_d)`` with
  ``R = [n s a]`` (eq. 4.11) [rad]; w_d = 0; Kd defaults: eq. 5.9, half eq. 5.10 (``defaults``).
* ``tau_ns``: the posture torque with the part J^T can produce removed (damped least squares,
  :data:`DLS_DAMPING`). ``sat``: the task torque is scaled by the largest alpha in [0, 1] that
  keeps every joint within ``torque_limits`` [N m], so the flange wrench keeps its direction.
* Timing: the torque is discrete state, computed at t_k from the state sampled at t_k and
  applied during [t_k, t_k+1) (one sample of delay, as on the arm).
* Force cap: ``F_p = Kp e_p + Kd e_p_dot`` [N] is scaled to ``|F_p| <= force_cap`` (direction
  kept; orientation part uncapped) before J^T, in the hold too (output ``commanded_force``).
* Safe hold: when ``stop`` > 0.5 is first seen, the flange pose of that sample is latched, with
  zero desired velocity, until a new context or ``Simulator.Initialize``; the target then backs
  off by ``retract_distance`` against the PD's F_p of the tick before (above
  :data:`RETRACT_FORCE_FLOOR`; in a press at rest the body pushes back with F_p, whatever the
  torque sensors read) over a smooth step of :data:`RETRACT_TIME`.

The controller holds its own robot-only plant and one context of it, written only from the
update callback. Derivations: docs/derivations.md, section "Cartesian PD controller".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from hrisafe.defaults import (
    CONTROL_PERIOD,
    KD_ORIENTATION_FACTOR,
    KD_POSITION_FACTOR,
    KP_ORIENTATION,
    KP_POSITION,
)
from hrisafe.errors import ParameterError, require_positive, require_vector
from hrisafe.models.gen3 import EFFORT_LIMITS, HOME_Q, NUM_JOINTS
from hrisafe.systems.robot_sample import (
    SAMPLE,
    fill_robot_sample,
    initial_robot_sample,
    robot_only_plant,
)

#: Damping lambda [m] of the damped-least-squares pseudo-inverse in the null-space projector.
#: ASSUMPTION: small next to the smallest singular value of J_WE over the workspace (0.16 at
#: HOME_Q), large enough to keep J J^T + lambda^2 I well conditioned at a singularity.
DLS_DAMPING = 0.01
#: Duration of the retraction's smooth step [s]. ASSUMPTION: 0.2 s, long beside the PD's own
#: settling at the thesis's gains (1/(zeta omega) ~ 0.1 s) so it follows the target without
#: overshoot, short beside the 1 s within which a clamped person must be freed; for 1 cm the
#: peak target speed is 1.5 d / RETRACT_TIME = 0.075 m/s.
RETRACT_TIME = 0.2
#: The PD's commanded force [N] below which the hold does not retract (no direction to trust).
#: ASSUMPTION: 1 N, above the PD's force in slow free motion at rest and far below any stop
#: threshold.
RETRACT_FORCE_FLOOR = 1.0

# Levi-Civita symbol eps[k, a, b].
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0


def orientation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """Thesis eq. 4.11: ``e_o = 1/2 (n x n_d + s x s_d + a x a_d)`` [rad-like, = sin(angle) axis].

    Args:
        R: current orientation R_WE (3x3), columns n, s, a.
        R_d: desired orientation (3x3), columns n_d, s_d, a_d.
    """
    R = np.asarray(R, dtype=float)
    R_d = np.asarray(R_d, dtype=float)
    return 0.5 * sum(np.cross(R[:, i], R_d[:, i]) for i in range(3))


def orientation_error_vee(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """The same error as ``1/2 vee(R_d R^T - R R_d^T)``."""
    S = np.asarray(R_d, dtype=float) @ np.asarray(R, dtype=float).T
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


def orientation_error_map(R_d: np.ndarray) -> np.ndarray:
    """The 3x9 matrix G with ``e_o = G @ R.reshape(-1)`` (R row-major), for a fixed R_d.

    e_o[k] = 1/2 sum_{a,b,c} eps[k,a,b] R[a,c] R_d[b,c], so G[k, 3a + c] = 1/2 sum_b
    eps[k,a,b] R_d[b,c].
    """
    return 0.5 * np.einsum("kab,bc->kac", _EPS, np.asarray(R_d, dtype=float)).reshape(3, 9)


def rotation_from_quaternion(quaternion_wxyz) -> np.ndarray:
    """Rotation matrix of a (not necessarily unit) quaternion [w, x, y, z]; raises on ~zero."""
    q = np.asarray(quaternion_wxyz, dtype=float)
    norm = float(np.sqrt(q @ q))
    if not np.isfinite(norm) or norm < 1e-9:
        raise ParameterError(
            f"desired_orientation must be a finite non-zero quaternion (norm > 1e-9); got {q}"
        )
    q = q / norm
    return RotationMatrix(Quaternion(q[0], q[1], q[2], q[3])).matrix()


def _gain(name: str, value, size: int) -> np.ndarray:
    arr = require_vector(name, value, size, broadcast_scalar=True)
    return require_positive(name, arr)


@dataclass(frozen=True)
class PdGains:
    """The controller's gains, checked and defaulted (see :class:`CartesianPdController`'s
    Args for each one's meaning, unit and default)."""

    kp_position: np.ndarray  # [N/m]
    kd_position: np.ndarray  # [N s/m]
    kp_orientation: np.ndarray  # [N m/rad]
    kd_orientation: np.ndarray  # [N m s/rad]
    nullspace: bool
    nullspace_stiffness: np.ndarray  # [N m/rad]
    nullspace_damping: np.ndarray  # [N m s/rad]
    q_posture: np.ndarray  # [rad]
    torque_limits: np.ndarray  # [N m]
    force_cap: float  # [N] bound on |F_p|; inf: no cap
    retract_distance: float  # [m] the hold's retraction; 0: hold the latched pose

    @classmethod
    def resolve(
        cls,
        *,
        kp_position=KP_POSITION,
        kp_orientation=KP_ORIENTATION,
        kd_position=None,
        kd_orientation=None,
        nullspace: bool = True,
        nullspace_stiffness=10.0,
        nullspace_damping=1.0,
        q_posture=None,
        torque_limits=None,
        force_cap=None,
        retract_distance=0.0,
    ) -> PdGains:
        """Check the gains; default Kd from eq. 5.9 and ``KD_ORIENTATION_FACTOR``, the posture
        HOME_Q, the limits EFFORT_LIMITS, no force cap (None) and no retraction."""
        kp_p = _gain("kp_position", kp_position, 3)
        kp_o = _gain("kp_orientation", kp_orientation, 3)
        kd_p = (
            KD_POSITION_FACTOR * np.sqrt(kp_p)
            if kd_position is None
            else _gain("kd_position", kd_position, 3)
        )
        kd_o = (
            KD_ORIENTATION_FACTOR * np.sqrt(kp_o)
            if kd_orientation is None
            else _gain("kd_orientation", kd_orientation, 3)
        )
        k_ns, d_ns = (
            require_positive(
                name, require_vector(name, value, 7, broadcast_scalar=True), allow_zero=True
            )
            for name, value in (
                ("nullspace_stiffness", nullspace_stiffness),
                ("nullspace_damping", nullspace_damping),
            )
        )
        q_post = require_vector("q_posture", HOME_Q if q_posture is None else q_posture, 7)
        limits = _gain(
            "torque_limits", EFFORT_LIMITS if torque_limits is None else torque_limits, 7
        )
        cap = np.inf if force_cap is None else float(require_positive("force_cap", force_cap))
        retract = float(require_positive("retract_distance", retract_distance, allow_zero=True))
        return cls(
            kp_p, kd_p, kp_o, kd_o, bool(nullspace), k_ns, d_ns, q_post, limits, cap, retract
        )

    def vector(self, time_step: float) -> np.ndarray:
        """Every gain in one vector: Kp_p, Kd_p, Kp_o, Kd_o, K_ns, D_ns, q_posture, limits,
        nullspace (1/0), 1 / force_cap [1/N] (0: no cap; finite, as every entry a gain
        schedule holds in its state must be), retract_distance [m], and the retraction's
        progress per tick ``time_step / RETRACT_TIME`` (the compiled loop's parameter order)."""
        return np.concatenate(
            [
                self.kp_position,
                self.kd_position,
                self.kp_orientation,
                self.kd_orientation,
                self.nullspace_stiffness,
                self.nullspace_damping,
                self.q_posture,
                self.torque_limits,
                [1.0 if self.nullspace else 0.0],
                [1.0 / self.force_cap, self.retract_distance],
                [float(require_positive("time_step", time_step)) / RETRACT_TIME],
            ]
        )


class CartesianPdController(LeafSystem):
    """Jacobian-transpose Cartesian PD of the flange E with gravity compensation (module doc).

    .. pydrake_system::

        name: CartesianPdController
        input_ports:
        - robot_state
        - desired_position
        - desired_velocity
        - desired_orientation
        - stop
        output_ports:
        - joint_torque
        - robot_sample
        - commanded_force

    Ports:
        robot_state (14): [q; v] of the arm [rad, rad/s].
        desired_position (3): p_WE desired, of the flange frame E in W [m].
        desired_velocity (3): desired translational velocity of E in W [m/s].
        desired_orientation (4): desired R_WE as a quaternion [w, x, y, z] (normalized here).
        stop (1): > 0.5 latches the safe hold (module docstring).
        joint_torque (7): the torque command [N m], discrete state (one sample of delay).
        robot_sample (:data:`~hrisafe.systems.robot_sample.SAMPLE`.size): the robot sample bus
            of the last update.
        commanded_force (3): the translational PD force F_p after the cap, in W [N], of the
            last update (discrete state).

    Args:
        actuator: ``ActuatorModel`` of the simulated arm, or a robot-only plant; default
            ``ActuatorModel()``.
        time_step: update period [s] (1 kHz on the arm).
        initial_state: robot state (14) the discrete state starts from (bus sampled there and
            torque = gravity compensation there) before the first update; default HOME_Q at
            rest.
        gains: keywords of :meth:`PdGains.resolve`, each checked there:
        kp_position: translational stiffness, scalar or per axis [N/m] (thesis: 1800).
        kp_orientation: rotational stiffness, scalar or per axis [N m/rad] (thesis: 200).
        kd_position: translational damping [N s/m]; default ``1.6 sqrt(kp_position)`` (eq. 5.9).
        kd_orientation: rotational damping [N m s/rad]; default ``KD_ORIENTATION_FACTOR
            sqrt(kp_orientation)`` (0.2; the thesis's eq. 5.10 has 0.4).
        nullspace: add the null-space posture term.
        nullspace_stiffness: K_ns, scalar or per joint [N m/rad]. ASSUMPTION: 10, a soft pull
            on the elbow's self-motion, small beside the task stiffness.
        nullspace_damping: D_ns, scalar or per joint [N m s/rad]. ASSUMPTION: 1.
        q_posture: posture the null-space term pulls to [rad]; default ``HOME_Q``.
        torque_limits: symmetric saturation per joint [N m]; default ``EFFORT_LIMITS``.
        force_cap: bound on the translational PD force |F_p| [N], > 0; default None (no cap).
        retract_distance: how far the safe hold backs away against the PD's last commanded
            force [m], >= 0; default 0 (hold the latched pose).
    """

    def __init__(
        self, actuator=None, *, time_step: float = CONTROL_PERIOD, initial_state=None, **gains
    ):
        super().__init__()
        require_positive("time_step", time_step)
        gains = PdGains.resolve(**gains)
        kp_p, kp_o = gains.kp_position, gains.kp_orientation
        kd_p, kd_o = gains.kd_position, gains.kd_orientation
        k_ns, d_ns = gains.nullspace_stiffness, gains.nullspace_damping
        q_post, limits = gains.q_posture, gains.torque_limits
        self.gains = gains
        self.kp_position, self.kp_orientation = kp_p, kp_o
        self.kd_position, self.kd_orientation = kd_p, kd_o
        self.nullspace = gains.nullspace
        self.torque_limits = limits.copy()
        self.time_step = float(time_step)
        self.force_cap = gains.force_cap
        self._inverse_cap = 1.0 / gains.force_cap  # [1/N]; 0: no cap
        self.retract_distance = gains.retract_distance
        self._retract_step = self.time_step / RETRACT_TIME  # progress s per tick

        self._plant, self._frame_E = robot_only_plant(actuator)
        # The controller's own plant context. The architecture prefers a cache entry keyed on
        # the state input; here the periodic/initialization update is the single writer and
        # the only reader, so a context held by the system is safe and skips the cache
        # bookkeeping on the 1 kHz path.
        self._plant_context = self._plant.CreateDefaultContext()

        # Per-tick work buffer: z = [1, p_d (3), v_d (3), bus (SAMPLE.size), tau_g (7)], so that
        # the task wrench and the null-space joint torque come from ONE product with the first 39
        # entries [1, p_d, v_d, q, v, p_WE, vec R_WE, w_WE, v_WE]:  [F; t0] = B z[:39]. The
        # gravity force tau_g [N m] sits after the bus: the controller needs it, the bus does not.
        self._buf = np.zeros(_Z0 + SAMPLE.size + NUM_JOINTS)
        self._buf[0] = 1.0
        self._bus_g = self._buf[_Z0:]
        self._bus = self._buf[_Z0 : _Z0 + SAMPLE.size]
        self._pd = self._buf[1:4]
        self._vd = self._buf[4:7]
        self._z = self._buf[: _Z0 + SAMPLE.V_WE.stop]
        self._B = np.zeros((13, self._z.size))
        rows_o, rows_p, rows_ns = slice(0, 3), slice(3, 6), slice(6, 13)
        self._B[rows_p, 1:4] = np.diag(kp_p)
        self._B[rows_p, 4:7] = np.diag(kd_p)
        self._B[rows_p, _col(SAMPLE.p_WE)] = -np.diag(kp_p)
        self._B[rows_p, _col(SAMPLE.V_WE)][:, 3:6] = -np.diag(kd_p)
        self._B[rows_o, _col(SAMPLE.V_WE)][:, 0:3] = -np.diag(kd_o)
        self._B_R = self._B[rows_o, _col(SAMPLE.R_WE)]  # kp_o G(R_d), rebuilt on change
        if self.nullspace:
            self._B[rows_ns, 0] = k_ns * q_post
            self._B[rows_ns, _col(SAMPLE.q)] = -np.diag(k_ns)
            self._B[rows_ns, _col(SAMPLE.v)] = -np.diag(d_ns)
        self._kp_o_col = kp_o[:, None]
        self._Ft = np.zeros(13)
        self._F = self._Ft[0:6]
        self._F_p = self._Ft[3:6]
        self._t0 = self._Ft[6:13]
        self._J = self._bus[SAMPLE.J_WE].reshape(6, 7)
        self._x = self._bus[0 : 2 * NUM_JOINTS]
        self._tau_g = self._bus_g[SAMPLE.size :]
        self._p_WE = self._bus[SAMPLE.p_WE]
        self._R_WE = self._bus[SAMPLE.R_WE]
        # LAPACK's Cholesky solve (the null-space term); deferred, as scipy.linalg's import is
        # a large part of a lone run's start-up and a run on the loop kernel builds no
        # CartesianPdController.
        from scipy.linalg.lapack import dposv

        self._dposv = dposv
        self._JJt = np.zeros((6, 6))
        self._Jt0 = np.zeros(6)
        self._lambda2_eye = DLS_DAMPING**2 * np.eye(6)
        self._tau = np.zeros(7)
        self._room = np.zeros(7)  # work buffer of _scale_into_limits
        # Key (tuple of 4 quaternion or 9 matrix entries) of the desired orientation the map
        # in self._B was built for; rebuilt only when it changes.
        self._rot_key = None

        self._frame_W = self._plant.world_frame()
        bus_g0 = initial_robot_sample(
            self._plant, self._plant_context, self._frame_E, initial_state, with_gravity=True
        )
        bus0 = bus_g0[: SAMPLE.size]
        tau0 = np.clip(-bus_g0[SAMPLE.size :], -limits, limits)

        self._state_in = self.DeclareVectorInputPort("robot_state", 2 * NUM_JOINTS)
        self._position_in = self.DeclareVectorInputPort("desired_position", 3)
        self._velocity_in = self.DeclareVectorInputPort("desired_velocity", 3)
        self._orientation_in = self.DeclareVectorInputPort("desired_orientation", 4)
        self._stop_in = self.DeclareVectorInputPort("stop", 1)
        self._torque_index = self.DeclareDiscreteState(BasicVector(tau0))
        self._bus_index = self.DeclareDiscreteState(BasicVector(bus0))
        # Hold latch: [latched 0/1, p_0 (3) [m], R_hold row-major (9), retraction d f/|f| (3)
        # [m], progress s of the retraction (1)].
        self._hold_index = self.DeclareDiscreteState(HOLD_SIZE)
        self._force_index = self.DeclareDiscreteState(3)
        self._torque_out = self.DeclareStateOutputPort("joint_torque", self._torque_index)
        self._sample_out = self.DeclareStateOutputPort("robot_sample", self._bus_index)
        self._force_out = self.DeclareStateOutputPort("commanded_force", self._force_index)
        self.DeclarePeriodicDiscreteUpdateEvent(self.time_step, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)

    # Port accessors.
    def get_robot_state_input_port(self):
        return self._state_in

    def get_desired_position_input_port(self):
        return self._position_in

    def get_desired_velocity_input_port(self):
        return self._velocity_in

    def get_desired_orientation_input_port(self):
        return self._orientation_in

    def get_stop_input_port(self):
        return self._stop_in

    def get_joint_torque_output_port(self):
        return self._torque_out

    def get_commanded_force_output_port(self):
        return self._force_out

    def get_robot_sample_output_port(self):
        return self._sample_out

    def is_holding(self, context: Context) -> bool:
        """Whether the safe hold has latched in this (system) context."""
        return bool(context.get_discrete_state(self._hold_index).get_value()[0] > 0.5)

    def hold_pose(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """The hold's final target (p_WE [m]: the latched position plus the retraction, R_WE
        3x3: the latched orientation); meaningful once :meth:`is_holding`."""
        h = context.get_discrete_state(self._hold_index).get_value()
        return h[1:4] + h[13:16], h[4:13].reshape(3, 3).copy()

    def _set_desired_orientation(self, R_d: np.ndarray) -> None:
        self._B_R[:] = self._kp_o_col * orientation_error_map(R_d)

    def _update(self, context: Context, discrete_state: DiscreteValues):
        bus = self._bus
        fill_robot_sample(
            self._plant,
            self._plant_context,
            self._frame_W,
            self._frame_E,
            self._state_in.Eval(context),
            self._bus_g,
            with_gravity=True,
        )
        hold = discrete_state.get_mutable_value(self._hold_index)
        if hold[0] < 0.5 and self._stop_in.Eval(context)[0] > 0.5:
            # Rising edge of stop: latch the pose of this sample.
            hold[0] = 1.0
            hold[1:4] = self._p_WE
            hold[4:13] = self._R_WE
            hold[13:17] = 0.0
            if self.retract_distance > 0.0:
                f = discrete_state.get_value(self._force_index)  # F_p of the last tick [N]
                norm = float(np.sqrt(f @ f))
                if norm > RETRACT_FORCE_FLOOR:
                    hold[13:16] = (-self.retract_distance / norm) * f
        if hold[0] > 0.5:
            key = tuple(hold[4:13].tolist())
            if key != self._rot_key:
                self._set_desired_orientation(hold[4:13].reshape(3, 3))
                self._rot_key = key
            s = hold[16]  # the retraction's progress: target p_0 + sigma(s) r, velocity sigma' r
            np.multiply(hold[13:16], s * s * (3.0 - 2.0 * s), out=self._pd)
            self._pd += hold[1:4]
            np.multiply(hold[13:16], 6.0 * s * (1.0 - s) / RETRACT_TIME, out=self._vd)
            hold[16] = min(1.0, s + self._retract_step)
        else:
            quat = self._orientation_in.Eval(context)
            key = tuple(quat.tolist())
            if key != self._rot_key:
                self._set_desired_orientation(rotation_from_quaternion(quat))
                self._rot_key = key
            self._pd[:] = self._position_in.Eval(context)
            self._vd[:] = self._velocity_in.Eval(context)
        np.matmul(self._B, self._z, out=self._Ft)
        F_p = self._F_p
        excess = np.sqrt(float(F_p @ F_p)) * self._inverse_cap  # |F_p| / force_cap
        if excess > 1.0:
            F_p *= 1.0 / excess
        discrete_state.set_value(self._force_index, F_p)
        F, J, tau = self._F, self._J, self._tau
        if self.nullspace:
            JJt = self._JJt
            np.matmul(J, J.T, out=JJt)
            JJt += self._lambda2_eye
            np.matmul(J, self._t0, out=self._Jt0)
            _, y, info = self._dposv(JJt, self._Jt0, overwrite_a=True, overwrite_b=True)
            if info == 0:  # always for lambda > 0; never apply a garbage null-space term
                F -= y
            np.matmul(F, J, out=tau)
            tau += self._t0
        else:
            np.matmul(F, J, out=tau)
        _scale_into_limits(tau, self._tau_g, self.torque_limits, self._room)
        discrete_state.set_value(self._torque_index, tau)
        discrete_state.set_value(self._bus_index, bus)


_Z0 = 7  # offset of the bus in the controller's work buffer [1, p_d, v_d, bus]
#: Size of the hold latch's state [latched, p_0 (3), R row-major (9), retraction (3), s].
HOLD_SIZE = 17


def _scale_into_limits(tau: np.ndarray, tau_g: np.ndarray, limits: np.ndarray, room) -> None:
    """In place: tau <- alpha tau - tau_g, alpha in [0, 1] the largest keeping |tau| <= limits.

    Args:
        tau: the task torque (7) [N m] on entry, the command on return.
        tau_g: Drake's generalized gravity force (7) [N m] (compensation subtracts it).
        limits: symmetric torque limits (7) [N m], > 0.
        room: a work buffer (7).
    """
    # Joint i allows alpha * tau_i up to L_i + g_i on the side tau_i points to. (A plain loop:
    # on seven entries it is faster than numpy's masked divide, 5.7 against 8.8 us.)
    np.copysign(limits, tau, out=room)
    room += tau_g
    alpha = 1.0
    for i in range(NUM_JOINTS):
        t = tau[i]
        if t != 0.0:
            a = room[i] / t
            if a < alpha:
                alpha = a
    if alpha < 0.0:
        alpha = 0.0
    tau *= alpha
    tau -= tau_g
    np.clip(tau, -limits, limits, out=tau)


def _col(field: slice) -> slice:
    """Columns of B (entries of the work buffer) holding a bus field."""
    return slice(_Z0 + field.start, _Z0 + field.stop)
