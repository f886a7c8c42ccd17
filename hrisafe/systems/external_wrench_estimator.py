"""External joint torque and tool wrench of the Gen3 from its joint torques (it has joint torque
sensors and no wrist force/torque sensor): a discrete first-order momentum-residual estimator
whose dynamics run in Drake's C++ systems.

* Residual of the plant step x_j -> x_{j+1}, with Drake's C++ ``InverseDynamics`` ID on a
  robot-only plant of the same ``ActuatorModel`` [N m]::

      tau_ext_j = ID(x_j, a_j) + D (v_{j+1} - v_j) - tau_j,     a_j = (v_{j+1} - v_j) / dt

* Filter ``r_dot = K (tau_ext - r)`` (K = ``gain`` [1/s]) discretised exactly:
  ``r <- r + (1 - exp(-K dt)) (tau_ext_j - r)``; it equals the generalized-momentum observer's.
* Wrench at E's origin in W, F_E_W = [m; f] [N m; N]: the damped least-squares solution of
  tau_ext = J_WE^T F (:data:`DLS_DAMPING`), with J of the held sample; the only Python part.
* Options, off by default: ``cutoff_hz`` [Hz], a first-order low-pass on the wrench (0 = off);
  ``deadband`` [N], a soft threshold on the force, f (1 - d/|f|) above d, 0 below.
* Timing: at the update of tick k the estimator reads (x_k, tau_k) and holds the previous pair,
  so the residual is that of the step x_{k-1} -> x_k; ``joint_torque`` must be sampled like the
  bus (the PD controller's discrete ``joint_torque`` output).

The estimator knows only its nominal model and the signals it is given: the torque sensors'
noise, bias and resolution belong to what feeds ``joint_torque``
(:class:`~hrisafe.systems.joint_sensors.SampledSignalSensor`). Derivations (the residual from
SAP's step, the momentum observer, the C++ chain and its hold times): docs/derivations.md,
section "External wrench estimator".
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    Demultiplexer,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    ZeroOrderHold,
)

from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.errors import ParameterError, require_positive, require_vector
from hrisafe.models.gen3 import NUM_JOINTS, ActuatorModel, make_gen3_plant
from hrisafe.systems.robot_sample import SAMPLE, fill_robot_sample, initial_robot_state

#: Damping lambda of the least-squares map from joint torques to the wrench. ASSUMPTION: small
#: next to the smallest singular value of J_WE (0.16 at HOME_Q): relative bias ~ lambda^2 /
#: sigma^2 < 4e-5 there.
DLS_DAMPING = 1e-3

_N = NUM_JOINTS
_HELD = SAMPLE.size + _N  # the hold's vector: [bus, joint torque]


class _WrenchMap(LeafSystem):
    """Damped least-squares map of the external joint torque to the tool wrench (module doc).

    .. pydrake_system::

        name: _WrenchMap
        input_ports:
        - external_joint_torque
        - held_sample
        output_ports:
        - external_wrench

    Ports:
        external_joint_torque (7): r [N m].
        held_sample (SAMPLE.size + 7): [bus, torque] held by ``sample_hold``; J_WE is read.
        external_wrench (6): F_E_W = [m; f] [N m; N], with the soft deadband on f if > 0.
    """

    def __init__(self, deadband: float):
        super().__init__()
        self._deadband = float(deadband)
        self._tau_in = self.DeclareVectorInputPort("external_joint_torque", _N)
        self._held_in = self.DeclareVectorInputPort("held_sample", _HELD)
        # LAPACK's Cholesky solve; deferred, as scipy.linalg's import is a large part of a lone
        # run's start-up and a run on the loop kernel builds no _WrenchMap.
        from scipy.linalg.lapack import dposv

        self._dposv = dposv
        self._JJt = np.zeros((6, 6))
        self._Jr = np.zeros(6)
        self._lambda2_eye = DLS_DAMPING**2 * np.eye(6)
        self._out = self.DeclareVectorOutputPort("external_wrench", 6, self._calc)

    def _calc(self, context: Context, output: BasicVector):
        J = self._held_in.Eval(context)[SAMPLE.J_WE].reshape(6, _N)
        np.matmul(J, J.T, out=self._JJt)
        self._JJt += self._lambda2_eye
        np.matmul(J, self._tau_in.Eval(context), out=self._Jr)
        _, w, info = self._dposv(self._JJt, self._Jr, overwrite_a=True, overwrite_b=True)
        if info != 0:
            w[:] = 0.0
        if self._deadband > 0.0:
            _apply_deadband(w, self._deadband)
        output.SetFromVector(w)


class _ForceDeadband(LeafSystem):
    """The soft force deadband after the C++ low-pass (only with both ``cutoff_hz`` and
    ``deadband`` on).

    .. pydrake_system::

        name: _ForceDeadband
        input_ports:
        - wrench
        output_ports:
        - wrench_deadband
    """

    def __init__(self, deadband: float):
        super().__init__()
        self._deadband = float(deadband)
        self._w = np.zeros(6)
        self._in = self.DeclareVectorInputPort("wrench", 6)
        self._out = self.DeclareVectorOutputPort("wrench_deadband", 6, self._calc)

    def _calc(self, context: Context, output: BasicVector):
        w = self._w
        w[:] = self._in.Eval(context)
        _apply_deadband(w, self._deadband)
        output.SetFromVector(w)


def _apply_deadband(w: np.ndarray, deadband: float) -> None:
    """f <- f (1 - d/|f|) if |f| > d else 0, on the force part w[3:6] [N], in place."""
    f = w[3:6]
    norm = float(np.sqrt(f @ f))
    f *= 0.0 if norm <= deadband else 1.0 - deadband / norm


def initial_held_pair(plant, initial_state=None, initial_torque=None) -> np.ndarray:
    """The sample hold's initial [bus, torque] (``SAMPLE.size`` + 7) (see the class's Args).

    Args:
        plant: a robot-only plant of the arm (its kinematics fill the bus).
        initial_state: [q; v] (14) [rad, rad/s]; default HOME_Q at rest.
        initial_torque: (7) [N m]; default the gravity compensation -tau_g at the state.
    """
    held = np.zeros(_HELD + _N)  # the bus, then tau_g after it, then room for the torque
    bus_g = held[: SAMPLE.size + _N]
    fill_robot_sample(
        plant,
        plant.CreateDefaultContext(),
        plant.world_frame(),
        plant.GetFrameByName("end_effector"),
        initial_robot_state(initial_state),
        bus_g,
        with_gravity=True,
    )
    if initial_torque is None:
        torque = -bus_g[SAMPLE.size :]
    else:
        torque = require_vector("initial_torque", initial_torque, _N)
    held[SAMPLE.size : _HELD] = torque
    return held[:_HELD].copy()


class ExternalWrenchEstimator(Diagram):
    """First-order momentum-residual estimate of the external joint torque and tool wrench
    (module doc): a Diagram of Drake C++ systems with a Python map to the wrench.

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
            [N m] (discrete state of the C++ ``residual`` hold).
        external_wrench (6): estimated wrench on the tool at E's origin, in W, [m; f]
            [N m; N].
        external_force (3): its force part f [N]: the force the environment exerts on the tool.

    Args:
        actuator: ``ActuatorModel`` of the simulated arm (its reflected rotor inertia and
            ``joint_damping`` enter the inverse dynamics); default ``ActuatorModel()``.
        gain: bandwidth K [1/s]; the residual's time constant is 1/K.
        time_step: update period [s]; must equal the plant's step for the exact cancellation.
        cutoff_hz: low-pass cutoff on the wrench [Hz], >= 0 (0 = off).
        deadband: force deadband [N], >= 0.
        initial_state: robot state [q; v] (14) [rad, rad/s] the sample hold starts from;
            default HOME_Q at rest.
        initial_torque: joint torque (7) [N m] the sample hold starts from, the torque applied
            at the start; default the gravity compensation at ``initial_state`` (what the
            Cartesian PD starts with).
    """

    def __init__(
        self,
        actuator: ActuatorModel | None = None,
        *,
        gain: float = 200.0,
        time_step: float = CONTROL_PERIOD,
        cutoff_hz: float = 0.0,
        deadband: float = 0.0,
        initial_state=None,
        initial_torque=None,
    ):
        super().__init__()
        actuator = ActuatorModel() if actuator is None else actuator
        if not isinstance(actuator, ActuatorModel):
            raise ParameterError(
                f"actuator must be an ActuatorModel or None; got {type(actuator)!r}"
            )
        self.gain = float(require_positive("gain", gain))
        self.time_step = float(require_positive("time_step", time_step))
        self.cutoff_hz = float(require_positive("cutoff_hz", cutoff_hz, allow_zero=True))
        self.deadband = float(require_positive("deadband", deadband, allow_zero=True))
        self.damping = np.asarray(actuator.joint_damping, dtype=float)  # [N m s/rad]

        dt = self.time_step
        alpha = 1.0 - np.exp(-self.gain * dt)  # residual update weight [-]
        # Kept alive with the diagram: InverseDynamics refers to it.
        self._plant, _ = make_gen3_plant(actuator)

        b = DiagramBuilder()
        pair = b.AddNamedSystem("sample_and_torque", Multiplexer([SAMPLE.size, _N]))
        eye = np.eye(_HELD)
        hold = b.AddNamedSystem(
            "sample_hold", LinearSystem(0.0 * eye, eye, eye, 0.0 * eye, time_period=dt)
        )
        hold.configure_default_state(initial_held_pair(self._plant, initial_state, initial_torque))
        both = b.AddNamedSystem("current_and_held", Multiplexer([_HELD, _HELD]))
        split = b.AddNamedSystem("held_state", Demultiplexer([2 * _N, _HELD - 2 * _N]))
        sample_index = b.ExportInput(pair.get_input_port(0), "robot_sample")
        torque_index = b.ExportInput(pair.get_input_port(1), "joint_torque")
        b.Connect(pair.get_output_port(0), hold.get_input_port())
        b.Connect(pair.get_output_port(0), both.get_input_port(0))
        b.Connect(hold.get_output_port(), both.get_input_port(1))
        b.Connect(hold.get_output_port(), split.get_input_port(0))

        # Columns of [current (bus, tau), held (bus, tau)] for v_{k}, v_{k-1}, tau_{k-1}.
        v_now = np.arange(SAMPLE.v.start, SAMPLE.v.stop)
        v_held = _HELD + v_now
        tau_held = _HELD + SAMPLE.size + np.arange(_N)
        rows = np.arange(_N)
        G_acc = np.zeros((_N, 2 * _HELD))  # a = (v_k - v_{k-1}) / dt [rad/s^2]
        G_acc[rows, v_now] = 1.0 / dt
        G_acc[rows, v_held] = -1.0 / dt
        acceleration = b.AddNamedSystem("acceleration", MatrixGain(G_acc))
        b.Connect(both.get_output_port(0), acceleration.get_input_port())
        inverse_dynamics = b.AddNamedSystem(
            "inverse_dynamics",
            InverseDynamics(self._plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics),
        )
        b.Connect(split.get_output_port(0), inverse_dynamics.get_input_port_estimated_state())
        b.Connect(
            acceleration.get_output_port(), inverse_dynamics.get_input_port_desired_acceleration()
        )

        # residual_step input: [r (7), ID (7), current and held (2 * _HELD)].
        sizes = [_N, _N, 2 * _HELD]
        inputs = b.AddNamedSystem("residual_inputs", Multiplexer(sizes))
        D = np.zeros((_N, sum(sizes)))
        D[rows, rows] = 1.0 - alpha  # (1 - alpha) r
        D[rows, _N + rows] = alpha  # + alpha ID(x_{k-1}, a)
        D[rows, 2 * _N + v_now] += alpha * self.damping  # + alpha D (v_k - v_{k-1})
        D[rows, 2 * _N + v_held] -= alpha * self.damping
        D[rows, 2 * _N + tau_held] = -alpha  # - alpha tau_{k-1}
        step = b.AddNamedSystem("residual_step", MatrixGain(D))
        residual = b.AddNamedSystem("residual", ZeroOrderHold(dt, _N))
        b.Connect(residual.get_output_port(), inputs.get_input_port(0))
        b.Connect(inverse_dynamics.get_output_port_generalized_force(), inputs.get_input_port(1))
        b.Connect(both.get_output_port(0), inputs.get_input_port(2))
        b.Connect(inputs.get_output_port(0), step.get_input_port())
        b.Connect(step.get_output_port(), residual.get_input_port())

        wrench_map = b.AddNamedSystem(
            "wrench_map", _WrenchMap(self.deadband if self.cutoff_hz == 0.0 else 0.0)
        )
        b.Connect(residual.get_output_port(), wrench_map.get_input_port(0))
        b.Connect(hold.get_output_port(), wrench_map.get_input_port(1))
        wrench = wrench_map.get_output_port(0)
        if self.cutoff_hz > 0.0:
            beta = 1.0 - np.exp(-2.0 * np.pi * self.cutoff_hz * dt)  # low-pass weight [-]
            eye = np.eye(6)
            # y_k = lp_{k-1} + beta (w_k - lp_{k-1}) is both the output and the next state.
            low_pass = b.AddNamedSystem(
                "low_pass",
                LinearSystem((1 - beta) * eye, beta * eye, (1 - beta) * eye, beta * eye, dt),
            )
            b.Connect(wrench, low_pass.get_input_port())
            wrench = low_pass.get_output_port()
            if self.deadband > 0.0:
                dead = b.AddNamedSystem("deadband", _ForceDeadband(self.deadband))
                b.Connect(wrench, dead.get_input_port(0))
                wrench = dead.get_output_port(0)
        force = b.AddNamedSystem("force_part", Demultiplexer([3, 3]))
        b.Connect(wrench, force.get_input_port(0))
        tau_index = b.ExportOutput(residual.get_output_port(), "external_joint_torque")
        wrench_index = b.ExportOutput(wrench, "external_wrench")
        force_index = b.ExportOutput(force.get_output_port(1), "external_force")
        b.BuildInto(self)
        # Port handles from the indices the exports returned.
        self._sample_in = self.get_input_port(sample_index)
        self._torque_in = self.get_input_port(torque_index)
        self._tau_out = self.get_output_port(tau_index)
        self._wrench_out = self.get_output_port(wrench_index)
        self._force_out = self.get_output_port(force_index)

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
