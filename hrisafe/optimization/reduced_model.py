"""A reduced, per-axis model of the admittance-controlled Gen3 in contact with a body region.

The model keeps, along one Cartesian axis (the motion axis of the task), every element of the
1 kHz loop that sets the contact force and the position error, and nothing else:

* the **admittance filter** (virtual mass M [kg], damping B [N s/m], stiffness K [N/m]) in the
  semi-implicit Euler form the arm runs (thesis eqs. 5.4-5.6 and the code of section 5.4.5):
  ``a = (F_hat - B (v_adm - c v_d) - K (p_adm - p_d)) / M;  v_adm += a dt;  p_adm += v_adm dt``
  with ``c = 0`` for the ``thesis`` law (damping on the absolute admittance velocity) and
  ``c = 1`` for the ``tracking`` law (eq. 6.1 with a_d = 0: the filter has no acceleration
  input, and the straight line at constant speed has a_d = 0 except at its two corners);
* the **tool**: the arm's operational-space mass Lambda [kg] along the axis,
  ``Lambda_u = 1 / (u^T J_v M(q)^-1 J_v^T u)``, computed from the Drake plant (M(q) includes
  the reflected rotor inertia of :class:`hrisafe.models.gen3.ActuatorModel`), and the joint
  viscous damping D seen at the tool, ``b_u = Lambda_u^2 u^T J_v M^-1 D M^-1 J_v^T u`` [N s/m]
  (the task-space projection of -D qdot for a motion qdot = M^-1 J^T Lambda xdot);
* the **inner Cartesian PD** (Kp 1800 N/m, Kd = 1.6 sqrt(Kp) = 67.9 N s/m, thesis section 6 and
  eq. 5.9) with **one sample of delay**: the force applied during the plant step k was computed
  from the state sampled at step k-1 (as ``CartesianPdController`` does);
* the **plant step** as Drake's discrete plant integrates free motion (semi-implicit Euler:
  ``v += dt (u + F_d - f - b_u v) / Lambda;  x += v dt``), the contact force f evaluated at the
  start of the step;
* the **body region** (ISO/TS 15066 Annex A two-body model): ``clamping`` = a spring k_H
  backed by a rigid wall at the contact position s_c, ``f = k_H max(0, x - s_c)``;
  ``collision`` = a free mass m_H behind the spring k_H, ``f = k_H max(0, x - x_H)``;
* the **force estimator** (generalised-momentum observer of bandwidth g = 200 1/s,
  ``EstimatorConfig.gain``) as a first-order discrete lag ``F_hat += g dt (F_ext - F_hat)`` of
  the total unmodelled force ``F_ext = F_d - f`` (the observer cannot tell a payload or
  gravity-compensation error F_d from a person);
* the **safety stop**: latched when ``|F_hat| > T`` (``ContactSafetyMonitor``); the reference
  freezes, and in the default ``hold`` mode the PD latches the tool position of that sample with
  zero desired velocity (``CartesianPdController``'s safe hold). Detection delay: the
  estimator's lag 1/g (a ramp is seen 1/(g dt) samples late) plus one sample for the monitor's
  latch, one for the controller, one for the torque hold;
* a **constant disturbance** F_d [N] on the tool (payload or gravity-compensation error).
  ASSUMPTION: 2 N by default (:data:`DEFAULT_DISTURBANCE`), about 0.2 kg of unmodelled payload;
  no source gives the Gen3's gravity-compensation error.

Coordinates: s [m] is the distance along the motion direction from the start of the path, so
the reference runs from 0 to L at speed v, a positive force pushes the tool forward, and the
person (surface at s_c) pushes back with -f.

Closed forms (derived here, tested against the discrete simulation):

* Free-motion steady error under F_d (series springs). At rest, the estimator reads F_hat = F_d;
  the filter settles where ``K (p_adm - p_d) = F_d``; the PD holds the tool where
  ``Kp (p_adm - x) + F_d = 0`` i.e. ``x - p_adm = F_d / Kp``. The two offsets add like two
  springs in series carrying the same force: ``e = x - p_d = F_d (1/K + 1/Kp)``.
* Ramp lag of the thesis law: at constant reference speed v, a = 0 and v_adm = v, so
  ``K (p_d - p_adm) = B v``: the reference lags by ``B v / K``. The tool lags the filter by a
  further ``b_u v / Kp`` (the PD must push against the joint damping). The tracking law has no
  B-lag (B multiplies v_adm - v_d = 0).
* Quasi-static clamping force, reference a depth delta = p_d - s_c past the contact (F_d = 0):
  filter, PD and body are three springs in series carrying f:
  ``f = delta / (1/K + 1/Kp + 1/k_H)``; with F_d: ``f = (delta + F_d (1/K + 1/Kp)) / c_total``.
* Admittance filter: ``omega_n = sqrt(K / M)`` [rad/s], ``zeta = B / (2 sqrt(K M))``.
* Two-body transient peak (free tool of mass m_R at speed v hitting a free body mass m_H behind
  k_H): energy balance ``1/2 mu v^2 = f^2 / (2 k_H)`` with ``mu = (1/m_H + 1/m_R)^-1``, so
  ``f_peak = v sqrt(mu k_H)`` (ISO/TS 15066 Annex A, eq. A.5 rearranged).

Each CasADi :class:`casadi.Function` is built once (per horizon length) and re-evaluated with
numeric parameters.
"""

from __future__ import annotations

import dataclasses as dc
import functools
import math

import casadi as ca
import numpy as np

from hrisafe.errors import (
    ParameterError,
    UnknownNameError,
    require_in_range,
    require_positive,
    require_vector,
)
from hrisafe.thesis.constants import (
    ADMITTANCE_LAWS,
    FORCE_LIMIT,
    KD_POSITION_FACTOR,
    KP_POSITION,
    SPEED,
    TIME_STEP,
    VIRTUAL_MASS,
)

#: Inner Cartesian PD damping (the thesis, eq. 5.9: kd = 1.6 sqrt(kp)).
KD_POSITION = KD_POSITION_FACTOR * math.sqrt(KP_POSITION)  # [N s/m] = 67.88
#: Generalised-momentum observer bandwidth [1/s] (hrisafe.config.EstimatorConfig.gain).
ESTIMATOR_GAIN = 200.0
#: ASSUMPTION: constant unmodelled force on the tool [N] (payload / gravity-compensation error).
DEFAULT_DISTURBANCE = 2.0
#: Thesis section 6.2: p_home -> p_desired, 0.254 m along -y.
PATH_LENGTH = 0.254  # [m]

MODES = ("free", "clamping", "collision")
STOP_MODES = ("hold", "freeze_reference")

#: Names of the simulation state, in order.
STATE_NAMES = (
    "t",  # [s] time since the start of the motion
    "p_adm",  # [m] admittance position
    "v_adm",  # [m/s] admittance velocity
    "x",  # [m] tool position
    "v",  # [m/s] tool velocity
    "u",  # [N] PD force held for the next plant step (one sample of delay)
    "f_hat",  # [N] estimated external force
    "x_h",  # [m] body-region surface (collision: moves with the body mass; clamping: wall)
    "v_h",  # [m/s] body mass velocity (collision)
    "stop",  # [0/1] latched stop
    "p_hold",  # [m] tool position latched at the stop
    "s_ref",  # [m] reference as last used (frozen after the stop)
)
NX = len(STATE_NAMES)
IDX = {name: i for i, name in enumerate(STATE_NAMES)}

#: Names of the parameter vector of the simulation, in order.
PARAM_NAMES = (
    "M",  # [kg] admittance virtual mass
    "B",  # [N s/m] admittance damping
    "K",  # [N/m] admittance stiffness
    "c_track",  # [-] 0: thesis law, 1: tracking law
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
)
NP = len(PARAM_NAMES)


# ----------------------------------------------------------------------------------------------
# The arm along one axis (Drake)


@dc.dataclass(frozen=True)
class ArmAxis:
    """The Gen3 seen at its flange along one unit direction.

    Attributes:
        direction: unit vector u in the world frame [-].
        mass: operational-space mass Lambda_u = 1/(u^T J_v M^-1 J_v^T u) [kg].
        damping: joint viscous damping seen at the flange along u in a steady motion [N s/m]:
            the flange moves at constant velocity along u with its orientation held (the
            controller holds it), and the joints take the least-dissipation velocities that do
            it, min qd^T D qd subject to J qd = [0; u] (J the 6x7 spatial Jacobian, D the joint
            damping): b = [0; u]^T (J D^-1 J^T)^-1 [0; u]. This is the force the PD must supply
            per unit speed, so the ramp lag is b v / Kp. (The inertia-weighted projection
            Lambda^2 u^T J_v M^-1 D M^-1 J_v^T u, which the first version used, describes an
            impulse, not a steady motion: 8.8 against 34.7 N s/m along -y at home; Drake's
            ramp lag follows the steady value.) The null-space term adds damping only to self-
            motion, which the constraint rules out, so it does not enter.
        q: the configuration [rad].
    """

    direction: tuple[float, float, float]
    mass: float  # [kg]
    damping: float  # [N s/m]
    q: tuple[float, ...]


def arm_axis(direction=(0.0, -1.0, 0.0), q=None, actuator=None) -> ArmAxis:
    """Operational-space mass and damping of the Gen3's ``end_effector`` along ``direction``.

    Computed from :func:`hrisafe.models.gen3.make_gen3_plant` (reflected rotor inertia in the
    mass matrix, joint damping from the same :class:`ActuatorModel`), at ``HOME_Q`` by default.

    Args:
        direction: a non-zero 3-vector; normalised here. Default -y, the thesis task's motion.
        q: joint positions [rad] (7); ``HOME_Q`` if None.
        actuator: an ``ActuatorModel``; the default one if None.
    """
    u = require_vector("direction", direction, 3)
    norm = float(np.linalg.norm(u))
    require_positive("|direction|", norm)
    key_q = None if q is None else tuple(float(v) for v in require_vector("q", q, 7))
    if actuator is None:
        return _arm_axis_cached(tuple(u / norm), key_q)
    return _arm_axis(u / norm, key_q, actuator)


@functools.lru_cache(maxsize=32)
def _arm_axis_cached(u: tuple, q: tuple | None) -> ArmAxis:
    return _arm_axis(np.asarray(u), q, None)


def _arm_axis(u: np.ndarray, q: tuple | None, actuator) -> ArmAxis:
    from pydrake.multibody.tree import JacobianWrtVariable

    from hrisafe.models.gen3 import HOME_Q, ActuatorModel, make_gen3_plant

    actuator = ActuatorModel() if actuator is None else actuator
    plant, gen3 = make_gen3_plant(actuator)
    ctx = plant.CreateDefaultContext()
    qv = HOME_Q if q is None else np.asarray(q)
    plant.SetPositions(ctx, qv)
    M = plant.CalcMassMatrix(ctx)  # includes gear_ratio^2 * rotor_inertia on the diagonal
    J = plant.CalcJacobianTranslationalVelocity(
        ctx,
        JacobianWrtVariable.kV,
        gen3.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    Minv_Jt_u = np.linalg.solve(M, J.T @ u)
    lam = 1.0 / float(u @ J @ Minv_Jt_u)
    J6 = plant.CalcJacobianSpatialVelocity(
        ctx,
        JacobianWrtVariable.kV,
        gen3.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    damping = steady_damping(J6, np.asarray(actuator.joint_damping), u)
    return ArmAxis(tuple(float(c) for c in u), lam, damping, tuple(float(c) for c in qv))


def steady_damping(J6: np.ndarray, joint_damping: np.ndarray, u: np.ndarray) -> float:
    """Least viscous force per unit speed to move the flange along u with orientation held.

    Solves min qd^T D qd subject to J6 qd = [0; u] through its KKT system (valid when some joint
    dampings are zero, where (J D^-1 J^T)^-1 is not defined): the multiplier is the flange
    wrench, and b = [0; u] . wrench [N s/m].

    Args:
        J6: 6x7 spatial-velocity Jacobian of the flange ([w; v] rows) [-, m].
        joint_damping: viscous damping per joint (7) [N m s/rad], >= 0.
        u: unit direction (3).
    """
    if not np.any(joint_damping > 0.0):
        return 0.0
    n = J6.shape[1]
    e = np.concatenate([np.zeros(3), u])
    kkt = np.zeros((n + 6, n + 6))
    kkt[:n, :n] = np.diag(joint_damping)  # D qd - J^T w = 0
    kkt[:n, n:] = -J6.T
    kkt[n:, :n] = J6  # J qd = e
    sol = np.linalg.lstsq(kkt, np.concatenate([np.zeros(n), e]), rcond=None)[0]
    return float(e @ sol[n:])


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
    dt: float = TIME_STEP  # [s]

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

    def replace(self, **changes) -> LoopParams:
        """A copy with some fields changed (validated again)."""
        return dc.replace(self, **changes)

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
        values = dict(
            M=self.mass,
            B=self.damping,
            K=self.stiffness,
            c_track=1.0 if self.law == "tracking" else 0.0,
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
            dt=self.dt,
        )
        return np.array([values[n] for n in PARAM_NAMES], dtype=float)


# ----------------------------------------------------------------------------------------------
# Closed forms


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


def reduced_mass(m_h, m_r):
    """Two-body reduced mass (1/m_H + 1/m_R)^-1 [kg] (ISO/TS 15066 Annex A)."""
    return 1.0 / (1.0 / m_h + 1.0 / m_r)


def transient_peak(speed, m_h, m_r, human_stiffness):
    """Two-body transient peak force v sqrt(mu k_H) [N] (ISO/TS 15066 Annex A)."""
    return speed * (reduced_mass(m_h, m_r) * human_stiffness) ** 0.5


def detection_delay(estimator_gain=ESTIMATOR_GAIN, dt=TIME_STEP) -> float:
    """Time [s] from a ramping contact force crossing the threshold to the held stop torque.

    The first-order lag sees a ramp 1/(g dt) samples late (= 1/g); the monitor latches one
    sample later, the controller acts on the next sample, and its torque is applied one sample
    after that.
    """
    return 1.0 / estimator_gain + 3.0 * dt


# ----------------------------------------------------------------------------------------------
# The discrete loop in CasADi


def _step_expr(z, p, linear: bool = False):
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
    # Admittance filter (semi-implicit Euler).
    acc = (
        S["f_hat"] - P["B"] * (S["v_adm"] - P["c_track"] * v_cmd) - P["K"] * (S["p_adm"] - s_cmd)
    ) / P["M"]
    v_adm_n = S["v_adm"] + dt * acc
    p_adm_n = S["p_adm"] + dt * v_adm_n
    # Cartesian PD (its output is held for the next plant step) with the latched safe hold.
    holding = 0.0 if linear else P["hold_on"] * stopped
    if linear:
        p_hold_n = S["p_hold"]
        p_hold_now = S["p_hold"]
    else:
        latched = S["p_hold"] > -1e8  # -1e9 marks "not latched"
        p_hold_now = ca.if_else(latched, S["p_hold"], S["x"])  # latch this sample's position
        p_hold_n = ca.if_else(stopped > 0.5, p_hold_now, -1e9)
    u_track = P["Kp"] * (S["p_adm"] - S["x"]) + P["Kd"] * (S["v_adm"] - S["v"])
    u_hold = P["Kp"] * (p_hold_now - S["x"]) - P["Kd"] * S["v"]
    u_n = (1.0 - holding) * u_track + holding * u_hold
    # Plant: semi-implicit Euler, contact force at the start of the step, torque held from k-1.
    v_n = S["v"] + dt * (S["u"] + P["F_d"] - f - P["b_arm"] * S["v"]) / P["Lam"]
    x_n = S["x"] + dt * v_n
    # Body mass (collision: free; clamping: inv_m_h = 0 keeps the surface on the wall).
    v_h_n = S["v_h"] + dt * P["inv_m_h"] * f
    x_h_n = S["x_h"] + dt * v_h_n
    return ca.vertcat(
        t + dt,
        p_adm_n,
        v_adm_n,
        x_n,
        v_n,
        u_n,
        f_hat_n,
        x_h_n,
        v_h_n,
        stop_n,
        p_hold_n,
        s_cmd,
    )


@functools.cache
def step_function() -> ca.Function:
    """The tick as a CasADi Function ``step(z[12], p[18]) -> z_next[12]`` (built once)."""
    z = ca.SX.sym("z", NX)
    p = ca.SX.sym("p", NP)
    return ca.Function("step", [z, p], [_step_expr(z, p)], ["z", "p"], ["z_next"])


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


@functools.cache
def _linear_matrices_function() -> ca.Function:
    """``(p, k_h) -> (A, Bs)``: Jacobians of the contact-engaged, stop-free tick (6 states)."""
    z = ca.SX.sym("z", NX)
    p = ca.SX.sym("p", NP)
    k = ca.SX.sym("k")
    p_k = ca.vertcat(p[: PARAM_NAMES.index("k_h")], k, p[PARAM_NAMES.index("k_h") + 1 :])
    zn = _step_expr(z, p_k, linear=True)
    keep = [IDX[n] for n in LINEAR_STATES]
    zs = ca.vertcat(*[z[i] for i in keep])
    zns = ca.vertcat(*[zn[i] for i in keep])
    A = ca.jacobian(zns, zs)
    Bs = ca.jacobian(zns, z[IDX["s_ref"]])  # reference position input
    A = ca.substitute(A, z, ca.DM.zeros(NX))
    Bs = ca.substitute(Bs, z, ca.DM.zeros(NX))
    return ca.Function("linear_tick", [p, k], [A, Bs], ["p", "k_h"], ["A", "B"])


#: State of the linear interaction loop (clamping against a wall, contact engaged, no stop).
LINEAR_STATES = ("p_adm", "v_adm", "x", "v", "u", "f_hat")


def interaction_matrices(params: LoopParams, human_stiffness: float):
    """Discrete closed-loop matrices of the interaction loop at body stiffness k [N/m].

    States :data:`LINEAR_STATES` (the body is a wall-backed spring, contact engaged, stop off);
    ``z+ = A(k) z + B s_ref``. ``A(k)`` is affine in k: ``A(k) = A(0) + k (A(1) - A(0))``.

    Returns:
        (A (6x6), B (6x1)) as numpy arrays.
    """
    require_positive("human_stiffness", human_stiffness, allow_zero=True)
    A, B = _linear_matrices_function()(params.vector("clamping"), float(human_stiffness))
    return np.array(A), np.array(B)


def admittance_port_matrices(params: LoopParams):
    """The admittance filter alone as the discrete port F -> v_adm (reference fixed at 0).

    State (p_adm, v_adm); input F_hat [N]; output y_k = v_adm,k+1 [m/s], the velocity with
    which the filter moves during the step the force acts over (the work of F_k over the step is
    exactly F_k (p_k+1 - p_k) = F_k y_k dt, so this output gives the discrete power pairing).

    Returns:
        (A 2x2, B 2x1, C 1x2, D 1x1) numpy arrays.
    """
    M, B, K, dt = params.mass, params.damping, params.stiffness, params.dt
    # v+ = v + dt/M (F - B v - K p);  p+ = p + dt v+
    Av = np.array([[-dt * K / M, 1.0 - dt * B / M]])
    Bv = np.array([[dt / M]])
    A = np.vstack([np.array([[1.0, 0.0]]) + dt * Av, Av])
    Bm = np.vstack([dt * Bv, Bv])
    C, D = Av, Bv  # y = v_adm,k+1
    return A, Bm, C, D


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
    p_adm = f_hat / K
    x = p_adm + f_hat / Kp
    z = np.zeros(NX)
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
