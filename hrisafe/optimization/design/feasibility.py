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

import contextlib
import dataclasses as dc
import math
from collections.abc import Callable

import numpy as np

from hrisafe.errors import InfeasibleError
from hrisafe.formatting import fmt
from hrisafe.optimization import protective_layers as pl
from hrisafe.optimization.design.design_problem import (
    DesignProblem,
    compliance_peak,
    loop_for,
    rest_position,
    stop_peak,
)
from hrisafe.optimization.design.design_spec import DesignSpec
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.optimization.model import reduced_model as rm

#: Stiffnesses [N/m] tried for the lowest clamping limit (log-spaced over the admissible box),
#: then this many again between the best one's two neighbours (the stability margins cut the
#: soft end of the box at a K the coarse grid can step over).
GRID_POINTS = 10
REFINE_POINTS = 10
#: Bisection steps of the speed search (geometric: the range's ratio to the 1/64 at the end).
SPEED_STEPS = 6
#: A limit must clear the lowest stop threshold by this fraction to be reported feasible [-].
FLOOR_CLEARANCE = 1e-3
#: Factors on a computed nearest limit tried until a design exists there [-].
CONFIRM_STEPS = (1.0, 1.01, 1.02, 1.05, 1.1, 1.2, 1.5, 2.0)
#: Factors on a computed nearest speed tried until a design exists there [-].
SPEED_CONFIRM_STEPS = (1.0, 0.95, 0.9, 0.8, 0.65, 0.5, 0.35, 0.25)
#: True while a nearest limit is being confirmed (its own refusals need no suggestion).
_confirming = False
#: The designer confirming suggestions (:func:`register_designer`).
_designer: Callable[[DesignSpec], object] | None = None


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
        vmax = _confirmed_speed(problem, speed_for_limit(problem, v))
        # One force limit for both kinds: it must also hold the clamping at this speed.
        needed = peak
        if problem.spec.force_limit is not None:
            needed = max(peak, lowest_clamping_limit(problem, v).peak, _layers_limit(problem))
        needed = _confirmed_limit(problem, needed)
        speed = (
            f"the highest speed meeting it is about {vmax:.4f} m/s"
            if vmax is not None
            else f"no speed down to {problem.spec.speed_bounds[0]:g} m/s has a design"
        )
        if "collision" in problem.limit_sources:
            limit = "; a higher force limit would not lift the pressure limit"
        elif needed is None:
            limit = f"; no higher force limit has a design at {v:g} m/s either"
        else:
            limit = f", or raise force_limit to at least {needed:.1f} N"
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
    limit must exceed. The stiffnesses: :data:`GRID_POINTS` log-spaced over the box, then
    :data:`REFINE_POINTS` between the best one's neighbours on that grid.
    """
    lo, hi = problem.bounds["stiffness"]
    grid = np.geomspace(lo, max(lo, hi), GRID_POINTS)
    best = _lowest_on(problem, grid, v, enough)
    if math.isfinite(best.peak) and best.peak > enough:
        i = int(np.argmin(np.abs(grid - best.stiffness)))
        fine = np.geomspace(grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)], REFINE_POINTS)
        finer = _lowest_on(problem, fine, v, enough)
        best = finer if finer.peak < best.peak else best
    return best


def _lowest_on(problem: DesignProblem, stiffnesses, v: float | None, enough: float) -> LowestLimit:
    """:func:`lowest_clamping_limit` over these stiffnesses [N/m]."""
    lp = problem.loop
    v = lp.speed if v is None else float(v)
    zeta = problem.spec.zeta_bounds[0]
    threshold = _lowest_threshold(problem)
    best = LowestLimit(math.inf, math.nan, False)
    for K in stiffnesses:
        K = float(K)
        B = zeta * 2.0 * math.sqrt(K * lp.mass)
        err = cf.steady_error(lp.disturbance, K, lp.kp)
        err += cf.ramp_lag(B, v, K, lp.law, lp.kp, lp.arm_damping)
        if err > problem.max_error or not problem.boundary.stable(lp.mass, B, K):
            continue
        peak = layers_peak(problem, K, B, lp.mass, v, threshold)
        if threshold is not None:
            peak = max(peak, threshold * (1.0 + FLOOR_CLEARANCE))  # the threshold < the limit
        if peak < best.peak:
            best = LowestLimit(float(peak), float(K), threshold is not None)
        if best.peak <= enough:
            break
    return best


def layers_peak(problem: DesignProblem, K, B, M, v, threshold: float | None) -> float:
    """The largest peak [N] over the layers the rule requires, each with the others failed:
    the stop alone (with a threshold) and the compliance (unless the stop alone is accepted)."""
    peaks = []
    if threshold is not None:
        peaks.append(stop_peak(problem, K, B, M, v, threshold))
    if problem.needs_compliance or threshold is None:
        peaks.append(compliance_peak(problem, K, B, M, v))
    return max(peaks)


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
    why = compliance_reason(problem)
    if why is not None:
        return InfeasibleError(
            f"{problem.lim_clamp:g} N{_source(problem, 'clamping')} cannot be met at "
            f"{lp.speed:g} m/s{_worst(problem)}: {why}"
        )
    low = lowest_clamping_limit(problem)
    v_ok = _confirmed_speed(problem, speed_for_limit(problem))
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
    speed = (
        f"no speed down to {problem.spec.speed_bounds[0]:g} m/s has a design"
        if v_ok is None
        else f"or {v_ok:.4f} m/s meets {problem.lim_clamp:g} N"
    )
    if "clamping" in problem.limit_sources:
        lowest = "a higher force limit would not lift the pressure limit"
    else:
        found = None if math.isinf(low.peak) else _confirmed_limit(problem, low.peak)
        lowest = (
            f"no higher force limit has a design at {lp.speed:g} m/s"
            if found is None
            else f"the lowest force limit with a design at {lp.speed:g} m/s is {found:.1f} N"
        )
    return InfeasibleError(
        f"{problem.lim_clamp:g} N{_source(problem, 'clamping')} cannot be met at {lp.speed:g} "
        f"m/s{_worst(problem)}: {reason}; {lowest}; {speed}{_push_bound_note(problem)}"
    )


def _push_bound_note(problem: DesignProblem) -> str:
    """Where the request bounds the push stiffness and the same request without the bound has a
    design (designed first): that the bound is what rules it out."""
    bound = problem.spec.max_push_stiffness
    if bound is None or not _can_confirm() or not _designs(problem, max_push_stiffness=None):
        return ""
    return f"; without --max-push-stiffness {bound:g} N/mm the request has a design"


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


# ----------------------------------------------------------------------------------------------
# The protective layers (protective_layers.py): the threshold's window, the cap, the compliance


def check_force_cap_budget(problem: DesignProblem) -> None:
    """Raise InfeasibleError when the world's forces alone reach the limit (no cap is left)."""
    if problem.force_cap is None or problem.force_cap > 0.0:
        return
    world = pl.world_force(problem.robust, problem.loop.disturbance)
    lim = _confirmed_limit(problem, _layers_limit(problem))
    out = [] if lim is None else [f"a force limit of at least {lim:.1f} N"]
    if _single_layer_designs(problem):
        out.append("--single-layer (no cap: the stop alone protects, the limit on one layer)")
    raise InfeasibleError(
        f"{problem.lim_clamp:g} N cannot be met{_worst(problem)}: the disturbance, payload "
        f"weight and friction alone reach {world:.2f} N, so no force cap holds the limit if the "
        f"estimate fails; {_nearest(out)}"
    )


@contextlib.contextmanager
def unconfirmed():
    """Within it refusals name their nearest requests without designing them (fronts and
    tables that only record whether a request is met)."""
    global _confirming
    before, _confirming = _confirming, True
    try:
        yield
    finally:
        _confirming = before


def register_designer(designer: Callable[[DesignSpec], object]) -> None:
    """Set the function that designs a request and raises InfeasibleError when it has no design
    whose certificates hold (``gain_design``'s, which calls this module and so registers itself
    rather than being imported), used to confirm suggestions."""
    global _designer
    _designer = designer


def _confirmed_limit(problem: DesignProblem, lim_clamp: float) -> float | None:
    """The requested force limit [N] nearest above the one whose designed-against clamping limit
    is ``lim_clamp`` for which a design exists (tried at the factors :data:`CONFIRM_STEPS`,
    rounded up to 0.1 N as printed; None: none of them, or a pressure limit sets the clamping
    limit). Unconfirmed inside a confirmation or without a registered designer."""
    lim = _requested_limit(problem, lim_clamp)
    if lim is None or not _can_confirm():
        return lim
    for factor in CONFIRM_STEPS:
        candidate = math.ceil(10.0 * lim * factor) / 10.0  # [N] as printed (0.1 N)
        if _designs(problem, force_limit=candidate):
            return candidate
    return None


def check_threshold_window(problem: DesignProblem, floor: float | None = None) -> None:
    """Raise InfeasibleError when no stop threshold is both above the false-stop floor (at rest,
    or ``floor`` [N], the floor at a design's gains) and reachable by a press (min(the force
    cap, the actuators' capacity) less the estimate's error), naming the nearest request that
    opens the window."""
    if not problem.needs_stop:
        return
    floor = problem.stop_floor() if floor is None else float(floor)
    reach = problem.reachable_threshold()
    fixed = problem.spec.stop_threshold
    if fixed is not None and fixed > reach:
        raise InfeasibleError(
            f"stop threshold {fmt(fixed, 'N')} cannot be reached: a press produces an estimate "
            f"of at most {fmt(reach, 'N')} ({_press(problem)}); use at most {fmt(reach, 'N')}"
        )
    if fixed is not None or floor <= reach:
        return
    raise InfeasibleError(
        f"{problem.lim_clamp:g} N{_source(problem, 'clamping')} cannot be met at "
        f"{problem.loop.speed:g} m/s{_worst(problem)}: the stop threshold must stay above the "
        f"false-stop floor {fmt(floor, 'N')}{_floor_source(problem)} and at most "
        f"{fmt(reach, 'N')}, the estimate a press reaches ({_press(problem)}); "
        + _window_nearest(problem, floor)
    )


def _window_limit(problem: DesignProblem) -> float:
    """The lowest clamping limit [N] whose force cap opens the threshold's window at rest (0
    without a stop or a cap): the floor over (1 - REACH_MARGIN), plus the estimate's error and
    the world's forces."""
    if not problem.needs_stop or problem.force_cap is None:
        return 0.0
    e = pl.estimate_error(problem.robust)
    world = pl.world_force(problem.robust, problem.loop.disturbance)
    return problem.stop_floor() / (1.0 - pl.REACH_MARGIN) + e + world


def _layers_limit(problem: DesignProblem) -> float:
    """The lowest clamping limit [N] the force cap admits before any gains are known: the
    world's forces, the cap covering them again with its margin, and the threshold's window."""
    if problem.force_cap is None:
        return 0.0
    world = pl.world_force(problem.robust, problem.loop.disturbance)
    return max(world * (2.0 + pl.CAP_MARGIN), _window_limit(problem))


def _press(problem: DesignProblem) -> str:
    e = pl.estimate_error(problem.robust)
    cap = "" if problem.force_cap is None else f"the force cap {fmt(problem.force_cap, 'N')}, "
    return (
        f"min({cap}{100 * (1 - pl.CAPACITY_MARGIN):g} % of the actuators' "
        f"{fmt(problem.capacity, 'N')} along the motion) less the "
        f"estimate's error {fmt(e, 'N')}, less {100 * pl.REACH_MARGIN:g} %"
    )


def _window_nearest(problem: DesignProblem, floor: float) -> str:
    """The nearest requests that open the threshold's window (limit, single layer)."""
    e = pl.estimate_error(problem.robust)
    press = floor / (1.0 - pl.REACH_MARGIN) + e  # [N] the PD force the press needs
    out = []
    if problem.force_cap is not None and press <= (1.0 - pl.CAPACITY_MARGIN) * problem.capacity:
        world = pl.world_force(problem.robust, problem.loop.disturbance)
        lim = _confirmed_limit(problem, max(_window_limit(problem), press + world))
        if lim is not None:
            out.append(
                f"a force limit of at least {lim:.1f} N (its force cap, the limit less "
                f"{world:.2f} N of disturbance, payload weight and friction, then lets a press "
                "reach a threshold above the floor)"
            )
    v_ok = _highest_designed_speed(problem)
    if v_ok is not None:
        out.append(f"a speed of at most {v_ok:.4f} m/s (less acceleration in free motion)")
    if (
        problem.force_cap is not None
        and pl.reachable_threshold(None, problem.capacity, problem.robust) >= floor
        and _single_layer_designs(problem)
    ):
        out.append("--single-layer (no cap: the stop alone protects, the limit on one layer)")
    if not out and press > (1.0 - pl.CAPACITY_MARGIN) * problem.capacity:
        return (
            f"no request opens it: the actuators' {fmt(problem.capacity, 'N')} along the motion "
            "is below what the floor needs"
        )
    return _nearest(out)


def _nearest(requests: list[str]) -> str:
    """The nearer requests, each designed before it is named, or that none has a design."""
    if not requests:
        return (
            "no nearer request tried (a higher force limit, a lower speed, --single-layer) has "
            "a design"
        )
    return "nearest feasible requests: " + "; or ".join(requests)


def _single_layer_designs(problem: DesignProblem) -> bool:
    """Whether the request with ``--single-layer`` has a design (False when it is single-layer
    already or relies on no stop; True unconfirmed: inside a confirmation, without a registered
    designer)."""
    if problem.spec.single_layer or not problem.spec.rely_on_stop:
        return False  # single-layer already, or no stop to rely on alone
    return _designs(problem, single_layer=True) if _can_confirm() else True


def _can_confirm() -> bool:
    """Whether suggestions are designed before they are named: a designer is registered and
    this is not a refusal inside another suggestion's design (nor :func:`unconfirmed`)."""
    return not _confirming and _designer is not None


def _designs(problem: DesignProblem, **changes) -> bool:
    """Whether the request with ``changes`` (DesignSpec fields) has a design (the registered
    designer), its own refusals unconfirmed."""
    with unconfirmed():
        try:
            _designer(dc.replace(problem.spec, **changes))
        except InfeasibleError:
            return False
    return True


def _confirmed_speed(problem: DesignProblem, v: float) -> float | None:
    """The first of the reduced model's nearest speed ``v`` [m/s] times
    :data:`SPEED_CONFIRM_STEPS` at which the request has a design; None when none does (or
    ``v`` is 0). Unconfirmed (``v`` as given) inside a confirmation or without a registered
    designer."""
    if v <= 0.0:
        return None
    if not _can_confirm() or problem.spec.optimise_speed:
        return v
    for candidate in (v * f for f in SPEED_CONFIRM_STEPS):
        if candidate >= problem.spec.speed_bounds[0] and _designs(problem, speed=candidate):
            return candidate
    return None


def _highest_designed_speed(problem: DesignProblem) -> float | None:
    """The highest speed [m/s] below the requested one (geometric bisection, :data:`SPEED_STEPS`
    steps) at which a design exists; None when not even the lowest admissible speed has one, or
    unconfirmed (inside a confirmation, no designer)."""
    if not _can_confirm() or problem.spec.optimise_speed:
        return None
    lo, hi = problem.spec.speed_bounds[0], problem.loop.speed
    if lo >= hi:
        return None
    v = _bisect_speed(lambda s: _designs(problem, speed=float(s)), lo, hi, SPEED_STEPS)
    return v if 0.0 < v < hi else None


def _requested_limit(problem: DesignProblem, lim_clamp: float) -> float | None:
    """The requested force limit [N] whose designed-against clamping limit is ``lim_clamp``
    (None when a pressure limit, not the force limit, sets it)."""
    if "clamping" in problem.limit_sources:
        return None
    return lim_clamp / (1.0 - problem.spec.limit_margin) * (1.0 + FLOOR_CLEARANCE)


def check_force_cap(problem: DesignProblem, loop: rm.LoopParams) -> None:
    """Raise InfeasibleError when the force cap leaves free motion (at ``loop``'s gains) less
    than :data:`protective_layers.CAP_MARGIN` above the force it needs."""
    if problem.force_cap is None:
        return
    need = pl.free_motion_force(loop, problem.robust)
    if need * (1.0 + pl.CAP_MARGIN) <= problem.force_cap:
        return
    world = pl.world_force(problem.robust, problem.loop.disturbance)
    out = []
    lim = _confirmed_limit(problem, need * (1.0 + pl.CAP_MARGIN) + world)
    if lim is not None:
        out.append(f"a force limit of at least {lim:.1f} N")
    v_ok = _bisect_speed(
        lambda v: (
            pl.free_motion_force(loop.replace(speed=v), problem.robust) * (1.0 + pl.CAP_MARGIN)
            <= problem.force_cap
        ),
        problem.spec.speed_bounds[0],
        loop.speed,
        SPEED_STEPS,
    )
    if v_ok > 0.0:
        out.append(f"a speed of at most {v_ok:.4f} m/s (these gains)")
    if _single_layer_designs(problem):
        out.append("--single-layer (no cap: the stop alone protects, the limit on one layer)")
    raise InfeasibleError(
        f"{problem.lim_clamp:g} N cannot be met at {loop.speed:g} m/s{_worst(problem)}: the "
        f"force cap, the limit less {world:.2f} N of disturbance, payload weight and friction, is"
        f" {fmt(problem.force_cap, 'N')}, and free motion needs {fmt(need, 'N')} plus "
        f"{100 * pl.CAP_MARGIN:.0f} %; {_nearest(out)}"
    )


def softest_stiffness(problem: DesignProblem) -> float:
    """The softest K [N/m] whose worst error (at the lowest damping ratio) is admissible."""
    lp = problem.loop
    zeta = problem.spec.zeta_bounds[0]
    lo, hi = problem.bounds["stiffness"]

    def error(K: float) -> float:
        B = zeta * 2.0 * math.sqrt(K * lp.mass)
        err = cf.steady_error(lp.disturbance, K, lp.kp)
        return err + cf.ramp_lag(B, lp.speed, K, lp.law, lp.kp, lp.arm_damping)

    if error(hi) > problem.max_error:
        return math.inf
    if error(lo) <= problem.max_error:
        return lo
    for _ in range(60):  # geometric bisection
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if error(mid) <= problem.max_error else (mid, hi)
    return hi


def compliance_reason(problem: DesignProblem) -> str | None:
    """Why the compliance layer cannot hold the limit, with the nearest requests (None: it can,
    at the softest admissible stiffness, in closed form)."""
    if not problem.needs_compliance:
        return None
    lp = problem.loop
    K = softest_stiffness(problem)
    e = problem.compliance_estimate_error
    k_h = lp.human_stiffness
    if math.isinf(K):
        return None
    f = cf.compliance_force(problem.over_travel, K, k_h, lp.kp, lp.disturbance, e)
    if f <= problem.lim_clamp:
        return None
    c_ctrl = 1.0 / K + 1.0 / lp.kp
    depth = problem.lim_clamp * (c_ctrl + 1.0 / k_h) - lp.disturbance * c_ctrl - e / K
    out = []
    if depth > 0.0:
        s_c = lp.path_length - depth
        out.append(f"a clamp position of at least {s_c:.3f} m (over-travel {depth:.3f} m)")
    lim = _confirmed_limit(problem, f)
    if lim is not None:
        out.append(f"a force limit of at least {lim:.1f} N")
    if problem.needs_stop and _single_layer_designs(problem):
        out.append("--single-layer (the stop alone, the limit on one layer)")
    return (
        f"with the stop failed the clamp force after {problem.over_travel:.3f} m of over-travel "
        f"is {f:.1f} N even at the softest stiffness whose error is admissible "
        f"({K:.3g} N/m, worst error {1e3 * problem.max_error:.0f} mm); {_nearest(out)}"
    )
