"""Admittance gain design under a contact-force limit (IPOPT through CasADi).

:func:`design_gains` chooses the admittance damping B [N s/m] and stiffness K [N/m] (mass M
[kg] fixed unless ``optimise_mass``; speed v [m/s] fixed unless ``optimise_speed``) for the
task of thesis section 6.2 to minimise the largest position error [m] over the task,

    e(K, B) = F_d (1/K + 1/Kp) + [thesis law] B v / K + b_u v / Kp

subject to, on the reduced model of :mod:`hrisafe.optimization.reduced_model`:

* peak clamping force <= the limit [N] (region backed by a wall), with the stop and its
  detection delay (``rely_on_stop=True``) or with the stop failed (``rely_on_stop=False``:
  pressed to the quasi-static force of the remaining path); the design also returns the
  highest stop threshold [N] that keeps the peak under the limit;
* peak collision force <= the transient limit [N];
* damping ratio in [zeta_min, zeta_max] (default 0.7-2, thesis 6.1.1);
* stability of the 1 kHz filter (Jury conditions) and robust stability of the coupled loop,
  ``K <= K_max(M, B)`` (:mod:`hrisafe.optimization.loop_stability`);
* positivity and box bounds on K, B (and M, v).

Each IPOPT solve is re-simulated in the discrete reduced model and the NLP re-solved with the
simulated peaks' offsets until they meet the limits; x and z get the motion axis's gains.
Raises :class:`~hrisafe.errors.InfeasibleError` when no design meets the request (naming the
binding reason and the nearest feasible request). Derivations (the objective, the constraints'
closed forms, thesis eqs. 6.4-6.7 corrected): docs/derivations.md, section "Gain design".
"""

from __future__ import annotations

import dataclasses as dc
import math
import statistics
import time

import numpy as np

from hrisafe.analysis.assessment import require_permitted
from hrisafe.errors import InfeasibleError, require_positive
from hrisafe.optimization import closed_forms as cf
from hrisafe.optimization import feasibility
from hrisafe.optimization import loop_matrices as lm
from hrisafe.optimization import loop_stability as ls
from hrisafe.optimization import stiffness_boundary as sb
from hrisafe.optimization.design_problem import (
    LBG,
    UBG,
    DesignProblem,
    free_peak_acceleration,
    loop_for,
    make_problem,
    nlp,
    sim_peaks,
)
from hrisafe.optimization.design_spec import DesignSpec, GainDesign, require_spec

#: The NLP aims this fraction under the limits, so the simulated peaks end at or below them.
AIM_MARGIN = 1e-3

# ----------------------------------------------------------------------------------------------
# Solve


def _solve_nlp(
    problem: DesignProblem, P: np.ndarray, starts, verbose: bool = False
) -> tuple[np.ndarray, dict, list]:
    solver, _ = nlp(verbose)
    b = problem.bounds
    lbx = np.log([b["stiffness"][0], b["damping"][0], b["mass"][0], b["speed"][0]])
    ubx = np.log([b["stiffness"][1], b["damping"][1], b["mass"][1], b["speed"][1]])
    best = None
    times = []
    for x0 in starts:
        x0 = np.clip(np.log(x0), lbx, ubx)
        t0 = time.perf_counter()
        sol = solver(x0=x0, p=P, lbx=lbx, ubx=ubx, lbg=LBG, ubg=UBG)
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
    spec: DesignSpec | None = None,
    *,
    max_rounds: int = 8,
    verbose: bool = False,
    permitted_only: bool = True,
) -> GainDesign:
    """Design admittance gains (B, K; optionally M and v) for the thesis task under a limit.

    Runs no Drake simulation: IPOPT (CasADi) on the reduced model, whose peaks are checked by
    simulating that model, not the arm. :func:`hrisafe.verify_design` runs the design in Drake.

    A request the body-region table does not permit is refused as ``hrisafe optimize`` refuses
    it, by the same function and with the same message
    (:func:`hrisafe.analysis.assessment.require_permitted`: a force limit above the region's,
    or a region the table permits no transient contact with).

    Args:
        spec: the request (:class:`DesignSpec`; None: the thesis's, 35 N at 3 cm/s).
        max_rounds: simulate-and-correct rounds.
        verbose: print IPOPT's iterations.
        permitted_only: refuse a request the table does not permit (False designs it anyway:
            for fronts that go past the limit, and for showing ``assess`` fail such a design).

    Returns:
        :class:`GainDesign` (``design.spec`` is ``spec``); its ``force_limit_*`` are the limits
        designed against (tightened by ``spec.limit_margin``).

    Raises:
        InfeasibleError: no admissible gains meet the limits; the message gives the lowest
            limit that can be met at this speed and the highest speed for this limit. Or
            (``permitted_only``) the table does not permit the request.
    """
    require_positive("max_rounds", max_rounds)
    spec = require_spec(spec)
    if permitted_only:
        require_permitted(spec.region, spec.table, spec.force_limit)
    return _design(make_problem(spec), int(max_rounds), verbose)


@dc.dataclass
class _Branch:
    """The outcome of one branch of the clamping bound (:func:`_design_branch`)."""

    stiffness: float  # [N/m]
    damping: float  # [N s/m]
    mass: float  # [kg]
    speed: float  # [m/s]
    threshold: float | None  # [N] stop threshold (None: no stop)
    peak_clamping: float  # [N] simulated on the reduced model
    peak_collision: float  # [N]
    stats: dict  # IPOPT's stats of the last solve
    solve_times: list[float] = dc.field(default_factory=list)  # [s] every IPOPT solve
    stable: bool = True  # robustly stable coupled loop (problem.boundary.refine found it so)

    @property
    def solved(self) -> bool:
        return bool(self.stats.get("success", False))

    def meets(self, problem: DesignProblem) -> bool:
        """IPOPT succeeded, the simulated peaks are within the limits, the error admitted and
        the stop threshold below the limit."""
        return (
            self.solved
            and self.stable
            and self.peak_clamping <= problem.lim_clamp
            and self.peak_collision <= problem.lim_coll
            and self.error(problem) <= problem.max_error * (1 + 1e-6)
            and (self.threshold is None or self.threshold < problem.lim_clamp)
        )

    def error(self, problem: DesignProblem) -> float:
        """Worst position error over the task at this branch's gains [m]."""
        lp = problem.loop
        err = cf.steady_error(lp.disturbance, self.stiffness, lp.kp)
        return err + cf.ramp_lag(
            self.damping, self.speed, self.stiffness, lp.law, lp.kp, lp.arm_damping
        )

    def objective(self, problem: DesignProblem) -> float:
        """The design objective at this branch's gains [m]."""
        task_time = problem.loop.path_length / self.speed  # [s]
        return self.error(problem) + problem.spec.time_weight * task_time


def _design(problem: DesignProblem, max_rounds: int = 8, verbose: bool = False) -> GainDesign:
    """Solve; with the stop trusted, also try the branch where the force never reaches it."""
    feasibility.check_threshold(problem)
    feasibility.check_collision_feasible(problem)
    branches = [True, False] if problem.spec.rely_on_stop else [False]
    results = [_design_branch(problem, b, max_rounds, verbose) for b in branches]
    times = [t for r in results for t in r.solve_times]
    found = [r for r in results if r.meets(problem)]
    if not found:
        raise feasibility.infeasible(problem, results[-1].stats.get("return_status", "?"))
    best = min(found, key=lambda r: r.objective(problem))
    return _result(problem, best, times)


def _design_branch(
    problem: DesignProblem, stop_branch: bool, max_rounds: int, verbose: bool
) -> _Branch:
    """One branch of the clamping bound.

    ``stop_branch`` True: the stop fires (peak = T + F_d + rise during the delay). False: the
    peak is the quasi-static force at the end of the path, which the stop never needs to cut
    (with ``rely_on_stop`` this is the soft-gain branch; without, the failed-stop bound).
    """
    t_fixed = problem.spec.stop_threshold
    floor = problem.stop_floor()
    t_use = floor if t_fixed is None else t_fixed
    off, fac = 0.0, 1.0
    margin = AIM_MARGIN
    times: list[float] = []
    starts = _starts(problem)
    _, parts = nlp()
    last = None
    for _ in range(max_rounds):
        P = problem.nlp_params(off, fac, t_use, margin, stop_branch)
        w, stats, t = _solve_nlp(problem, P, starts, verbose)
        times += t
        K, B, M, v = np.exp(w)
        stable = not problem.boundary.refine(M, B, K)  # False: the table now excludes (M, B, K)
        _, clamp_sur, coll_sur, g = parts(w, P)
        clamp_sur, coll_sur = float(clamp_sur), float(coll_sur)
        active = float(g[0]) > -1e-3 * problem.lim_clamp
        floor = problem.stop_floor(free_peak_acceleration(loop_for(problem, K, B, M, v, None)))
        threshold = None
        if problem.spec.rely_on_stop:
            threshold = t_fixed
            if t_fixed is None:
                threshold = _highest_threshold(problem, K, v, off, clamp_sur - t_use, stop_branch)
                threshold = max(threshold, floor)
        loop = loop_for(problem, K, B, M, v, threshold)
        pc, ph, _stopped = sim_peaks(problem, loop)
        last = _Branch(float(K), float(B), float(M), float(v), threshold, pc, ph, dict(stats))
        last.stable = stable
        # Feedback: what the closed forms miss, measured on the discrete model.
        sur_at_sim = clamp_sur
        if stop_branch and threshold is not None:
            sur_at_sim = clamp_sur - t_use + threshold
        new_off = pc - sur_at_sim
        new_fac = fac * ph / max(coll_sur, 1e-12)
        converged = abs(new_off - off) < 2e-4 * problem.lim_clamp and abs(new_fac - fac) < 2e-4
        off, fac = new_off, max(new_fac, 1e-6)
        settled = converged or not active
        if last.meets(problem) and settled and (threshold is None or threshold >= floor):
            break
        if t_fixed is None:
            t_use = max(t_use, floor)  # the floor rose with the new gains' acceleration
        if not last.solved and stable:
            break  # infeasible branch: more rounds will not help
        starts = [np.exp(w)] + _starts(problem)
    last.solve_times = times
    return last


def _highest_threshold(
    problem: DesignProblem, K: float, v: float, off: float, rise: float, stop_branch: bool
) -> float:
    """Highest stop threshold [N] that keeps the clamping peak under the limit.

    Stop branch: the limit less the offset the discrete model adds and the closed form's rise
    above the threshold (F_d plus the rise during the detection delay). Other branch: the limit
    less F_d and the rise during the delay. Both less the worst world's overshoot
    (:meth:`DesignProblem.robust_overshoot`), which ``off`` holds already on the stop branch.
    """
    margin = AIM_MARGIN
    if stop_branch:
        return problem.lim_clamp * (1 - margin) - off - rise
    tau = cf.detection_delay(problem.loop.estimator_gain, problem.loop.dt)
    rate = problem.clamping_rate(K, v)
    threshold = problem.lim_clamp * (1 - margin) - problem.loop.disturbance - rate * tau
    return threshold - problem.robust_overshoot(K, v)


def _result(problem: DesignProblem, best: _Branch, times: list[float]) -> GainDesign:
    lp = problem.loop
    K, B, M, v, threshold = best.stiffness, best.damping, best.mass, best.speed, best.threshold
    stats = best.stats
    loop = loop_for(problem, K, B, M, v, threshold)
    # The false-stop floor the threshold was held above: at these gains' free-motion peak.
    floor = problem.stop_floor(free_peak_acceleration(loop_for(problem, K, B, M, v, None)))
    goal = cf.steady_error(lp.disturbance, K, lp.kp)
    lag = cf.ramp_lag(B, v, K, lp.law, lp.kp, lp.arm_damping)
    rho_free = max(abs(np.linalg.eigvals(lm.interaction_matrices(loop, 0.0)[0])))
    rho = max(
        max(abs(np.linalg.eigvals(lm.interaction_matrices(loop, k)[0])))
        for k in np.linspace(0.0, lp.human_stiffness, 9)
    )
    settle = math.log(50.0) * lp.dt / -math.log(rho_free) if rho_free < 1 else math.inf
    notes = list(problem.notes)
    if problem.spec.rely_on_stop and problem.spec.stop_threshold is None:
        notes.append(
            f"stop threshold set to {threshold:.2f} N so that the clamping peak stays under "
            f"{problem.lim_clamp:g} N (the force overshoots the threshold by F_d plus the rise"
            f" during the {1e3 * cf.detection_delay(lp.estimator_gain, lp.dt):.0f} ms detection"
            f" delay{_worst_overshoot(problem, K, v, floor)})"
        )
    if not problem.spec.rely_on_stop:
        notes.append("clamping bound assumes the stop fails: the reference goes on to the goal")
    notes += _other_axes_notes(lp, M, B, K)
    notes += _saturation_notes(lp, best.peak_clamping)
    return GainDesign(
        mass=[float(M)] * 3,
        damping=[float(B)] * 3,
        stiffness=[float(K)] * 3,
        law=lp.law,
        speed=float(v),
        steady_error=float(goal + lag),
        goal_error=float(goal),
        ramp_lag=float(lag),
        peak_force_clamping=float(best.peak_clamping),
        peak_force_collision=float(best.peak_collision),
        force_limit_clamping=problem.lim_clamp,
        force_limit_collision=problem.lim_coll,
        stop_threshold=None if threshold is None else float(threshold),
        rely_on_stop=problem.spec.rely_on_stop,
        settling_time=float(settle),
        damping_ratio=float(cf.damping_ratio(B, K, M)),
        natural_frequency=float(cf.natural_frequency(K, M)),
        spectral_radius=float(rho),
        solver_status=str(stats.get("return_status", "")),
        iterations=int(stats.get("iter_count", -1)),
        solve_time=float(times[-1]) if times else float("nan"),
        solve_times=[float(t) for t in times],
        region=problem.spec.region,
        table=problem.spec.table,
        disturbance=float(lp.disturbance),
        arm_mass=float(lp.arm_mass),
        spec=problem.spec,
        notes=notes,
        force_capacity=None if lp.force_capacity is None else list(lp.force_capacity),
        robustness=_robustness(problem, K, v, threshold, floor),
    )


def _saturation_notes(lp, peak_clamping: float) -> list[str]:
    """A note when the predicted clamping peak is the actuators' limit, not the controller's."""
    if lp.force_capacity is None or peak_clamping < lp.force_capacity[0]:
        return []
    return [
        f"the actuators saturate: the arm pushes at most {lp.force_capacity[0]:.1f} N along the"
        " motion (joint torque limits, gravity compensated, HOME_Q), so the predicted clamping"
        f" peak {peak_clamping:.1f} N is that limit plus F_d, not the admittance's force"
    ]


def _other_axes_notes(lp, M: float, B: float, K: float) -> list[str]:
    """A note for each other axis along which these gains are not robustly stable."""
    notes = []
    for name, bands in zip(("x", "z"), sb.other_axes(lp), strict=True):
        if not ls.robustly_stable(bands, M, B, K):
            rho = ls.robust_radius(bands, M, B, K)
            notes.append(
                f"along {name} (Lambda {bands.model_arm_mass:.2f} kg, b {bands.arm_damping:.1f}"
                f" N s/m) these gains are not robustly stable in contact: spectral radius up to"
                f" {rho:.5f} over the uncertainty bands; the stability bound is designed along"
                " the motion axis only"
            )
    return notes


def _worst_overshoot(problem: DesignProblem, K: float, v: float, floor: float) -> str:
    """The note's robust part: the worst world's overshoot and the threshold's window, from
    ``floor`` [N], the false-stop floor the threshold was held above."""
    if problem.robust is None:
        return ""
    static = problem.stop_floor()
    return (
        f", plus {problem.robust_overshoot(K, v):.2f} N in the worst world of "
        f"{problem.robust.set_name}: latency, bias and noise; window "
        f"{floor:.2f} N (false-stop floor: {static:.2f} N at rest plus the unmodelled mass's "
        f"{floor - static:.2f} N in motion) to the threshold"
    )


def _robustness(problem: DesignProblem, K, v, threshold, floor: float) -> dict | None:
    """The set's bounds and the stop threshold's window [``floor``, ``threshold``] [N]."""
    if problem.robust is None:
        return None
    out = problem.robust.summary()
    out["floor_N"] = floor
    out["overshoot_N"] = problem.robust_overshoot(K, v)
    out["threshold_N"] = threshold
    return out


# ----------------------------------------------------------------------------------------------
# Pareto front and solve-time measurement


@dc.dataclass(frozen=True)
class ParetoPoint:
    """One point of :func:`pareto_front` (NaNs where no design meets the limit)."""

    force_limit: float  # [N]
    steady_error: float  # [m]
    peak_force: float  # [N] simulated clamping peak
    damping: float  # [N s/m]
    stiffness: float  # [N/m]

    @property
    def feasible(self) -> bool:
        return math.isfinite(self.steady_error)


def pareto_front(
    spec: DesignSpec | None = None, limits=(20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 70.0, 100.0)
) -> list[ParetoPoint]:
    """Re-solve ``spec`` with the force limit as a parameter (one point per limit)."""
    spec = require_spec(spec)
    points = []
    for lim in limits:
        require_positive("limit", lim)
        try:
            d = design_gains(dc.replace(spec, force_limit=float(lim)), permitted_only=False)
        except InfeasibleError:
            points.append(ParetoPoint(float(lim), math.nan, math.nan, math.nan, math.nan))
            continue
        points.append(
            ParetoPoint(
                float(lim), d.steady_error, d.peak_force_clamping, d.damping[1], d.stiffness[1]
            )
        )
    return points


def median_solve_time(design: GainDesign) -> float:
    """Median IPOPT wall time over every solve of a design [s]."""
    return statistics.median(design.solve_times)
