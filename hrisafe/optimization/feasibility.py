"""Why a design request cannot be met, and the nearest request that can.

An infeasible request ends with the binding reason and two nearest feasible requests, both
computed on the reduced model (worst world of the uncertainty set when the problem has one):
the lowest force limit met at the requested speed, and the highest speed meeting the requested
limit. What binds:

* **collision**: the transient peak is close to v sqrt(mu k_H) whatever the gains, so only a
  lower speed helps;
* **clamping**: with the stop, the force passes the threshold by F_d, the rise during the
  detection delay and the worst world's overshoot, and the threshold cannot go below the
  false-stop floor; without it, the quasi-static force at the end of the path needs a soft K,
  whose error F_d / K must stay within the admissible error;
* a fixed stop threshold below the false-stop floor.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np

from hrisafe.errors import InfeasibleError
from hrisafe.formatting import fmt
from hrisafe.optimization import closed_forms as cf
from hrisafe.optimization import reduced_model as rm
from hrisafe.optimization.design_problem import (
    DesignProblem,
    loop_for,
    rest_position,
)

#: Stiffnesses [N/m] tried for the lowest clamping limit (log-spaced over the admissible box).
GRID_POINTS = 10
#: Bisection steps of the speed search (geometric: the range's ratio to the 1/64 at the end).
SPEED_STEPS = 6
#: A limit must clear the lowest stop threshold by this fraction to be reported feasible [-].
FLOOR_CLEARANCE = 1e-3


@dc.dataclass(frozen=True)
class LowestLimit:
    """The lowest clamping peak an admissible design reaches at one speed."""

    peak: float  # [N] (inf: no stiffness keeps the error admissible)
    stiffness: float  # [N/m]
    stopped: bool  # the stop cut it (False: the quasi-static force stayed under the threshold)


def collision_peak(problem: DesignProblem, v: float) -> float:
    """Simulated collision peak at speed v [N], with the thesis's final gains (B 25, K 150).

    The transient peak is close to v sqrt(mu k_H) and depends little on the admittance gains.
    The body is placed where the tool has reached cruise speed (1.5 s into the motion, or the
    problem's collision position if nearer), so slow speeds need no long run.
    """
    lp = problem.loop
    loop = loop_for(problem, 150.0, 25.0, lp.mass, v, None)
    ahead = min(problem.spec.collision_position, 1.5 * v)
    n = int(math.ceil((ahead / v + 1.0) / lp.dt))
    return rm.simulate(loop, "collision", rest_position(loop) + ahead, num_steps=n).peak_force


def _bisect_speed(ok, lo: float, hi: float, steps: int) -> float:
    """Largest speed in [lo, hi] for which ``ok`` holds (0 if not even at lo), geometric."""
    if not ok(lo):
        return 0.0
    if ok(hi):
        return hi
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def check_collision_feasible(problem: DesignProblem) -> None:
    """Raise InfeasibleError when no gains meet the collision limit at the requested speed."""
    v = problem.bounds["speed"][0]  # the speed itself unless optimise_speed
    peak = collision_peak(problem, v)
    if peak > problem.lim_coll:
        vmax = speed_for_limit(problem, v)
        # One force limit for both kinds: it must also hold the clamping at this speed.
        needed = peak
        if problem.spec.force_limit is not None:
            needed = max(peak, lowest_clamping_limit(problem, v).peak)
        speed = (
            f"the highest speed meeting it is about {vmax:.4f} m/s"
            if vmax > 0.0
            else f"no speed down to {problem.spec.speed_bounds[0]:g} m/s meets every limit"
        )
        limit = (
            "; a higher force limit would not lift the pressure limit"
            if "collision" in problem.limit_sources
            else f", or raise force_limit to at least {needed:.1f} N"
        )
        raise InfeasibleError(
            f"collision limit {problem.lim_coll:g} N{_source(problem, 'collision')} cannot be "
            f"met at speed {v:g} m/s "
            f"(transient peak {peak:.1f} N, close to v sqrt(mu k_H) and nearly independent of "
            f"the admittance gains{_worst(problem)}); {speed}{limit}"
        )


def check_threshold(problem: DesignProblem) -> None:
    """Raise InfeasibleError for a fixed stop threshold below the false-stop floor."""
    fixed = problem.spec.stop_threshold
    floor = problem.stop_floor()
    if problem.spec.rely_on_stop and fixed is not None and fixed < floor:
        raise InfeasibleError(
            f"stop threshold {fmt(fixed, 'N')} is below the false-stop floor {fmt(floor, 'N')}"
            f"{_floor_source(problem)}: free motion would trip the stop; use at least "
            f"{fmt(floor, 'N')}"
        )


def lowest_clamping_limit(
    problem: DesignProblem, v: float | None = None, enough: float = -math.inf
) -> LowestLimit:
    """Lowest clamping peak [N] over admissible designs at speed ``v`` (the problem's if None).

    The search ends at the first design whose peak is at most ``enough`` [N] (when only
    whether a limit can be met matters).

    Admissible: stiffness in the box at the lowest admissible damping ratio, robustly stable
    (the problem's boundary), worst error within the problem's
    bound, and the stop threshold at the false-stop floor (the lowest it may be), which the
    limit must exceed.
    """
    lp = problem.loop
    v = lp.speed if v is None else float(v)
    lo, hi = problem.bounds["stiffness"]
    zeta = problem.spec.zeta_bounds[0]
    threshold = _lowest_threshold(problem)
    best = LowestLimit(math.inf, math.nan, False)
    for K in np.geomspace(lo, max(lo, hi), GRID_POINTS):
        B = zeta * 2.0 * math.sqrt(K * lp.mass)
        err = cf.steady_error(lp.disturbance, K, lp.kp)
        err += cf.ramp_lag(B, v, K, lp.law, lp.kp, lp.arm_damping)
        if err > problem.max_error or not problem.boundary.stable(lp.mass, B, K):
            continue
        loop = loop_for(problem, K, B, lp.mass, v, threshold)
        clamp = rm.simulate(loop, "clamping", problem.spec.clamp_position)
        peak = clamp.peak_force
        if clamp.stopped:
            peak += problem.robust_overshoot(K, v)
        if threshold is not None:
            peak = max(peak, threshold * (1.0 + FLOOR_CLEARANCE))  # the threshold < the limit
        if peak < best.peak:
            best = LowestLimit(float(peak), float(K), clamp.stopped)
        if best.peak <= enough:
            break
    return best


def _lowest_threshold(problem: DesignProblem) -> float | None:
    if not problem.spec.rely_on_stop:
        return None
    fixed = problem.spec.stop_threshold
    return problem.stop_floor() if fixed is None else fixed


def speed_for_limit(problem: DesignProblem, v: float | None = None) -> float:
    """Highest speed [m/s] at most ``v`` (the requested one) whose lowest peaks meet both
    limits (0: not even the lowest admissible speed)."""
    v = problem.loop.speed if v is None else float(v)
    floor = _lowest_threshold(problem)
    if floor is not None and floor >= problem.lim_clamp:
        return 0.0  # the false-stop floor does not depend on the speed

    def ok(speed: float) -> bool:
        lim = problem.lim_clamp
        return (
            collision_peak(problem, speed) <= problem.lim_coll
            and lowest_clamping_limit(problem, speed, enough=lim).peak <= lim
        )

    low = min(problem.spec.speed_bounds[0], v)
    return _bisect_speed(ok, low, v, SPEED_STEPS)


def infeasible(problem: DesignProblem, status: str) -> InfeasibleError:
    """The error of a request no design meets: the binding reason and the nearest requests."""
    lp = problem.loop
    low = lowest_clamping_limit(problem)
    v_ok = speed_for_limit(problem)
    floor = _lowest_threshold(problem)
    if floor is not None and floor >= problem.lim_clamp:
        reason = (
            f"the stop threshold must stay above {fmt(floor, 'N')}{_floor_source(problem)} "
            "and below the limit: no threshold lets free motion run and stops the arm before "
            "the limit"
        )
    elif low.peak <= problem.lim_clamp:
        reason = (
            f"IPOPT found no design meeting every constraint ({status}) although a grid design "
            f"at K = {low.stiffness:.3g} N/m reaches {low.peak:.1f} N"
        )
    elif problem.spec.rely_on_stop:
        reason = (
            f"the clamping force passes the stop threshold by F_d {fmt(lp.disturbance, 'N')}, "
            "the rise during the detection delay and the worst world's overshoot, and the "
            f"threshold cannot go below {fmt(problem.stop_floor(), 'N')}"
            f"{_floor_source(problem)}; softer gains that never reach it leave an error above "
            f"{1e3 * problem.max_error:.0f} mm"
        )
    else:
        reason = (
            "if the stop fails, the clamping force at the end of the path stays under the limit "
            f"only with gains whose error exceeds {1e3 * problem.max_error:.0f} mm"
        )
    lowest = "no admissible design" if math.isinf(low.peak) else f"{low.peak:.1f} N"
    speed = (
        f"no speed down to {problem.spec.speed_bounds[0]:g} m/s meets it"
        if v_ok <= 0.0
        else f"or {v_ok:.4f} m/s meets {problem.lim_clamp:g} N"
    )
    return InfeasibleError(
        f"{problem.lim_clamp:g} N{_source(problem, 'clamping')} cannot be met at {lp.speed:g} "
        f"m/s{_worst(problem)}: {reason}; "
        f"the lowest limit met at {lp.speed:g} m/s is {lowest}; {speed}"
    )


def _source(problem: DesignProblem, kind: str) -> str:
    why = problem.limit_sources.get(kind)
    return f" ({why})" if why else ""


def _worst(problem: DesignProblem) -> str:
    return "" if problem.robust is None else f" over {problem.robust.set_name}"


def _floor_source(problem: DesignProblem) -> str:
    if problem.robust is None or problem.spec.min_stop_threshold is not None:
        return ""
    return (
        f" (what {problem.robust.set_name}'s disturbance, payload, friction, torque bias and "
        "noise make the estimate read in free motion)"
    )
