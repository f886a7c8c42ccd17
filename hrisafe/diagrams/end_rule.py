"""When a run's outcome is decided: the rule that ends a run early (``end_when_decided: true``).
Checked every :data:`CHECK_PERIOD` of simulated time, a run ends at the first check where all
four have held for :data:`HOLD_CHECKS` consecutive checks (:meth:`EndRule.decided`):

1. Inputs over: the push has ended (``start`` + ``duration``; a constant push is on for good
   from its start), and so have the injected faults (``start_time`` + the missed cycles). Runs
   with perception (a camera schedule) and joint-task runs are never ended early.
2. Arm at rest: every joint of the true arm slower than :data:`REST_SPEED`.
3. Reference done: the stop latched and is obeyed (``safety.stop``: the arm holds its retract
   pose whatever the line does), and, while a body is still pressed, :data:`FREED_WITHIN` has
   passed since the first check that saw the latch (the person's release is judged); or the
   line has ended (start time + path length / speed) and the stop cannot trip: disabled, or
   the estimate below :data:`QUIET_SHARE` of the threshold.
4. Body decided: no body region; or its force not rising (at most :data:`FORCE_TOL` above the
   last check) and the region pressed and at rest (slower than :data:`BODY_REST_SPEED`), or
   free of the arm and unable to come back: its signed distance to the arm's contact geometry
   beyond the farthest it can travel back, for a ``collision`` region on its return spring the
   amplitude sqrt(s^2 + m v^2 / k_return) of its energy (damping only shrinks it), within the
   joint's back travel; a ``clamping`` region, held by its viscous wall, only if not already
   moving towards the arm.

Everything comes from the root context at the check (true plant state, stop latch, estimate,
body force, the region's joint, SceneGraph's signed distance), never from the sensors. The
thresholds are ASSUMPTION: early-ended runs of every built-in scenario keep the full run's peak
and verdict (tests/diagrams/test_end_rule.py).
"""

from __future__ import annotations

import math

import numpy as np

from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.human import BACK_TRAVEL, RETURN_STIFFNESS
from hrisafe.models.gen3 import NUM_JOINTS

#: Simulated time between two checks of the rule [s].
CHECK_PERIOD = 0.05
#: Consecutive checks the rule must hold at before the run ends [-] (0.25 s).
HOLD_CHECKS = 5
#: Every joint of the arm slower than this counts as at rest [rad/s] (ASSUMPTION: at the Gen3's
#: reach of 0.9 m, 0.09 mm/s at the tool).
REST_SPEED = 1e-3
#: The region's joint slower than this counts as at rest [m/s] (ASSUMPTION).
BODY_REST_SPEED = 1e-4
#: A body force at most this much above the previous check counts as not rising [N].
FORCE_TOL = 1e-3
#: With the stop armed and not latched, the estimate must stay below this share of the stop
#: threshold [-] (ASSUMPTION: at rest the estimate is steady; the margin is left to sensor noise).
QUIET_SHARE = 0.8
#: A person clamped when the stop latched is to be freed within this time of it [s] (with the
#: release fraction ``hrisafe.diagrams.simulate.FREED_FRACTION``; ASSUMPTION: the project's
#: release criterion): while the body is pressed the rule does not end a run sooner.
FREED_WITHIN = 1.0
#: Clearance required beyond the farthest a free region can come back [m] (ASSUMPTION).
GAP_MARGIN = 1e-3


def motion_end(cfg: ScenarioConfig) -> float:
    """Time the trajectory's reference reaches its goal [s]."""
    t = cfg.trajectory
    return t.start_time + float(np.linalg.norm(np.subtract(t.goal, t.start))) / t.speed


def inputs_end(cfg: ScenarioConfig) -> float:
    """Time every timed input of ``cfg`` has ended [s] (rule 1); ``inf`` with perception and
    for the joint task (whose stiffness recovers slowly after its push: never ended early)."""
    if cfg.perception.enabled or cfg.task != "cartesian":
        return math.inf
    end = 0.0
    if cfg.push.profile != "none":
        push = cfg.push
        end = max(end, push.start + (0.0 if push.profile == "constant" else push.duration))
    if cfg.faults.any():
        burst = cfg.faults.missed_cycles * cfg.controller.period
        end = max(end, cfg.faults.start_time + burst)
    return end


def _eval(port, root):
    return np.asarray(port.Eval(port.get_system().GetMyContextFromRoot(root)), dtype=float)


class EndRule:
    """The module's rule for one built station; :meth:`decided` is called at each check."""

    def __init__(self, station):
        cfg = station.config
        self.station = station
        self.inputs_end = inputs_end(cfg)
        self.motion_end = motion_end(cfg)
        self.stop_armed = bool(cfg.safety.stop)
        self.quiet = QUIET_SHARE * float(cfg.safety.stop_threshold)
        self.held = 0
        self.last_force: float | None = None
        self.latch_seen: float | None = None  # [s] the first check that saw the stop latched

    def decided(self, root) -> str | None:
        """The reason the outcome is decided at this check (rules 1-4 held for
        :data:`HOLD_CHECKS` checks), or None."""
        reason = self._holds(root)
        self.held = self.held + 1 if reason is not None else 0
        return reason if self.held >= HOLD_CHECKS else None

    def _holds(self, root) -> str | None:
        station, t = self.station, root.get_time()
        ports = station.ports
        force = None
        if station.human is not None:
            force = float(np.linalg.norm(_eval(ports["body_force"], root)))
        rising = (
            force is not None
            and self.last_force is not None
            and force > self.last_force + FORCE_TOL
        )
        if t < self.inputs_end or rising:
            return None
        v = _eval(ports["robot_state"], root)[NUM_JOINTS:]
        if np.max(np.abs(v)) >= REST_SPEED:
            return None
        latched = self.stop_armed and "stop" in ports and _eval(ports["stop"], root)[0] >= 0.5
        if latched and self.latch_seen is None:
            self.latch_seen = t
        if latched and force is not None and force > FORCE_TOL:
            if t < self.latch_seen + FREED_WITHIN:  # pressed: not decided before the release
                return None
        if latched:
            reason = "the stop latched and the arm is at rest"
        elif t >= self.motion_end and self._stop_quiet(root):
            reason = "the motion ended and the arm is at rest"
        else:
            return None
        if station.human is None:
            return reason
        body = self._body(root, force)
        return None if body is None else f"{reason}; {body}"

    def _stop_quiet(self, root) -> bool:
        if not self.stop_armed or "estimated_force" not in self.station.ports:
            return True
        estimate = _eval(self.station.ports["estimated_force"], root)
        return float(np.linalg.norm(estimate)) < self.quiet

    def _body(self, root, force: float) -> str | None:
        """Rule 4 past the force check: the body's state in words, or None."""
        station = self.station
        human = station.human
        plant = station.plant
        plant_context = plant.GetMyContextFromRoot(root)
        s = float(human.joint.get_translation(plant_context))
        s_dot = float(human.joint.get_translation_rate(plant_context))
        if force > FORCE_TOL:
            if abs(s_dot) < BODY_REST_SPEED:
                return "the body is pressed and at rest"
            return None
        try:
            query = plant.get_geometry_query_input_port().Eval(plant_context)
            gap = query.ComputeSignedDistancePairClosestPoints(
                human.geometry_id, human.tool_tip_geometry_id
            ).distance
        except RuntimeError:  # a geometry pair without a signed distance: run to the end
            return None
        if human.spec.mode == "collision":
            amplitude = math.sqrt(s * s + human.spec.mass * s_dot * s_dot / RETURN_STIFFNESS)
            reach = s + min(amplitude, BACK_TRAVEL)  # [m] the face's largest move back
        elif s_dot > -BODY_REST_SPEED:
            reach = 0.0
        else:
            return None
        if gap > reach + GAP_MARGIN:
            return "the body is clear of the arm and cannot come back to it"
        return None
