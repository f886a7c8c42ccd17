"""External joint torque and tool wrench of the Gen3 from its joint torques: a discrete
generalized-momentum observer.

The Gen3 has joint torque sensors and no wrist force/torque sensor, so the wrench a person or a
body region exerts on the tool is estimated from the joint torques.

Observer. With the generalized momentum p = M(q) v the arm's dynamics read

    p_dot = tau + tau_g - C(q, v) v + M_dot v - D v + tau_ext

(``tau_g`` Drake's generalized gravity force, ``C v`` Drake's bias term, D the ActuatorModel's
viscous joint damping; the reflected rotor inertia is already inside Drake's M). The residual r
obeys ``r_dot = K (tau_ext - r)`` with K = ``gain`` [1/s]. Discretized over one step j -> j+1
of the 1 ms plant, with ``M_dot v`` taken as the backward difference (M_{j+1} - M_j) v_{j+1} / dt,
the momentum balance reduces to the one-step generalized-momentum residual

    tau_ext_j = [p_{j+1} - p_j - (M_{j+1} - M_j) v_{j+1}] / dt - (tau_j + tau_g_j - (C v)_j
                - D v_{j+1})
              = M_j (v_{j+1} - v_j) / dt - tau_j - tau_g_j + (C v)_j + D v_{j+1}

which is exact for Drake's discrete (SAP) step, whose joint damping is implicit (D v_{j+1}),
and the residual is the exact zero-order-hold discretization of the first-order filter:

    r <- r + (1 - exp(-K dt)) (tau_ext_j - r)

so a step of tau_ext gives r(n dt) = (1 - exp(-K n dt)) tau_ext at the samples.

Timing: with Drake's default sampled plant output ports, the discrete plant takes its step at
each tick before the controllers' discrete updates run; the PD controller (or RobotSampler) then
samples the new state x_k into the bus and computes the torque tau_k, which the plant applies
over its next step x_k -> x_{k+1}. At its update the estimator therefore reads the pair
(x_k, tau_k); it keeps the previous pair (x_{k-1}, tau_{k-1}) and evaluates the residual of the
step x_{k-1} -> x_k. The first tick only fills this history. ``joint_torque`` must be sampled
like the bus (the PD controller's ``joint_torque`` output, a discrete state).

Wrench. The external joint torque maps to the wrench at E's origin expressed in W,
F_E_W = [m; f] (Drake's order), through tau_ext = J_WE^T F. F is the damped least-squares
solution F = (J J^T + lambda^2 I)^{-1} J tau_ext (lambda = :data:`DLS_DAMPING`; with lambda -> 0
this is the Moore-Penrose pseudo-inverse of J^T, exact when tau_ext lies in the range of J^T).

Imperfections (all off by default):

* ``noise_std`` [N m]: white Gaussian noise on every joint-torque sample, from a counter-based
  stream: the noise of tick n depends only on (seed, n), so a run is reproducible whatever was
  simulated before.
* ``bias`` [N m]: a constant offset on the joint-torque signal (scalar or per joint).
* ``cutoff_hz`` [Hz]: first-order low-pass on the wrench (exact discretization,
  pole exp(-2 pi f_c dt)); 0 = off.
* ``deadband`` [N]: forces with magnitude below it read 0; above it the magnitude is reduced by
  the deadband (continuous soft threshold, f (1 - d/|f|), so the admittance loop sees no jump).
  Applied after the low-pass, to the force only; the moment passes.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem
from scipy.linalg.lapack import dposv

from hrisafe.errors import require_positive, require_vector
from hrisafe.models.gen3 import NUM_JOINTS, ActuatorModel
from hrisafe.systems.robot_sample import SAMPLE

#: Damping lambda of the least-squares map from joint torques to the wrench. ASSUMPTION: small
#: next to the smallest singular value of J_WE (0.16 at HOME_Q): relative bias ~ lambda^2 /
#: sigma^2 < 4e-5 there.
DLS_DAMPING = 1e-3

_NOISE_BLOCK = 1024  # ticks of noise drawn at once

# Internal state layout: [count, r (7), u_prev (7), v_prev (7), M_prev / dt (49),
# (C v - tau_g)_prev (7), wrench low-pass state (6)].
_COUNT = 0
_R = slice(1, 8)
_UP = slice(8, 15)
_VP = slice(15, 22)
_MP = slice(22, 71)
_CG = slice(71, 78)
_LP = slice(78, 84)
_SIZE = 84


class ExternalWrenchEstimator(LeafSystem):
    """Generalized-momentum observer of the external joint torque and tool wrench (module doc).

    .. pydrake_system::

        name: ExternalWrenchEstimator
        input_ports:
        - robot_sample
        - joint_torque
        output_ports:
        - external_joint_torque
        - external_wrench
        - external_force

    Ports:
        robot_sample (:data:`~hrisafe.systems.robot_sample.SAMPLE`.size): the robot sample bus.
        joint_torque (7): the joint torque applied to the arm [N m] (the command, as the
            joint torque sensors would read it).
        external_joint_torque (7): estimated tau_ext, joint torque the environment applies
            [N m].
        external_wrench (6): estimated wrench on the tool at E's origin, in W, [m; f]
            [N m; N].
        external_force (3): its force part f [N]: the force the environment exerts on the tool.

    Args:
        actuator: ``ActuatorModel`` of the simulated arm (its ``joint_damping`` enters the
            observer); default ``ActuatorModel()``.
        gain: observer bandwidth K [1/s]; the residual's time constant is 1/K.
        time_step: update period [s]; must equal the plant's step for the exact cancellation.
        noise_std: standard deviation of the joint-torque noise [N m], >= 0.
        bias: constant joint-torque bias [N m], scalar or 7; default 0.
        cutoff_hz: low-pass cutoff on the wrench [Hz], >= 0 (0 = off).
        deadband: force deadband [N], >= 0.
        seed: seed of the noise stream.
    """

    def __init__(
        self,
        actuator: ActuatorModel | None = None,
        *,
        gain: float = 200.0,
        time_step: float = 1e-3,
        noise_std: float = 0.0,
        bias=None,
        cutoff_hz: float = 0.0,
        deadband: float = 0.0,
        seed: int = 0,
    ):
        super().__init__()
        actuator = ActuatorModel() if actuator is None else actuator
        if not isinstance(actuator, ActuatorModel):
            from hrisafe.errors import ParameterError

            raise ParameterError(
                f"actuator must be an ActuatorModel or None; got {type(actuator)!r}"
            )
        self.gain = float(require_positive("gain", gain))
        self.time_step = float(require_positive("time_step", time_step))
        self.noise_std = float(require_positive("noise_std", noise_std, allow_zero=True))
        self.bias = require_vector(
            "bias", 0.0 if bias is None else bias, NUM_JOINTS, broadcast_scalar=True
        )
        self.cutoff_hz = float(require_positive("cutoff_hz", cutoff_hz, allow_zero=True))
        self.deadband = float(require_positive("deadband", deadband, allow_zero=True))
        if not isinstance(seed, int | np.integer) or seed < 0:
            from hrisafe.errors import ParameterError

            raise ParameterError(f"seed must be a non-negative integer; got {seed!r}")
        self.seed = int(seed)
        self.damping = np.asarray(actuator.joint_damping, dtype=float)  # [N m s/rad]

        dt = self.time_step
        self._alpha = 1.0 - np.exp(-self.gain * dt)  # residual update weight [-]
        self._beta = 1.0 - np.exp(-2.0 * np.pi * self.cutoff_hz * dt)  # low-pass weight [-]
        self._inv_dt = 1.0 / dt
        self._has_bias = bool(np.any(self.bias != 0.0))
        self._noise_block_index = -1
        self._noise_block = np.zeros((_NOISE_BLOCK, NUM_JOINTS))

        # Preallocated per-tick buffers: the internal state is copied in and out of one array
        # with views made here.
        self._s = np.zeros(_SIZE)
        self._r, self._up = self._s[_R], self._s[_UP]
        self._vp, self._cg, self._lp = self._s[_VP], self._s[_CG], self._s[_LP]
        self._Mp = self._s[_MP].reshape(NUM_JOINTS, NUM_JOINTS)
        self._bus = np.zeros(SAMPLE.size)
        self._v = self._bus[SAMPLE.v]
        self._M = self._bus[SAMPLE.M].reshape(NUM_JOINTS, NUM_JOINTS)
        self._g = self._bus[SAMPLE.tau_g]
        self._c = self._bus[SAMPLE.bias]
        self._J = self._bus[SAMPLE.J_WE].reshape(6, NUM_JOINTS)
        self._u = np.zeros(NUM_JOINTS)
        self._dv = np.zeros(NUM_JOINTS)
        self._e = np.zeros(NUM_JOINTS)
        self._tmp7 = np.zeros(NUM_JOINTS)
        self._JJt = np.zeros((6, 6))
        self._Jr = np.zeros(6)
        self._lambda2_eye = DLS_DAMPING**2 * np.eye(6)
        self._w = np.zeros(6)

        self._sample_in = self.DeclareVectorInputPort("robot_sample", SAMPLE.size)
        self._torque_in = self.DeclareVectorInputPort("joint_torque", NUM_JOINTS)
        self._tau_index = self.DeclareDiscreteState(NUM_JOINTS)
        self._wrench_index = self.DeclareDiscreteState(6)
        self._force_index = self.DeclareDiscreteState(3)
        self._internal_index = self.DeclareDiscreteState(BasicVector(np.zeros(_SIZE)))
        self._tau_out = self.DeclareStateOutputPort("external_joint_torque", self._tau_index)
        self._wrench_out = self.DeclareStateOutputPort("external_wrench", self._wrench_index)
        self._force_out = self.DeclareStateOutputPort("external_force", self._force_index)
        self.DeclarePeriodicDiscreteUpdateEvent(dt, 0.0, self._update)

    def get_robot_sample_input_port(self):
        return self._sample_in

    def get_joint_torque_input_port(self):
        return self._torque_in

    def get_external_joint_torque_output_port(self):
        return self._tau_out

    def get_external_wrench_output_port(self):
        return self._wrench_out

    def get_external_force_output_port(self):
        return self._force_out

    def torque_noise(self, tick: int) -> np.ndarray:
        """The joint-torque noise [N m] (7) added at update number ``tick`` (0, 1, ...)."""
        block, row = divmod(int(tick), _NOISE_BLOCK)
        if block != self._noise_block_index:
            rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([self.seed, block])))
            self._noise_block = self.noise_std * rng.standard_normal((_NOISE_BLOCK, NUM_JOINTS))
            self._noise_block_index = block
        return self._noise_block[row]

    def _update(self, context: Context, discrete_state: DiscreteValues):
        s = self._s
        s[:] = discrete_state.get_value(self._internal_index)
        self._bus[:] = self._sample_in.Eval(context)
        u = self._u
        u[:] = self._torque_in.Eval(context)
        count = s[_COUNT]
        if self.noise_std > 0.0:
            u += self.torque_noise(int(count))
        if self._has_bias:
            u += self.bias
        if count >= 1.0:
            # One-step momentum residual of the step (previous sample -> this sample).
            e = self._e
            np.subtract(self._v, self._vp, out=self._dv)
            np.matmul(self._Mp, self._dv, out=e)
            e += self._cg
            np.multiply(self.damping, self._v, out=self._tmp7)
            e += self._tmp7
            e -= self._up
            e -= self._r
            e *= self._alpha
            self._r += e
            # Wrench at E in W by damped least squares through J^T.
            J = self._J
            np.matmul(J, J.T, out=self._JJt)
            self._JJt += self._lambda2_eye
            np.matmul(J, self._r, out=self._Jr)
            _, w, info = dposv(self._JJt, self._Jr, overwrite_a=True, overwrite_b=True)
            if info != 0:
                w = self._Jr * 0.0
            if self.cutoff_hz > 0.0:
                lp = self._lp
                w -= lp
                w *= self._beta
                lp += w
                w = lp
            out = self._w
            out[:] = w
            if self.deadband > 0.0:
                f = out[3:6]
                norm = float(np.sqrt(f @ f))
                f *= 0.0 if norm <= self.deadband else 1.0 - self.deadband / norm
            discrete_state.set_value(self._tau_index, self._r)
            discrete_state.set_value(self._wrench_index, out)
            discrete_state.set_value(self._force_index, out[3:6])
        # Shift the history: torque of this tick, and this sample as the previous one.
        self._up[:] = u
        self._vp[:] = self._v
        np.multiply(self._M, self._inv_dt, out=self._Mp)
        np.subtract(self._c, self._g, out=self._cg)
        s[_COUNT] = count + 1.0  # ticks since the start (also the noise stream's counter)
        discrete_state.set_value(self._internal_index, s)
