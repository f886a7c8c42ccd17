"""Admittance gain design under a contact-force limit (IPOPT through CasADi).

The problem (thesis section 6.2, stated exactly). Move the tool L = 0.254 m at speed v; choose
the admittance damping B [N s/m] and stiffness K [N/m] (mass M fixed at 2 kg unless
``optimise_mass``; speed fixed unless ``optimise_speed``) to

    minimise   e(K, B) = F_d (1/K + 1/Kp) + [thesis law] B v / K + b_u v / Kp

i.e. the free-motion steady error at the goal under the disturbance F_d, **plus** the tracking
lag while moving. We use the **sum**, not the max: while the tool moves both offsets are present
at once, and when the disturbance points against the motion they add (the worst case over the
disturbance's sign, which is unknown); at the goal only the first remains. The sum is therefore
the largest position error over the whole task. ``b_u v / Kp`` (the PD pushing against the
joint damping) does not depend on the design and is kept so the number is the model's error.

subject to, on the reduced model of :mod:`hrisafe.optimization.reduced_model`:

* peak **clamping** force <= the limit (region backed by a wall), with the stop and its
  detection delay. ``rely_on_stop=True``: the stop works; the force rises to the threshold T
  (plus F_d, which the estimator subtracts: it sees F_d - f), keeps rising for the detection
  delay 1/g + 3 dt at the quasi-static rate r = v / (1/K + 1/Kp + 1/k_H), and the hold stops it.
  The design also returns the highest threshold that keeps the peak under the limit (a stop at
  the limit itself can never hold the limit: the force always overshoots it).
  ``rely_on_stop=False``: the stop fails; the reference goes on to the goal, so the body is
  pressed to the quasi-static force of a depth L - s_c past the contact (s_c = ``clamp_position``,
  default 0: ASSUMPTION, the worst case, the body in contact at the start of the path).
* peak **collision** force <= the transient limit (free body mass m_H behind k_H, the tool
  arriving at cruise speed at ``collision_position``, default mid-path).
* damping ratio in [zeta_min, zeta_max] (default 0.7-2: no oscillation, thesis 6.1.1);
* stability of the 1 kHz semi-implicit filter: ``B dt / M <= 2 - m`` and
  ``4 - 2 B dt / M - K dt^2 / M >= m`` (Jury conditions of its characteristic polynomial);
* bandwidth: ``sqrt(K / M) <= bandwidth_ratio * sqrt(Kp / Lambda)``. ASSUMPTION: the virtual
  dynamics is rendered only if the inner PD loop is at least as fast as the filter it tracks;
  default ratio 1. This bound, not the force limit, caps K when the stop is trusted;
* positivity and box bounds on K, B (and M, v).

The inequalities use smooth closed forms of the reduced model (above). After each IPOPT solve
the design is re-simulated in the discrete reduced model (1 kHz, delays, unilateral contact,
latched stop), and the difference between simulated peak and closed form is fed back as an
offset; the NLP is re-solved until the simulated peaks meet the limits (normally 2-3 rounds).
The solver's status is never trusted alone.

Thesis eqs. 6.4-6.7, corrected. Eq. 6.4 (a = 0, F_ext = 0, B = 2 zeta sqrt(K M)) is the
ramp-lag balance ``K (p_d - p_adm) = B v``, so ``p_d - p_adm = 2 zeta v sqrt(M / K)`` and a 1 mm
lag needs ``K = (2 zeta v sqrt(M) / 1 mm)^2``: 72 N/m for the thesis's zeta = 0.1 (which is a
damping ratio, not an overshoot), 3528 N/m for zeta = 0.7, not 9000; and B = 2 zeta sqrt(K M) is
then 2.4 N s/m, not 25. Eq. 6.5 (35 N in place of F_ext) is again a force balance; it fixes an
offset, not a bound on K, and eqs. 6.6-6.7 do not follow from it (their terms do not even share
units). The relation that does bound the force is the series-spring clamping force
``f = (delta + F_d (1/K + 1/Kp)) / (1/K + 1/Kp + 1/k_H)`` for a reference driven a depth delta
past the contact, plus, with a stop, the overshoot F_d + r (1/g + 3 dt) above its threshold.

The other axes (x, z) get the same M, B, K as the motion axis: the thesis uses equal values, a
person may be met along any axis, and on the other axes the reference does not move, so their
clamping depth and lag are smaller than on the motion axis.
"""

from __future__ import annotations

import dataclasses as dc
import functools
import math
import statistics
import time

import casadi as ca
import numpy as np

from hrisafe.errors import InfeasibleError, UnknownNameError, require_in_range, require_positive
from hrisafe.optimization import reduced_model as rm

#: Default box bounds.
STIFFNESS_BOUNDS = (1.0, 5000.0)  # [N/m] ASSUMPTION: range the thesis explored (50-9000 cut)
DAMPING_BOUNDS = (0.1, 2000.0)  # [N s/m]
MASS_BOUNDS = (0.5, 10.0)  # [kg]
SPEED_BOUNDS = (0.005, 0.25)  # [m/s]
#: Jury-condition margin of the filter's stability constraints [-].
JURY_MARGIN = 0.05

_NLP_PARAMS = (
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
    "bw2",
    "dt",
    "time_weight",
    "reg",
)


@dc.dataclass
class GainDesign:
    """A designed admittance (per axis x, y, z) and what the reduced model predicts for it.

    Attributes:
        mass, damping, stiffness: M [kg], B [N s/m], K [N/m] per axis.
        law: admittance law the design is for.
        speed: task speed [m/s].
        steady_error: the objective, worst position error over the task [m].
        goal_error: free-motion error at the goal F_d (1/K + 1/Kp) [m].
        ramp_lag: lag while moving [m].
        peak_force_clamping / peak_force_collision: simulated peaks [N].
        force_limit_clamping / force_limit_collision: the limits used [N].
        stop_threshold: stop threshold the design assumes [N] (None: stop assumed failed).
        rely_on_stop: whether the clamping bound trusts the stop.
        settling_time: 2 % settling time of the slowest closed-loop mode (free motion) [s].
        damping_ratio, natural_frequency: of the admittance filter [-], [rad/s].
        spectral_radius: max over k in [0, k_H] of the discrete closed-loop spectral radius.
        solver_status, iterations, solve_time: of the last IPOPT solve ([s] wall).
        solve_times: wall time of every IPOPT solve of this design [s].
        region, table: body region used.
        disturbance: F_d [N]; arm_mass: Lambda [kg].
        notes: decisions taken on the way (fallbacks, conservative choices).
    """

    mass: list[float]
    damping: list[float]
    stiffness: list[float]
    law: str
    speed: float
    steady_error: float
    goal_error: float
    ramp_lag: float
    peak_force_clamping: float
    peak_force_collision: float
    force_limit_clamping: float
    force_limit_collision: float
    stop_threshold: float | None
    rely_on_stop: bool
    settling_time: float
    damping_ratio: float
    natural_frequency: float
    spectral_radius: float
    solver_status: str
    iterations: int
    solve_time: float
    solve_times: list[float]
    region: str
    table: str
    disturbance: float
    arm_mass: float
    notes: list[str] = dc.field(default_factory=list)

    def to_config_overrides(self) -> dict[str, object]:
        """Dotted ``hrisafe.config`` keys this design sets.

        ``admittance.*`` always; ``trajectory.speed`` (the design holds for this speed); and
        ``safety.stop_threshold`` / ``safety.stop`` for the stop the design assumes (the
        threshold it computed, or a disabled stop when ``rely_on_stop`` is False: the case it
        was checked for), with ``safety.force_limit``, the limit that threshold protects, when
        clamping and collision share one (else each scenario's region limit applies).
        """
        out: dict[str, object] = {
            "admittance.mass": list(self.mass),
            "admittance.damping": list(self.damping),
            "admittance.stiffness": list(self.stiffness),
            "admittance.law": self.law,
            "trajectory.speed": self.speed,
        }
        if self.stop_threshold is not None:
            out["safety.stop_threshold"] = self.stop_threshold
            if math.isclose(self.force_limit_clamping, self.force_limit_collision):
                out["safety.force_limit"] = self.force_limit_clamping
            out["safety.stop"] = True
        elif not self.rely_on_stop:
            out["safety.stop"] = False
        return out

    def to_config_dict(self) -> dict:
        """The overrides as a nested mapping (a partial scenario, for ``--config``)."""
        nested: dict = {}
        for key, value in self.to_config_overrides().items():
            node = nested
            *head, last = key.split(".")
            for part in head:
                node = node.setdefault(part, {})
            node[last] = value
        return nested

    def to_yaml(self) -> str:
        """YAML text loadable as ``hrisafe simulate --config design.yaml``."""
        from pydrake.common.yaml import yaml_dump

        return yaml_dump(self.to_config_dict())

    def write_yaml(self, path) -> None:
        """Write :meth:`to_yaml` atomically."""
        from hrisafe.io import write_text

        write_text(path, self.to_yaml())

    def summary(self) -> dict:
        """Plain dict of every field (JSON-ready)."""
        return dc.asdict(self)


# ----------------------------------------------------------------------------------------------
# The NLP (built once)


def _surrogates(w, P):
    """Closed forms of the objective and constraints in the log variables w = ln(K, B, M, v)."""
    K, B, M, v = (ca.exp(w[i]) for i in range(4))
    p = {n: P[i] for i, n in enumerate(_NLP_PARAMS)}
    c_ctrl = 1.0 / K + 1.0 / p["Kp"]
    c_tot = c_ctrl + 1.0 / p["k_h"]
    rate = v / c_tot  # [N/s] quasi-static rise of the clamping force
    f_stop = p["T_use"] + p["F_d"] + rate * p["tau"]
    f_end = (p["L"] - p["s_clamp"] + p["F_d"] * c_ctrl) / c_tot
    clamp = p["rely"] * f_stop + (1.0 - p["rely"]) * f_end
    mu = 1.0 / (1.0 / p["m_h"] + 1.0 / p["Lam"])
    coll = p["fac_coll"] * v * ca.sqrt(mu * p["k_h"])
    zeta = B / (2.0 * ca.sqrt(K * M))
    err = p["F_d"] * c_ctrl + p["c_thesis"] * B * v / K + p["b_arm"] * v / p["Kp"]
    obj = err + p["time_weight"] * p["L"] / v + p["reg"] * (ca.log(zeta)) ** 2
    b = B * p["dt"] / M
    kap = K * p["dt"] ** 2 / M
    g = ca.vertcat(
        clamp + p["off_clamp"] - p["lim_clamp"],  # <= 0
        coll - p["lim_coll"],  # <= 0
        zeta - p["zeta_min"],  # >= 0
        p["zeta_max"] - zeta,  # >= 0
        2.0 - JURY_MARGIN - b,  # >= 0
        4.0 - 2.0 * b - kap - JURY_MARGIN,  # >= 0
        ca.log(p["bw2"] * p["Kp"] * M) - ca.log(K * p["Lam"]),  # >= 0 (bandwidth)
    )
    return obj, g, err, clamp, coll


@functools.cache
def _nlp(verbose: bool = False):
    w = ca.SX.sym("w", 4)
    P = ca.SX.sym("P", len(_NLP_PARAMS))
    obj, g, err, clamp, coll = _surrogates(w, P)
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
        "parts", [w, P], [err, clamp, coll, g], ["w", "P"], ["err", "clamp", "coll", "g"]
    )
    return solver, parts


_LBG = np.array([-np.inf, -np.inf, 0.0, 0.0, 0.0, 0.0, 0.0])
_UBG = np.array([0.0, 0.0, np.inf, np.inf, np.inf, np.inf, np.inf])


# ----------------------------------------------------------------------------------------------
# Problem set-up


@dc.dataclass
class DesignProblem:
    loop: rm.LoopParams
    lim_clamp: float
    lim_coll: float
    region: str
    table: str
    rely_on_stop: bool
    stop_threshold: float | None  # fixed threshold, or None (designed)
    min_stop_threshold: float
    clamp_position: float
    collision_position: float
    zeta: tuple[float, float]
    bandwidth_ratio: float
    bounds: dict[str, tuple[float, float]]
    time_weight: float
    notes: list[str]

    def nlp_params(
        self, off_clamp: float, fac_coll: float, t_use: float, margin: float, stop_branch: bool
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
            s_clamp=self.clamp_position,
            c_thesis=1.0 if lp.law == "thesis" else 0.0,
            rely=1.0 if stop_branch else 0.0,
            T_use=t_use,
            tau=rm.detection_delay(lp.estimator_gain, lp.dt),
            off_clamp=off_clamp,
            fac_coll=fac_coll,
            lim_clamp=self.lim_clamp * (1.0 - margin),
            lim_coll=self.lim_coll * (1.0 - margin),
            zeta_min=self.zeta[0],
            zeta_max=self.zeta[1],
            bw2=self.bandwidth_ratio**2,
            dt=lp.dt,
            time_weight=self.time_weight,
            reg=1e-7 if lp.law == "tracking" else 1e-9,
        )
        return np.array([values[n] for n in _NLP_PARAMS])


def _region_limits(region: str, table: str, notes: list[str]):
    from hrisafe.models.body_regions import load_region

    r = load_region(region, table)
    transient = r.transient_force
    if transient is None:
        transient = r.quasi_static_force
        notes.append(
            f"{table} gives no transient limit for {region!r} (transient contact not permitted);"
            f" the collision case uses the quasi-static limit {transient:g} N (conservative)"
        )
    m_h = r.effective_mass
    if m_h is None:
        raise UnknownNameError(f"body region with an effective mass in {table}", region, ())
    return r.quasi_static_force, transient, r.spring_constant, m_h


def make_problem(
    force_limit: float | None = 35.0,
    region: str = "neck_front_larynx",
    table: str = "thesis_table_1",
    speed: float = 0.03,
    law: str = "thesis",
    mass: float = 2.0,
    optimise_mass: bool = False,
    optimise_speed: bool = False,
    *,
    rely_on_stop: bool = True,
    stop_threshold: float | None = None,
    min_stop_threshold: float = 10.0,
    disturbance: float = rm.DEFAULT_DISTURBANCE,
    clamp_position: float = 0.0,
    collision_position: float = 0.5 * rm.PATH_LENGTH,
    zeta_bounds: tuple[float, float] = (0.7, 2.0),
    bandwidth_ratio: float = 1.0,
    stiffness_bounds: tuple[float, float] = STIFFNESS_BOUNDS,
    damping_bounds: tuple[float, float] = DAMPING_BOUNDS,
    mass_bounds: tuple[float, float] = MASS_BOUNDS,
    speed_bounds: tuple[float, float] = SPEED_BOUNDS,
    time_weight: float = 1e-4,
    loop_overrides: dict | None = None,
    limit_margin: float = 0.0,
) -> DesignProblem:
    """The design problem of :func:`design_gains` (same arguments), for :func:`evaluate`."""
    notes: list[str] = []
    qs, tr, k_h, m_h = _region_limits(region, table, notes)
    if force_limit is None:
        lim_clamp, lim_coll = qs, tr
    else:
        require_positive("force_limit", force_limit)
        lim_clamp = lim_coll = float(force_limit)
    require_in_range("limit_margin", limit_margin, lower=0.0, upper=1.0, upper_inclusive=False)
    if limit_margin > 0.0:
        lim_clamp, lim_coll = (lim * (1.0 - limit_margin) for lim in (lim_clamp, lim_coll))
        notes.append(
            f"designed against limits tightened by a margin of {100 * limit_margin:.2f} %: "
            f"{lim_clamp:.3f} N clamping, {lim_coll:.3f} N collision"
        )
    require_positive("speed", speed)
    require_positive("mass", mass)
    require_positive("disturbance magnitude", abs(disturbance), allow_zero=True)
    zmin, zmax = (float(z) for z in zeta_bounds)
    require_positive("zeta_bounds[0]", zmin)
    require_in_range("zeta_bounds[1]", zmax, lower=zmin)
    require_positive("bandwidth_ratio", bandwidth_ratio)
    require_positive("min_stop_threshold", min_stop_threshold)
    if stop_threshold is not None:
        require_positive("stop_threshold", stop_threshold)
    require_in_range("clamp_position", clamp_position, lower=0.0, upper=rm.PATH_LENGTH)
    require_in_range("collision_position", collision_position, lower=0.0, upper=rm.PATH_LENGTH)
    bounds = {}
    for name, b in (
        ("stiffness", stiffness_bounds),
        ("damping", damping_bounds),
        ("mass", mass_bounds if optimise_mass else (mass, mass)),
        ("speed", speed_bounds if optimise_speed else (speed, speed)),
    ):
        lo, hi = (float(x) for x in b)
        require_positive(f"{name} lower bound", lo)
        require_in_range(f"{name} upper bound", hi, lower=lo)
        bounds[name] = (lo, hi)
    loop = rm.LoopParams(
        mass=mass,
        law=law,
        human_stiffness=k_h,
        human_mass=m_h,
        disturbance=abs(disturbance),
        speed=speed,
        **(loop_overrides or {}),
    )
    return DesignProblem(
        loop=loop,
        lim_clamp=lim_clamp,
        lim_coll=lim_coll,
        region=region,
        table=table,
        rely_on_stop=rely_on_stop,
        stop_threshold=stop_threshold,
        min_stop_threshold=min_stop_threshold,
        clamp_position=float(clamp_position),
        collision_position=float(collision_position),
        zeta=(zmin, zmax),
        bandwidth_ratio=float(bandwidth_ratio),
        bounds=bounds,
        time_weight=float(time_weight),
        notes=notes,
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


def _loop_for(problem: DesignProblem, K, B, M, v, threshold) -> rm.LoopParams:
    lp = problem.loop
    return dc.replace(
        lp,
        stiffness=float(K),
        damping=float(B),
        mass=float(M),
        speed=float(v),
        stop_threshold=threshold,
    )


def _sim_peaks(problem: DesignProblem, loop: rm.LoopParams) -> tuple[float, float, bool]:
    clamp = rm.simulate(loop, "clamping", problem.clamp_position)
    coll = rm.simulate(loop, "collision", _rest_position(loop) + problem.collision_position)
    return clamp.peak_force, coll.peak_force, clamp.stopped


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
    if not problem.rely_on_stop:
        threshold = None
    elif threshold is None:
        threshold = problem.stop_threshold
    loop = _loop_for(problem, K, B, M, v, threshold)
    pc, ph, stopped = _sim_peaks(problem, loop)
    err = rm.steady_error(loop.disturbance, K, loop.kp) + rm.ramp_lag(
        B, v, K, loop.law, loop.kp, loop.arm_damping
    )
    zeta = rm.damping_ratio(B, K, M)
    b, kap = B * loop.dt / M, K * loop.dt**2 / M
    ok = (
        pc <= problem.lim_clamp
        and ph <= problem.lim_coll
        and problem.zeta[0] * (1 - 1e-6) <= zeta <= problem.zeta[1] * (1 + 1e-6)
        and b <= 2.0 - JURY_MARGIN
        and 4.0 - 2.0 * b - kap >= JURY_MARGIN
        and K * loop.arm_mass <= problem.bandwidth_ratio**2 * loop.kp * M * (1 + 1e-6)
    )
    return Evaluation(err, pc, ph, zeta, bool(ok), stopped)


# ----------------------------------------------------------------------------------------------
# Solve


def _solve_nlp(
    problem: DesignProblem, P: np.ndarray, starts, verbose: bool = False
) -> tuple[np.ndarray, dict, list]:
    solver, _ = _nlp(verbose)
    b = problem.bounds
    lbx = np.log([b["stiffness"][0], b["damping"][0], b["mass"][0], b["speed"][0]])
    ubx = np.log([b["stiffness"][1], b["damping"][1], b["mass"][1], b["speed"][1]])
    best = None
    times = []
    for x0 in starts:
        x0 = np.clip(np.log(x0), lbx, ubx)
        t0 = time.perf_counter()
        sol = solver(x0=x0, p=P, lbx=lbx, ubx=ubx, lbg=_LBG, ubg=_UBG)
        times.append(time.perf_counter() - t0)  # [s] wall time of the IPOPT call
        stats = solver.stats()
        w = np.array(sol["x"]).ravel()
        g = np.array(sol["g"]).ravel()
        viol = max(0.0, float(np.max(g[:2])), float(-np.min(g[2:])))
        f = float(sol["f"])
        cand = (viol > 1e-6, f, w, dict(stats))
        if best is None or (cand[0], cand[1]) < (best[0], best[1]):
            best = cand
    return best[2], best[3], times


def _starts(problem: DesignProblem):
    b = problem.bounds
    M0 = math.sqrt(b["mass"][0] * b["mass"][1])
    v0 = math.sqrt(b["speed"][0] * b["speed"][1])
    out = []
    for K in (30.0, 300.0, 3000.0):
        K = min(max(K, b["stiffness"][0]), b["stiffness"][1])
        B = 2.0 * math.sqrt(K * M0)
        out.append([K, B, M0, v0])
    return out


def design_gains(
    force_limit: float | None = 35.0,
    region: str = "neck_front_larynx",
    table: str = "thesis_table_1",
    speed: float = 0.03,
    law: str = "thesis",
    mass: float = 2.0,
    optimise_mass: bool = False,
    optimise_speed: bool = False,
    *,
    rely_on_stop: bool = True,
    stop_threshold: float | None = None,
    min_stop_threshold: float = 10.0,
    disturbance: float = rm.DEFAULT_DISTURBANCE,
    clamp_position: float = 0.0,
    collision_position: float = 0.5 * rm.PATH_LENGTH,
    zeta_bounds: tuple[float, float] = (0.7, 2.0),
    bandwidth_ratio: float = 1.0,
    stiffness_bounds: tuple[float, float] = STIFFNESS_BOUNDS,
    damping_bounds: tuple[float, float] = DAMPING_BOUNDS,
    mass_bounds: tuple[float, float] = MASS_BOUNDS,
    speed_bounds: tuple[float, float] = SPEED_BOUNDS,
    time_weight: float = 1e-4,
    max_rounds: int = 8,
    verbose: bool = False,
    loop_overrides: dict | None = None,
    limit_margin: float = 0.0,
) -> GainDesign:
    """Design admittance gains (B, K; optionally M and v) for the thesis task under a limit.

    Args:
        force_limit: limit on the contact force [N] for both clamping and collision; None
            takes the region's quasi-static limit (clamping) and transient limit (collision)
            from ``table``.
        region, table: body region (``hrisafe.models.body_regions``): k_H, m_H and limits.
        speed: task speed [m/s] (start value if ``optimise_speed``).
        law: ``thesis`` or ``tracking``.
        mass: virtual mass M [kg] (start value if ``optimise_mass``).
        optimise_mass, optimise_speed: make M / v decision variables (the objective then adds
            ``time_weight * L / v`` [m], ``time_weight`` in m/s: 1e-4 trades 1 mm for 10 s).
        rely_on_stop: trust the stop (True) or bound the force as if it failed (False).
        stop_threshold: fixed stop threshold [N]; None: the design returns the highest
            threshold that keeps the clamping peak under the limit (at least
            ``min_stop_threshold`` [N], ASSUMPTION: 10 N, above F_d and the IFA's 5 N band, so
            the disturbance and noise cannot trip it).
        disturbance: constant force on the tool |F_d| [N] (ASSUMPTION, 2 N).
        clamp_position: where along the path the body meets the tool in clamping [m].
        collision_position: distance [m] from the tool's rest position at the start (offset
            by the disturbance) to the free body's surface.
        zeta_bounds: admissible damping ratios.
        bandwidth_ratio: sqrt(K/M) <= ratio * sqrt(Kp/Lambda).
        max_rounds: simulate-and-correct rounds.
        verbose: print IPOPT's iterations.
        loop_overrides: extra :class:`reduced_model.LoopParams` fields (kp, arm_mass, ...).
        limit_margin: design against ``limit * (1 - limit_margin)`` (both limits), in [0, 1);
            :func:`hrisafe.optimization.verify.verify_design` raises it when a full Drake
            simulation breaks the limit. The design's ``force_limit_*`` are the tightened ones.

    Returns:
        :class:`GainDesign`.

    Raises:
        InfeasibleError: no admissible gains meet the limits; the message gives the lowest
            limit that can be met at this speed and the highest speed for this limit.
    """
    problem = make_problem(
        force_limit,
        region,
        table,
        speed,
        law,
        mass,
        optimise_mass,
        optimise_speed,
        rely_on_stop=rely_on_stop,
        stop_threshold=stop_threshold,
        min_stop_threshold=min_stop_threshold,
        disturbance=disturbance,
        clamp_position=clamp_position,
        collision_position=collision_position,
        zeta_bounds=zeta_bounds,
        bandwidth_ratio=bandwidth_ratio,
        stiffness_bounds=stiffness_bounds,
        damping_bounds=damping_bounds,
        mass_bounds=mass_bounds,
        speed_bounds=speed_bounds,
        time_weight=time_weight,
        loop_overrides=loop_overrides,
        limit_margin=limit_margin,
    )
    return _design(problem, max_rounds, verbose)


def _design(problem: DesignProblem, max_rounds: int = 8, verbose: bool = False) -> GainDesign:
    """Solve; with the stop trusted, also try the branch where the force never reaches it."""
    _check_collision_feasible(problem)
    branches = [True, False] if problem.rely_on_stop else [False]
    found = []
    times: list[float] = []
    last = None
    for stop_branch in branches:
        res = _design_branch(problem, stop_branch, max_rounds, verbose)
        times += res[-1]
        last = res
        K, B, M, v, threshold, pc, ph, stats, _ = res
        if stats.get("success", False) and pc <= problem.lim_clamp and ph <= problem.lim_coll:
            err = rm.steady_error(problem.loop.disturbance, K, problem.loop.kp) + rm.ramp_lag(
                B, v, K, problem.loop.law, problem.loop.kp, problem.loop.arm_damping
            )
            found.append((err + problem.time_weight * problem.loop.path_length / v, res))
    if not found:
        K, B, M, v, threshold, pc, ph, stats, _ = last
        raise InfeasibleError(_infeasible_message(problem, pc, ph, stats))
    K, B, M, v, threshold, pc, ph, stats, _ = min(found, key=lambda item: item[0])[1]
    return _result(problem, K, B, M, v, threshold, pc, ph, stats, times)


def _design_branch(problem: DesignProblem, stop_branch: bool, max_rounds: int, verbose: bool):
    """One branch of the clamping bound.

    ``stop_branch`` True: the stop fires (peak = T + F_d + rise during the delay). False: the
    peak is the quasi-static force at the end of the path, which the stop never needs to cut
    (with ``rely_on_stop`` this is the soft-gain branch; without, the failed-stop bound).
    """
    t_fixed = problem.stop_threshold
    t_use = problem.min_stop_threshold if t_fixed is None else t_fixed
    off, fac = 0.0, 1.0
    margin = 1e-3  # aim 0.1 % under the limits, so the simulated peaks end at or below them
    times: list[float] = []
    starts = _starts(problem)
    _, parts = _nlp()
    tau = rm.detection_delay(problem.loop.estimator_gain, problem.loop.dt)
    last = None
    for _ in range(max_rounds):
        P = problem.nlp_params(off, fac, t_use, margin, stop_branch)
        w, stats, t = _solve_nlp(problem, P, starts, verbose)
        times += t
        K, B, M, v = np.exp(w)
        _, clamp_sur, coll_sur, g = parts(w, P)
        clamp_sur, coll_sur = float(clamp_sur), float(coll_sur)
        active = float(g[0]) > -1e-3 * problem.lim_clamp
        threshold = None
        if problem.rely_on_stop:
            threshold = t_fixed
            if t_fixed is None:
                # Highest threshold keeping the peak under the limit (the NLP ensured >= T_min).
                if stop_branch:
                    threshold = problem.lim_clamp * (1 - margin) - off - (clamp_sur - t_use)
                else:
                    rate = v / (1 / K + 1 / problem.loop.kp + 1 / problem.loop.human_stiffness)
                    threshold = problem.lim_clamp * (1 - margin) - problem.loop.disturbance
                    threshold -= rate * tau
                threshold = max(threshold, problem.min_stop_threshold)
        loop = _loop_for(problem, K, B, M, v, threshold)
        pc, ph, _stopped = _sim_peaks(problem, loop)
        ok = bool(stats.get("success", False)) and pc <= problem.lim_clamp
        ok = ok and ph <= problem.lim_coll
        last = (K, B, M, v, threshold, pc, ph, stats)
        # Feedback: what the closed forms miss, measured on the discrete model.
        sur_at_sim = clamp_sur
        if stop_branch and threshold is not None:
            sur_at_sim = clamp_sur - t_use + threshold
        new_off = pc - sur_at_sim
        new_fac = fac * ph / max(coll_sur, 1e-12)
        converged = abs(new_off - off) < 2e-4 * problem.lim_clamp and abs(new_fac - fac) < 2e-4
        off, fac = new_off, max(new_fac, 1e-6)
        if ok and (converged or not active):
            break
        if not stats.get("success", False):
            break  # infeasible branch: more rounds will not help
        starts = [np.exp(w)] + _starts(problem)
    return (*last, times)


def _result(problem, K, B, M, v, threshold, pc, ph, stats, times) -> GainDesign:
    lp = problem.loop
    loop = _loop_for(problem, K, B, M, v, threshold)
    goal = rm.steady_error(lp.disturbance, K, lp.kp)
    lag = rm.ramp_lag(B, v, K, lp.law, lp.kp, lp.arm_damping)
    rho_free = max(abs(np.linalg.eigvals(rm.interaction_matrices(loop, 0.0)[0])))
    rho = max(
        max(abs(np.linalg.eigvals(rm.interaction_matrices(loop, k)[0])))
        for k in np.linspace(0.0, lp.human_stiffness, 9)
    )
    settle = math.log(50.0) * lp.dt / -math.log(rho_free) if rho_free < 1 else math.inf
    notes = list(problem.notes)
    if problem.rely_on_stop and problem.stop_threshold is None:
        notes.append(
            f"stop threshold set to {threshold:.2f} N so that the clamping peak stays under "
            f"{problem.lim_clamp:g} N (the force overshoots the threshold by F_d plus the rise"
            f" during the {1e3 * rm.detection_delay(lp.estimator_gain, lp.dt):.0f} ms detection"
            " delay)"
        )
    if not problem.rely_on_stop:
        notes.append("clamping bound assumes the stop fails: the reference goes on to the goal")
    return GainDesign(
        mass=[float(M)] * 3,
        damping=[float(B)] * 3,
        stiffness=[float(K)] * 3,
        law=lp.law,
        speed=float(v),
        steady_error=float(goal + lag),
        goal_error=float(goal),
        ramp_lag=float(lag),
        peak_force_clamping=float(pc),
        peak_force_collision=float(ph),
        force_limit_clamping=problem.lim_clamp,
        force_limit_collision=problem.lim_coll,
        stop_threshold=None if threshold is None else float(threshold),
        rely_on_stop=problem.rely_on_stop,
        settling_time=float(settle),
        damping_ratio=float(rm.damping_ratio(B, K, M)),
        natural_frequency=float(rm.natural_frequency(K, M)),
        spectral_radius=float(rho),
        solver_status=str(stats.get("return_status", "")),
        iterations=int(stats.get("iter_count", -1)),
        solve_time=float(times[-1]) if times else float("nan"),
        solve_times=[float(t) for t in times],
        region=problem.region,
        table=problem.table,
        disturbance=float(lp.disturbance),
        arm_mass=float(lp.arm_mass),
        notes=notes,
    )


# ----------------------------------------------------------------------------------------------
# Infeasibility: what would be feasible


def _collision_peak(problem: DesignProblem, v: float) -> float:
    """Simulated collision peak at speed v [N], with the thesis's final gains (B 25, K 150).

    The transient peak is close to v sqrt(mu k_H) and depends little on the admittance gains.
    The body is placed where the tool has reached cruise speed (1.5 s into the motion, or the
    problem's collision position if nearer), so slow speeds need no long run.
    """
    lp = problem.loop
    loop = _loop_for(problem, 150.0, 25.0, lp.mass, v, None)
    ahead = min(problem.collision_position, 1.5 * v)
    n = int(math.ceil((ahead / v + 1.0) / lp.dt))
    return rm.simulate(loop, "collision", _rest_position(loop) + ahead, num_steps=n).peak_force


def _rest_position(loop: rm.LoopParams) -> float:
    """Tool position at rest at the start of the path [m] (offset by the disturbance)."""
    return float(rm.equilibrium_state(loop, "free", 0.0)[rm.IDX["x"]])


def _highest_speed(problem: DesignProblem, limit: float) -> float:
    """Largest speed [m/s] (within 1e-3 .. 0.5 m/s) whose collision peak meets ``limit``."""
    lo, hi = 1e-3, 0.5
    if _collision_peak(problem, lo) > limit:
        return 0.0
    if _collision_peak(problem, hi) <= limit:
        return hi
    for _ in range(14):
        mid = math.sqrt(lo * hi)
        if _collision_peak(problem, mid) <= limit:
            lo = mid
        else:
            hi = mid
    return lo


def _check_collision_feasible(problem: DesignProblem) -> None:
    v = problem.bounds["speed"][0]  # the speed itself unless optimise_speed
    peak = _collision_peak(problem, v)
    if peak > problem.lim_coll:
        vmax = _highest_speed(problem, problem.lim_coll)
        raise InfeasibleError(
            f"collision limit {problem.lim_coll:g} N cannot be met at speed {v:g} m/s "
            f"(transient peak {peak:.1f} N, close to v sqrt(mu k_H) and nearly independent of "
            f"the admittance gains); the highest speed meeting it is about {vmax:.4f} m/s, "
            f"or raise force_limit to at least {peak:.1f} N"
        )


def _lowest_clamping_limit(problem: DesignProblem) -> tuple[float, float]:
    """Lowest clamping peak over a small grid of admissible designs: (peak [N], K [N/m])."""
    lp = problem.loop
    lo, hi = problem.bounds["stiffness"]
    best = (math.inf, lo)
    k_bw = problem.bandwidth_ratio**2 * lp.kp * lp.mass / lp.arm_mass
    if problem.rely_on_stop:
        T = problem.min_stop_threshold if problem.stop_threshold is None else problem.stop_threshold
    else:
        T = None
    for K in np.geomspace(lo, min(hi, k_bw), 8):
        B = max(problem.zeta[0], 1.0) * 2.0 * math.sqrt(K * lp.mass)
        B = min(B, problem.zeta[1] * 2.0 * math.sqrt(K * lp.mass))
        loop = _loop_for(problem, K, B, lp.mass, lp.speed, T)
        peak = rm.simulate(loop, "clamping", problem.clamp_position).peak_force
        best = min(best, (peak, float(K)))
    return best


def _infeasible_message(problem: DesignProblem, pc: float, ph: float, stats: dict) -> str:
    low, K = _lowest_clamping_limit(problem)
    vmax = _highest_speed(problem, problem.lim_coll)
    how = "with the stop" if problem.rely_on_stop else "if the stop fails"
    best = ""
    if stats.get("success", False):
        best = f"; best design simulated at {pc:.1f} N clamping, {ph:.1f} N collision"
    return (
        f"no admittance gains keep the clamping force <= {problem.lim_clamp:g} N {how} at "
        f"{problem.loop.speed:g} m/s (IPOPT: {stats.get('return_status', '?')}{best}); the "
        f"lowest clamping limit that can be met at this speed is about {low:.1f} N "
        f"(K = {K:.3g} N/m); the collision limit {problem.lim_coll:g} N allows speeds up to "
        f"{vmax:.4f} m/s"
    )


# ----------------------------------------------------------------------------------------------
# Pareto front and solve-time measurement


def pareto_front(limits=(20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 70.0, 100.0), **kwargs):
    """Re-solve with the force limit as a parameter.

    Returns:
        rows ``(limit [N], steady error [m], peak clamping force [N], B [N s/m], K [N/m])``;
        a limit no design can meet gives a row with NaNs.
    """
    rows = []
    for lim in limits:
        require_positive("limit", lim)
        try:
            d = design_gains(force_limit=float(lim), **kwargs)
        except InfeasibleError:
            rows.append((float(lim), math.nan, math.nan, math.nan, math.nan))
            continue
        rows.append(
            (float(lim), d.steady_error, d.peak_force_clamping, d.damping[1], d.stiffness[1])
        )
    return rows


def median_solve_time(design: GainDesign) -> float:
    """Median IPOPT wall time over every solve of a design [s]."""
    return statistics.median(design.solve_times)
