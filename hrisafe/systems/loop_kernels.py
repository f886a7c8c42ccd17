"""The per-tick math of the Cartesian loop (admittance filter, stop latch, PD controller, wrench
estimator) as CasADi expressions, compiled into C kernels that run inside Drake LeafSystems.

The laws are those of the admittance filter's discrete ``LinearSystem``, the station's
``stop_latch``, :mod:`hrisafe.systems.cartesian_pd_controller` (Jacobian-transpose PD,
null-space posture term, direction-preserving saturation, latched safe hold) and
:mod:`hrisafe.systems.external_wrench_estimator` (one-step momentum residual with the implicit
joint damping, first-order filter, damped least-squares wrench map, bias, noise, low-pass and
soft deadband), with the same discrete states updated at the same ticks, so a diagram built
from these kernels reproduces the Python systems' trajectories to rounding. The arm's
kinematics and dynamics come from :func:`hrisafe.models.gen3.symbolic.symbolic_arm`: the
model's links, read from its Drake plant; the drive train (reflected inertia, joint damping)
and every gain are run-time parameters, so one compiled library serves every configuration.

The controllers see only measured signals and the model: their inputs are the robot state
[q; v] as sensed, the desired motion, the stop, and the measured joint torque the estimator
uses (wired by default from the command, as the joint torque sensors would read it), so a
sensing system can sit between the plant and the loop.

:class:`KernelSystem` runs one kernel ``step(u, m, p, periodic) -> m'`` as the periodic
discrete update of its state m (one vector: every output is a slice of it, served by C++
demultiplexers without a Python call). :class:`CartesianLoop` is the Diagram with the named
ports of the loop around one kernel computing every part; the
separate kernels (:func:`pd_kernel_function`, :func:`estimator_kernel_function`) exist for the
benchmark that chose the fused one (``docs/design.md``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    MatrixGain,
    Multiplexer,
)

from hrisafe.codegen import CompiledKernel, compile_kernel
from hrisafe.errors import ParameterError, require_positive, require_vector
from hrisafe.models.gen3 import NUM_JOINTS, ActuatorModel
from hrisafe.models.gen3.symbolic import SymbolicArm, symbolic_arm
from hrisafe.systems import cartesian_pd_controller as pd_law
from hrisafe.systems import external_wrench_estimator as estimator_law
from hrisafe.systems.robot_sample import SAMPLE
from hrisafe.thesis.constants import TIME_STEP

_N = NUM_JOINTS
_HELD = SAMPLE.size + _N  # the estimator's held pair [bus, torque]


class Layout:
    """Named slices of a flat vector, built from (name, size) pairs in order."""

    def __init__(self, *fields: tuple[str, int]):
        self.fields = tuple(name for name, _ in fields)
        start = 0
        self.slices: dict[str, slice] = {}
        for name, size in fields:
            self.slices[name] = slice(start, start + size)
            start += size
        self.size = start

    def __getattr__(self, name: str) -> slice:
        try:
            return self.__dict__["slices"][name]
        except KeyError:
            raise AttributeError(name) from None

    def split(self, vector: ca.SX) -> dict[str, ca.SX]:
        """The fields of a symbolic vector, by name."""
        return {name: vector[s] for name, s in self.slices.items()}

    def sizes(self) -> list[int]:
        return [s.stop - s.start for s in self.slices.values()]


#: The PD part's inputs: measured [q; v] [rad, rad/s], desired p_WE [m] and translational
#: velocity [m/s], desired orientation quaternion wxyz, stop (> 0.5 latches the hold).
PD_INPUT = Layout(("x", 2 * _N), ("p_d", 3), ("v_d", 3), ("quat", 4), ("stop", 1))
#: The PD part's memory: torque command [N m], the robot sample bus, the hold latch
#: [latched, p_hold [m], R_hold row-major], and the squared norm of the desired quaternion.
PD_MEMORY = Layout(("tau", _N), ("bus", SAMPLE.size), ("hold", 13), ("quat_norm2", 1))
#: The estimator's inputs: the bus of the last PD update, the measured joint torque [N m] and
#: the torque noise of the previous tick [N m].
EST_INPUT = Layout(("bus", SAMPLE.size), ("tau_meas", _N), ("noise", _N))
#: The estimator's memory: the held [bus, torque], the residual r [N m], the wrench map's
#: output [N m; N], the low-pass state and the wrench served [N m; N].
EST_MEMORY = Layout(("held", _HELD), ("r", _N), ("w_map", 6), ("lp", 6), ("wrench", 6))
PD_PARAMS = Layout(
    ("kp_p", 3),
    ("kd_p", 3),
    ("kp_o", 3),
    ("kd_o", 3),
    ("k_ns", _N),
    ("d_ns", _N),
    ("q_post", _N),
    ("limits", _N),
    ("nullspace", 1),
)
EST_PARAMS = Layout(
    ("alpha", 1),
    ("dt", 1),
    ("reflected_inertia", _N),
    ("damping", _N),
    ("bias", _N),
    ("deadband", 1),
    ("beta", 1),
    ("low_pass", 1),
)


def _layout_fields(layout: Layout) -> list[tuple[str, int]]:
    return list(zip(layout.fields, layout.sizes(), strict=True))


#: The admittance filter's discrete LinearSystem (``AdmittanceFilter.as_linear_system``):
#: state [p; v] (6) [m; m/s], input [p_d; v_d; F] (9), output [p; v; a] (9); the matrices are
#: parameters, column-major.
ADM_STATES, ADM_INPUTS, ADM_OUTPUTS = 6, 9, 9
ADM_PARAMS = Layout(
    ("A", ADM_STATES * ADM_STATES),
    ("B", ADM_STATES * ADM_INPUTS),
    ("C", ADM_OUTPUTS * ADM_STATES),
    ("D", ADM_OUTPUTS * ADM_INPUTS),
)
#: The stop latch: the force limit [N], and whether the PD obeys the latch (1) or the stop
#: input (0).
STOP_PARAMS = Layout(("force_limit", 1), ("internal_stop", 1))

#: The fused loop: the measured state, the reference motion [p_d; v_d] the admittance filter
#: tracks, the desired orientation, an external stop, the measured torque and the noise; the
#: memories and parameters of the PD, the estimator, the admittance filter and the stop latch.
LOOP_INPUT = Layout(
    ("x", 2 * _N), ("reference", 6), ("quat", 4), ("stop", 1), ("tau_meas", _N), ("noise", _N)
)
LOOP_MEMORY = Layout(
    *_layout_fields(PD_MEMORY),
    *_layout_fields(EST_MEMORY),
    ("admittance", ADM_STATES),
    ("latch", 1),
)
LOOP_PARAMS = Layout(
    *_layout_fields(PD_PARAMS),
    *_layout_fields(EST_PARAMS),
    *_layout_fields(ADM_PARAMS),
    *_layout_fields(STOP_PARAMS),
)


# ----------------------------------------------------------------------------------------------
# The laws, symbolic


def _row_major(M: ca.SX) -> ca.SX:
    return ca.reshape(M.T, M.numel(), 1)


def _from_row_major(v: ca.SX, rows: int, cols: int) -> ca.SX:
    return ca.reshape(v, cols, rows).T


def _cholesky_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """x with A x = b for a symmetric positive-definite A (Cholesky, written out)."""
    n = A.shape[0]
    L = [[ca.SX(0.0)] * n for _ in range(n)]
    for j in range(n):
        s = A[j, j] - sum((L[j][k] * L[j][k] for k in range(j)), ca.SX(0.0))
        L[j][j] = ca.sqrt(s)
        for i in range(j + 1, n):
            t = A[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0.0))
            L[i][j] = t / L[j][j]
    y = [ca.SX(0.0)] * n
    for i in range(n):
        y[i] = (b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0.0))) / L[i][i]
    x = [ca.SX(0.0)] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0.0))) / L[i][i]
    return ca.vertcat(*x)


def _quaternion_rotation(quat: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(R, |quat|^2) of a quaternion wxyz, normalised first."""
    norm2 = ca.dot(quat, quat)
    w, x, y, z = ca.vertsplit(quat / ca.sqrt(norm2), 1)
    R = ca.vertcat(
        ca.horzcat(w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)),
        ca.horzcat(2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)),
        ca.horzcat(2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z),
    )
    return R, norm2


def _scale_into_limits(t: ca.SX, tau_g: ca.SX, limits: ca.SX) -> ca.SX:
    """alpha t - tau_g with the largest alpha in [0, 1] keeping |.| <= limits (the PD's law)."""
    alpha = ca.SX(1.0)
    for i in range(_N):
        room = ca.if_else(t[i] >= 0, limits[i], -limits[i]) + tau_g[i]
        safe = ca.if_else(t[i] == 0, 1.0, t[i])
        alpha = ca.fmin(alpha, ca.if_else(t[i] == 0, 1.0, room / safe))
    alpha = ca.fmax(alpha, 0.0)
    return ca.fmin(ca.fmax(alpha * t - tau_g, -limits), limits)


def pd_step(arm: SymbolicArm, u: dict, m: dict, p: dict) -> dict:
    """One update of the Cartesian PD (the laws of ``cartesian_pd_controller``): new memory."""
    q, v = u["x"][:_N], u["x"][_N:]
    kin = arm.body_kinematics(q)
    pose = arm.pose(q, kin)
    J = arm.jacobian(q, kin)
    tau_g = arm.gravity(q, kin)
    twist = J @ v
    bus = ca.vertcat(u["x"], pose.p, _row_major(pose.R), twist, _row_major(J))
    # Safe hold: latch this sample's pose on the first tick stop is seen.
    latched = m["hold"][0] > 0.5
    start = ca.logic_and(ca.logic_not(latched), u["stop"][0] > 0.5)
    hold = ca.if_else(start, ca.vertcat(1.0, pose.p, _row_major(pose.R)), m["hold"])
    holding = hold[0] > 0.5
    R_quat, norm2 = _quaternion_rotation(u["quat"])
    R_d = ca.if_else(holding, _from_row_major(hold[4:13], 3, 3), R_quat)
    p_d = ca.if_else(holding, hold[1:4], u["p_d"])
    v_d = ca.if_else(holding, ca.SX.zeros(3), u["v_d"])
    S = R_d @ pose.R.T
    e_o = 0.5 * ca.vertcat(S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1])
    F = ca.vertcat(
        p["kp_o"] * e_o - p["kd_o"] * twist[0:3],
        p["kp_p"] * (p_d - pose.p) + p["kd_p"] * (v_d - twist[3:6]),
    )
    t0 = p["nullspace"][0] * (p["k_ns"] * (p["q_post"] - q) - p["d_ns"] * v)
    JJt = J @ J.T + pd_law.DLS_DAMPING**2 * ca.SX.eye(6)
    task = J.T @ (F - _cholesky_solve(JJt, J @ t0)) + t0
    tau = _scale_into_limits(task, tau_g, p["limits"])
    return {"tau": tau, "bus": bus, "hold": hold, "quat_norm2": norm2}


def _deadband(w: ca.SX, deadband: ca.SX) -> ca.SX:
    """The soft force deadband of the estimator on w = [m; f]."""
    f = w[3:6]
    norm = ca.sqrt(ca.dot(f, f))
    scale = ca.if_else(norm <= deadband, 0.0, 1.0 - deadband / ca.fmax(norm, 1e-300))
    return ca.vertcat(w[0:3], f * scale)


def estimator_step(arm: SymbolicArm, u: dict, m: dict, p: dict, periodic: ca.SX) -> dict:
    """One update of the wrench estimator (the laws of ``external_wrench_estimator``)."""
    held = m["held"]
    q_h, v_h = held[SAMPLE.q], held[SAMPLE.v]
    tau_h = held[SAMPLE.size :]
    v_now = u["bus"][SAMPLE.v]
    dv = v_now - v_h
    a = dv / p["dt"][0]
    inverse_dynamics = (
        arm.rigid_inverse_dynamics(q_h, v_h, a) + p["reflected_inertia"] * a + p["damping"] * v_h
    )
    residual = inverse_dynamics + p["damping"] * dv - tau_h - p["bias"] - u["noise"]
    alpha = p["alpha"][0]
    r = (1.0 - alpha) * m["r"] + alpha * residual
    new_held = ca.vertcat(u["bus"], u["tau_meas"])
    J = _from_row_major(new_held[SAMPLE.J_WE], 6, _N)
    JJt = J @ J.T + estimator_law.DLS_DAMPING**2 * ca.SX.eye(6)
    w_raw = _cholesky_solve(JJt, J @ r)
    low_pass = p["low_pass"][0] > 0.5
    w_map = ca.if_else(low_pass, w_raw, _deadband(w_raw, p["deadband"][0]))
    beta = p["beta"][0]
    lp = (1.0 - beta) * m["lp"] + beta * m["w_map"]
    y = (1.0 - beta) * lp + beta * w_map
    wrench = ca.if_else(low_pass, _deadband(y, p["deadband"][0]), w_map)
    new = {"held": new_held, "r": r, "w_map": w_map, "lp": lp, "wrench": wrench}
    # The estimator does not update at initialization (periodic = 0), as its systems do not.
    return {k: ca.if_else(periodic > 0.5, new[k], m[k]) for k in EST_MEMORY.fields}


def _function(name: str, inputs: Layout, memory: Layout, params: Layout, law) -> ca.Function:
    u = ca.SX.sym("u", inputs.size)
    m = ca.SX.sym("m", memory.size)
    p = ca.SX.sym("p", params.size)
    periodic = ca.SX.sym("periodic")  # 1 on the periodic ticks, 0 at initialization
    new = law(inputs.split(u), memory.split(m), params.split(p), periodic)
    m_new = ca.vertcat(*(new[k] for k in memory.fields))
    return ca.Function(name, [u, m, p, periodic], [m_new], {"cse": True})


def loop_step(arm: SymbolicArm, u: dict, m: dict, p: dict, periodic: ca.SX) -> dict:
    """One tick of the whole loop, every part reading the others' last outputs (the memory):
    the admittance filter and the stop latch read the last force estimate, the PD reads the
    filter's output and the latch, the estimator the last bus and the measured torque."""
    force = m["wrench"][3:6]  # [N], the estimate served since the last tick
    adm_u = ca.vertcat(u["reference"], force)
    A = ca.reshape(p["A"], ADM_STATES, ADM_STATES)
    B = ca.reshape(p["B"], ADM_STATES, ADM_INPUTS)
    C = ca.reshape(p["C"], ADM_OUTPUTS, ADM_STATES)
    D = ca.reshape(p["D"], ADM_OUTPUTS, ADM_INPUTS)
    y = C @ m["admittance"] + D @ adm_u  # the filter's output, the PD's desired motion
    limit = p["force_limit"][0]
    tripped = ca.if_else(ca.dot(force, force) > limit * limit, 1.0, 0.0)
    stop = ca.if_else(p["internal_stop"][0] > 0.5, m["latch"], u["stop"])
    pd_u = {"x": u["x"], "p_d": y[0:3], "v_d": y[3:6], "quat": u["quat"], "stop": stop}
    new = pd_step(arm, pd_u, m, p)
    est_u = {"bus": m["bus"], "tau_meas": u["tau_meas"], "noise": u["noise"]}
    new.update(estimator_step(arm, est_u, m, p, periodic))
    # The filter and the latch update on the periodic ticks only (not at initialization).
    tick = periodic > 0.5
    new["admittance"] = ca.if_else(tick, A @ m["admittance"] + B @ adm_u, m["admittance"])
    new["latch"] = ca.if_else(tick, ca.fmax(m["latch"], tripped), m["latch"])
    return new


@cache
def loop_kernel_function() -> ca.Function:
    """``loop_step(u, m, p, periodic) -> m'``: the admittance filter, the stop latch, the PD and
    the estimator in one update (:func:`loop_step`)."""
    arm = symbolic_arm()
    return _function(
        "hrisafe_loop_step",
        LOOP_INPUT,
        LOOP_MEMORY,
        LOOP_PARAMS,
        lambda u, m, p, periodic: loop_step(arm, u, m, p, periodic),
    )


@cache
def pd_kernel_function() -> ca.Function:
    """``pd_step(u, m, p, periodic) -> m'``: the PD alone (``periodic`` unused)."""
    arm = symbolic_arm()
    return _function(
        "hrisafe_pd_step",
        PD_INPUT,
        PD_MEMORY,
        PD_PARAMS,
        lambda u, m, p, periodic: pd_step(arm, u, m, p),
    )


@cache
def estimator_kernel_function() -> ca.Function:
    """``estimator_step(u, m, p, periodic) -> m'``: the estimator alone."""
    arm = symbolic_arm()
    return _function(
        "hrisafe_estimator_step",
        EST_INPUT,
        EST_MEMORY,
        EST_PARAMS,
        lambda u, m, p, periodic: estimator_step(arm, u, m, p, periodic),
    )


# ----------------------------------------------------------------------------------------------
# Parameters


@dataclass(frozen=True)
class EstimatorSettings:
    """The estimator's settings, as ``ExternalWrenchEstimator`` takes them (its Args)."""

    gain: float = 200.0  # [1/s]
    noise_std: float = 0.0  # [N m]
    bias: np.ndarray | float = 0.0  # [N m]
    cutoff_hz: float = 0.0  # [Hz]
    deadband: float = 0.0  # [N]
    seed: int = 0

    def vector(self, actuator: ActuatorModel, time_step: float) -> np.ndarray:
        """The estimator's entries of the kernel's parameter vector (:data:`EST_PARAMS`)."""
        gain = float(require_positive("gain", self.gain))
        cutoff = float(require_positive("cutoff_hz", self.cutoff_hz, allow_zero=True))
        deadband = float(require_positive("deadband", self.deadband, allow_zero=True))
        bias = require_vector("bias", self.bias, _N, broadcast_scalar=True)
        beta = 1.0 - np.exp(-2.0 * np.pi * cutoff * time_step) if cutoff > 0.0 else 0.0
        return np.concatenate(
            [
                [1.0 - np.exp(-gain * time_step), time_step],
                actuator.reflected_inertia(),
                actuator.joint_damping,
                bias,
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
            ``force_limit`` (as ``stop_latch``).
        admittance_output (9): the filter's [p; v; a] [m; m/s; m/s^2] (C++ feedthrough).

    Args:
        actuator: the model's drive train (reflected inertia, joint damping); default
            ``ActuatorModel()``.
        gains: the PD's gains (``PdGains.resolve(...)``); default the controller's defaults.
        estimator: the estimator's settings; default :class:`EstimatorSettings`.
        admittance: the ``AdmittanceFilter`` whose discrete matrices and initial state the
            kernel runs; ``None``: the reference goes straight to the PD.
        force_limit: the stop latch's force limit [N]; default inf (never trips).
        stop_from_latch: the PD obeys the latch instead of the ``stop`` input.
        time_step: update period [s].
        initial_state: robot state (14) the states start from; default HOME_Q at rest.
        params_input: add an input ``params`` carrying the kernel's parameters each tick
            (:func:`loop_parameters`: scheduled gains and stop threshold); the admittance's
            output port keeps ``admittance``'s C and D (its p and v rows do not depend on them).
    """

    def __init__(
        self,
        actuator: ActuatorModel | None = None,
        *,
        gains: pd_law.PdGains | None = None,
        estimator: EstimatorSettings | None = None,
        admittance=None,
        force_limit: float = np.inf,
        stop_from_latch: bool = False,
        time_step: float = TIME_STEP,
        initial_state=None,
        params_input: bool = False,
    ):
        super().__init__()
        actuator = ActuatorModel() if actuator is None else actuator
        gains = pd_law.PdGains.resolve() if gains is None else gains
        estimator = EstimatorSettings() if estimator is None else estimator
        dt = float(require_positive("time_step", time_step))
        limit = float(force_limit)
        if not limit > 0.0:  # inf allowed: a latch that never trips
            raise ParameterError(f"force_limit must be > 0 [N]; got {force_limit!r}")
        A, B, C, D, z0 = _admittance_matrices(admittance)
        params = loop_parameters(actuator, gains, estimator, admittance, limit, stop_from_latch, dt)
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
        noise_port = gather.get_input_port(LOOP_INPUT.fields.index("noise"))
        if estimator.noise_std > 0.0:
            noise = estimator_law.CounterNoise(float(estimator.noise_std), int(estimator.seed))
            source = b.AddNamedSystem("torque_noise", estimator_law.TorqueNoise(noise, dt))
        else:
            source = b.AddNamedSystem("no_noise", ConstantVectorSource(np.zeros(_N)))
        b.Connect(source.get_output_port(0), noise_port)
        split = b.AddNamedSystem("memory", Demultiplexer(LOOP_MEMORY.sizes()))
        b.Connect(kernel.get_output_port(0), split.get_input_port(0))
        field = LOOP_MEMORY.fields.index
        for name, out in (
            ("joint_torque", "tau"),
            ("robot_sample", "bus"),
            ("external_joint_torque", "r"),
            ("external_wrench", "wrench"),
            ("stop", "latch"),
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
        """The latched hold target (p_WE [m], R_WE 3x3)."""
        hold = self.memory(context)["hold"]
        return hold[1:4].copy(), hold[4:13].reshape(3, 3).copy()


def loop_parameters(
    actuator: ActuatorModel,
    gains: pd_law.PdGains,
    estimator: EstimatorSettings,
    admittance,
    force_limit: float,
    stop_from_latch: bool,
    time_step: float,
) -> np.ndarray:
    """The kernel's p: the PD's gains, the estimator's settings, the admittance's discrete
    matrices (A, B, C, D) and the stop latch's force limit [N] (arguments as
    :class:`CartesianLoop`'s)."""
    A, B, C, D, _ = _admittance_matrices(admittance)
    return np.concatenate(
        [
            gains.vector(),
            estimator.vector(actuator, time_step),
            *(M.reshape(-1, order="F") for M in (A, B, C, D)),
            [float(force_limit), 1.0 if stop_from_latch else 0.0],
        ]
    )


def initial_memory(actuator: ActuatorModel, gains: pd_law.PdGains, initial_state) -> np.ndarray:
    """The loop's state (:data:`LOOP_MEMORY`) before the first update, as the Python systems
    start theirs; its first ``PD_MEMORY.size`` entries are the PD's, the rest the estimator's."""
    from hrisafe.models.gen3 import make_gen3_plant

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


def _admittance_matrices(admittance):
    """(A, B, C, D, z0) of ``admittance`` (an ``AdmittanceFilter``), or of the pass-through
    y = [p_d; v_d; 0] when it is None."""
    if admittance is None:
        D = np.zeros((ADM_OUTPUTS, ADM_INPUTS))
        D[:6, :6] = np.eye(6)
        A = np.zeros((ADM_STATES, ADM_STATES))
        B = np.zeros((ADM_STATES, ADM_INPUTS))
        C = np.zeros((ADM_OUTPUTS, ADM_STATES))
        return A, B, C, D, np.zeros(ADM_STATES)
    A, B, C, D = admittance.discrete_matrices()
    return A, B, C, D, admittance.initial_state()


def _check_quaternion(memory: np.ndarray) -> None:
    norm2 = memory[LOOP_MEMORY.quat_norm2.start]
    if not norm2 > 1e-18:  # also catches NaN
        raise ParameterError(
            "desired_orientation must be a finite non-zero quaternion (norm > 1e-9); "
            f"got squared norm {norm2}"
        )
