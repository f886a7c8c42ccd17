"""The robust bound K_max(M, B) of the coupled loop as a table the gain design can use.

:class:`StiffnessBoundary` holds ln K_max on a log grid of virtual masses and dampings, the
smallest :func:`loop_stability.stiffness_limit` over the axes it is built for, interpolated
bilinearly in (ln M, ln B) the same way by the NLP (a CasADi interpolant whose values are NLP
parameters) and by :meth:`StiffnessBoundary.limit`. Grid values are computed where a design
lands (:meth:`StiffnessBoundary.refine`), so a bound that does not bind costs one stability
check of the final gains, not a whole table.

The bound holds with margins (:data:`MARGIN_FACTORS`, :data:`LONG_PERIOD`): a gain set passes
only if the loop also stays robustly stable with K doubled, B halved, M halved, and rebuilt at
the longer period, each alone. A design is thereby kept off the stability edges that
:mod:`hrisafe.optimization.model.stability_margins` measures and the verdict checks. The longer
period is required only where the Cartesian PD itself holds it against the body region
(:func:`pd_holds`); against stiff regions (hand, wrist) it does not with any admittance gains,
and the design's period edge is then a limit of the controller, stated, not designed away.
"""

from __future__ import annotations

import dataclasses as dc
import functools
import math

import numpy as np

from hrisafe.optimization.model.loop_stability import (
    DECAY_MARGIN,
    LoopBands,
    StiffnessInterval,
    axis_bands,
    robustly_stable,
    stiffness_interval,
)
from hrisafe.optimization.model.reduced_model import LoopParams

#: Size of the NLP's table (fixed: the NLP is built once): masses x dampings, log-spaced over
#: the design's box bounds (a fixed mass fills every row).
NUM_MASSES = 3
NUM_DAMPINGS = 25
#: The person's stiffness range the bound holds over is [0, scale k_H]: the top of
#: ``gen3_realistic``'s ``human.stiffness_scale`` band.
HUMAN_STIFFNESS_SCALE = 1.25
#: The task's motion axis (world frame), along which the bound is a design constraint.
MOTION_AXIS = (0.0, -1.0, 0.0)
#: The factors a design must hold, each alone: (parameter, factor on it) [-]. K up, B and M down
#: are the directions in which the filter's mode meets the PD's contact mode or loses damping
#: (ASSUMPTION: a factor of 2 covers a mis-set gain and the arm's apparent mass error).
MARGIN_FACTORS = (("stiffness", 2.0), ("damping", 0.5), ("mass", 0.5))
#: The longer controller period a design must hold [s]: a 500 Hz loop, the rate ROS users of
#: the Gen3's Kortex API report running at.
LONG_PERIOD = 0.002
#: The admittance held still for :func:`pd_holds`: a damping [N s/m] (the design box's top) and
#: stiffness [N/m] at which its reference barely moves under any contact force.
STILL_DAMPING = 1e5
STILL_STIFFNESS = 1.0
#: Ratio between the transverse dampings :func:`transverse_damping` tries [-].
TRANSVERSE_STEP = 1.25
#: The axes across the motion (:func:`other_axes`): along x the arm is three times heavier
#: (2.67 kg at HOME_Q) and less damped (12.5 N s/m), so its PD contact mode is slower and
#: lightly damped, and low-damping gains the motion axis accepts can oscillate there: their
#: damping is designed apart (:func:`transverse_damping`).
OTHER_AXES = ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0))


@dc.dataclass(frozen=True)
class MarginCase:
    """One gain set the loop must hold: the design's (M, B, K) times these factors, on these
    bands (the design's period, or :data:`LONG_PERIOD`)."""

    axes: tuple[LoopBands, ...]
    mass_factor: float = 1.0  # [-]
    damping_factor: float = 1.0  # [-]
    stiffness_factor: float = 1.0  # [-]


def margin_cases(
    axes: tuple[LoopBands, ...], long_axes: tuple[LoopBands, ...] | None
) -> tuple[MarginCase, ...]:
    """The design's own gains on ``axes``, each of :data:`MARGIN_FACTORS` alone, and the gains
    on ``long_axes`` (the loop rebuilt at :data:`LONG_PERIOD`; None: not required)."""
    cases = [MarginCase(axes)]
    cases += [MarginCase(axes, **{f"{parameter}_factor": f}) for parameter, f in MARGIN_FACTORS]
    if long_axes is not None:
        cases.append(MarginCase(long_axes))
    return tuple(cases)


@functools.lru_cache(maxsize=4096)
def cases_hold(
    cases: tuple[MarginCase, ...],
    mass: float,
    damping: float,
    stiffness: float,
    margin: float = DECAY_MARGIN,
) -> bool:
    """:func:`robustly_stable` on every axis of every case, at (M [kg], B [N s/m], K [N/m])
    times the case's factors. Cached: a pure function of its arguments (a design asks it again
    at the same gains: the table's refinement, the design's evaluation, its record)."""
    return all(
        robustly_stable(
            bands,
            mass * case.mass_factor,
            damping * case.damping_factor,
            stiffness * case.stiffness_factor,
            margin,
        )
        for case in cases
        for bands in case.axes
    )


class StiffnessBoundary:
    """The robustly stable K(M, B) [N/m] on a log grid, filled where the design looks.

    At grid point (``masses[i]`` [kg], ``dampings[j]`` [N s/m]), ``log_low[i, j]`` and
    ``log_high[i, j]`` are ln of the ends of the stable interval of K, the intersection over
    ``cases`` (:func:`margin_cases`: the design's gains and each margin) and their axes of
    :func:`loop_stability.stiffness_interval`; between grid points both are
    interpolated bilinearly in (ln M, ln B), the same way by :meth:`interval` and by the NLP
    (:meth:`tables`, :meth:`unit_coordinates`). A grid value is computed the first time a
    design lands next to it unstable (:meth:`refine`); until then it is the box (no
    constraint). Computing every value up front would cost ~0.1-0.5 s per (axis, M, B) for a
    bound that binds only at low damping ratios.
    """

    def __init__(self, cases, masses, dampings, k_box: tuple[float, float], margin=DECAY_MARGIN):
        self.cases = tuple(cases)
        self.axes = self.cases[0].axes  # the design's own bands (its period)
        self.masses = tuple(float(m) for m in masses)
        self.dampings = tuple(float(b) for b in dampings)
        self.k_box = (float(k_box[0]), float(k_box[1]))  # [N/m]
        self.margin = float(margin)
        shape = (len(self.masses), len(self.dampings))
        self.log_low = np.full(shape, math.log(self.k_box[0]))
        self.log_high = np.full(shape, math.log(self.k_box[1]))
        self.computed = np.zeros(shape, dtype=bool)

    def unit_coordinates(self, mass, damping):
        """(u_M, u_B): the point's position on the ln-spaced grid, 0 to 1 (floats or CasADi)."""
        u = []
        for grid, value in ((self.masses, mass), (self.dampings, damping)):
            span = math.log(grid[-1] / grid[0]) if len(grid) > 1 else 0.0
            u.append(0.0 * value if span == 0.0 else (_log(value) - math.log(grid[0])) / span)
        return tuple(u)

    def tables(self) -> tuple[np.ndarray, np.ndarray]:
        """(ln low, ln high), :data:`NUM_MASSES` rows (a single mass repeated) x the dampings."""
        out = []
        for rows in (self.log_low, self.log_high):
            out.append(np.repeat(rows, NUM_MASSES, axis=0) if rows.shape[0] == 1 else rows.copy())
        return out[0], out[1]

    def interval(self, mass: float, damping: float) -> StiffnessInterval:
        """The stable K interval [N/m] at (M, B), interpolated as the NLP does."""
        u_m, u_b = (min(max(float(u), 0.0), 1.0) for u in self.unit_coordinates(mass, damping))
        ends = []
        for tab in self.tables():
            ub = np.linspace(0.0, 1.0, tab.shape[1])
            per_mass = np.array([np.interp(u_b, ub, row) for row in tab])
            um = np.linspace(0.0, 1.0, tab.shape[0])
            ends.append(float(math.exp(np.interp(u_m, um, per_mass))))
        return StiffnessInterval(ends[0], ends[1])

    def stable(self, mass: float, damping: float, stiffness: float) -> bool:
        """:func:`cases_hold` for this boundary's cases, at these gains."""
        return cases_hold(self.cases, mass, damping, stiffness, self.margin)

    def exact_interval(self, mass: float, damping: float) -> StiffnessInterval:
        """The K [N/m] at (M, B) stable in every case (the margins), within the box
        (:func:`exact_interval`)."""
        return exact_interval(self.cases, float(mass), float(damping), self.k_box, self.margin)

    def refine(self, mass: float, damping: float, stiffness: float) -> bool:
        """Make the tables exclude (M, B, K) if the loop is not robustly stable there.

        Computes the grid values around (M, B) not yet computed; when all were, narrows them
        to the exact interval at (M, B) (a flat cut through the cell). Returns True if the
        tables changed (the design must be solved again), False if the gains are robustly
        stable.
        """
        if self.stable(mass, damping, stiffness):
            return False
        cell = [
            (i, j)
            for i in self._bracket(self.masses, mass)
            for j in self._bracket(self.dampings, damping)
        ]
        todo = [(i, j) for i, j in cell if not self.computed[i, j]]
        for i, j in todo:
            self._set(i, j, self.exact_interval(self.masses[i], self.dampings[j]))
            self.computed[i, j] = True
        if not todo:
            here = self.exact_interval(mass, damping)
            for i, j in cell:
                lo = max(math.exp(self.log_low[i, j]), here.low)
                hi = min(math.exp(self.log_high[i, j]), here.high)
                self._set(i, j, StiffnessInterval(lo, hi))
        return True

    def _set(self, i: int, j: int, iv: StiffnessInterval) -> None:
        if iv.empty:  # nothing stable: an inverted interval one e-fold outside the box
            iv = StiffnessInterval(math.e * self.k_box[1], self.k_box[0] / math.e)
        self.log_low[i, j], self.log_high[i, j] = math.log(iv.low), math.log(iv.high)

    @staticmethod
    def _bracket(grid: tuple[float, ...], value: float) -> list[int]:
        j = int(np.searchsorted(grid, value))
        return sorted({min(max(j - 1, 0), len(grid) - 1), min(j, len(grid) - 1)})


@functools.lru_cache(maxsize=4096)
def exact_interval(
    cases: tuple[MarginCase, ...],
    mass: float,
    damping: float,
    k_box: tuple[float, float],
    margin: float = DECAY_MARGIN,
) -> StiffnessInterval:
    """The K [N/m] at (M [kg], B [N s/m]) robustly stable in every case, within ``k_box``: the
    intersection of each case's stable interval (:func:`loop_stability.stiffness_interval` on
    each of its axes, at its factors on M and B), divided by its stiffness factor. Cached: a
    pure function of its arguments, shared by every design that looks at the same point."""
    low, high = k_box
    for case in cases:
        f = case.stiffness_factor
        for bands in case.axes:
            iv = stiffness_interval(
                bands,
                mass * case.mass_factor,
                damping * case.damping_factor,
                margin,
                k_min=k_box[0] * f,
                k_top=k_box[1] * f,
            )
            low, high = max(low, iv.low / f), min(high, iv.high / f)
    return StiffnessInterval(low, high)


def _log(value):
    return math.log(value) if isinstance(value, (int, float, np.floating)) else value.log()


def _controller(loop: LoopParams) -> dict:
    return dict(
        kp=loop.kp,
        kd=loop.kd,
        estimator_alpha=1.0 - math.exp(-loop.estimator_gain * loop.dt),
        dt=loop.dt,
    )


def loop_axes(loop: LoopParams, latencies: tuple[int, ...] = (0, 1, 2)) -> tuple[LoopBands, ...]:
    """The bands along the motion axis of a reduced loop (its PD, estimator, body region,
    its Lambda and b), as the design's constraint holds them; ``latencies`` [samples]: the
    extra latencies it must stay stable with (the uncertainty set's, from the design)."""
    k_max = HUMAN_STIFFNESS_SCALE * loop.human_stiffness
    bands = axis_bands(
        k_max,
        loop.human_mass,
        MOTION_AXIS,
        latencies=tuple(latencies),
        arm_mass=loop.arm_mass,
        arm_damping=loop.arm_damping,
        **_controller(loop),
    )
    return (bands,)


def pd_holds(axes: tuple[LoopBands, ...], mass: float) -> bool:
    """Whether the PD alone is robustly stable on ``axes``: the loop with the admittance's
    reference held still (:data:`STILL_DAMPING`, :data:`STILL_STIFFNESS`, virtual mass
    ``mass`` [kg]), so that no admittance gains are to blame for an instability."""
    return all(robustly_stable(b, mass, STILL_DAMPING, STILL_STIFFNESS) for b in axes)


def _period_cases(axes_of, loop: LoopParams, mass: float, latencies) -> tuple[MarginCase, ...]:
    """:func:`margin_cases` on ``axes_of(loop, latencies)`` at the loop's own period and, where
    the PD holds it there (:func:`pd_holds`, virtual mass ``mass`` [kg]), rebuilt at
    :data:`LONG_PERIOD` (the estimator's step and the delays in samples with it)."""
    long_axes = axes_of(loop.replace(dt=LONG_PERIOD), latencies)
    required = long_axes if pd_holds(long_axes, mass) else None
    return margin_cases(axes_of(loop, latencies), required)


def loop_cases(loop: LoopParams, latencies: tuple[int, ...] = (0, 1, 2)) -> tuple[MarginCase, ...]:
    """The margin cases along the motion axis (:func:`loop_axes`), at the loop's virtual mass."""
    return _period_cases(loop_axes, loop, loop.mass, latencies)


def other_axes(loop: LoopParams, latencies: tuple[int, ...] = (0, 1, 2)) -> tuple[LoopBands, ...]:
    """The bands of :data:`OTHER_AXES` (the arm's own Lambda and b there)."""
    k_max = HUMAN_STIFFNESS_SCALE * loop.human_stiffness
    return tuple(
        axis_bands(k_max, loop.human_mass, d, latencies=tuple(latencies), **_controller(loop))
        for d in OTHER_AXES
    )


def transverse_damping(
    loop: LoopParams,
    mass: float,
    damping: float,
    stiffness: float,
    top: float,
    latencies: tuple[int, ...] = (0, 1, 2),
) -> float | None:
    """The damping [N s/m] of the axes across the motion (:data:`OTHER_AXES`): the smallest of
    ``damping`` times powers of :data:`TRANSVERSE_STEP`, up to ``top``, at which both axes hold
    every margin case (:func:`margin_cases`; the longer period where the PD holds it there), at
    the design's M [kg] and K [N/m]; None when none up to ``top`` does.

    Across the motion the arm is heavier and less damped (along x Lambda 2.67 kg, b 12.5 N s/m
    at HOME_Q), and the motion axis's B can leave its PD contact mode unstable there."""
    cases = transverse_cases(loop, mass, latencies)
    b = float(damping)
    while b <= top * (1.0 + 1e-12):
        if cases_hold(cases, mass, b, stiffness):
            return b
        b *= TRANSVERSE_STEP
    return None


def transverse_cases(
    loop: LoopParams, mass: float, latencies: tuple[int, ...] = (0, 1, 2)
) -> tuple[MarginCase, ...]:
    """The margin cases across the motion (:func:`other_axes`), at virtual mass ``mass`` [kg]."""
    return _period_cases(other_axes, loop, mass, latencies)


def axis_values(motion: float, transverse: float) -> list[float]:
    """A per-axis gain [x, y, z] (world frame): ``motion`` along :data:`MOTION_AXIS`,
    ``transverse`` along the others."""
    return [motion if c != 0.0 else transverse for c in MOTION_AXIS]


def boundary_for(
    cases: tuple[MarginCase, ...],
    mass_bounds: tuple[float, float],
    damping_bounds: tuple[float, float],
    k_box: tuple[float, float],
) -> StiffnessBoundary:
    """A new, lazily filled boundary of these cases over the design's box bounds: its tables
    are refined by one design only, so a design does not depend on the ones made before it
    (their grid values are shared through :func:`exact_interval`'s cache)."""
    lo, hi = mass_bounds
    masses = (lo,) if hi == lo else tuple(np.geomspace(lo, hi, NUM_MASSES))
    dampings = tuple(np.geomspace(*damping_bounds, NUM_DAMPINGS))
    return StiffnessBoundary(cases, masses, dampings, k_box)
