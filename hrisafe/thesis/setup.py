"""The set-ups of the reproduced experiments: the plan (durations), the families of runs and the
geometry of a press or clamping along the move of the thesis, section 6.2.

Every config value an experiment depends on is set explicitly, as overrides on the built-in
``move_to_position`` scenario, so a change to a built-in scenario does not change the
reproduction. A *family* is one sweep: runs that share a set-up and differ in a grid of keys.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np

from hrisafe.defaults import (
    FORCE_LIMIT,
    KP_ORIENTATION,
    KP_POSITION,
    SPEED,
    THESIS_KD_ORIENTATION_FACTOR,
    THESIS_P_DESIRED,
    THESIS_P_HOME,
    VIRTUAL_MASS,
)
from hrisafe.diagrams.ik import flange_pose, solve_flange_position
from hrisafe.errors import ParameterError
from hrisafe.models.body_regions import load_region
from hrisafe.models.gen3 import EFFORT_LIMITS, HOME_Q, TOOL_TIP_OFFSET, TOOL_TIP_RADIUS
from hrisafe.thesis import metrics as tm

#: Base scenario of every family; every value that matters is overridden (module docstring).
BASE_SCENARIO = "move_to_position"
#: The person's push along +y in sections 6.1.1 / 6.1.2 (ASSUMPTION: 5 N; the thesis gives none).
PUSH_FORCE = 5.0  # [N]
#: When the desired line starts (and a push begins) [s].
START_TIME = 0.5
#: Direction of the move of section 6.2 (p_home -> p_desired is along -y).
MOVE_DIRECTION = (0.0, -1.0, 0.0)


@dc.dataclass(frozen=True)
class Plan:
    """Durations and geometry of the runs; ``quick`` shortens them (for tests).

    Attributes:
        quick: the shortened plan.
        move_distance: length of the move along -y [m] (full: p_home -> p_desired, 0.254 m).
        move_settle: simulated time after the desired line ends [s].
        contact_speed: speed of the press / clamping approach [m/s].
        contact_settle: time after the line ends in the press / clamping runs [s].
        clamp_gap: tool-tip-to-face gap at the start of the clamping runs [m]; None = the face
            where the Table 10 experiment puts it.
        push_duration: length of the push-and-release runs [s].
    """

    quick: bool
    move_distance: float
    move_settle: float
    contact_speed: float
    contact_settle: float
    clamp_gap: float | None
    push_duration: float


def make_plan(quick: bool = False) -> Plan:
    """The full plan (thesis geometry and speed) or the quick one (short moves, faster
    approaches)."""
    full_distance = float(np.linalg.norm(np.subtract(THESIS_P_DESIRED, THESIS_P_HOME)))
    if quick:
        return Plan(True, 0.045, 1.0, 0.1, 1.0, 0.01, 3.0)
    return Plan(False, full_distance, 3.0, SPEED, 2.0, None, 6.0)


def plan_goal_text(plan: Plan) -> str:
    """Where the move ends, in words."""
    if plan.quick:
        return f"a point {plan.move_distance:g} m away (quick plan)"
    return "p_desired"


@dc.dataclass(frozen=True)
class Family:
    """Runs sharing a set-up, one sweep: ``scenario`` + ``overrides``, over ``grid``."""

    id: str
    title: str
    overrides: tuple[str, ...]
    grid: dict
    scenario: str = BASE_SCENARIO


def family(fid: str, title: str, overrides, grid: dict) -> Family:
    """A family whose overrides leave out its grid keys (run_sweep refuses a key in both)."""
    kept = tuple(o for o in overrides if o.partition("=")[0] not in grid)
    return Family(fid, title, kept, grid)


def vector_text(v) -> str:
    """A vector as a ``--set`` value."""
    return "[" + ",".join(f"{float(x):.6g}" for x in v) + "]"


def run_duration(start_time: float, distance: float, speed: float, settle: float) -> float:
    """Length of a run [s]: the line's start, its travel and the settle, up to 10 ms."""
    return math.ceil((start_time + distance / speed + settle) * 100.0) / 100.0


def move_duration(plan: Plan) -> float:
    """Length of a move-to-position run of ``plan`` [s]."""
    return run_duration(START_TIME, plan.move_distance, SPEED, plan.move_settle)


def base_overrides(name: str) -> list[str]:
    """Overrides every family starts from: thesis chapter-6 controller, no person, no region."""
    return [
        f"name={name}",
        "task=cartesian",
        "log_period=0.001",
        "seed=0",
        f"admittance.mass={VIRTUAL_MASS}",
        "admittance.law=thesis",
        f"cartesian_pd.kp_position={KP_POSITION}",
        f"cartesian_pd.kp_orientation={KP_ORIENTATION}",
        "cartesian_pd.kd_position=null",
        f"cartesian_pd.kd_orientation={THESIS_KD_ORIENTATION_FACTOR * math.sqrt(KP_ORIENTATION)}",
        "cartesian_pd.nullspace=true",
        f"trajectory.start={vector_text(THESIS_P_HOME)}",
        f"trajectory.speed={SPEED}",
        f"trajectory.start_time={START_TIME}",
        "push.profile=none",
        "human.mode=none",
        f"safety.stop_threshold={FORCE_LIMIT}",
        "safety.stop=false",
        "safety.retract_distance=0.0",  # the thesis's arm held its pose after the stop
        "estimator.gain=200.0",
        "estimator.cutoff_hz=0.0",
        "estimator.deadband=0.0",
        "sensing.torque_noise_std=0.0",
        "sensing.torque_bias=[0,0,0,0,0,0,0]",
    ]


def move_overrides(name: str, plan: Plan) -> list[str]:
    """The move of section 6.2 along -y, ``plan.move_distance`` long."""
    goal = np.asarray(THESIS_P_HOME) + plan.move_distance * np.asarray(MOVE_DIRECTION)
    return base_overrides(name) + [
        f"trajectory.goal={vector_text(goal)}",
        f"duration={move_duration(plan)}",
    ]


def static_push_overrides(name: str, plan: Plan, hold: float) -> list[str]:
    """The robot holding p_home while a person pushes along +y for ``hold`` [s] and lets go."""
    return base_overrides(name) + [
        f"trajectory.goal={vector_text(THESIS_P_HOME)}",
        f"duration={plan.push_duration}",
        "push.profile=hold_release",
        f"push.force=[0,{PUSH_FORCE},0]",
        f"push.start={START_TIME}",
        f"push.duration={hold}",
    ]


@dc.dataclass(frozen=True)
class ContactGeometry:
    """Where the tool meets a region on a move along u from the start (all in W).

    Attributes:
        approach: unit direction u of the move [-].
        leading_point: the tool tip's leading point at the start [m].
        face: a point of the region's face on the path [m].
        gap: distance along u from the leading point to the face [m].
        travel: length of the desired line [m].
        depth: how far the desired line ends past the first touch, travel - gap [m].
        lever: horizontal distance of the touch point from the base axis, perpendicular to u
            (joint 1's lever for the contact force) [m].
    """

    approach: np.ndarray
    leading_point: np.ndarray
    face: np.ndarray
    gap: float
    travel: float
    depth: float
    lever: float

    @property
    def goal(self) -> np.ndarray:
        return np.asarray(THESIS_P_HOME) + self.travel * self.approach


def contact_geometry(
    gap: float | None = None, depth: float | None = None, face=None, goal=None
) -> ContactGeometry:
    """The contact geometry of a move from p_home along -y (tool orientation of the Kinova home).

    Give either ``gap`` and ``depth`` [m] (the face and goal follow) or ``face`` and ``goal``
    [m] (the gap and depth follow).
    """
    u = np.asarray(MOVE_DIRECTION, dtype=float)
    start = np.asarray(THESIS_P_HOME, dtype=float)
    R_home = flange_pose(HOME_Q)[1]
    q0 = solve_flange_position(start, seed=HOME_Q, R_target=R_home)
    R0 = flange_pose(q0)[1]
    leading = start + R0 @ np.array([0.0, 0.0, TOOL_TIP_OFFSET]) + TOOL_TIP_RADIUS * u
    if face is None:
        if gap is None or depth is None:
            raise ParameterError("contact_geometry needs gap and depth, or face and goal")
        face = leading + gap * u
        travel = gap + depth
    else:
        face = np.asarray(face, dtype=float)
        gap = float((face - leading) @ u)
        travel = float((np.asarray(goal, dtype=float) - start) @ u)
        depth = travel - gap
    touch = leading + gap * u
    lever = abs(float(touch[0] * u[1] - touch[1] * u[0]))
    return ContactGeometry(
        u, leading, np.asarray(face), float(gap), float(travel), float(depth), lever
    )


def contact_overrides(
    name: str,
    plan: Plan,
    geometry: ContactGeometry,
    region: tuple[str, str],
    speed: float,
) -> list[str]:
    """A move along ``geometry`` into a backed body ``region`` (name, table) at ``speed``."""
    duration = run_duration(START_TIME, geometry.travel, speed, plan.contact_settle)
    return base_overrides(name) + [
        f"trajectory.goal={vector_text(geometry.goal)}",
        f"trajectory.speed={speed}",
        f"duration={duration}",
        "human.mode=clamping",
        f"human.region={region[0]}",
        f"human.table={region[1]}",
        f"human.position={vector_text(geometry.face)}",
    ]


def human_stiffness(region: tuple[str, str]) -> float:
    """Spring constant [N/m] of a body ``region`` (name, table)."""
    return float(load_region(region[0], region[1]).spring_constant)


def push_capacity(geometry: ContactGeometry) -> float:
    """The arm's static push capacity [N] at ``geometry``'s touch (joint 1's peak torque)."""
    return tm.push_capacity(float(EFFORT_LIMITS[0]), geometry.lever)
