"""The coupled loop's predicted stability against full Drake simulations.

:func:`stability_run` runs the station with given admittance gains either pressed into the
clamping scenario's body region (stop off, the reference 5 mm past the region's face, so the
contact stays engaged at a moderate force) or in free motion (a 5 cm line), logged every tick,
and classifies its end: **unstable** when the simulation diverged (a state left its physical
bound, :mod:`hrisafe.diagrams.state_bounds`, or the simulation failed), or when the tool's
oscillation over the last 0.5 s (peak to peak about its mean) is above :data:`OSCILLATION_TOL`
and has not decayed to less than :data:`DECAY_RATIO` of the 0.5 s before (sustained or growing).
:func:`predicted_limit` is the same loop's bound from :mod:`loop_stability` (nominal world, the
scenario's body stiffness and axis), so the two can be compared K by K.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np

from hrisafe.config import ScenarioConfig, load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.models.body_regions import load_region
from hrisafe.optimization.model import loop_stability as ls
from hrisafe.optimization.model.arm_axis import arm_axis

#: Peak-to-peak tool oscillation over the last 0.5 s above which a run is oscillating [m].
OSCILLATION_TOL = 1e-4
#: An oscillation that shrinks below this fraction of the previous 0.5 s is decaying [-].
DECAY_RATIO = 0.7
#: Motion axes of the check (world frame) and the line along each: start, contact, goal [m].
LINES = {
    "y": ((0.447, 0.003, 0.431), (0.447, -0.12, 0.431), (0.447, -0.125, 0.431)),
    "x": ((0.447, 0.003, 0.431), (0.55, 0.003, 0.431), (0.555, 0.003, 0.431)),
}
AXIS_DIRECTIONS = {"y": (0.0, -1.0, 0.0), "x": (1.0, 0.0, 0.0)}
FREE_LINE = 0.05  # [m] length of the free-motion line


@dc.dataclass(frozen=True)
class StabilityRun:
    """One Drake run's verdict (module docstring)."""

    stiffness: float  # [N/m]
    damping: float  # [N s/m]
    mode: str  # "clamping" or "free"
    axis: str  # "y" or "x"
    diverged: bool
    oscillation: float  # [m] peak-to-peak tool position about its mean, last 0.5 s
    previous: float  # [m] the same over the 0.5 s before
    peak_force: float  # [N] largest body force (0 in free motion)
    message: str | None = None  # what left which bound when (None: finished)

    @property
    def unstable(self) -> bool:
        if self.diverged or not math.isfinite(self.oscillation):
            return True
        return self.oscillation > OSCILLATION_TOL and self.oscillation >= (
            DECAY_RATIO * self.previous
        )


def stability_config(stiffness: float, damping: float, mode: str, axis: str) -> ScenarioConfig:
    """The scenario of :func:`stability_run` (6 s at 3 cm/s; logged every 1 ms)."""
    start, face, goal = (list(p) for p in LINES[axis])
    if mode == "free":
        cfg = load_scenario("move_to_position")
        u = np.asarray(AXIS_DIRECTIONS[axis])
        goal = list(np.asarray(start) + FREE_LINE * u)
        human = cfg.human
    else:
        cfg = load_scenario("clamping")
        human = dc.replace(cfg.human, position=face)
    return dc.replace(
        cfg,
        trajectory=dc.replace(cfg.trajectory, start=start, goal=goal),
        human=human,
        admittance=dc.replace(cfg.admittance, stiffness=[stiffness] * 3, damping=[damping] * 3),
        safety=dc.replace(cfg.safety, stop=False),
        duration=6.0,
        log_period=cfg.plant.time_step,
    ).validate()


def stability_run(stiffness: float, damping: float, mode: str = "clamping", axis: str = "y"):
    """Run :func:`stability_config` in Drake and classify its end (:class:`StabilityRun`)."""
    run = run_scenario(stability_config(stiffness, damping, mode, axis))
    t = np.asarray(run.log.get("time", np.zeros(0)))
    x = np.asarray(run.log.get("actual_position", np.zeros((0, 3))))
    end = float(t[-1]) if t.size else 0.0

    def swing(a: float, b: float) -> float:
        window = (t > a) & (t <= b)
        if not window.any():
            return math.inf
        seg = x[window] - x[window].mean(axis=0)
        return float(np.linalg.norm(seg, axis=1).max() * 2.0)

    force = run.log.get("body_force")
    peak = float(np.linalg.norm(force, axis=1).max()) if force is not None and len(force) else 0.0
    return StabilityRun(
        float(stiffness),
        float(damping),
        mode,
        axis,
        not run.finished,  # diverged, or the simulation failed
        swing(end - 0.5, end),
        swing(end - 1.0, end - 0.5),
        peak,
        run.summary.get("message"),
    )


def predicted_limit(damping: float, mode: str = "clamping", axis: str = "y", mass: float = 2.0):
    """The nominal loop's stable K interval at B (the clamping scenario's body, wall-backed,
    k in [0, k_H]; free: k = 0), from the Drake arm's Lambda and b along the axis."""
    cfg = load_scenario("clamping")
    k_h = 0.0 if mode == "free" else load_region(cfg.human.region, cfg.human.table).spring_constant
    arm = arm_axis(AXIS_DIRECTIONS[axis])
    bands = ls.LoopBands(
        arm_masses=(arm.mass,),
        model_arm_mass=arm.mass,
        arm_damping=arm.damping,
        latencies=(0,),
        human_stiffness_max=k_h,
    )
    return ls.stiffness_interval(bands, mass, damping)
