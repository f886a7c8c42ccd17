"""The Cartesian loop's compiled kernels as Drake systems: KernelSystem and CartesianLoop.

The kernels (:mod:`hrisafe.systems.kernel_laws`: the admittance filter, the stop latch, the PD
controller and the wrench estimator as CasADi expressions) are compiled to C
(:func:`hrisafe.codegen.compile_kernel`) and run here, with the same discrete states updated at
the same ticks as the Python systems, so a diagram built from them reproduces the Python
systems' trajectories to rounding. The drive train (reflected inertia, joint damping) and every
gain are run-time parameters, so one compiled library serves every configuration.

The controllers see only measured signals and the model: their inputs are the robot state
[q; v] as sensed, the desired motion, the stop, and the measured joint torque the estimator
uses (wired by default from the command, as the joint torque sensors would read it), so a
sensing system can sit between the plant and the loop.

:class:`KernelSystem` runs one kernel ``step(u, m, p, periodic) -> m'`` as the periodic
discrete update of its state m (one vector: every output is a slice of it, served by C++
demultiplexers without a Python call). :class:`CartesianLoop` is the Diagram with the named
ports of the loop around one kernel computing every part.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    Demultiplexer,
    MatrixGain,
    Multiplexer,
)

from hrisafe.codegen import CompiledKernel, compile_kernel
from hrisafe.defaults import CONTROL_PERIOD, ESTIMATE_FAULTS
from hrisafe.errors import (
    ParameterError,
    require_choice,
    require_integer,
    require_positive,
    require_vector,
)
from hrisafe.models.gen3 import NUM_JOINTS, ActuatorModel, make_gen3_plant
from hrisafe.systems import cartesian_pd_controller as pd_law
from hrisafe.systems import external_wrench_estimator as estimator_law
from hrisafe.systems.admittance_law import AdmittanceLaw, flatten_matrices
from hrisafe.systems.kernel_laws import (
    ADM_INPUTS,
    ADM_OUTPUTS,
    ADM_STATES,
    LOOP_INPUT,
    LOOP_MEMORY,
    loop_kernel_function,
)
from hrisafe.systems.robot_sample import SAMPLE

_N = NUM_JOINTS


# ----------------------------------------------------------------------------------------------
# Parameters


@dataclass(frozen=True)
class EstimatorSettings:
    """The estimator's settings, as ``ExternalWrenchEstimator`` takes them (its Args)."""

    gain: float = 200.0  # [1/s]
    cutoff_hz: float = 0.0  # [Hz]
    deadband: float = 0.0  # [N]

    def vector(self, actuator: ActuatorModel, time_step: float) -> np.ndarray:
        """The estimator's entries of the kernel's parameter vector (:data:`EST_PARAMS`)."""
        gain = float(require_positive("gain", self.gain))
        cutoff = float(require_positive("cutoff_hz", self.cutoff_hz, allow_zero=True))
        deadband = float(require_positive("deadband", self.deadband, allow_zero=True))
        beta = 1.0 - np.exp(-2.0 * np.pi * cutoff * time_step) if cutoff > 0.0 else 0.0
        return np.concatenate(
            [
                [1.0 - np.exp(-gain * time_step), time_step],
                actuator.reflected_inertia(),
                actuator.joint_damping,
                [deadband, beta, 1.0 if cutoff > 0.0 else 0.0],
            ]
        )


# ----------------------------------------------------------------------------------------------
# Systems


class KernelSystem(LeafSystem):
    """One compiled kernel ``step(u, m, p, periodic) -> m'`` as a periodic discrete update.

    .. pydrake_system::

        name: KernelSystem
        input_ports:
        - input
        output_ports:
        - memory

    Ports:
        input (kernel input size): the kernel's u, gathered by C++ multiplexers.
        memory (kernel memory size): the state m after the last update (a state output port).

    Args:
        kernel: the compiled kernel (this system's own buffers).
        memory0: the state before the first update.
        params: the kernel's p (constant).
        time_step: update period [s].
        initialize: also run the update once at ``Simulator.Initialize()`` with
            ``periodic`` = 0 (the PD samples the initial state; nothing else updates).
        check: called with the new state after every update (raise there on bad input).
        params_input: read p from an input port ``params`` before every update (gains that
            change during a run); ``params`` is then only the value before it is connected.
    """

    def __init__(
        self,
        kernel: CompiledKernel,
        memory0: np.ndarray,
        params: np.ndarray,
        time_step: float,
        *,
        initialize: bool,
        check: Callable[[np.ndarray], None] | None = None,
        params_input: bool = False,
        estimate_fault: str = "none",
        fault_tick: int = 0,
    ):
        super().__init__()
        self._kernel = kernel
        self._check = check
        u_size, m_size, p_size, _ = kernel.signature.inputs
        params = np.asarray(params, dtype=float)
        if params.shape != (p_size,) or np.isnan(params).any():
            raise ParameterError(f"params must be {p_size} numbers; got shape {params.shape}")
        kernel.inputs[2][:] = params  # an infinite entry is allowed (a latch never tripping)
        self._u, self._m, self._flag = kernel.inputs[0], kernel.inputs[1], kernel.inputs[3]
        self._p = kernel.inputs[2]
        self._m_new = kernel.outputs[0]
        self._in = self.DeclareVectorInputPort("input", u_size)
        self._params_in = self.DeclareVectorInputPort("params", p_size) if params_input else None
        self._state = self.DeclareDiscreteState(
            BasicVector(require_vector("memory0", memory0, m_size))
        )
        self._out = self.DeclareStateOutputPort("memory", self._state)
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._update)
        if initialize:
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)

    def memory(self, context: Context) -> np.ndarray:
        """The state m in this system's context (a copy)."""
        return context.get_discrete_state(self._state).get_value().copy()

    def _step(self, context: Context, discrete_state, periodic: float) -> None:
        self._u[:] = self._in.Eval(context)
        if self._params_in is not None:
            self._p[:] = self._params_in.Eval(context)
        self._m[:] = context.get_discrete_state(self._state).get_value()
        self._flag[0] = periodic
        self._kernel()
        if self._check is not None:
            self._check(self._m_new)
        discrete_state.set_value(self._state, self._m_new)

    def _update(self, context: Context, discrete_state) -> None:
        self._step(context, discrete_state, 1.0)

    def _initialize(self, context: Context, discrete_state) -> None:
        self._step(context, discrete_state, 0.0)


class CartesianLoop(Diagram):
    """The admittance filter, the stop latch, the Cartesian PD controller and the wrench
    estimator computed by one compiled kernel, with the laws and timing of the station's
    ``LinearSystem`` filter, ``stop_latch``, ``CartesianPdController`` and
    ``ExternalWrenchEstimator``.

    .. pydrake_system::

        name: CartesianLoop
        input_ports:
        - robot_state
        - reference
        - desired_orientation
        - stop
        - measured_joint_torque
        output_ports:
        - joint_torque
        - robot_sample
        - external_joint_torque
        - external_wrench
        - external_force
        - stop
        - admittance_output
        - commanded_force

    Ports:
        robot_state (14): measured [q; v] of the arm [rad, rad/s].
        reference (6): [p_d; v_d] [m; m/s], the motion the admittance filter tracks (without a
            filter: the PD's desired position and velocity).
        desired_orientation (4), stop (1): as the PD controller's (``stop`` is obeyed unless
            ``stop_from_latch``).
        measured_joint_torque (7): the joint torque the estimator reads [N m] (wire the
            ``joint_torque`` output to it for the command as the sensors would read it).
        joint_torque (7), robot_sample (``SAMPLE.size``): as the PD controller's.
        external_joint_torque (7), external_wrench (6), external_force (3): as the
            estimator's.
        stop (1): the stop latch, 1 from the tick after |external_force| first exceeded
            ``stop_threshold`` or the tool tip's speed ``max_tool_speed`` (as ``stop_latch``).
        admittance_output (9): the filter's [p; v; a] [m; m/s; m/s^2] (C++ feedthrough).
        commanded_force (3): as the PD controller's (the translational PD force after the
            cap [N]); the hold retracts against its value of the tick before the stop, as the
            Python PD does.

    Args:
        actuator: the model's drive train (reflected inertia, joint damping); default
            ``ActuatorModel()``.
        gains: the PD's gains (``PdGains.resolve(...)``); default the controller's defaults.
        estimator: the estimator's settings; default :class:`EstimatorSettings`.
        admittance: the admittance law the kernel runs (its discrete matrices); ``None``: the
            reference goes straight to the PD.
        admittance_start: the thesis law's initial admittance position p_0 [m] (None: the
            origin; the tracking law takes none: its offset starts at zero).
        stop_threshold: the stop latch's threshold [N]; default inf (never trips).
        max_tool_speed: the speed supervision [m/s]: the latch also trips the first tick the
            tool tip's speed from the last robot sample (the encoders) passes it; None: none.
        stop_from_latch: the PD obeys the latch instead of the ``stop`` input.
        time_step: update period [s].
        initial_state: robot state (14) the states start from; default HOME_Q at rest.
        params_input: add an input ``params`` carrying the kernel's parameters each tick
            (:func:`loop_parameters`: scheduled gains and stop threshold); the admittance's
            output port keeps ``admittance``'s C and D (its p and v rows do not depend on them).
        estimate_fault: ``none``, ``zero`` or ``frozen``: the force estimate the filter and
            the stop read (and ``external_force`` serves) from tick ``fault_tick`` on, as
            :func:`hrisafe.diagrams.faults.estimate_fault` makes it for the Python systems.
        fault_tick: the first faulted tick (tick k at t = k ``time_step``).
    """

    def __init__(
        self,
        actuator: ActuatorModel | None = None,
        *,
        gains: pd_law.PdGains | None = None,
        estimator: EstimatorSettings | None = None,
        admittance: AdmittanceLaw | None = None,
        admittance_start=None,
        stop_threshold: float = np.inf,
        max_tool_speed: float | None = None,
        stop_from_latch: bool = False,
        time_step: float = CONTROL_PERIOD,
        initial_state=None,
        params_input: bool = False,
        estimate_fault: str = "none",
        fault_tick: int = 0,
    ):
        super().__init__()
        actuator = ActuatorModel() if actuator is None else actuator
        gains = pd_law.PdGains.resolve() if gains is None else gains
        estimator = EstimatorSettings() if estimator is None else estimator
        dt = float(require_positive("time_step", time_step))
        threshold = float(stop_threshold)
        if not threshold > 0.0:  # inf allowed: a latch that never trips
            raise ParameterError(f"stop_threshold must be > 0 [N]; got {stop_threshold!r}")
        A, B, C, D = _admittance_matrices(admittance)
        z0 = (
            np.zeros(ADM_STATES)
            if admittance is None
            else admittance.initial_state(admittance_start)
        )
        params = loop_parameters(
            actuator,
            gains,
            estimator,
            admittance,
            threshold,
            stop_from_latch,
            dt,
            max_tool_speed=max_tool_speed,
            estimate_fault=estimate_fault,
            fault_tick=fault_tick,
        )
        memory0 = initial_memory(actuator, gains, initial_state)
        memory0[LOOP_MEMORY.admittance] = z0
        kernel = KernelSystem(
            compile_kernel(loop_kernel_function()),
            memory0,
            params,
            dt,
            initialize=True,
            check=_check_quaternion,
            params_input=params_input,
        )
        self._kernel = kernel

        b = DiagramBuilder()
        b.AddNamedSystem("kernel", kernel)
        gather = b.AddNamedSystem("inputs", Multiplexer(LOOP_INPUT.sizes()))
        b.Connect(gather.get_output_port(0), kernel.get_input_port(0))
        if params_input:
            b.ExportInput(kernel.GetInputPort("params"), "params")
        names = ("robot_state", "reference", "desired_orientation", "stop")
        for i, name in enumerate((*names, "measured_joint_torque")):
            b.ExportInput(gather.get_input_port(i), name)
        split = b.AddNamedSystem("memory", Demultiplexer(LOOP_MEMORY.sizes()))
        b.Connect(kernel.get_output_port(0), split.get_input_port(0))
        field = LOOP_MEMORY.fields.index
        for name, out in (
            ("joint_torque", "tau"),
            ("robot_sample", "bus"),
            ("external_joint_torque", "r"),
            ("external_wrench", "wrench"),
            ("stop", "latch"),
            ("commanded_force", "commanded_force"),
        ):
            b.ExportOutput(split.get_output_port(field(out)), name)
        force = b.AddNamedSystem("force_part", Demultiplexer([3, 3]))
        b.Connect(split.get_output_port(field("wrench")), force.get_input_port(0))
        b.ExportOutput(force.get_output_port(1), "external_force")
        # The filter's output y = C z + D [reference; force], served without a Python call.
        output_in = b.AddNamedSystem("admittance_terms", Multiplexer([ADM_STATES, 6, 3]))
        b.Connect(split.get_output_port(field("admittance")), output_in.get_input_port(0))
        b.ConnectInput("reference", output_in.get_input_port(1))
        b.Connect(force.get_output_port(1), output_in.get_input_port(2))
        output = b.AddNamedSystem("admittance_output", MatrixGain(np.hstack([C, D])))
        b.Connect(output_in.get_output_port(0), output.get_input_port())
        b.ExportOutput(output.get_output_port(), "admittance_output")
        b.BuildInto(self)

    def memory(self, context: Context) -> dict[str, np.ndarray]:
        """The kernel's state by field (:data:`LOOP_MEMORY`) in this diagram's context."""
        m = self._kernel.memory(self.GetSubsystemContext(self._kernel, context))
        return {name: m[s] for name, s in LOOP_MEMORY.slices.items()}

    def is_holding(self, context: Context) -> bool:
        """Whether the safe hold has latched (this diagram's context)."""
        return bool(self.memory(context)["hold"][0] > 0.5)

    def hold_pose(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """The hold's final target (p_WE [m], R_WE 3x3), as the PD controller's."""
        hold = self.memory(context)["hold"]
        return hold[1:4] + hold[13:16], hold[4:13].reshape(3, 3).copy()


def loop_parameters(
    actuator: ActuatorModel,
    gains: pd_law.PdGains,
    estimator: EstimatorSettings,
    admittance: AdmittanceLaw | None,
    stop_threshold: float,
    stop_from_latch: bool,
    time_step: float,
    *,
    max_tool_speed: float | None = None,
    estimate_fault: str = "none",
    fault_tick: int = 0,
) -> np.ndarray:
    """The kernel's p: the PD's gains, the estimator's settings, the admittance's discrete
    matrices (A, B, C, D), the stop latch's threshold [N] and speed supervision, and the
    estimate fault (arguments as :class:`CartesianLoop`'s)."""
    _require_period(admittance, time_step)
    inverse_speed = 0.0
    if max_tool_speed is not None:
        inverse_speed = 1.0 / float(require_positive("max_tool_speed", max_tool_speed))
    return np.concatenate(
        [
            gains.vector(time_step),
            estimator.vector(actuator, time_step),
            flatten_matrices(*_admittance_matrices(admittance)),
            [float(stop_threshold), 1.0 if stop_from_latch else 0.0, inverse_speed],
            _fault_vector(estimate_fault, fault_tick),
        ]
    )


def _fault_vector(estimate_fault: str, fault_tick) -> list[float]:
    """The kernel's :data:`FAULT_PARAMS`: the estimate fault's code and its first tick."""
    code = ESTIMATE_FAULTS.index(require_choice("estimate_fault", estimate_fault, ESTIMATE_FAULTS))
    return [float(code), float(require_integer("fault_tick", fault_tick, lower=0))]


def initial_memory(actuator: ActuatorModel, gains: pd_law.PdGains, initial_state) -> np.ndarray:
    """The loop's state (:data:`LOOP_MEMORY`) before the first update, as the Python systems
    start theirs; its first ``PD_MEMORY.size`` entries are the PD's, the rest the estimator's."""
    plant, _ = make_gen3_plant(actuator)
    held = estimator_law.initial_held_pair(plant, initial_state)
    memory = np.zeros(LOOP_MEMORY.size)
    memory[LOOP_MEMORY.bus] = held[: SAMPLE.size]
    # The held torque is the gravity compensation; the PD's first command is it, clipped.
    tau0 = held[SAMPLE.size :]
    memory[LOOP_MEMORY.tau] = np.clip(tau0, -gains.torque_limits, gains.torque_limits)
    memory[LOOP_MEMORY.quat_norm2] = 1.0
    memory[LOOP_MEMORY.held] = held
    return memory


def _admittance_matrices(admittance: AdmittanceLaw | None):
    """(A, B, C, D) of ``admittance``, or of the pass-through y = [p_d; v_d; 0] when it is
    None."""
    if admittance is None:
        D = np.zeros((ADM_OUTPUTS, ADM_INPUTS))
        D[:6, :6] = np.eye(6)
        A = np.zeros((ADM_STATES, ADM_STATES))
        B = np.zeros((ADM_STATES, ADM_INPUTS))
        C = np.zeros((ADM_OUTPUTS, ADM_STATES))
        return A, B, C, D
    return admittance.matrices()


def _require_period(admittance: AdmittanceLaw | None, time_step: float) -> None:
    """The law must be discretised at the loop's period (ParameterError naming both)."""
    if admittance is not None and not math.isclose(admittance.period, time_step, rel_tol=1e-12):
        raise ParameterError(
            f"admittance.period must equal the loop's time_step {time_step:g} s; got "
            f"{admittance.period:g} s"
        )


#: Where the kernel's state holds |desired quaternion|^2 (an int: read every tick).
_QUAT_NORM2 = LOOP_MEMORY.quat_norm2.start


def _check_quaternion(memory: np.ndarray) -> None:
    norm2 = memory[_QUAT_NORM2]
    if not norm2 > 1e-18:  # also catches NaN
        raise ParameterError(
            "desired_orientation must be a finite non-zero quaternion (norm > 1e-9); "
            f"got squared norm {norm2}"
        )
