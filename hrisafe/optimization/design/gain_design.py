"""Admittance gain design under a contact-force limit (IPOPT through CasADi).

:func:`design_gains` chooses the admittance damping B [N s/m] and stiffness K [N/m] (mass M
[kg] fixed unless ``optimise_mass``; speed v [m/s] fixed unless ``optimise_speed``) for the
task of thesis section 6.2 to minimise the largest position error [m] over the task,

    e(K, B) = F_d (1/K + 1/Kp) + [thesis law] B v / K + b_u v / Kp

subject to, on the reduced model of :mod:`hrisafe.optimization.model.reduced_model`:

* peak clamping force <= the limit [N] (region backed by a wall), with the stop and its
  detection delay (``rely_on_stop=True``) or with the stop failed (``rely_on_stop=False``:
  pressed to the quasi-static force of the remaining path); the design also returns the
  highest stop threshold [N] that keeps the peak under the limit;
* peak collision force <= the transient limit [N];
* damping ratio in [zeta_min, zeta_max] (default 0.7-2, thesis 6.1.1);
* robust stability of the coupled loop, ``K <= K_max(M, B)``
  (:mod:`hrisafe.optimization.model.loop_stability`; the filter alone is stable at every K);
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
from hrisafe.optimization import protective_layers as pl
from hrisafe.optimization.certificates import certify_design
from hrisafe.optimization.design import feasibility
from hrisafe.optimization.design.design_problem import (
    LBG,
    UBG,
    DesignProblem,
    bias_share,
    compliance_peak,
    free_peak_acceleration,
    loop_for,
    make_problem,
    nlp,
    sim_peaks,
    stop_peak,
)
from hrisafe.optimization.design.design_spec import (
    DesignSpec,
    GainDesign,
    admittance_share,
    push_stiffness,
    require_spec,
)
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.optimization.model import loop_matrices as lm
from hrisafe.optimization.model import loop_stability as ls
from hrisafe.optimization.model import stiffness_boundary as sb

#: The NLP aims this fraction under the limits, so the simulated peaks end at or below them.
AIM_MARGIN = 1e-3
#: Rounds whose gains the stability bound's table excluded, at most, in one design: each
#: computes a cell of the table or narrows one, so a design converges within a few of them.
MAX_REFINEMENTS = 2 * sb.NUM_MASSES * sb.NUM_DAMPINGS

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
    simulating that model, not the arm. :func:`hrisafe.confirm_design` runs the design in Drake.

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
class _Outcome:
    """One round of :func:`_design_layers`: the gains, the threshold and each layer's peak."""

    stiffness: float  # [N/m]
    damping: float  # [N s/m]
    mass: float  # [kg]
    speed: float  # [m/s]
    threshold: float | None  # [N] stop threshold (None: no stop)
    peak_clamping: float  # [N] the loop as built (every layer working), reduced model
    peak_collision: float  # [N]
    stats: dict  # IPOPT's stats of the last solve
    peak_compliance: float | None = None  # [N] the stop failed, no cap (None: not required)
    peak_stop: float | None = None  # [N] the stop alone, no cap (None: no stop)
    floor: float = 0.0  # [N] the false-stop floor at these gains
    reach: float = math.inf  # [N] the highest reachable threshold
    solve_times: list[float] = dc.field(default_factory=list)  # [s] every IPOPT solve
    stable: bool = True  # robustly stable coupled loop (problem.boundary.refine found it so)

    @property
    def solved(self) -> bool:
        return bool(self.stats.get("success", False))

    def meets(self, problem: DesignProblem) -> bool:
        """IPOPT succeeded, every required layer holds the limit alone, the collision peak and
        the error are admitted, and the stop threshold lies in [floor, reach] under the limit."""
        lim = problem.lim_clamp
        comply = not problem.needs_compliance or (
            self.peak_compliance is not None and self.peak_compliance <= lim
        )
        layers_hold = comply and (self.peak_stop is None or self.peak_stop <= lim)
        threshold_ok = self.threshold is None or (
            self.floor * (1 - 1e-9) <= self.threshold < lim
            and self.threshold <= self.reach * (1 + 1e-9)
        )
        return (
            self.solved
            and self.stable
            and layers_hold
            and self.peak_clamping <= lim
            and self.peak_collision <= problem.lim_coll
            and self.error(problem) <= problem.max_error * (1 + 1e-6)
            and threshold_ok
        )

    def error(self, problem: DesignProblem) -> float:
        """Worst position error over the task at these gains [m]."""
        lp = problem.loop
        err = cf.steady_error(lp.disturbance, self.stiffness, lp.kp)
        return err + cf.ramp_lag(
            self.damping, self.speed, self.stiffness, lp.law, lp.kp, lp.arm_damping
        )


def _design(problem: DesignProblem, max_rounds: int = 8, verbose: bool = False) -> GainDesign:
    """Solve for gains meeting every required layer at once; refuse with the reason if none."""
    feasibility.check_threshold(problem)
    feasibility.check_collision_feasible(problem)
    feasibility.check_force_cap_budget(problem)
    feasibility.check_threshold_window(problem)
    best = _design_layers(problem, max_rounds, verbose)
    if problem.spec.single_layer and not best.meets(problem):
        # The stop alone with stiff gains may fail where soft gains, whose free motion keeps
        # the false-stop floor low, hold: try the stop with the compliance's constraint too.
        soft = _design_layers(dc.replace(problem, compliance_required=True), max_rounds, verbose)
        soft.solve_times = best.solve_times + soft.solve_times
        best = soft
    if not best.meets(problem) and best.threshold is not None and best.floor > best.reach:
        feasibility.check_threshold_window(problem, best.floor)
    if not best.meets(problem):
        raise feasibility.infeasible(problem, best.stats.get("return_status", "?"))
    feasibility.check_force_cap(problem, loop_for(problem, *_gains(best), None))
    return _result(problem, best, best.solve_times)


def _gains(o: _Outcome) -> tuple[float, float, float, float]:
    return o.stiffness, o.damping, o.mass, o.speed


def _design_layers(problem: DesignProblem, max_rounds: int, verbose: bool) -> _Outcome:
    """Simulate-and-correct rounds of the NLP with every required layer's constraint.

    The stop layer's constraint is the closed form at the lowest threshold (the false-stop
    floor; a fixed threshold if the spec has one), the compliance layer's the series-spring
    force at the end of the over-travel; each gets the offset the discrete model measured.
    ``max_rounds`` counts the rounds at robustly stable gains; a round whose gains the
    stability bound's table then excludes (:meth:`StiffnessBoundary.refine`) is solved again
    and not counted, up to :data:`MAX_REFINEMENTS` such rounds.
    """
    rely = problem.needs_stop
    t_fixed = problem.spec.stop_threshold
    floor = problem.stop_floor()
    t_use = floor if t_fixed is None else t_fixed
    off_stop, off_end, fac = 0.0, 0.0, 1.0
    margin = AIM_MARGIN
    times: list[float] = []
    starts = _starts(problem)
    _, parts = nlp()
    last = None
    rounds = refinements = 0
    while rounds < max_rounds and refinements <= MAX_REFINEMENTS:
        P = problem.nlp_params(off_stop if rely else off_end, fac, t_use, margin, rely, off_end)
        w, stats, t = _solve_nlp(problem, P, starts, verbose)
        times += t
        K, B, M, v = (float(x) for x in np.exp(w))
        stable = not problem.boundary.refine(M, B, K)  # False: the table now excludes (M, B, K)
        rounds, refinements = (rounds + 1, refinements) if stable else (rounds, refinements + 1)
        _, clamp_sur, coll_sur, g, end_sur = parts(w, P)
        clamp_sur, coll_sur, end_sur = float(clamp_sur), float(coll_sur), float(end_sur)
        g = np.array(g).ravel()
        active = float(g[0]) > -1e-3 * problem.lim_clamp or float(g[-1]) < 1e-3 * problem.lim_clamp
        floor = problem.stop_floor(free_peak_acceleration(loop_for(problem, K, B, M, v, None)))
        reach = problem.reachable_threshold() if rely else math.inf
        threshold = None
        if rely:
            threshold = t_fixed
            if t_fixed is None:
                high = problem.lim_clamp * (1 - margin) - off_stop - (clamp_sur - t_use)
                threshold = max(min(high, reach), floor)
        as_built = problem.capped_loop(loop_for(problem, K, B, M, v, threshold))
        pc, ph, stopped = sim_peaks(problem, as_built)
        if not stopped:
            pc += bias_share(problem, K)
        p_end = compliance_peak(problem, K, B, M, v)  # recorded even when not required
        p_stop = None if threshold is None else stop_peak(problem, K, B, M, v, threshold)
        last = _Outcome(K, B, M, v, threshold, pc, ph, dict(stats), p_end, p_stop, floor, reach)
        last.stable = stable
        # Feedback: what the closed forms miss, measured on the discrete model.
        new_off_stop = off_stop
        if p_stop is not None:
            new_off_stop = p_stop - (clamp_sur - t_use + threshold)
        new_off_end = off_end
        if problem.needs_compliance or not rely:
            new_off_end = p_end - bias_share(problem, K) - end_sur
        new_fac = fac * ph / max(coll_sur, 1e-12)
        tol = 2e-4 * problem.lim_clamp
        converged = (
            abs(new_off_stop - off_stop) < tol
            and abs(new_off_end - off_end) < tol
            and abs(new_fac - fac) < 2e-4
        )
        off_stop, off_end, fac = new_off_stop, new_off_end, max(new_fac, 1e-6)
        settled = converged or not active
        if last.meets(problem) and settled:
            break
        if t_fixed is None:
            t_use = max(t_use, floor)  # the floor rose with the new gains' acceleration
        if not last.solved and stable:
            break  # infeasible: more rounds will not help
        starts = [np.exp(w)] + _starts(problem)
    last.solve_times = times
    return last


def _result(problem: DesignProblem, best: _Outcome, times: list[float]) -> GainDesign:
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
    max_speed = None
    if best.threshold is not None:
        max_speed = pl.supervised_speed(_speed_bound(problem), v)
    layers = _layers(problem, best, max_speed)
    notes += _layer_notes(problem, layers)
    latencies = problem.boundary.axes[0].latencies
    transverse = sb.transverse_damping(lp, M, B, K, problem.bounds["damping"][1], latencies)
    notes.append(_transverse_note(sb.other_axes(lp, latencies), M, B, K, transverse))
    notes += _saturation_notes(lp, best.peak_clamping)
    return GainDesign(
        mass=float(M),
        damping=float(B),
        transverse_damping=float(B if transverse is None else transverse),
        stiffness=float(K),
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
        force_cap=problem.force_cap,
        layers=[layer.record() for layer in layers],
        single_layer=problem.spec.single_layer,
        push_stiffness=push_stiffness(K, lp.kp),
        admittance_share=admittance_share(K, lp.kp),
        max_tool_speed=max_speed,
    )


def _speed_bound(problem: DesignProblem) -> float:
    """:func:`protective_layers.speed_bound` of the problem's collision limit and worst world
    (the region's largest k_H and m_H, the arm's Lambda plus the unmodelled mass) [m/s]."""
    lp = problem.loop
    extra = 0.0 if problem.robust is None else problem.robust.unmodelled_mass
    return pl.speed_bound(problem.lim_coll, lp.human_mass, lp.arm_mass + extra, lp.human_stiffness)


def _layers(problem: DesignProblem, best: _Outcome, max_speed: float | None) -> list[pl.Layer]:
    """Each protective layer with the others failed (:mod:`protective_layers`); ``max_speed``
    the speed supervision's bound [m/s] (None: no stop, so no speed layer)."""
    lim = problem.lim_clamp
    lp = problem.loop
    K = best.stiffness
    over = problem.over_travel
    out = [
        pl.Layer(
            "compliance",
            pl.RELIES_ON["compliance"],
            best.peak_compliance,
            lim,
            problem.needs_compliance,
            f"stop failed, no cap: the reference runs {over:.3f} m past the contact; series "
            f"springs 1/K + 1/Kp + 1/k_H = 1/{K:.4g} + 1/{lp.kp:g} + 1/{lp.human_stiffness:g} m/N"
            f" with F_d {lp.disturbance:g} N and the estimate reading "
            f"{problem.compliance_estimate_error:.2f} N low; reduced model, worst world",
        )
    ]
    if best.threshold is not None:
        out.append(
            pl.Layer(
                "stop",
                pl.RELIES_ON["stop"],
                best.peak_stop,
                lim,
                True,
                f"the stop alone, no cap: threshold {best.threshold:.2f} N, "
                f"{1e3 * cf.detection_delay(lp.estimator_gain, lp.dt):.0f} ms detection delay, "
                f"worst world's overshoot {problem.robust_overshoot(K, best.speed):.2f} N, over "
                "an over-travel long enough to reach the threshold",
            )
        )
    if problem.force_cap is not None:
        world = pl.world_force(problem.robust, lp.disturbance)
        need = pl.free_motion_force(loop_for(problem, *_gains(best), None), problem.robust)
        out.append(
            pl.Layer(
                "force_cap",
                pl.RELIES_ON["force_cap"],
                problem.force_cap + world,
                lim,
                True,
                f"estimate failed (no yield, no stop): cap {problem.force_cap:.2f} N on the PD's "
                f"translational force plus {world:.2f} N of disturbance, payload weight and "
                f"friction; free motion needs {need:.2f} N of it (margin "
                f"{100 * pl.CAP_MARGIN:.0f} % required)",
            )
        )
    if max_speed is not None:
        lp = problem.loop
        extra = 0.0 if problem.robust is None else problem.robust.unmodelled_mass
        m_h = lp.human_mass
        arm = lp.arm_mass + extra
        peak = (
            max_speed * np.sqrt(arm * lp.human_stiffness)
            if m_h is None
            else cf.transient_peak(max_speed, m_h, arm, lp.human_stiffness)
        )
        out.append(
            pl.Layer(
                "speed",
                pl.RELIES_ON["speed"],
                float(peak),
                problem.lim_coll,
                not problem.spec.single_layer,
                f"estimate failed, the capped PD free to accelerate the arm: the stop latches "
                f"when the tool tip's speed from the encoders passes {max_speed:.3f} m/s; an "
                f"impact at that speed peaks at v sqrt(mu k_H) = {peak:.2f} N (ISO/TS 15066 "
                f"Annex A; m_H {m_h if m_h is not None else 'fixed'} kg, Lambda {arm:.3f} kg, "
                f"k_H {lp.human_stiffness:g} N/m), {100 * pl.SPEED_MARGIN:.0f} % of the "
                "collision limit left to the capped drive and the trip's overshoot",
            )
        )
    return out


def _layer_notes(problem: DesignProblem, layers: list[pl.Layer]) -> list[str]:
    """The design rule in words: which layers hold the limit alone."""
    names = [layer.name for layer in layers if layer.required]
    if problem.spec.single_layer:
        return [
            "single layer (--single-layer): the force limit rests on one protective layer, the "
            "stop; if it or the estimate fails, nothing else is designed to hold the limit"
        ]
    return [
        "each protective layer alone holds the limit (single-fault tolerance): "
        + ", ".join(
            f"{x.name} {x.peak_N:.2f} N"
            + ("" if x.limit_N == problem.lim_clamp else f" (against {x.limit_N:g} N)")
            for x in layers
            if x.name in names
        )
        + f" against {problem.lim_clamp:g} N"
    ]


def _saturation_notes(lp, peak_clamping: float) -> list[str]:
    """A note when the predicted clamping peak is the actuators' limit, not the controller's."""
    if lp.force_capacity is None or peak_clamping < lp.force_capacity[0]:
        return []
    return [
        f"the actuators saturate: the arm pushes at most {lp.force_capacity[0]:.1f} N along the"
        " motion (joint torque limits, gravity compensated, HOME_Q), so the predicted clamping"
        f" peak {peak_clamping:.1f} N is that limit plus F_d, not the admittance's force"
    ]


def _transverse_note(axes, M: float, B: float, K: float, transverse: float | None) -> str:
    """The note on the damping across the motion (:func:`sb.transverse_damping`); ``axes``: the
    bands there (:func:`sb.other_axes`)."""
    rho = max(ls.robust_radius(bands, M, B, K) for bands in axes)
    arm = f"along x Lambda {axes[0].model_arm_mass:.2f} kg, b {axes[0].arm_damping:.1f} N s/m"
    if transverse is None:
        return (
            f"across the motion (x, z) no damping up to the box's top keeps B = {B:.4g} N s/m "
            f"robustly stable in contact with its margins (spectral radius up to {rho:.5f} "
            "at the motion's B): the design is not robustly stable across the motion"
        )
    if transverse == B:
        return "across the motion (x, z) the motion's damping holds the stability margins too"
    zeta = cf.damping_ratio(transverse, K, M)
    return (
        f"across the motion (x, z) the damping is {transverse:.4g} N s/m (zeta {zeta:.2f}): the "
        f"motion's {B:.4g} N s/m leaves the PD's contact mode there not robustly stable "
        f"(spectral radius up to {rho:.5f}; {arm}); this is the smallest that holds the "
        "stability margins"
    )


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
    stop_threshold: float = math.nan  # [N] the design's stop threshold (NaN: none)

    @property
    def feasible(self) -> bool:
        return math.isfinite(self.steady_error)


def pareto_front(
    spec: DesignSpec | None = None, limits=(20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 70.0, 100.0)
) -> list[ParetoPoint]:
    """Re-solve ``spec`` with the force limit as a parameter (one point per limit; a limit with
    no design is a point without one: its refusal's nearer requests are not designed)."""
    spec = require_spec(spec)
    points = []
    for lim in limits:
        require_positive("limit", lim)
        try:
            with feasibility.unconfirmed():
                d = design_gains(dc.replace(spec, force_limit=float(lim)), permitted_only=False)
        except InfeasibleError:
            points.append(ParetoPoint(float(lim), math.nan, math.nan, math.nan, math.nan))
            continue
        points.append(
            ParetoPoint(
                float(lim),
                d.steady_error,
                d.peak_force_clamping,
                d.damping,
                d.stiffness,
                math.nan if d.stop_threshold is None else float(d.stop_threshold),
            )
        )
    return points


def _certified_design(spec: DesignSpec) -> GainDesign:
    """A design of ``spec`` whose certificates hold (what a refusal may offer instead: a request
    whose design ``hrisafe optimize`` would then fail is not one to name).

    Raises:
        InfeasibleError: no design, or a design whose certificates do not hold.
    """
    design = design_gains(spec)
    failing = [name for name, c in certify_design(design).items() if not c.holds]
    if failing:
        raise InfeasibleError(f"the design's certificates fail: {', '.join(failing)}")
    return design


feasibility.register_designer(_certified_design)


def median_solve_time(design: GainDesign) -> float:
    """Median IPOPT wall time over every solve of a design [s]."""
    return statistics.median(design.solve_times)
