"""The per-tick laws of the Cartesian loop as CasADi expressions: the kernels' source.

The laws are those of the admittance filter's discrete ``LinearSystem``, the station's
``stop_latch``, :mod:`hrisafe.systems.cartesian_pd_controller` (Jacobian-transpose PD,
null-space posture term, direction-preserving saturation, latched safe hold) and
:mod:`hrisafe.systems.external_wrench_estimator` (one-step momentum residual with the implicit
joint damping, first-order filter, damped least-squares wrench map, low-pass and soft
deadband), with the same discrete states updated at the same ticks, so a diagram built
from these kernels reproduces the Python systems' trajectories to rounding. The arm's
kinematics and dynamics come from :func:`hrisafe.models.gen3.symbolic.symbolic_arm`: the
model's links, read from its Drake plant; the drive train (reflected inertia, joint damping)
and every gain are run-time parameters, so one compiled library serves every configuration.

Every kernel is ``step(u, m, p, periodic) -> m'`` over flat vectors whose fields are named by a
:class:`Layout`: :func:`loop_kernel_function` computes every part in one update (the one the
station runs), :func:`pd_kernel_function` and :func:`estimator_kernel_function` one part each
(for the benchmark that chose the fused one, ``docs/design.md``).
:mod:`hrisafe.systems.loop_kernels` compiles them and runs them inside Drake systems.
"""

from __future__ import annotations

from functools import cache

import casadi as ca

from hrisafe.models.gen3 import NUM_JOINTS
from hrisafe.models.gen3.symbolic import SymbolicArm, symbolic_arm
from hrisafe.systems import cartesian_pd_controller as pd_law
from hrisafe.systems import external_wrench_estimator as estimator_law
from hrisafe.systems.admittance_law import MATRIX_SHAPES
from hrisafe.systems.robot_sample import SAMPLE, tool_tip_velocity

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
#: [latched, p_0 [m], R_hold row-major, retraction [m], progress], the squared norm of the
#: desired quaternion, and the translational PD force after the cap [N].
PD_MEMORY = Layout(
    ("tau", _N),
    ("bus", SAMPLE.size),
    ("hold", pd_law.HOLD_SIZE),
    ("quat_norm2", 1),
    ("commanded_force", 3),
)
#: The estimator's inputs: the bus of the last PD update and the measured joint torque [N m].
EST_INPUT = Layout(("bus", SAMPLE.size), ("tau_meas", _N))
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
    ("inverse_force_cap", 1),
    ("retract_distance", 1),
    ("retract_step", 1),
)
EST_PARAMS = Layout(
    ("alpha", 1),
    ("dt", 1),
    ("reflected_inertia", _N),
    ("damping", _N),
    ("deadband", 1),
    ("beta", 1),
    ("low_pass", 1),
)


def _layout_fields(layout: Layout) -> list[tuple[str, int]]:
    return list(zip(layout.fields, layout.sizes(), strict=True))


#: The admittance law's discrete system (``admittance_filter.linear_admittance``):
#: state [p; v] (6) [m; m/s], input [p_d; v_d; F] (9), output [p; v; a] (9); the matrices are
#: parameters, laid out as :func:`~hrisafe.systems.admittance_law.flatten_matrices` does.
ADM_STATES, ADM_INPUTS = MATRIX_SHAPES["B"]
ADM_OUTPUTS = MATRIX_SHAPES["C"][0]
ADM_PARAMS = Layout(*((name, rows * cols) for name, (rows, cols) in MATRIX_SHAPES.items()))
#: The stop latch: the stop threshold [N], whether the PD obeys the latch (1) or the stop
#: input (0), and the speed supervision's 1 / max_tool_speed [s/m] (0: none).
STOP_PARAMS = Layout(("stop_threshold", 1), ("internal_stop", 1), ("inverse_max_tool_speed", 1))
#: An injected fault of the force estimate (``faults.estimate``): its code (0 none, 1 zero,
#: 2 frozen: the index in :data:`hrisafe.defaults.ESTIMATE_FAULTS`) and the tick it starts on.
FAULT_PARAMS = Layout(("estimate_fault", 1), ("fault_tick", 1))

#: The fused loop: the measured state, the reference motion [p_d; v_d] the admittance filter
#: tracks, the desired orientation, an external stop and the measured torque; the
#: memories and parameters of the PD, the estimator, the admittance filter and the stop latch.
LOOP_INPUT = Layout(("x", 2 * _N), ("reference", 6), ("quat", 4), ("stop", 1), ("tau_meas", _N))
LOOP_MEMORY = Layout(
    *_layout_fields(PD_MEMORY),
    *_layout_fields(EST_MEMORY),
    ("admittance", ADM_STATES),
    ("latch", 1),
    ("tick", 1),  # periodic updates done so far: the index of the next tick
)
LOOP_PARAMS = Layout(
    *_layout_fields(PD_PARAMS),
    *_layout_fields(EST_PARAMS),
    *_layout_fields(ADM_PARAMS),
    *_layout_fields(STOP_PARAMS),
    *_layout_fields(FAULT_PARAMS),
)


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
    # Safe hold: latch this sample's pose on the first tick stop is seen, and the retraction
    # against the translational force commanded on the last tick (none at or below the floor).
    latched = m["hold"][0] > 0.5
    start = ca.logic_and(ca.logic_not(latched), u["stop"][0] > 0.5)
    f = -m["commanded_force"]
    f_norm = ca.sqrt(ca.dot(f, f))
    retract = ca.if_else(
        f_norm > pd_law.RETRACT_FORCE_FLOOR,
        (p["retract_distance"][0] / ca.fmax(f_norm, pd_law.RETRACT_FORCE_FLOOR)) * f,
        ca.SX.zeros(3),
    )
    latch = ca.vertcat(1.0, pose.p, _row_major(pose.R), retract, 0.0)
    hold = ca.if_else(start, latch, m["hold"])
    holding = hold[0] > 0.5
    s = hold[16]
    R_quat, norm2 = _quaternion_rotation(u["quat"])
    R_d = ca.if_else(holding, _from_row_major(hold[4:13], 3, 3), R_quat)
    p_d = ca.if_else(holding, hold[1:4] + (s * s * (3.0 - 2.0 * s)) * hold[13:16], u["p_d"])
    v_d = ca.if_else(holding, (6.0 * s * (1.0 - s) / pd_law.RETRACT_TIME) * hold[13:16], u["v_d"])
    hold = ca.vertcat(hold[0:16], ca.if_else(holding, ca.fmin(1.0, s + p["retract_step"][0]), s))
    S = R_d @ pose.R.T
    e_o = 0.5 * ca.vertcat(S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1])
    # The force cap: F_p scaled to |F_p| <= force_cap (1 / force_cap = 0: never scaled).
    F_p = p["kp_p"] * (p_d - pose.p) + p["kd_p"] * (v_d - twist[3:6])
    excess = ca.sqrt(ca.dot(F_p, F_p)) * p["inverse_force_cap"][0]
    F_p = (1.0 / ca.fmax(excess, 1.0)) * F_p
    F = ca.vertcat(p["kp_o"] * e_o - p["kd_o"] * twist[0:3], F_p)
    t0 = p["nullspace"][0] * (p["k_ns"] * (p["q_post"] - q) - p["d_ns"] * v)
    JJt = J @ J.T + pd_law.DLS_DAMPING**2 * ca.SX.eye(6)
    task = J.T @ (F - _cholesky_solve(JJt, J @ t0)) + t0
    tau = _scale_into_limits(task, tau_g, p["limits"])
    return {
        "tau": tau,
        "bus": bus,
        "hold": hold,
        "quat_norm2": norm2,
        "commanded_force": F_p,
    }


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
    residual = inverse_dynamics + p["damping"] * dv - tau_h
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
    limit = p["stop_threshold"][0]
    tripped = ca.if_else(ca.dot(force, force) > limit * limit, 1.0, 0.0)
    # The speed supervision: the tool tip's speed from the last bus (the encoders), against
    # max_tool_speed as |v| / max_tool_speed > 1 (never with 1 / max_tool_speed = 0).
    tip = ca.vertcat(*tool_tip_velocity(m["bus"][SAMPLE.tip_kinematics]))
    speed_ratio2 = ca.dot(tip, tip) * p["inverse_max_tool_speed"][0] ** 2
    tripped = ca.fmax(tripped, ca.if_else(speed_ratio2 > 1.0, 1.0, 0.0))
    stop = ca.if_else(p["internal_stop"][0] > 0.5, m["latch"], u["stop"])
    pd_u = {
        "x": u["x"],
        "p_d": y[0:3],
        "v_d": y[3:6],
        "quat": u["quat"],
        "stop": stop,
    }
    new = pd_step(arm, pd_u, m, p)
    est_u = {"bus": m["bus"], "tau_meas": u["tau_meas"]}
    new.update(estimator_step(arm, est_u, m, p, periodic))
    # The filter and the latch update on the periodic ticks only (not at initialization).
    tick = periodic > 0.5
    new["admittance"] = ca.if_else(tick, A @ m["admittance"] + B @ adm_u, m["admittance"])
    new["latch"] = ca.if_else(tick, ca.fmax(m["latch"], tripped), m["latch"])
    new["wrench"] = ca.if_else(tick, _estimate_fault(m, new["wrench"], p), m["wrench"])
    new["tick"] = ca.if_else(tick, m["tick"] + 1.0, m["tick"])
    return new


def _estimate_fault(m: dict, wrench: ca.SX, p: dict) -> ca.SX:
    """The wrench served to the next tick (index ``m["tick"] + 1``) under the estimate fault
    (:data:`FAULT_PARAMS`): its force 0 from the fault's tick (``zero``), or the force served
    to that tick kept from then on (``frozen``); the moment is the estimator's."""
    reader = m["tick"][0] + 1.0
    start = p["fault_tick"][0]
    code = p["estimate_fault"][0]
    force = wrench[3:6]
    zero = ca.if_else(reader >= start, ca.SX.zeros(3), force)
    frozen = ca.if_else(reader > start, m["wrench"][3:6], force)
    faulted = ca.if_else(code > 1.5, frozen, ca.if_else(code > 0.5, zero, force))
    return ca.vertcat(wrench[0:3], faulted)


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
