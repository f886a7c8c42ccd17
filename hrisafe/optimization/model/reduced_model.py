"""A reduced, per-axis model of the admittance-controlled Gen3 in contact with a body region.

Along the task's motion axis it keeps every element of the 1 kHz loop that sets the contact
force and the position error, and nothing else:

* the admittance filter (M [kg], B [N s/m], K [N/m]): the arm's own discrete law, the one-axis
  matrices of :meth:`LoopParams.admittance_law` as the tick's parameters, either law;
* the tool: the operational-space mass Lambda [kg] and joint damping b_u [N s/m] at the flange
  (:mod:`hrisafe.optimization.model.arm_axis`), stepped as Drake's discrete plant steps free motion;
* the inner Cartesian PD (Kp [N/m], Kd = 1.6 sqrt(Kp)) with one sample of delay;
* the body region (ISO/TS 15066 Annex A): ``clamping``, a spring k_H [N/m] backed by a wall at
  s_c; ``collision``, a free mass m_H [kg] behind k_H; unilateral contact;
* the force estimator as a first-order discrete lag of bandwidth g [1/s] of the total
  unmodelled force F_d - f, and the latched stop at |F_hat| > T [N] with its detection delay;
* a constant disturbance F_d [N] on the tool. ASSUMPTION: 2 N (:data:`DEFAULT_DISTURBANCE`),
  about 0.2 kg of unmodelled payload; no source gives the Gen3's gravity-compensation error.

Coordinates: s [m] is the distance along the motion direction from the start of the path. Each
CasADi :class:`casadi.Function` is built once (per horizon length) and re-evaluated with numeric
parameters. The equations of each element: docs/derivations.md, section "Reduced model"; closed
forms in :mod:`hrisafe.optimization.model.closed_forms`, the linearised loop in
:mod:`hrisafe.optimization.model.loop_matrices`.
"""

from __future__ import annotations

import dataclasses as dc
import functools
import math

import casadi as ca
import numpy as np

from hrisafe.defaults import (
    ADMITTANCE_LAWS,
    CONTROL_PERIOD,
    FORCE_LIMIT,
    KD_POSITION_FACTOR,
    KP_POSITION,
    SPEED,
    VIRTUAL_MASS,
)
from hrisafe.errors import (
    ParameterError,
    UnknownNameError,
    require_in_range,
    require_positive,
    require_vector,
)
from hrisafe.optimization.model.arm_axis import arm_axis
from hrisafe.optimization.model.closed_forms import ESTIMATOR_GAIN, clamping_force
from hrisafe.systems.admittance_law import AXIS_ENTRIES, AdmittanceLaw, AxisLaw

#: Inner Cartesian PD damping (the thesis, eq. 5.9: kd = 1.6 sqrt(kp)).
KD_POSITION = KD_POSITION_FACTOR * math.sqrt(KP_POSITION)  # [N s/m] = 67.88
#: ASSUMPTION: constant unmodelled force on the tool [N] (payload / gravity-compensation error).
DEFAULT_DISTURBANCE = 2.0
#: Thesis section 6.2: p_home -> p_desired, 0.254 m along -y.
PATH_LENGTH = 0.254  # [m]

MODES = ("free", "clamping", "collision")
#: PD force bound standing for "no saturation" [N].
_UNLIMITED = 1e12
STOP_MODES = ("hold", "freeze_reference")

#: Names of the simulation state, in order.
STATE_NAMES = (
    "t",  # [s] time since the start of the motion
    "filter_p",  # [m] filter state: p_adm (thesis law), the offset e = p_adm - p_d (tracking)
    "filter_v",  # [m/s] filter state: v_adm (thesis law), e' = v_adm - v_d (tracking)
    "x",  # [m] tool position
    "v",  # [m/s] tool velocity
    "u",  # [N] PD force held for the next plant step (one sample of delay)
    "f_hat",  # [N] estimated external force
    "x_h",  # [m] body-region surface (collision: moves with the body mass; clamping: wall)
    "v_h",  # [m/s] body mass velocity (collision)
    "stop",  # [0/1] latched stop
    "p_hold",  # [m] tool position latched at the stop
    "s_ref",  # [m] reference as last used (frozen after the stop)
    "p_adm",  # [m] admittance reference the PD tracked on the last tick
)
NX = len(STATE_NAMES)
IDX = {name: i for i, name in enumerate(STATE_NAMES)}

#: Names of the parameter vector of the simulation, in order: the admittance law's one-axis
#: matrices (``AxisLaw.entries``: A, B, C, D row-major), then the loop's scalars.
PARAM_NAMES = (
    *(f"adm_{i}" for i in range(AXIS_ENTRIES)),  # the admittance law's discrete matrices
    "Kp",  # [N/m] inner PD stiffness
    "Kd",  # [N s/m] inner PD damping
    "Lam",  # [kg] operational-space mass of the arm along the axis
    "b_arm",  # [N s/m] joint damping seen at the tool
    "k_h",  # [N/m] body-region spring constant (0: no body)
    "inv_m_h",  # [1/kg] 1 / body mass (0: wall-backed, clamping)
    "F_d",  # [N] constant disturbance force on the tool, along +s
    "v_ref",  # [m/s] reference speed
    "L",  # [m] path length
    "T",  # [N] stop threshold
    "stop_on",  # [0/1] stop enabled
    "hold_on",  # [0/1] 1: PD holds the latched tool position after the stop
    "alpha",  # [-] estimator gain * dt
    "dt",  # [s]
    "u_fwd",  # [N] largest PD force along +s the actuators deliver
    "u_back",  # [N] largest along -s
)
NP = len(PARAM_NAMES)


# ----------------------------------------------------------------------------------------------
# Parameters


@dc.dataclass
class LoopParams:
    """Numeric parameters of the reduced loop (one axis). Units in the field comments.

    ``arm_mass`` / ``arm_damping`` None: taken from :func:`arm_axis` at HOME_Q along -y.
    """

    mass: float = VIRTUAL_MASS  # [kg] admittance M (thesis Table 7)
    damping: float = 25.0  # [N s/m] admittance B (thesis section 6.2.3)
    stiffness: float = 150.0  # [N/m] admittance K (thesis section 6.2.3)
    law: str = "thesis"
    kp: float = KP_POSITION  # [N/m]
    kd: float = KD_POSITION  # [N s/m]
    arm_mass: float | None = None  # [kg] Lambda
    arm_damping: float | None = None  # [N s/m]
    human_stiffness: float = 10000.0  # [N/m] k_H (thesis Table 1 neck front CC 10 N/mm)
    human_mass: float | None = 1.2  # [kg] m_H (ISO/TS 15066 Table A.3 neck); None: wall
    disturbance: float = DEFAULT_DISTURBANCE  # [N] along +s (into the body)
    speed: float = SPEED  # [m/s] (thesis section 6.2)
    path_length: float = PATH_LENGTH  # [m]
    stop_threshold: float | None = FORCE_LIMIT  # [N] None: no stop
    stop_mode: str = "hold"
    estimator_gain: float = ESTIMATOR_GAIN  # [1/s]
    dt: float = CONTROL_PERIOD  # [s]
    #: Largest PD force [N] the actuators deliver along +s and -s (force_capacity.py); None:
    #: unlimited. Beyond it the PD force is held there, as the arm's direction-preserving
    #: torque saturation holds the flange force.
    force_capacity: tuple[float, float] | None = None

    def __post_init__(self):
        if self.law not in ADMITTANCE_LAWS:
            raise UnknownNameError("admittance law", self.law, ADMITTANCE_LAWS)
        if self.stop_mode not in STOP_MODES:
            raise UnknownNameError("stop mode", self.stop_mode, STOP_MODES)
        require_positive("mass", self.mass)
        require_positive("damping", self.damping, allow_zero=True)
        require_positive("stiffness", self.stiffness)
        require_positive("kp", self.kp)
        require_positive("kd", self.kd, allow_zero=True)
        require_positive("human_stiffness", self.human_stiffness, allow_zero=True)
        if self.human_mass is not None:
            require_positive("human_mass", self.human_mass)
        require_positive("speed", self.speed, allow_zero=True)
        require_positive("path_length", self.path_length, allow_zero=True)
        if self.stop_threshold is not None:
            require_positive("stop_threshold", self.stop_threshold)
        require_positive("estimator_gain", self.estimator_gain)
        require_in_range("dt", self.dt, lower=0.0, upper=0.1, lower_inclusive=False)
        require_in_range("estimator_gain * dt", self.estimator_gain * self.dt, upper=1.0, lower=0.0)
        if self.arm_mass is None or self.arm_damping is None:
            axis = arm_axis()
            if self.arm_mass is None:
                self.arm_mass = axis.mass
            if self.arm_damping is None:
                self.arm_damping = axis.damping
        require_positive("arm_mass", self.arm_mass)
        require_positive("arm_damping", self.arm_damping, allow_zero=True)
        if self.force_capacity is not None:
            self.force_capacity = tuple(float(f) for f in self.force_capacity)
            for name, f in zip(("forward", "backward"), self.force_capacity, strict=True):
                require_positive(f"force_capacity {name}", f)

    def replace(self, **changes) -> LoopParams:
        """A copy with some fields changed (validated again)."""
        return dc.replace(self, **changes)

    def admittance_law(self) -> AdmittanceLaw:
        """The admittance law of the loop (the same M, B, K on every axis), at ``dt``."""
        return AdmittanceLaw(self.mass, self.damping, self.stiffness, self.law, self.dt)

    def vector(self, mode: str) -> np.ndarray:
        """The parameter vector of the simulation for contact ``mode`` (see :data:`MODES`)."""
        if mode not in MODES:
            raise UnknownNameError("contact mode", mode, MODES)
        k_h = 0.0 if mode == "free" else self.human_stiffness
        inv_m_h = 0.0
        if mode == "collision":
            if self.human_mass is None:
                raise UnknownNameError("contact mode without a body mass", mode, ("clamping",))
            inv_m_h = 1.0 / self.human_mass
        entries = self.admittance_law().axis(1).entries()
        values = dict(
            **{f"adm_{i}": e for i, e in enumerate(entries)},
            Kp=self.kp,
            Kd=self.kd,
            Lam=self.arm_mass,
            b_arm=self.arm_damping,
            k_h=k_h,
            inv_m_h=inv_m_h,
            F_d=self.disturbance,
            v_ref=self.speed,
            L=self.path_length,
            T=0.0 if self.stop_threshold is None else self.stop_threshold,
            stop_on=0.0 if self.stop_threshold is None else 1.0,
            hold_on=1.0 if self.stop_mode == "hold" else 0.0,
            alpha=self.estimator_gain * self.dt,
            u_fwd=_UNLIMITED if self.force_capacity is None else self.force_capacity[0],
            u_back=_UNLIMITED if self.force_capacity is None else self.force_capacity[1],
            dt=self.dt,
        )
        return np.array([values[n] for n in PARAM_NAMES], dtype=float)


# ----------------------------------------------------------------------------------------------
# The discrete loop in CasADi


def step_expr(z, p, linear: bool = False):
    """One 1 ms tick of the loop: every part updates from the same pre-update state."""
    P = {n: p[i] for i, n in enumerate(PARAM_NAMES)}
    S = {n: z[i] for i, n in enumerate(STATE_NAMES)}
    dt = P["dt"]
    t = S["t"]
    if linear:  # reference as an external input handled by the caller: s_ref held in state
        s_cmd = S["s_ref"]
        v_cmd = 0.0
        stopped = 0.0
        f = P["k_h"] * (S["x"] - S["x_h"])
    else:
        stopped = S["stop"]
        s_traj = ca.fmin(ca.fmax(P["v_ref"] * t, 0.0), P["L"])
        v_traj = ca.if_else(ca.logic_and(t >= 0, P["v_ref"] * t < P["L"]), P["v_ref"], 0.0)
        s_cmd = ca.if_else(stopped > 0.5, S["s_ref"], s_traj)
        v_cmd = ca.if_else(stopped > 0.5, 0.0, v_traj)
        f = P["k_h"] * ca.fmax(0.0, S["x"] - S["x_h"])
    f_ext = P["F_d"] - f  # what the momentum observer sees
    # Estimator and monitor.
    f_hat_n = S["f_hat"] + P["alpha"] * (f_ext - S["f_hat"])
    if linear:
        stop_n = 0.0
    else:
        trip = ca.logic_and(P["stop_on"] > 0.5, ca.fabs(S["f_hat"]) > P["T"])
        stop_n = ca.fmax(stopped, ca.if_else(trip, 1.0, 0.0))
    # Admittance filter: the arm's law (thesis: state (p_adm, v_adm); tracking: the offset).
    law = AxisLaw.from_entries([P[f"adm_{i}"] for i in range(AXIS_ENTRIES)])
    filter_x = (S["filter_p"], S["filter_v"])
    filter_u = (s_cmd, v_cmd, S["f_hat"])
    p_adm, v_adm, _ = law.output(filter_x, filter_u)
    filter_p_n, filter_v_n = law.next_state(filter_x, filter_u)
    # Cartesian PD (its output is held for the next plant step) with the latched safe hold.
    holding = 0.0 if linear else P["hold_on"] * stopped
    if linear:
        p_hold_n = S["p_hold"]
        p_hold_now = S["p_hold"]
    else:
        latched = S["p_hold"] > -1e8  # -1e9 marks "not latched"
        p_hold_now = ca.if_else(latched, S["p_hold"], S["x"])  # latch this sample's position
        p_hold_n = ca.if_else(stopped > 0.5, p_hold_now, -1e9)
    u_track = P["Kp"] * (p_adm - S["x"]) + P["Kd"] * (v_adm - S["v"])
    u_hold = P["Kp"] * (p_hold_now - S["x"]) - P["Kd"] * S["v"]
    u_n = (1.0 - holding) * u_track + holding * u_hold
    if not linear:  # the actuators' torque limits (force_capacity); the linear tick has none
        u_n = ca.fmin(ca.fmax(u_n, -P["u_back"]), P["u_fwd"])
    # Plant: semi-implicit Euler, contact force at the start of the step, torque held from k-1.
    v_n = S["v"] + dt * (S["u"] + P["F_d"] - f - P["b_arm"] * S["v"]) / P["Lam"]
    x_n = S["x"] + dt * v_n
    # Body mass (collision: free; clamping: inv_m_h = 0 keeps the surface on the wall).
    v_h_n = S["v_h"] + dt * P["inv_m_h"] * f
    x_h_n = S["x_h"] + dt * v_h_n
    return ca.vertcat(
        t + dt,
        filter_p_n,
        filter_v_n,
        x_n,
        v_n,
        u_n,
        f_hat_n,
        x_h_n,
        v_h_n,
        stop_n,
        p_hold_n,
        s_cmd,
        p_adm,
    )


@functools.cache
def step_function() -> ca.Function:
    """The tick as a CasADi Function ``step(z[NX], p[NP]) -> z_next[NX]`` (built once)."""
    z = ca.SX.sym("z", NX)
    p = ca.SX.sym("p", NP)
    return ca.Function("step", [z, p], [step_expr(z, p)], ["z", "p"], ["z_next"])


@functools.cache
def simulator(num_steps: int) -> ca.Function:
    """``sim(z0, p) -> Z`` (NX x num_steps: the states after each tick), built once per length.

    The tick is rolled with ``mapaccum`` (a loop in CasADi's virtual machine, not unrolled).
    """
    step = step_function()
    acc = step.mapaccum("roll", int(num_steps))
    z0 = ca.MX.sym("z0", NX)
    p = ca.MX.sym("p", NP)
    Z = acc(z0, ca.repmat(p, 1, int(num_steps)))
    return ca.Function(f"sim_{num_steps}", [z0, p], [Z], ["z0", "p"], ["Z"])


# ----------------------------------------------------------------------------------------------
# Simulation


def equilibrium_state(params: LoopParams, mode: str, contact_position: float) -> np.ndarray:
    """The rest state at the start of the path (reference at s = 0), closed form.

    Clamping: f0 = clamping_force(-s_c, ...) if positive (the body may already be pressed when
    it touches the start). Collision and free: no contact at rest (the body surface at
    ``contact_position`` > tool position is checked by the caller).
    """
    K, Kp, F_d = params.stiffness, params.kp, params.disturbance
    f0 = 0.0
    if mode == "clamping":
        f0 = max(
            0.0,
            clamping_force(-contact_position, K, params.human_stiffness, Kp, F_d),
        )
    f_hat = F_d - f0
    p_adm = f_hat / K  # at s = 0 the offset of the tracking law is p_adm too
    x = p_adm + f_hat / Kp
    z = np.zeros(NX)
    z[IDX["filter_p"]] = p_adm
    z[IDX["p_adm"]] = p_adm
    z[IDX["x"]] = x
    z[IDX["u"]] = -f_hat
    z[IDX["f_hat"]] = f_hat
    z[IDX["x_h"]] = contact_position if mode != "free" else 1e9
    z[IDX["p_hold"]] = -1e9
    return z


@dc.dataclass
class Trajectory:
    """A simulated run. Arrays are per tick (index 0 = initial state)."""

    time: np.ndarray  # [s]
    states: np.ndarray  # (N+1, NX), columns STATE_NAMES
    force: np.ndarray  # [N] contact force on the body
    mode: str

    def column(self, name: str) -> np.ndarray:
        return self.states[:, IDX[name]]

    @property
    def peak_force(self) -> float:
        """Largest contact force on the body [N]."""
        return float(self.force.max()) if self.force.size else 0.0

    @property
    def stopped(self) -> bool:
        return bool(self.states[-1, IDX["stop"]] > 0.5)


def horizon_steps(params: LoopParams, settle: float = 2.0) -> int:
    """Ticks covering the motion plus ``settle`` [s], rounded up to a multiple of 500."""
    t = (params.path_length / params.speed if params.speed > 0 else 0.0) + settle
    n = int(math.ceil(t / params.dt / 500.0)) * 500
    return max(n, 500)


def simulate(
    params: LoopParams,
    mode: str = "free",
    contact_position: float | None = None,
    num_steps: int | None = None,
    z0: np.ndarray | None = None,
) -> Trajectory:
    """Run the reduced loop along the path.

    Args:
        params: loop parameters.
        mode: ``free``, ``clamping`` or ``collision``.
        contact_position: body surface position s_c [m] along the path (needed for contact
            modes).
        num_steps: ticks to run; :func:`horizon_steps` by default.
        z0: initial state (NX); the closed-form rest state at s = 0 by default.
    """
    if mode not in MODES:
        raise UnknownNameError("contact mode", mode, MODES)
    if mode != "free" and contact_position is None:
        raise UnknownNameError("contact_position for mode", mode, ("free",))
    s_c = 0.0 if contact_position is None else float(contact_position)
    n = horizon_steps(params) if num_steps is None else int(num_steps)
    require_positive("num_steps", n)
    if z0 is None:
        z0 = equilibrium_state(params, mode, s_c)
    z0 = require_vector("z0", z0, NX)
    if mode == "collision" and z0[IDX["x"]] > z0[IDX["x_h"]]:
        raise ParameterError(
            f"contact_position must be ahead of the tool at rest ({z0[IDX['x']]:.6g} m) in "
            f"collision mode; got {z0[IDX['x_h']]:.6g}"
        )
    Z = np.array(simulator(n)(z0, params.vector(mode)))
    states = np.vstack([z0[None, :], Z.T])
    if mode == "free":
        force = np.zeros(states.shape[0])
    else:
        force = params.human_stiffness * np.maximum(
            0.0, states[:, IDX["x"]] - states[:, IDX["x_h"]]
        )
    time = np.arange(states.shape[0]) * params.dt
    return Trajectory(time, states, force, mode)
