"""The gain-design problem made numeric: its NLP, the problem of a request, a gain set evaluated.

:func:`nlp` is the IPOPT problem over w = ln(K, B, M, v) built once from the smooth closed forms
of the reduced model (:func:`surrogates`; the problem is stated in
:mod:`hrisafe.optimization.design.gain_design`); :func:`make_problem` turns a :class:`DesignSpec`
into
a :class:`DesignProblem` (its reduced loop, limits and box bounds); :func:`evaluate` checks one
gain set on the discrete reduced model.
"""

from __future__ import annotations

import dataclasses as dc
import functools
import math

import casadi as ca
import numpy as np

from hrisafe.analysis.iso15066 import pressure_limited_force
from hrisafe.formatting import fmt
from hrisafe.models.body_regions import load_region
from hrisafe.models.gen3 import TOOL_TIP_RADIUS
from hrisafe.optimization import protective_layers as pl
from hrisafe.optimization.design.design_spec import NOMINAL_MIN_THRESHOLD, DesignSpec, require_spec
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.optimization.model import stiffness_boundary as sb
from hrisafe.optimization.model.force_capacity import force_capacity
from hrisafe.optimization.model.robust_bounds import RobustBounds, robust_bounds

NLP_PARAMS = (
    "Kp",
    "Lam",
    "b_arm",
    "k_h",
    "m_h",
    "F_d",
    "L",
    "s_clamp",
    "c_thesis",
    "rely",
    "T_use",
    "tau",
    "off_clamp",
    "fac_coll",
    "lim_clamp",
    "lim_coll",
    "zeta_min",
    "zeta_max",
    "u_m0",  # the stiffness bound's table: u_M = (ln M - u_m0) u_m_scale, likewise for B
    "u_m_scale",
    "u_b0",
    "u_b_scale",
    "time_weight",
    "reg",
    "max_err",
    "comply",  # 1: the compliance layer is required (the no-stop clamping bound below)
    "off_end",  # [N] the discrete model's offset on the no-stop clamping force
    "e_est",  # [N] how far the estimate may read low (worst world): the filter yields less
)


#: Length of the stiffness bound's table at the end of the parameter vector.
NUM_TABLE = 2 * sb.NUM_MASSES * sb.NUM_DAMPINGS

# ----------------------------------------------------------------------------------------------
# The NLP (built once)


@functools.cache
def _k_limit_interpolant() -> ca.Function:
    """ln K(u_M, u_B) from a table passed as a parameter (bilinear, column-major values)."""
    grid = [np.linspace(0.0, 1.0, sb.NUM_MASSES), np.linspace(0.0, 1.0, sb.NUM_DAMPINGS)]
    return ca.interpolant("k_limit", "linear", [list(g) for g in grid])


def surrogates(w, P):
    """Closed forms of the objective and constraints in the log variables w = ln(K, B, M, v)."""
    K, B, M, v = (ca.exp(w[i]) for i in range(4))
    p = {n: P[i] for i, n in enumerate(NLP_PARAMS)}
    n_table = NUM_TABLE // 2
    table_low = P[len(NLP_PARAMS) : len(NLP_PARAMS) + n_table]
    table_high = P[len(NLP_PARAMS) + n_table :]
    c_ctrl = 1.0 / K + 1.0 / p["Kp"]
    c_tot = c_ctrl + 1.0 / p["k_h"]
    rate = v / c_tot  # [N/s] quasi-static rise of the clamping force
    f_stop = p["T_use"] + p["F_d"] + rate * p["tau"]
    f_end = (p["L"] - p["s_clamp"] + p["F_d"] * c_ctrl) / c_tot
    clamp = p["rely"] * f_stop + (1.0 - p["rely"]) * f_end
    # The compliance layer: the stop failed, the estimate reading e_est low, so the filter
    # yields e_est / K less (closed_forms.compliance_force).
    f_comply = f_end + p["e_est"] / (K * c_tot)
    mu = 1.0 / (1.0 / p["m_h"] + 1.0 / p["Lam"])
    coll = p["fac_coll"] * v * ca.sqrt(mu * p["k_h"])
    zeta = B / (2.0 * ca.sqrt(K * M))
    err = p["F_d"] * c_ctrl + p["c_thesis"] * B * v / K + p["b_arm"] * v / p["Kp"]
    obj = err + p["time_weight"] * p["L"] / v + p["reg"] * (ca.log(zeta)) ** 2
    u = ca.vertcat((w[2] - p["u_m0"]) * p["u_m_scale"], (w[1] - p["u_b0"]) * p["u_b_scale"])
    log_k_low = _k_limit_interpolant()(u, table_low)
    log_k_high = _k_limit_interpolant()(u, table_high)
    g = ca.vertcat(
        clamp + p["off_clamp"] - p["lim_clamp"],  # <= 0
        coll - p["lim_coll"],  # <= 0
        zeta - p["zeta_min"],  # >= 0
        p["zeta_max"] - zeta,  # >= 0
        w[0] - log_k_low,  # >= 0: K within the coupled loop's robustly stable interval
        log_k_high - w[0],  # >= 0
        p["max_err"] - err,  # >= 0 (the error stays within what the request admits)
        p["comply"] * (p["lim_clamp"] - p["off_end"] - f_comply),  # >= 0: compliance layer
    )
    return obj, g, err, clamp, coll, f_end


@functools.cache
def nlp(verbose: bool = False):
    w = ca.SX.sym("w", 4)
    P = ca.SX.sym("P", len(NLP_PARAMS) + NUM_TABLE)
    obj, g, err, clamp, coll, f_end = surrogates(w, P)
    solver = ca.nlpsol(
        "gain_design",
        "ipopt",
        {"x": w, "p": P, "f": 1e3 * obj, "g": g},  # objective in mm for IPOPT's scaling
        {
            "ipopt.print_level": 5 if verbose else 0,
            "ipopt.sb": "yes",
            "print_time": verbose,
            "ipopt.tol": 1e-10,
            "ipopt.max_iter": 200,
        },
    )
    parts = ca.Function(
        "parts",
        [w, P],
        [err, clamp, coll, g, f_end],
        ["w", "P"],
        ["err", "clamp", "coll", "g", "clamp_end"],
    )
    return solver, parts


LBG = np.array([-np.inf, -np.inf, 0.0, 0.0, 0.0, 0.0, 0.0])
UBG = np.array([0.0, 0.0, np.inf, np.inf, np.inf, np.inf, np.inf])
#: The compliance layer's row, last in g (>= 0).
LBG = np.append(LBG, 0.0)
UBG = np.append(UBG, np.inf)


# ----------------------------------------------------------------------------------------------
# Problem set-up


@dc.dataclass
class DesignProblem:
    """A :class:`DesignSpec` made numeric: its reduced loop, limits [N] and box bounds.

    With an uncertainty set, ``loop`` is its worst world for the forces (the region's stiffness
    and mass at the top of their bands) and ``robust`` holds the set's bounds on the estimate.
    """

    spec: DesignSpec
    loop: rm.LoopParams
    lim_clamp: float  # [N]
    lim_coll: float  # [N]
    bounds: dict[str, tuple[float, float]]
    notes: list[str]
    boundary: sb.StiffnessBoundary  # stable K(M, B) of the coupled loop (filled where needed)
    robust: RobustBounds | None = None
    limit_sources: dict[str, str] = dc.field(default_factory=dict)  # kind -> why it is lower
    #: [N] cap on the PD's translational force (None: no cap, ``single_layer``)
    force_cap: float | None = None
    #: the compliance layer's constraint is imposed (None: unless ``single_layer``)
    compliance_required: bool | None = None

    @property
    def needs_stop(self) -> bool:
        """The stop layer is part of the design (``rely_on_stop``)."""
        return bool(self.spec.rely_on_stop)

    @property
    def needs_compliance(self) -> bool:
        """The compliance layer must hold the limit alone (not ``single_layer``)."""
        if self.compliance_required is not None:
            return self.compliance_required
        return not self.spec.single_layer

    @property
    def compliance_estimate_error(self) -> float:
        """How far the estimate may read low in a quasi-static clamp [N]: the worst world's bias
        along the task axis (its noise averages out through the filter's slow compliance)."""
        return 0.0 if self.robust is None else float(self.robust.bias_axis)

    @property
    def over_travel(self) -> float:
        """How far the reference runs past the contact in clamping [m]: L - s_c."""
        return float(self.loop.path_length - self.spec.clamp_position)

    @property
    def capacity(self) -> float:
        """The actuators' largest PD force along the motion [N] (inf: unlimited)."""
        cap = self.loop.force_capacity
        return float("inf") if cap is None else float(cap[0])

    def reachable_threshold(self) -> float:
        """Highest stop threshold a press reaches [N] (:mod:`protective_layers`)."""
        return pl.reachable_threshold(self.force_cap, self.capacity, self.robust)

    def capped_loop(self, loop: rm.LoopParams) -> rm.LoopParams:
        """``loop`` with its PD force saturating at min(the actuators' capacity, the cap)."""
        if self.force_cap is None:
            return loop
        cap = loop.force_capacity or (math.inf, math.inf)
        return loop.replace(force_capacity=tuple(min(c, self.force_cap) for c in cap))

    @property
    def max_error(self) -> float:
        """Largest admissible worst position error [m] (the path's length unless asked)."""
        return self.loop.path_length if self.spec.max_error is None else self.spec.max_error

    def stop_floor(self, peak_acceleration: float = 0.0) -> float:
        """Lowest admissible stop threshold [N] at a free-motion peak acceleration [m/s^2]."""
        if self.spec.min_stop_threshold is not None:
            floor = self.spec.min_stop_threshold
        elif self.robust is None:
            floor = NOMINAL_MIN_THRESHOLD
        else:
            floor = 0.0
        if self.robust is not None:
            floor = max(floor, self.robust.floor_at(peak_acceleration))
        return float(floor)

    def clamping_rate(self, K: float, v: float) -> float:
        """Quasi-static rise of the clamping force [N/s]: v / (1/K + 1/Kp + 1/k_H)."""
        lp = self.loop
        return float(v / (1.0 / K + 1.0 / lp.kp + 1.0 / lp.human_stiffness))

    def robust_overshoot(self, K: float, v: float) -> float:
        """How far the worst world's stop lets the peak pass the nominal estimate's [N]."""
        return 0.0 if self.robust is None else self.robust.overshoot(self.clamping_rate(K, v))

    def nlp_params(
        self,
        off_clamp: float,
        fac_coll: float,
        t_use: float,
        margin: float,
        stop_branch: bool,
        off_end: float = 0.0,
    ):
        lp = self.loop
        values = dict(
            Kp=lp.kp,
            Lam=lp.arm_mass,
            b_arm=lp.arm_damping,
            k_h=lp.human_stiffness,
            m_h=lp.human_mass,
            F_d=abs(lp.disturbance),
            L=lp.path_length,
            s_clamp=self.spec.clamp_position,
            c_thesis=1.0 if lp.law == "thesis" else 0.0,
            rely=1.0 if stop_branch else 0.0,
            T_use=t_use,
            tau=cf.detection_delay(lp.estimator_gain, lp.dt),
            off_clamp=off_clamp,
            fac_coll=fac_coll,
            lim_clamp=self.lim_clamp * (1.0 - margin),
            lim_coll=self.lim_coll * (1.0 - margin),
            zeta_min=self.spec.zeta_bounds[0],
            zeta_max=self.spec.zeta_bounds[1],
            **self._table_coordinates(),
            time_weight=self.spec.time_weight,
            reg=1e-7 if lp.law == "tracking" else 1e-9,
            max_err=self.max_error,
            comply=1.0 if self.needs_compliance else 0.0,
            off_end=off_end,
            e_est=self.compliance_estimate_error,
        )
        scalars = np.array([values[n] for n in NLP_PARAMS])
        low, high = self.boundary.tables()
        return np.concatenate([scalars, low.ravel(order="F"), high.ravel(order="F")])

    def _table_coordinates(self) -> dict[str, float]:
        """Offsets and scales mapping ln M, ln B to the table's unit grid (0 scale: one M)."""
        out = {}
        for key, grid in (("m", self.boundary.masses), ("b", self.boundary.dampings)):
            span = math.log(grid[-1] / grid[0])
            out[f"u_{key}0"] = math.log(grid[0])
            out[f"u_{key}_scale"] = 0.0 if span == 0.0 else 1.0 / span
        return out


def _region_limits(spec: DesignSpec, notes: list[str]):
    """(quasi-static limit [N], transient limit [N], k_H [N/m], m_H [kg]) of the spec's region."""
    r = load_region(spec.region, spec.table)
    transient = r.transient_force
    if transient is None:
        transient = r.quasi_static_force
        notes.append(
            f"{spec.table} gives no transient limit for {spec.region!r} (transient contact not "
            f"permitted); the collision case uses the quasi-static limit {transient:g} N"
        )
    return r.quasi_static_force, transient, r.spring_constant, r.effective_mass


def _pressure_capped(spec: DesignSpec, lim_clamp: float, lim_coll: float, sources: dict):
    """The force limits lowered to where the tool pressure reaches the region's limits.

    The pressure under the tool sphere grows with the force (``iso15066.contact_pressure``, the
    model the runs are judged with), so the pressure limit is a force limit too. ``sources``
    gets, per contact kind, why its limit is lower than the force limit.
    """
    r = load_region(spec.region, spec.table)
    out = []
    for kind, limit, transient in (("clamping", lim_clamp, False), ("collision", lim_coll, True)):
        p_lim = r.pressure_limit(transient=transient)
        force = limit if p_lim is None else pressure_limited_force(p_lim, r.spring_constant)
        if force < limit:
            sources[kind] = (
                f"the tool pressure reaches {p_lim:g} N/cm^2 under the "
                f"{1e3 * TOOL_TIP_RADIUS:g} mm tool sphere at {force:.2f} N, below the "
                f"{limit:g} N force limit"
            )
        out.append(min(force, limit))
    return out[0], out[1]


def _robust_note(b: RobustBounds) -> str:
    unmodelled = f"; not bounded here (left to the campaign): {', '.join(b.unmodelled)}"
    return (
        f"robust over {b.set_name}: region stiffness x{b.stiffness_scale:g} and mass "
        f"x{b.mass_scale:g}, {b.latency_steps} samples of extra latency, the estimate reading "
        f"up to {fmt(b.bias_axis, 'N')} low (its bias along the task axis) and "
        f"{fmt(b.noise_axis, 'N')} noise std along the task axis; false-stop floor at rest "
        f"{fmt(b.floor, 'N')}" + (unmodelled if b.unmodelled else "")
    )


def make_problem(spec: DesignSpec | None = None) -> DesignProblem:
    """The design problem of ``spec`` (:func:`design_gains`), for :func:`evaluate`."""
    spec = require_spec(spec)
    notes: list[str] = []
    qs, tr, k_h, m_h = _region_limits(spec, notes)
    if spec.force_limit is None:
        lim_clamp, lim_coll = qs, tr
    else:
        lim_clamp = lim_coll = float(spec.force_limit)
    limit_sources: dict[str, str] = {}
    lim_clamp, lim_coll = _pressure_capped(spec, lim_clamp, lim_coll, limit_sources)
    notes += [f"{kind}: {why}; designed against it" for kind, why in limit_sources.items()]
    if spec.limit_margin > 0.0:
        lim_clamp, lim_coll = (lim * (1.0 - spec.limit_margin) for lim in (lim_clamp, lim_coll))
        notes.append(
            f"designed against limits tightened by a margin of {100 * spec.limit_margin:.2f} %: "
            f"{lim_clamp:.3f} N clamping, {lim_coll:.3f} N collision"
        )
    capacity = force_capacity(sb.MOTION_AXIS)
    loop = rm.LoopParams(
        force_capacity=(capacity.forward, capacity.backward),
        mass=spec.mass,
        law=spec.law,
        human_stiffness=k_h,
        human_mass=m_h,
        disturbance=abs(spec.disturbance),
        speed=spec.speed,
        dt=spec.period,
        **(spec.loop_overrides or {}),
    )
    bounds = spec.box_bounds()
    robust = None
    latencies = (0, 1, 2)  # [samples] the stability bound's own default without a set
    if spec.uncertainty is not None:
        robust = robust_bounds(
            spec.uncertainty,
            disturbance=loop.disturbance,
            estimator_gain=loop.estimator_gain,
            dt=loop.dt,
        ).scaled(**(spec.robust_overrides or {}))
        latencies = tuple(range(robust.latency_steps + 1))
    boundary = sb.boundary_for(
        sb.loop_cases(loop, latencies), bounds["mass"], bounds["damping"], bounds["stiffness"]
    )
    if robust is not None:
        loop = loop.replace(
            human_stiffness=loop.human_stiffness * robust.stiffness_scale,
            human_mass=loop.human_mass * robust.mass_scale,
        )
        notes.append(_robust_note(robust))
    force_cap = None
    if not spec.single_layer:
        force_cap = pl.force_cap_for(lim_clamp, robust, loop.disturbance)
    return DesignProblem(
        spec=spec,
        loop=loop,
        lim_clamp=lim_clamp,
        lim_coll=lim_coll,
        bounds=bounds,
        notes=notes,
        boundary=boundary,
        robust=robust,
        limit_sources=limit_sources,
        force_cap=force_cap,
    )


# ----------------------------------------------------------------------------------------------
# Evaluation on the reduced model


@dc.dataclass
class Evaluation:
    """A gain set checked on the reduced model."""

    steady_error: float  # [m]
    peak_force_clamping: float  # [N]
    peak_force_collision: float  # [N]
    damping_ratio: float
    feasible: bool
    stopped: bool
    peak_force_compliance: float | None = None  # [N] the stop failed, no cap
    peak_force_stop: float | None = None  # [N] the stop alone, no cap


def loop_for(problem: DesignProblem, K, B, M, v, threshold) -> rm.LoopParams:
    lp = problem.loop
    return dc.replace(
        lp,
        stiffness=float(K),
        damping=float(B),
        mass=float(M),
        speed=float(v),
        stop_threshold=threshold,
    )


def sim_peaks(problem: DesignProblem, loop: rm.LoopParams) -> tuple[float, float, bool]:
    """Clamping and collision peaks [N] on the reduced loop and whether the stop tripped.

    When the stop trips, the clamping peak adds the worst world's overshoot
    (:meth:`DesignProblem.robust_overshoot`): that world's estimate trips it later.
    """
    clamp = rm.simulate(loop, "clamping", problem.spec.clamp_position)
    coll = rm.simulate(loop, "collision", rest_position(loop) + problem.spec.collision_position)
    peak = clamp.peak_force
    if clamp.stopped:
        peak += problem.robust_overshoot(loop.stiffness, loop.speed)
    return peak, coll.peak_force, clamp.stopped


def compliance_peak(problem: DesignProblem, K, B, M, v) -> float:
    """The compliance layer's peak [N]: the stop failed, no cap, the reference running the
    over-travel past the contact; the discrete reduced model in the worst world, plus what the
    estimate's worst bias adds (the filter yields bias / K less)."""
    loop = loop_for(problem, K, B, M, v, None)
    peak = rm.simulate(loop, "clamping", problem.spec.clamp_position).peak_force
    return float(peak + bias_share(problem, K))


def bias_share(problem: DesignProblem, K: float) -> float:
    """What the estimate's worst bias adds to the compliance layer's clamp force [N]."""
    lp = problem.loop
    c_total = 1.0 / K + 1.0 / lp.kp + 1.0 / lp.human_stiffness
    return problem.compliance_estimate_error / (K * c_total)


def stop_peak(problem: DesignProblem, K, B, M, v, threshold: float) -> float:
    """The stop layer's peak [N]: the stop alone (no cap), on an over-travel long enough for the
    quasi-static force to pass the threshold by half again (the task's own if longer), plus the
    worst world's overshoot."""
    lp = problem.loop
    c_total = 1.0 / K + 1.0 / lp.kp + 1.0 / lp.human_stiffness
    depth = 1.5 * (threshold + lp.disturbance) * c_total  # [m] past the contact
    s_c = problem.spec.clamp_position
    loop = loop_for(problem, K, B, M, v, threshold)
    loop = loop.replace(path_length=max(lp.path_length, s_c + depth))
    run = rm.simulate(loop, "clamping", s_c)
    peak = run.peak_force
    if run.stopped:
        peak += problem.robust_overshoot(K, v)
    return float(peak)


def free_peak_acceleration(loop: rm.LoopParams) -> float:
    """Largest tool acceleration of the free motion on the reduced loop [m/s^2]."""
    v = rm.simulate(loop.replace(stop_threshold=None), "free").column("v")
    return float(np.max(np.abs(np.diff(v)))) / loop.dt


def evaluate(problem: DesignProblem, K, B, M=None, v=None, threshold=None) -> Evaluation:
    """Objective and simulated peaks of a gain set, and whether it meets every constraint.

    Args:
        problem: from :func:`make_problem`.
        K, B: stiffness [N/m] and damping [N s/m] (M [kg], v [m/s]: the problem's if None).
        threshold: stop threshold [N] when the problem relies on the stop; the problem's fixed
            threshold if None (no stop when it has none).
    """
    M = problem.loop.mass if M is None else M
    v = problem.loop.speed if v is None else v
    if not problem.spec.rely_on_stop:
        threshold = None
    elif threshold is None:
        threshold = problem.spec.stop_threshold
    loop = problem.capped_loop(loop_for(problem, K, B, M, v, threshold))
    pc, ph, stopped = sim_peaks(problem, loop)
    if not stopped:
        pc += bias_share(problem, K)
    p_end = compliance_peak(problem, K, B, M, v)
    p_stop = None if threshold is None else stop_peak(problem, K, B, M, v, threshold)
    layers_hold = (not problem.needs_compliance or p_end <= problem.lim_clamp) and (
        p_stop is None or p_stop <= problem.lim_clamp
    )
    err = cf.steady_error(loop.disturbance, K, loop.kp) + cf.ramp_lag(
        B, v, K, loop.law, loop.kp, loop.arm_damping
    )
    zeta = cf.damping_ratio(B, K, M)
    ok = (
        pc <= problem.lim_clamp
        and ph <= problem.lim_coll
        and problem.spec.zeta_bounds[0] * (1 - 1e-6)
        <= zeta
        <= problem.spec.zeta_bounds[1] * (1 + 1e-6)
        and problem.boundary.stable(M, B, K)
        and err <= problem.max_error
        and layers_hold
        and (threshold is None or threshold <= problem.reachable_threshold() * (1 + 1e-9))
    )
    return Evaluation(err, pc, ph, zeta, bool(ok), stopped, p_end, p_stop)


def rest_position(loop: rm.LoopParams) -> float:
    """Tool position at rest at the start of the path [m] (offset by the disturbance)."""
    return float(rm.equilibrium_state(loop, "free", 0.0)[rm.IDX["x"]])
