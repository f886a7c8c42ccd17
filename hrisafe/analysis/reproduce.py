"""``hrisafe reproduce``: the thesis's experiments (chapters 5.3.1 and 6) re-run in simulation.

The thesis (000_7a30b0b52b2b1847.txt) measured a real Kinova Gen3 with a person pushing the tool
by hand and reported what it saw as tables and behaviour words. This module re-runs each
experiment in the Drake station (:mod:`hrisafe.diagrams`) and writes, per experiment, a CSV table
and PNG figures beside the thesis's values, plus ``reproduce.md`` (and ``reproduce.json``): for
every comparison the thesis value, the simulated value, agree/disagree and, where they disagree,
the likely cause.

Experiments (``--only`` names):

==============  ===============================================================================
``table7``      Table 7 (5.3.1): the three preliminary gain rows on the move along -y
``figures25_27`` Figures 25-27 (5.3.1): K_P,pos = 200 / 1800 / 3200 (K_P,ori = 200), Y tracking
``b0``          6.1.1 (B = 0): push, release, oscillation
``k0``          6.1.2 (K = 0): push, release, no return
``table8``      Table 8 (6.1.3): force against K at B = 250 (a press against a hand)
``table9``      Table 9 (6.1.4): behaviour classes derived from the runs above
``table10``     Table 10 and Figures 41-44 (6.2): move to position and clamping for three (B, K)
==============  ===============================================================================

Runs go through :func:`hrisafe.analysis.sweep.run_sweep` (worker processes), one sweep per
*family* of runs that share a set-up and differ in a grid of config keys; the sweep folders are
kept under ``<out>/runs/<family>/`` with their journals and each run's resolved ``.yaml`` and a
decimated trace. Every config value an experiment depends on is set explicitly (overrides on the
built-in ``move_to_position`` scenario), so a change to a built-in scenario does not change the
reproduction.

Agreement rules (stated, not tuned per row): a thesis number agrees with a simulated one within
:data:`AGREE_RELATIVE` (25 %: the thesis's values come from one person's push on one arm, read
off plots); a thesis band (e.g. "1-5 mm") agrees when the simulated value lies in it with its
edges widened by :data:`BAND_TOLERANCE` (10 %); a behaviour word agrees when the class derived
with the thresholds of :mod:`hrisafe.analysis.reproduce_metrics` is the same word.
"""

from __future__ import annotations

import csv
import dataclasses as dc
import io
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from hrisafe.analysis import reproduce_metrics as rm
from hrisafe.errors import ConfigError, ParameterError, UnknownNameError
from hrisafe.io import save_figure, write_json, write_text
from hrisafe.thesis.constants import (
    KP_ORIENTATION,
    KP_POSITION,
    SPEED,
    THESIS_P_DESIRED,
    THESIS_P_HOME,
    VIRTUAL_MASS,
)

#: A thesis number and a simulated one agree within this relative difference [-].
AGREE_RELATIVE = 0.25
#: A thesis band's edges are widened by this fraction when checking a simulated value [-].
BAND_TOLERANCE = 0.10
#: Closed-form checks (simulation against its own model's closed form) pass within this [-].
CHECK_RELATIVE = 0.05

#: Base scenario of every family; every value that matters is overridden (module docstring).
BASE_SCENARIO = "move_to_position"
MASS = VIRTUAL_MASS  # [kg]

# ----------------------------------------------------------------------------------------------
# The thesis's numbers (000_7a30b0b52b2b1847.txt)

#: Table 7 (section 5.3.1), rows as printed: M, B, K per axis; K_P, K_D as [position, orientation].
THESIS_TABLE_7 = (
    {
        "row": 1,
        "M": 2.0,
        "B": 20.0,
        "K": 200.0,
        "kp": (1000.0, 100.0),
        "kd": (500.0, 30.0),
        "following": rm.FOLLOW_BAD,
        "gravity": None,
        "behaviour": "Difficulty by moving along the path.",
    },
    {
        "row": 2,
        "M": 2.0,
        "B": 3.0,
        "K": 100.0,
        "kp": (1800.0, 50.0),
        "kd": (130.0, 20.0),
        "following": rm.FOLLOW_GOOD,
        "gravity": rm.GRAVITY_SAG,
        "behaviour": "Good following of the trajectory. The gravity is not completely compensated.",
    },
    {
        "row": 3,
        "M": 2.0,
        "B": 3.0,
        "K": 200.0,
        "kp": (1800.0, 50.0),
        "kd": (130.0, 20.0),
        "following": rm.FOLLOW_GOOD,
        "gravity": rm.GRAVITY_OK,
        "behaviour": "Good following of the trajectory. The gravity is completely compensated.",
    },
)
#: Table 7 row 1 re-run with eq. 5.10's K_D,ori = 0.4 sqrt(100) = 4 N m s/rad (a diagnostic: is
#: the printed K_D,ori = 30 what makes row 1 misbehave?).
TABLE7_DIAGNOSTIC_KD_ORI = 4.0  # [N m s/rad]
#: Figures 25-27 (section 5.3.1): K_P,pos [N/m] along Y, K_P,ori = 200 N m/rad.
THESIS_FIGURE_KP = (200.0, 1800.0, 3200.0)
#: Table 8 (section 6.1.3, B = 250 N s/m): K [N/m] -> "actuator force" [N].
THESIS_TABLE_8 = ((50.0, 5.0), (300.0, 50.0), (750.0, 100.0), (3000.0, 150.0))
THESIS_TABLE_8_DAMPING = 250.0  # [N s/m] "the optimal parameter recommended by the Kinova guide"
#: Table 10 (section 6.2.3, B = 25 N s/m), plus the K = 150 row of its closing text:
#: (K [N/m], wrench force as printed, force band [N], position error as printed, error band [m]).
THESIS_TABLE_10 = (
    (1500.0, "1500 N", (1500.0, 1500.0), "< 1 mm", (None, 1e-3)),
    (36.0, "36 N", (36.0, 36.0), "> 1 cm", (1e-2, None)),
    (150.0, "<= 40 N", (None, 40.0), "1-5 mm", (1e-3, 5e-3)),
)
THESIS_TABLE_10_DAMPING = 25.0  # [N s/m]
#: Section 6.2.1 / Figure 41: the analytic design K = 9000, B = 25, "1 mm of position error ...
#: and an overshoot less than 0.1".
THESIS_ANALYTIC_K = 9000.0  # [N/m]

# ----------------------------------------------------------------------------------------------
# Set-ups

#: Table 8: how far the reference is driven past the first touch of the hand [m]. ASSUMPTION:
#: the thesis does not give the person's displacement; 0.10 m is what makes the series closed
#: form give the thesis's 5 N at K = 50 N/m (5 N x (1/50 + 1/1800 + 1/75000) m/N = 0.103 m).
PRESS_DEPTH = 0.10
#: Table 8: gap between the tool tip and the hand at the start [m] (ASSUMPTION: small, so the
#: press starts at once).
PRESS_GAP = 0.005
#: Table 8: the person's hand (ISO/TS 15066 Table A.3, hands and fingers: 75 N/mm, 0.6 kg).
PRESS_REGION = ("hand_fingers", "iso_ts_15066")
#: Table 10 clamping: the built-in clamping scenario's region (thesis Table 1 neck front/larynx,
#: CSF 35 N, CC 10 N/mm) with its face on the path at y = -0.12 m (ASSUMPTION: the thesis gives
#: no position for the 35 N case).
CLAMP_REGION = ("neck_front_larynx", "thesis_table_1")
CLAMP_FACE = (0.447, -0.12, 0.431)  # [m]
#: Sections 6.1.1 / 6.1.2: the person's push along +y (ASSUMPTION: 5 N; the thesis gives none).
PUSH_FORCE = 5.0  # [N]
#: 6.1.1: hold before the release [s] (ASSUMPTION: 0.25 s, releasing both K = 150 and K = 600
#: references mid-swing, |sin(omega T / 2)| = 0.88 and 0.83).
B0_HOLD = 0.25
B0_STIFFNESS = (150.0, 600.0)  # [N/m] the built-in value and one above the thesis's "K > 500"
#: 6.1.2: hold [s] and the damping values [N s/m] (6.1.2: "a variation of B ... does not affect").
K0_HOLD = 0.6
K0_DAMPING = (25.0, 100.0)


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
            at :data:`CLAMP_FACE`.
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


@dc.dataclass(frozen=True)
class Family:
    """Runs sharing a set-up, one sweep: ``scenario`` + ``overrides``, over ``grid``."""

    id: str
    title: str
    overrides: tuple[str, ...]
    grid: dict
    scenario: str = BASE_SCENARIO


def _vec(v) -> str:
    return "[" + ",".join(f"{float(x):.6g}" for x in v) + "]"


def _duration(start_time: float, distance: float, speed: float, settle: float) -> float:
    return math.ceil((start_time + distance / speed + settle) * 100.0) / 100.0


def _base(name: str) -> list[str]:
    """Overrides every family starts from: thesis chapter-6 controller, no person, no region."""
    return [
        f"name={name}",
        "task=cartesian",
        "log_period=0.001",
        "seed=0",
        f"admittance.mass={MASS}",
        "admittance.law=thesis",
        f"cartesian_pd.kp_position={KP_POSITION}",
        f"cartesian_pd.kp_orientation={KP_ORIENTATION}",
        "cartesian_pd.kd_position=null",
        "cartesian_pd.kd_orientation=null",
        "cartesian_pd.nullspace=true",
        f"trajectory.start={_vec(THESIS_P_HOME)}",
        f"trajectory.speed={SPEED}",
        "trajectory.start_time=0.5",
        "push.profile=none",
        "human.mode=none",
        "safety.stop_threshold=35.0",
        "safety.stop=false",
        "estimator.gain=200.0",
        "estimator.noise_std=0.0",
        "estimator.cutoff_hz=0.0",
        "estimator.deadband=0.0",
        "estimator.bias=[0,0,0,0,0,0,0]",
    ]


def _move(name: str, plan: Plan) -> list[str]:
    goal = np.asarray(THESIS_P_HOME) + plan.move_distance * np.array([0.0, -1.0, 0.0])
    duration = _duration(0.5, plan.move_distance, SPEED, plan.move_settle)
    return _base(name) + [f"trajectory.goal={_vec(goal)}", f"duration={duration}"]


def _static_push(name: str, plan: Plan, hold: float) -> list[str]:
    return _base(name) + [
        f"trajectory.goal={_vec(THESIS_P_HOME)}",
        f"duration={plan.push_duration}",
        "push.profile=hold_release",
        f"push.force=[0,{PUSH_FORCE},0]",
        "push.start=0.5",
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
    from hrisafe.diagrams.ik import flange_pose, solve_flange_position
    from hrisafe.models.gen3 import HOME_Q, TOOL_TIP_OFFSET, TOOL_TIP_RADIUS

    u = np.array([0.0, -1.0, 0.0])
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


def _contact_run(name: str, plan: Plan, geometry: ContactGeometry, region, speed) -> list[str]:
    duration = _duration(0.5, geometry.travel, speed, plan.contact_settle)
    return _base(name) + [
        f"trajectory.goal={_vec(geometry.goal)}",
        f"trajectory.speed={speed}",
        f"duration={duration}",
        "human.mode=clamping",
        f"human.region={region[0]}",
        f"human.table={region[1]}",
        f"human.position={_vec(geometry.face)}",
    ]


def press_geometry() -> ContactGeometry:
    """Table 8's press against the hand (:data:`PRESS_GAP`, :data:`PRESS_DEPTH`)."""
    return contact_geometry(gap=PRESS_GAP, depth=PRESS_DEPTH)


def clamp_geometry(plan: Plan) -> ContactGeometry:
    """Table 10's clamping: the face at :data:`CLAMP_FACE` and the goal p_desired (full plan);
    the quick plan keeps the same depth past the touch with a ``clamp_gap`` start gap."""
    full = contact_geometry(face=CLAMP_FACE, goal=THESIS_P_DESIRED)
    if plan.clamp_gap is None:
        return full
    return contact_geometry(gap=plan.clamp_gap, depth=full.depth)


def families(plan: Plan) -> dict[str, Family]:
    """Every family of runs, by id."""
    fams = []
    r1 = THESIS_TABLE_7[0]
    fams.append(
        Family(
            "table7_row1",
            "Table 7 row 1",
            tuple(
                _move("thesis_table7_row1", plan)
                + [
                    f"admittance.damping={r1['B']}",
                    f"cartesian_pd.kp_position={r1['kp'][0]}",
                    f"cartesian_pd.kp_orientation={r1['kp'][1]}",
                    f"cartesian_pd.kd_position={r1['kd'][0]}",
                ]
            ),
            # The printed K_D,ori and, as a diagnostic, eq. 5.10's 0.4 sqrt(K_P,ori).
            {"cartesian_pd.kd_orientation": [r1["kd"][1], TABLE7_DIAGNOSTIC_KD_ORI]},
        )
    )
    r2 = THESIS_TABLE_7[1]
    fams.append(
        Family(
            "table7_rows23",
            "Table 7 rows 2-3",
            tuple(
                _move("thesis_table7_rows23", plan)
                + [
                    f"admittance.damping={r2['B']}",
                    f"cartesian_pd.kp_position={r2['kp'][0]}",
                    f"cartesian_pd.kp_orientation={r2['kp'][1]}",
                    f"cartesian_pd.kd_position={r2['kd'][0]}",
                    f"cartesian_pd.kd_orientation={r2['kd'][1]}",
                ]
            ),
            {"admittance.stiffness": [THESIS_TABLE_7[1]["K"], THESIS_TABLE_7[2]["K"]]},
        )
    )
    r3 = THESIS_TABLE_7[2]
    fams.append(
        Family(
            "figures25_27",
            "Figures 25-27",
            tuple(
                _move("thesis_figures25_27", plan)
                + [
                    f"admittance.damping={r3['B']}",
                    f"admittance.stiffness={r3['K']}",
                    f"cartesian_pd.kp_orientation={KP_ORIENTATION}",
                ]
            ),
            {"cartesian_pd.kp_position": list(THESIS_FIGURE_KP)},
        )
    )
    fams.append(
        Family(
            "b0",
            "6.1.1 B = 0",
            tuple(_static_push("thesis_b0", plan, B0_HOLD) + ["admittance.damping=0"]),
            {"admittance.stiffness": list(B0_STIFFNESS)},
        )
    )
    fams.append(
        Family(
            "k0",
            "6.1.2 K = 0",
            tuple(_static_push("thesis_k0", plan, K0_HOLD) + ["admittance.stiffness=0"]),
            {"admittance.damping": list(K0_DAMPING)},
        )
    )
    press = press_geometry()
    fams.append(
        Family(
            "table8_press",
            "Table 8 press against a hand",
            tuple(
                _contact_run("thesis_table8_press", plan, press, PRESS_REGION, plan.contact_speed)
                + [f"admittance.damping={THESIS_TABLE_8_DAMPING}"]
            ),
            {"admittance.stiffness": [k for k, _ in THESIS_TABLE_8]},
        )
    )
    fams.append(
        Family(
            "table9_move",
            "Table 9 move at B = 250",
            tuple(
                _move("thesis_table9_move", plan) + [f"admittance.damping={THESIS_TABLE_8_DAMPING}"]
            ),
            {"admittance.stiffness": [k for k, _ in THESIS_TABLE_8]},
        )
    )
    fams.append(
        Family(
            "table10_move",
            "Table 10 move to position",
            tuple(
                _move("thesis_table10_move", plan)
                + [f"admittance.damping={THESIS_TABLE_10_DAMPING}"]
            ),
            {"admittance.stiffness": [r[0] for r in THESIS_TABLE_10] + [THESIS_ANALYTIC_K]},
        )
    )
    clamp = clamp_geometry(plan)
    fams.append(
        Family(
            "table10_clamp",
            "Table 10 clamping",
            tuple(
                _contact_run("thesis_table10_clamp", plan, clamp, CLAMP_REGION, plan.contact_speed)
                + [f"admittance.damping={THESIS_TABLE_10_DAMPING}"]
            ),
            {"admittance.stiffness": [r[0] for r in THESIS_TABLE_10], "safety.stop": [True, False]},
        )
    )
    out = {}
    for f in fams:  # a grid key must not also be an override (run_sweep refuses that)
        kept = tuple(o for o in f.overrides if o.partition("=")[0] not in f.grid)
        out[f.id] = dc.replace(f, overrides=kept)
    return out


# ----------------------------------------------------------------------------------------------
# Results of a family and of an experiment


@dc.dataclass
class FamilyRuns:
    """The rows of one family's sweep and where its traces are."""

    family: Family
    rows: list[dict]
    folder: Path

    def row(self, **values) -> dict:
        """The row whose grid values match ``values`` (keys with '.' spelled as '__')."""
        for row in self.rows:
            if all(_same(row.get(k.replace("__", ".")), v) for k, v in values.items()):
                return row
        raise KeyError(f"no run of family {self.family.id} with {values}")

    def trace(self, row: dict) -> dict | None:
        name = row.get("trace")
        if not name:
            return None
        with np.load(self.folder / "traces" / name) as data:
            return {k: data[k] for k in data.files}


def _same(a, b) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b or a == b
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return a == b


@dc.dataclass
class Comparison:
    """One thesis statement against the simulation.

    Attributes:
        quantity: what is compared.
        thesis: the thesis's value or words (as printed).
        simulated: the simulated value or derived words.
        agree: True / False, or None when the thesis gives nothing to compare with.
        cause: why they differ (or, when they agree, the mechanism seen in the simulation).
    """

    quantity: str
    thesis: str
    simulated: str
    agree: bool | None
    cause: str = ""


@dc.dataclass
class Check:
    """A simulated value against the closed form of the simulated model itself."""

    quantity: str
    closed_form: float
    simulated: float
    tolerance: float
    unit: str = ""

    @property
    def passed(self) -> bool:
        if not (math.isfinite(self.closed_form) and math.isfinite(self.simulated)):
            return False
        scale = max(abs(self.closed_form), 1e-12)
        return abs(self.simulated - self.closed_form) <= self.tolerance * scale


@dc.dataclass
class ExperimentReport:
    """What one experiment produced (rows go to its CSV; the rest to reproduce.md / JSON)."""

    name: str
    title: str
    setup: str
    columns: list[str]
    rows: list[dict]
    comparisons: list[Comparison]
    checks: list[Check] = dc.field(default_factory=list)
    display: list[list[str]] = dc.field(default_factory=list)
    figures: list[str] = dc.field(default_factory=list)
    csv: str = ""
    notes: list[str] = dc.field(default_factory=list)

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "title": self.title,
            "setup": self.setup,
            "rows": self.rows,
            "comparisons": [dc.asdict(c) for c in self.comparisons],
            "checks": [dict(dc.asdict(c), passed=c.passed) for c in self.checks],
            "figures": self.figures,
            "csv": self.csv,
            "notes": self.notes,
            "agree": sum(1 for c in self.comparisons if c.agree is True),
            "disagree": sum(1 for c in self.comparisons if c.agree is False),
        }


@dc.dataclass
class _Context:
    plan: Plan
    runs: dict[str, FamilyRuns]
    folder: Path
    report: ExperimentReport | None = None

    def figure(self, fig, name: str) -> str:
        save_figure(fig, self.folder / name, dpi=110)
        return name


# ----------------------------------------------------------------------------------------------
# Formatting


def _saturation_story(drift: float, peak: float) -> str:
    """What a saturated press did, from the run: held its line, or slid along the face."""
    if drift > 1e-3:  # [m]
        return (
            f"the tool slid {_mm(drift)} along the frictionless face while saturated and the "
            f"force peaked at {_n(peak)}."
        )
    return (
        "the controller scaled its task torque into the limits, keeping the wrench's direction,"
        f" so the tool held its line (lateral drift {_mm(drift)}) and the force levelled at "
        f"{_n(peak)}: the first joint to reach its limit caps the whole task wrench, below the "
        "bound joint 1 alone would allow."
    )


def _mm(x) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{1e3 * float(x):.3g} mm"


def _n(x) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{float(x):.3g} N"


def _agree_value(thesis: float, simulated: float) -> bool:
    return abs(simulated - thesis) <= AGREE_RELATIVE * abs(thesis)


def _in_band(value: float, band: tuple[float | None, float | None]) -> bool:
    lo, hi = band
    if lo is not None and value < lo * (1.0 - BAND_TOLERANCE):
        return False
    return not (hi is not None and value > hi * (1.0 + BAND_TOLERANCE))


def _f(row: dict, key: str) -> float:
    v = row.get(key)
    return float("nan") if v is None or v == "" else float(v)


def _failed(row: dict) -> str | None:
    if row.get("error"):
        return str(row["error"])
    if row.get("diverged"):
        return str(row.get("message") or "diverged")
    return None


# ----------------------------------------------------------------------------------------------
# Experiments


def _analyse_table7(ctx: _Context) -> ExperimentReport:
    from hrisafe.analysis import reproduce_plots as rp

    r1 = ctx.runs["table7_row1"]
    r23 = ctx.runs["table7_rows23"]
    runs = [
        (THESIS_TABLE_7[0], r1, r1.row(cartesian_pd__kd_orientation=THESIS_TABLE_7[0]["kd"][1])),
        (THESIS_TABLE_7[1], r23, r23.row(admittance__stiffness=THESIS_TABLE_7[1]["K"])),
        (THESIS_TABLE_7[2], r23, r23.row(admittance__stiffness=THESIS_TABLE_7[2]["K"])),
    ]
    diag_row = r1.row(cartesian_pd__kd_orientation=TABLE7_DIAGNOSTIC_KD_ORI)
    rows, comparisons, traces, labels = [], [], [], []
    for spec, fam, row in runs:
        follow, gravity = rm.table7_words(
            _f(row, "saturation_fraction"),
            _f(row, "torque_step_rms_Nm"),
            _f(row, "max_error_to_admittance_m"),
            _f(row, "final_z_error_m"),
            bool(row.get("diverged")) or bool(row.get("error")),
        )
        per_joint_rms = [_f(row, f"torque_step_rms_per_joint_Nm[{j}]") for j in range(7)]
        buzzing = [j + 1 for j in range(7) if per_joint_rms[j] > rm.CHATTER_RMS]
        rows.append(
            {
                "row": spec["row"],
                "M_kg": spec["M"],
                "B_Ns_per_m": spec["B"],
                "K_N_per_m": spec["K"],
                "kp_position_N_per_m": spec["kp"][0],
                "kp_orientation_Nm_per_rad": spec["kp"][1],
                "kd_position_Ns_per_m": spec["kd"][0],
                "kd_orientation_Nms_per_rad": spec["kd"][1],
                "thesis_behaviour": spec["behaviour"],
                "max_error_to_desired_m": _f(row, "max_error_to_desired_m"),
                "max_error_to_admittance_m": _f(row, "max_error_to_admittance_m"),
                "error_end_of_line_m": _f(row, "error_end_of_line_m"),
                "final_error_m": _f(row, "final_error_m"),
                "final_z_error_m": _f(row, "final_z_error_m"),
                "max_z_sag_m": _f(row, "max_z_sag_m"),
                "max_orientation_error_deg": math.degrees(_f(row, "max_orientation_error_rad")),
                "saturation_fraction": _f(row, "saturation_fraction"),
                "torque_step_rms_Nm": _f(row, "torque_step_rms_Nm"),
                "buzzing_joints": " ".join(str(j) for j in buzzing),
                "derived_following": follow,
                "derived_gravity": gravity,
                "diverged": bool(row.get("diverged")),
            }
        )
        if spec["row"] == 1:
            rows[-1]["diagnostic_kd_orientation_4_torque_step_rms_Nm"] = _f(
                diag_row, "torque_step_rms_Nm"
            )
        tr = fam.trace(row)
        if tr is not None:
            traces.append(tr)
            labels.append(
                f"row {spec['row']}: B={spec['B']:g}, K={spec['K']:g}, "
                f"KP={list(spec['kp'])}, KD={list(spec['kd'])}"
            )
    a, b, c = rows
    diag = r1.row(cartesian_pd__kd_orientation=TABLE7_DIAGNOSTIC_KD_ORI)
    diag_words = rm.table7_words(
        _f(diag, "saturation_fraction"),
        _f(diag, "torque_step_rms_Nm"),
        _f(diag, "max_error_to_admittance_m"),
        _f(diag, "final_z_error_m"),
        bool(diag.get("diverged")) or bool(diag.get("error")),
    )
    # Row 1: following.
    if a["derived_following"] == rm.FOLLOW_BAD:
        cause = (
            f"Same words, and the simulation shows a mechanism: the torque command of joints "
            f"{a['buzzing_joints'] or '-'} alternates tick to tick (RMS step "
            f"{a['torque_step_rms_Nm']:.3g} N m, a joint at its limit on "
            f"{100 * a['saturation_fraction']:.3g}% of the ticks): a loop-rate limit cycle. The "
            f"printed K_D,ori = 30 N m s/rad causes it: the same row with eq. 5.10's K_D,ori = "
            f"{TABLE7_DIAGNOSTIC_KD_ORI:g} gives RMS step {_f(diag, 'torque_step_rms_Nm'):.2g} "
            f"N m and '{diag_words[0]}' (explicit damping beyond what the wrist's inertia "
            "tolerates at a 1 ms step; see CartesianPdController's stability notes). On the real "
            "arm this would be felt as buzzing; the thesis does not say what the difficulty "
            f"looked like. Final z error {_mm(a['final_z_error_m'])}"
            + (
                " (within tolerance: the saturation scales the task torque and keeps gravity "
                "compensated)."
                if abs(a["final_z_error_m"]) <= rm.GRAVITY_SAG_TOLERANCE
                else " (the saturation leaves gravity partly uncompensated)."
            )
        )
    else:
        cause = (
            "The simulated arm follows the path smoothly with these gains (no saturation, no "
            "limit cycle). On the real arm the 'difficulty' is likely friction and velocity "
            "noise amplified by K_D,pos = 500 N s/m, neither of which the model has (joint "
            "friction is viscous only; the velocity is exact)."
        )
    comparisons.append(
        Comparison(
            "row 1 (B 20, K 200, KP [1000, 100], KD [500, 30]): following",
            THESIS_TABLE_7[0]["behaviour"],
            f"{a['derived_following']} (max |real - admittance| "
            f"{_mm(a['max_error_to_admittance_m'])}, torque step RMS "
            f"{a['torque_step_rms_Nm']:.3g} N m)",
            a["derived_following"] == rm.FOLLOW_BAD,
            cause,
        )
    )
    for spec, r in ((THESIS_TABLE_7[1], b), (THESIS_TABLE_7[2], c)):
        ok = r["derived_following"] == rm.FOLLOW_GOOD
        comparisons.append(
            Comparison(
                f"row {spec['row']} (B 3, K {spec['K']:g}, KP [1800, 50], KD [130, 20]): following",
                rm.FOLLOW_GOOD,
                f"{r['derived_following']} (max |real - desired| "
                f"{_mm(r['max_error_to_desired_m'])}, of which the admittance's own lag and "
                f"ringing at B = 3: max |real - admittance| {_mm(r['max_error_to_admittance_m'])})",
                ok,
                ""
                if ok
                else "the simulated arm leaves its reference by more than the stated tolerance",
            )
        )
        ok = r["derived_gravity"] == spec["gravity"]
        if spec["gravity"] == rm.GRAVITY_SAG and not ok:
            cause = (
                "The simulated controller compensates gravity with the very model the plant "
                "uses, and the estimator (same model) reads no force at rest, so no sag is left "
                f"at any K (final z error {_mm(b['final_z_error_m'])} at K = 100, "
                f"{_mm(c['final_z_error_m'])} at K = 200). On the real arm a residual of the "
                "gravity model (link masses, cables, the tool) enters the measured wrench as a "
                "constant vertical force F_r, which the admittance turns into a z offset "
                "F_r (1/K + 1/Kp): halving K from 200 to 100 N/m doubles it, which fits row 2 "
                "sagging and row 3 not (a 0.1 N residual gives 1.06 mm at K = 100 and 0.56 mm "
                "at K = 200). Not simulated: the residual is not known."
            )
        elif ok:
            cause = ""
        else:
            cause = (
                f"final z error {_mm(r['final_z_error_m'])} exceeds the "
                f"{_mm(rm.GRAVITY_SAG_TOLERANCE)} tolerance: torque saturation leaves gravity "
                "partly uncompensated in the simulation"
            )
        comparisons.append(
            Comparison(
                f"row {spec['row']}: gravity",
                spec["gravity"],
                f"{r['derived_gravity']} (final z error {_mm(r['final_z_error_m'])}, max sag "
                f"{_mm(r['max_z_sag_m'])})",
                ok,
                cause,
            )
        )
    figures = []
    if len(traces) == 3:
        figures.append(
            ctx.figure(
                rp.plot_table7(traces, labels, "Table 7 rows on the move along -y"),
                "table7_rows.png",
            )
        )
    display = [
        [
            "row",
            "thesis",
            "max real-desired",
            "max real-admittance",
            "final z error",
            "torque step RMS",
            "derived",
        ]
    ]
    for r in rows:
        display.append(
            [
                str(r["row"]),
                r["thesis_behaviour"],
                _mm(r["max_error_to_desired_m"]),
                _mm(r["max_error_to_admittance_m"]),
                _mm(r["final_z_error_m"]),
                f"{r['torque_step_rms_Nm']:.3g} N m",
                f"{r['derived_following']}; {r['derived_gravity']}",
            ]
        )
    setup = (
        "Each row of Table 7 (M, B, K per axis; K_P and K_D as [position, orientation], K_D as "
        "printed, not from eqs. 5.9-5.10) drives the move of section 6.2 "
        f"(p_home -> {plan_goal_text(ctx.plan)} along -y at {SPEED * 100:g} cm/s, thesis "
        "admittance law eq. 5.6), no person. Behaviour words are derived: "
        f"'{rm.FOLLOW_BAD}' when a joint saturates on more than {100 * rm.SATURATION_FRACTION:g}% "
        f"of the ticks, the torque command steps by more than {rm.CHATTER_RMS:g} N m RMS tick "
        f"to tick, or the tool strays more than {_mm(rm.FOLLOW_TOLERANCE)} from its admittance "
        f"reference; gravity 'completely compensated' when the final z error at rest is within "
        f"{_mm(rm.GRAVITY_SAG_TOLERANCE)}. Logged at 1 kHz (a 2 ms log aliases a loop-rate "
        "limit cycle to a constant)."
    )
    return ExperimentReport(
        "table7",
        "Table 7: preliminary gains (thesis 5.3.1)",
        setup,
        list(rows[0]),
        rows,
        comparisons,
        display=display,
        figures=figures,
    )


def plan_goal_text(plan: Plan) -> str:
    if plan.quick:
        return f"a point {plan.move_distance:g} m away (quick plan)"
    return "p_desired"


def _analyse_figures25_27(ctx: _Context) -> ExperimentReport:
    from hrisafe.analysis import reproduce_plots as rp

    fam = ctx.runs["figures25_27"]
    rows, traces = [], []
    for kp in THESIS_FIGURE_KP:
        row = fam.row(cartesian_pd__kp_position=kp)
        rows.append(
            {
                "kp_position_N_per_m": kp,
                "kp_orientation_Nm_per_rad": KP_ORIENTATION,
                "kd_position_Ns_per_m": 1.6 * math.sqrt(kp),
                "kd_orientation_Nms_per_rad": 0.4 * math.sqrt(KP_ORIENTATION),
                "max_error_to_desired_m": _f(row, "max_error_to_desired_m"),
                "max_error_to_admittance_m": _f(row, "max_error_to_admittance_m"),
                "error_end_of_line_m": _f(row, "error_end_of_line_m"),
                "final_error_m": _f(row, "final_error_m"),
                "max_z_sag_m": _f(row, "max_z_sag_m"),
                "max_orientation_error_deg": math.degrees(_f(row, "max_orientation_error_rad")),
                "diverged": bool(row.get("diverged")),
            }
        )
        traces.append(fam.trace(row))
    figures = []
    for number, kp, tr in zip((25, 26, 27), THESIS_FIGURE_KP, traces, strict=True):
        if tr is not None:
            figures.append(
                ctx.figure(
                    rp.plot_tracking(tr, 1, f"Figure {number}: Y axis, Kp position = {kp:g}"),
                    f"fig{number}_kp{kp:g}.png",
                )
            )
    if all(tr is not None for tr in traces):
        figures.append(
            ctx.figure(
                rp.plot_error_overlay(
                    traces,
                    [f"Kp = {kp:g}" for kp in THESIS_FIGURE_KP],
                    "Figures 25-27: tracking errors",
                ),
                "figures25_27_errors.png",
            )
        )
    e = {r["kp_position_N_per_m"]: r["max_error_to_admittance_m"] for r in rows}
    diff = abs(e[1800.0] - e[3200.0])
    comparisons = [
        Comparison(
            "difference between K_P,pos = 1800 and 3200",
            "minimal",
            f"max |real - admittance| {_mm(e[1800.0])} vs {_mm(e[3200.0])} (difference "
            f"{_mm(diff)})",
            diff < rm.POSITION_ERROR_THRESHOLD,
            ""
            if diff < rm.POSITION_ERROR_THRESHOLD
            else "the PD tracking error falls roughly as 1/Kp in the model",
        ),
        Comparison(
            "K_P,pos = 200 against 1800 (why 1800 was kept)",
            "worse (implied by the choice)",
            f"max |real - admittance| {_mm(e[200.0])} vs {_mm(e[1800.0])} "
            f"({e[200.0] / max(e[1800.0], 1e-12):.3g}x)",
            e[200.0] > 2.0 * e[1800.0],
            "",
        ),
    ]
    display = [
        [
            "K_P,pos",
            "K_D,pos (eq. 5.9)",
            "max real-desired",
            "max real-admittance",
            "final error",
            "max z sag",
        ]
    ]
    for r in rows:
        display.append(
            [
                f"{r['kp_position_N_per_m']:g}",
                f"{r['kd_position_Ns_per_m']:.3g}",
                _mm(r["max_error_to_desired_m"]),
                _mm(r["max_error_to_admittance_m"]),
                _mm(r["final_error_m"]),
                _mm(r["max_z_sag_m"]),
            ]
        )
    setup = (
        "The move along -y of section 6.2 with K_P,pos = 200, 1800 and 3200 N/m, K_P,ori = 200 "
        "N m/rad and K_D from eqs. 5.9-5.10 (1.6 sqrt(Kp), 0.4 sqrt(Kp)). ASSUMPTION: the "
        "admittance of Table 7's last row (M 2 kg, B 3 N s/m, K 200 N/m), the setting the "
        "thesis had just chosen; its own lag (B v / K = 0.45 mm) and ringing are the same in "
        "all three runs, so |real - admittance| isolates the PD."
    )
    return ExperimentReport(
        "figures25_27",
        "Figures 25-27: K_P position along Y (thesis 5.3.1)",
        setup,
        list(rows[0]),
        rows,
        comparisons,
        display=display,
        figures=figures,
    )


def _b0_prediction(row_cfg_k: float) -> float:
    return rm.b0_release_amplitude(PUSH_FORCE, row_cfg_k, MASS, B0_HOLD)


def _analyse_b0(ctx: _Context) -> ExperimentReport:
    from hrisafe.analysis import reproduce_plots as rp

    fam = ctx.runs["b0"]
    rows, traces, checks = [], [], []
    for k in B0_STIFFNESS:
        row = fam.row(admittance__stiffness=k)
        predicted = _b0_prediction(k)
        cls = rm.classify_release(
            int(_f(row, "act_reversals")),
            _f(row, "act_persistence"),
            _f(row, "act_final_displacement_m"),
            _f(row, "act_max_displacement_m"),
        )
        rows.append(
            {
                "K_N_per_m": k,
                "B_Ns_per_m": 0.0,
                "push_N": PUSH_FORCE,
                "hold_s": B0_HOLD,
                "closed_form_amplitude_m": predicted,
                "admittance_first_amplitude_m": _f(row, "adm_first_amplitude_m"),
                "admittance_last_second_amplitude_m": _f(row, "adm_last_amplitude_m"),
                "admittance_persistence": _f(row, "adm_persistence"),
                "real_first_amplitude_m": _f(row, "act_first_amplitude_m"),
                "real_last_second_amplitude_m": _f(row, "act_last_amplitude_m"),
                "real_persistence": _f(row, "act_persistence"),
                "real_reversals": int(_f(row, "act_reversals")),
                "max_real_vs_admittance_before_release_m": _f(
                    row, "max_real_vs_admittance_before_release_m"
                ),
                "max_real_vs_admittance_after_release_m": _f(
                    row, "max_real_vs_admittance_after_release_m"
                ),
                "derived_class": cls,
            }
        )
        checks.append(
            Check(
                f"K = {k:g}: reference amplitude after the release",
                predicted,
                _f(row, "adm_first_amplitude_m"),
                CHECK_RELATIVE,
                "m",
            )
        )
        traces.append(fam.trace(row))
    lo, hi = rows
    comparisons = [
        Comparison(
            f"K = {lo['K_N_per_m']:g}: after the release",
            "undesired oscillations",
            f"{lo['derived_class']}: {lo['real_reversals']} reversals, amplitude "
            f"{_mm(lo['real_first_amplitude_m'])}, still {_mm(lo['real_last_second_amplitude_m'])} "
            "in the last second",
            lo["derived_class"] == rm.OSCILLATION,
            "",
        ),
        Comparison(
            "real vs admittance after the release (region A of Figure 35)",
            "a big difference",
            f"max |real - admittance| {_mm(lo['max_real_vs_admittance_after_release_m'])} after "
            f"the release vs {_mm(lo['max_real_vs_admittance_before_release_m'])} before "
            f"(K = {lo['K_N_per_m']:g})",
            lo["max_real_vs_admittance_after_release_m"]
            > lo["max_real_vs_admittance_before_release_m"],
            "The simulated arm lags its swinging reference by the PD's tracking error only; "
            "on the real arm the hand's release and joint friction add to it.",
        ),
        Comparison(
            f"K = {hi['K_N_per_m']:g} (> 500): oscillation amplitude",
            "minimal",
            f"{_mm(hi['real_first_amplitude_m'])} (vs {_mm(lo['real_first_amplitude_m'])} at "
            f"K = {lo['K_N_per_m']:g}; closed form {_mm(hi['closed_form_amplitude_m'])})",
            hi["real_first_amplitude_m"] <= rm.OSCILLATION_AMPLITUDE,
            f"The amplitude is 2 F / K |sin(omega T / 2)|: it falls as 1/K for the same push "
            f"and depends on when the person lets go, but no K makes it vanish; with a "
            f"{PUSH_FORCE:g} N push it stays above 1 mm up to K = 2 F / 1 mm = "
            f"{2 * PUSH_FORCE / 1e-3:.0f} N/m. The thesis's 'minimal' at K > 500 likely "
            "reflects a smaller displacement by the person at high K (the robot is stiffer to "
            "push), not a property of K.",
        ),
        Comparison(
            f"K = {hi['K_N_per_m']:g} (> 500): how long the oscillation lasts",
            "short propagation time",
            f"persistence {hi['real_persistence']:.3g} (last-second / first amplitude): "
            f"{hi['derived_class']}",
            hi["real_persistence"] < rm.OSCILLATION_PERSISTENCE,
            "With B = 0 the admittance filter is undamped at every K (its discrete eigenvalues "
            "have |z| = 1), so the simulated reference swings for ever at K = 600 as at 150. On "
            "the real arm the loop is not closed on an ideal force: joint friction, the wrench "
            "estimate's dynamics and the person's hand add damping, more visibly at high K "
            "where the swing is small and fast.",
        ),
    ]
    figures = []
    if all(tr is not None for tr in traces):
        figures.append(
            ctx.figure(
                rp.plot_release(
                    traces,
                    [f"B = 0, K = {k:g} N/m" for k in B0_STIFFNESS],
                    1,
                    THESIS_P_HOME[1],
                    [0.5 + B0_HOLD] * 2,
                    [r["closed_form_amplitude_m"] for r in rows],
                    "+- closed-form amplitude 2F/K |sin(wT/2)|",
                    "6.1.1 (B = 0): push and release (thesis Figure 35)",
                ),
                "b0_release.png",
            )
        )
    display = [
        [
            "K",
            "closed-form amplitude",
            "real: first",
            "real: last second",
            "persistence",
            "reversals",
            "derived class",
        ]
    ]
    for r in rows:
        display.append(
            [
                f"{r['K_N_per_m']:g}",
                _mm(r["closed_form_amplitude_m"]),
                _mm(r["real_first_amplitude_m"]),
                _mm(r["real_last_second_amplitude_m"]),
                f"{r['real_persistence']:.3g}",
                str(r["real_reversals"]),
                r["derived_class"],
            ]
        )
    setup = (
        f"The robot holds p_home (B = 0, M = {MASS:g} kg); a person's push of {PUSH_FORCE:g} N "
        f"along +y is held {B0_HOLD:g} s and released at once (ASSUMPTION: the thesis gives "
        "neither force nor timing; our person is a force profile, not a hand that also damps). "
        f"Oscillation: at least {rm.OSCILLATION_MIN_REVERSALS} velocity reversals more than "
        f"{_mm(rm.OSCILLATION_AMPLITUDE)} from home after the release, and an amplitude in the "
        f"last second of at least {rm.OSCILLATION_PERSISTENCE:g} of the first."
    )
    return ExperimentReport(
        "b0",
        "6.1.1: damping equal to zero (B = 0)",
        setup,
        list(rows[0]),
        rows,
        comparisons,
        checks=checks,
        display=display,
        figures=figures,
    )


def k0_impulse(hold: float = K0_HOLD, force: float = PUSH_FORCE, dt: float = 1e-3) -> float:
    """Impulse [N s] of the hold_release push as HumanPush applies it (whole 1 ms samples)."""
    return force * max(1, round(hold / dt)) * dt


def _analyse_k0(ctx: _Context) -> ExperimentReport:
    from hrisafe.analysis import reproduce_plots as rp

    fam = ctx.runs["k0"]
    rows, traces, checks = [], [], []
    for b in K0_DAMPING:
        row = fam.row(admittance__damping=b)
        predicted = rm.k0_displacement(k0_impulse(), b)
        final = _f(row, "act_final_displacement_m")
        peak = _f(row, "act_max_displacement_m")
        cls = rm.classify_release(
            int(_f(row, "act_reversals")), _f(row, "act_persistence"), final, peak
        )
        rows.append(
            {
                "B_Ns_per_m": b,
                "K_N_per_m": 0.0,
                "push_N": PUSH_FORCE,
                "hold_s": K0_HOLD,
                "closed_form_displacement_m": predicted,
                "admittance_final_displacement_m": _f(row, "adm_final_displacement_m"),
                "real_final_displacement_m": final,
                "real_max_displacement_m": peak,
                "real_overshoot_fraction": (peak - final) / final if final > 0 else float("nan"),
                "real_drift_last_second_m": _f(row, "act_drift_last_second_m"),
                "derived_class": cls,
            }
        )
        checks.append(
            Check(f"B = {b:g}: final displacement J / B", predicted, final, CHECK_RELATIVE, "m")
        )
        traces.append(fam.trace(row))
    lo, hi = rows
    overs = [r["real_overshoot_fraction"] for r in rows]
    small = [0.01 < o < 0.2 for o in overs]
    comparisons = [
        Comparison(
            f"B = {lo['B_Ns_per_m']:g}: after the release",
            "stays in the reached position (no return)",
            f"{lo['derived_class']}: {_mm(lo['real_final_displacement_m'])} from home at the end "
            f"(closed form J / B = {_mm(lo['closed_form_displacement_m'])}), drift in the last "
            f"second {_mm(lo['real_drift_last_second_m'])}",
            lo["derived_class"] == rm.UNCONTROLLED,
            "",
        ),
        Comparison(
            f"another B (B = {hi['B_Ns_per_m']:g})",
            "does not change the (lack of) return",
            f"{hi['derived_class']}: {_mm(hi['real_final_displacement_m'])} (J / B = "
            f"{_mm(hi['closed_form_displacement_m'])})",
            hi["derived_class"] == rm.UNCONTROLLED,
            "",
        ),
        Comparison(
            "overshoot at the end of the push",
            "a small overshoot",
            ", ".join(
                f"{100 * o:.2g}% past the final position at B = {r['B_Ns_per_m']:g}"
                for o, r in zip(overs, rows, strict=True)
            ),
            any(small),
            "The reference itself cannot pass its final value (after the push its velocity "
            "decays as exp(-B t / M)). The real tool can: the push acts on the arm too, so "
            f"while it is held the tool runs about F / Kp = {1e3 * PUSH_FORCE / KP_POSITION:.2g} "
            "mm ahead of its reference; after the release the reference coasts F M / B^2 = "
            + ", ".join(
                f"{1e3 * PUSH_FORCE * MASS / r['B_Ns_per_m'] ** 2:.2g} mm (B = {r['B_Ns_per_m']:g})"
                for r in rows
            )
            + ": where it coasts less than the lead, the tool falls back onto it, an "
            "overshoot. The thesis's hand letting go and the real arm's friction come on top.",
        ),
    ]
    figures = []
    if all(tr is not None for tr in traces):
        figures.append(
            ctx.figure(
                rp.plot_release(
                    traces,
                    [f"K = 0, B = {b:g} N s/m" for b in K0_DAMPING],
                    1,
                    THESIS_P_HOME[1],
                    [0.5 + K0_HOLD] * 2,
                    [r["closed_form_displacement_m"] for r in rows],
                    "closed form J / B",
                    "6.1.2 (K = 0): push and release (thesis Figures 36-37)",
                ),
                "k0_release.png",
            )
        )
    display = [["B", "closed form J/B", "real final", "real max", "overshoot", "derived class"]]
    for r in rows:
        display.append(
            [
                f"{r['B_Ns_per_m']:g}",
                _mm(r["closed_form_displacement_m"]),
                _mm(r["real_final_displacement_m"]),
                _mm(r["real_max_displacement_m"]),
                f"{100 * r['real_overshoot_fraction']:.3g}%",
                r["derived_class"],
            ]
        )
    setup = (
        f"The robot holds p_home (K = 0, M = {MASS:g} kg); a person's push of {PUSH_FORCE:g} N "
        f"along +y is held {K0_HOLD:g} s (impulse J = {k0_impulse():.3g} N s) and released "
        f"(ASSUMPTION: the thesis gives no numbers). 'Non-controlled error': not oscillating, "
        f"more than {_mm(rm.POSITION_ERROR_THRESHOLD)} from home at the end and keeping more "
        f"than {rm.NO_RETURN_FRACTION:g} of its largest displacement."
    )
    return ExperimentReport(
        "k0",
        "6.1.2: stiffness equal to zero (K = 0)",
        setup,
        list(rows[0]),
        rows,
        comparisons,
        checks=checks,
        display=display,
        figures=figures,
    )


def _human_stiffness(region) -> float:
    from hrisafe.models.body_regions import load_region

    return float(load_region(region[0], region[1]).spring_constant)


def _capacity(geometry: ContactGeometry) -> float:
    from hrisafe.models.gen3 import EFFORT_LIMITS

    return rm.push_capacity(float(EFFORT_LIMITS[0]), geometry.lever)


def table8_rows(runs: FamilyRuns) -> list[dict]:
    """Table 8's simulated forces with the closed forms beside them (one dict per K)."""
    geometry = press_geometry()
    k_h = _human_stiffness(PRESS_REGION)
    capacity = _capacity(geometry)
    rows = []
    for k, thesis_force in THESIS_TABLE_8:
        row = runs.row(admittance__stiffness=k)
        series = rm.series_force(geometry.depth, k, KP_POSITION, k_h)
        rows.append(
            {
                "K_N_per_m": k,
                "B_Ns_per_m": THESIS_TABLE_8_DAMPING,
                "thesis_force_N": thesis_force,
                "peak_force_N": _f(row, "peak_contact_force_N"),
                "quasi_static_force_N": _f(row, "quasi_static_force_N"),
                "series_closed_form_N": series,
                "push_capacity_N": capacity,
                "saturation_fraction": _f(row, "saturation_fraction"),
                "max_lateral_drift_m": _f(row, "max_lateral_drift_m"),
                "within_capacity": bool(series < capacity),
                "max_joint_speed_rad_per_s": _f(row, "max_joint_speed_rad_per_s"),
                "thesis_implied_depth_m": thesis_force * (1.0 / k + 1.0 / KP_POSITION + 1.0 / k_h),
                "error": _failed(row) or "",
            }
        )
    return rows


def _analyse_table8(ctx: _Context) -> ExperimentReport:
    from hrisafe.analysis import reproduce_plots as rp

    fam = ctx.runs["table8_press"]
    geometry = press_geometry()
    k_h = _human_stiffness(PRESS_REGION)
    rows = table8_rows(fam)
    capacity = rows[0]["push_capacity_N"]
    k_inf = geometry.depth / (1.0 / KP_POSITION + 1.0 / k_h)
    comparisons, checks = [], []
    for r in rows:
        k = r["K_N_per_m"]
        ok = _agree_value(r["thesis_force_N"], r["peak_force_N"])
        if k == THESIS_TABLE_8[0][0]:
            cause = (
                f"Agrees by construction: the press depth {geometry.depth:g} m was chosen so "
                f"that the closed form gives the thesis's {r['thesis_force_N']:g} N at K = {k:g}."
            )
        elif r["within_capacity"]:
            cause = (
                f"The person's displacement is unknown: here the reference is driven "
                f"{geometry.depth:g} m past the touch for every K; the thesis's "
                f"{r['thesis_force_N']:g} N needs {r['thesis_implied_depth_m']:.3g} m at "
                f"K = {k:g} (F (1/K + 1/Kp + 1/k_H)), i.e. the person pushed the tool further "
                "than at K = 50. The column is also called 'actuator force' (a Kortex reading "
                "of the arm's own effort), not a force measured at the hand."
            )
        else:
            cause = (
                f"Beyond what the arm can push: along y at p_home joint 1 alone balances the "
                f"contact force's moment, so a static tool force is at most "
                f"{r['push_capacity_N']:.3g} N (39 N m / {geometry.lever:.3f} m;"
                f" the series closed form asks {r['series_closed_form_N']:.3g} N). The simulated "
                f"command saturated on {100 * r['saturation_fraction']:.3g}% of the ticks; "
                + _saturation_story(r["max_lateral_drift_m"], r["peak_force_N"])
                + f" Joint speeds reached {r['max_joint_speed_rad_per_s']:.3g} rad/s. The thesis's "
                f"{r['thesis_force_N']:g} N would need "
                f"{r['thesis_force_N'] * geometry.lever:.3g} N m at joint 1: it cannot be a "
                "static force the actuators produced (a person overpowering the arm, or a "
                "wrench estimate that includes the backdriven joints' friction)."
            )
        comparisons.append(
            Comparison(
                f"K = {k:g}: force",
                f"{r['thesis_force_N']:g} N",
                f"peak {_n(r['peak_force_N'])}, quasi-static {_n(r['quasi_static_force_N'])} "
                f"(closed form {_n(r['series_closed_form_N'])})",
                ok,
                "" if ok and k != THESIS_TABLE_8[0][0] else cause,
            )
        )
        if r["within_capacity"]:
            checks.append(
                Check(
                    f"K = {k:g}: quasi-static force, series springs",
                    r["series_closed_form_N"],
                    r["quasi_static_force_N"],
                    CHECK_RELATIVE,
                    "N",
                )
            )
    peaks = [r["peak_force_N"] for r in rows]
    monotone = bool(all(b > a for a, b in zip(peaks, peaks[1:], strict=False)))
    ratio = peaks[-1] / peaks[0] if peaks[0] > 0 else float("nan")
    comparisons.append(
        Comparison(
            "trend of the force with K",
            "grows with K, less than linearly ('like a logarithm')",
            f"{'monotone' if monotone else 'not monotone'}; K x{3000 / 50:g} gives force "
            f"x{ratio:.3g}",
            monotone and ratio < 3000.0 / 50.0,
            f"Three springs in series: the force flattens towards depth / (1/Kp + 1/k_H) = "
            f"{k_inf:.3g} N as K grows, and the arm's push capacity ({capacity:.3g} N) caps it "
            "earlier: the saturating trend the thesis saw.",
        )
    )
    figures = []
    figures.append(
        ctx.figure(
            rp.plot_force_vs_k(
                [r["K_N_per_m"] for r in rows],
                {
                    "thesis Table 8": [r["thesis_force_N"] for r in rows],
                    "simulated peak": peaks,
                    "simulated quasi-static": [r["quasi_static_force_N"] for r in rows],
                    "series closed form": [r["series_closed_form_N"] for r in rows],
                },
                capacity,
                rm.SAFE_FORCE,
                "Table 8: force against K (B = 250)",
            ),
            "table8_force_vs_k.png",
        )
    )
    traces = [fam.trace(fam.row(admittance__stiffness=r["K_N_per_m"])) for r in rows]
    if all(tr is not None for tr in traces):
        figures.append(
            ctx.figure(
                rp.plot_force_traces(
                    traces,
                    [f"K = {r['K_N_per_m']:g}" for r in rows],
                    rm.SAFE_FORCE,
                    "Table 8: contact force on the hand",
                ),
                "table8_forces.png",
            )
        )
    display = [
        [
            "K [N/m]",
            "thesis force",
            "simulated peak",
            "simulated quasi-static",
            "closed form",
            "note",
        ]
    ]
    for r in rows:
        display.append(
            [
                f"{r['K_N_per_m']:g}",
                f"{r['thesis_force_N']:g} N",
                _n(r["peak_force_N"]),
                _n(r["quasi_static_force_N"]),
                _n(r["series_closed_form_N"]),
                "within push capacity"
                if r["within_capacity"]
                else f"saturated (capacity {capacity:.3g} N); slid {_mm(r['max_lateral_drift_m'])}",
            ]
        )
    setup = (
        "The thesis's person displaced the tool along Y against the admittance (B = 250, "
        "K = 50-3000). Reproduced as a press: the tool moves from p_home along -y at "
        f"{ctx.plan.contact_speed * 100:g} cm/s into the person's hand (ISO/TS 15066 Table A.3 "
        f"hands/fingers, k_H = {k_h / 1000:g} N/mm, backed: quasi-static) "
        f"{geometry.gap * 1000:g} mm ahead, and the desired line ends {geometry.depth:g} m past "
        "the touch: the same statics as a hand holding the tool that far from where the "
        "admittance wants it (ASSUMPTION: depth chosen to match the K = 50 row). Closed form: "
        "depth / (1/K + 1/Kp + 1/k_H); static push capacity along y: 39 N m / "
        f"{geometry.lever:.3f} m = {capacity:.3g} N (joint 1). 35 N stop disarmed (section "
        "6.1.3 had none)."
    )
    return ExperimentReport(
        "table8",
        "Table 8: force against K (thesis 6.1.3)",
        setup,
        list(rows[0]),
        rows,
        comparisons,
        checks=checks,
        display=display,
        figures=figures,
    )


def _thesis_class_for_k(k: float) -> str | None:
    if k < 300.0:
        return rm.SAFE_WITH_ERROR
    if k > 300.0:
        return rm.UNSAFE_WITHOUT_ERROR
    return None


def predicted_move_error(plan: Plan, damping: float, stiffness: float) -> float:
    """Closed-form |p_adm - p_goal| [m] at the end of a move of the plan (thesis law)."""
    elapsed = _duration(0.5, plan.move_distance, SPEED, plan.move_settle) - 0.5
    return abs(rm.thesis_law_error(MASS, damping, stiffness, plan.move_distance, SPEED, elapsed))


def table9_rows(runs: dict[str, FamilyRuns], plan: Plan) -> list[dict]:
    """Table 9's rows: the derived class of every run beside its closed-form class."""
    rows = []
    for k in B0_STIFFNESS:
        row = runs["b0"].row(admittance__stiffness=k)
        amp = _b0_prediction(k)
        rows.append(
            {
                "B_Ns_per_m": 0.0,
                "K_N_per_m": k,
                "source": "b0",
                "reversals": int(_f(row, "act_reversals")),
                "persistence": _f(row, "act_persistence"),
                "final_displacement_m": _f(row, "act_final_displacement_m"),
                "peak_force_N": None,
                "final_error_m": None,
                "closed_form": f"amplitude {amp * 1e3:.3g} mm, undamped",
                "closed_form_class": rm.OSCILLATION
                if amp > rm.OSCILLATION_AMPLITUDE
                else rm.RETURNS,
                "derived_class": rm.classify_release(
                    int(_f(row, "act_reversals")),
                    _f(row, "act_persistence"),
                    _f(row, "act_final_displacement_m"),
                    _f(row, "act_max_displacement_m"),
                ),
                "thesis_class": rm.OSCILLATION,
            }
        )
    for b in K0_DAMPING:
        row = runs["k0"].row(admittance__damping=b)
        disp = rm.k0_displacement(k0_impulse(), b)
        rows.append(
            {
                "B_Ns_per_m": b,
                "K_N_per_m": 0.0,
                "source": "k0",
                "reversals": int(_f(row, "act_reversals")),
                "persistence": _f(row, "act_persistence"),
                "final_displacement_m": _f(row, "act_final_displacement_m"),
                "peak_force_N": None,
                "final_error_m": None,
                "closed_form": f"J / B = {disp * 1e3:.3g} mm, at rest",
                "closed_form_class": rm.UNCONTROLLED
                if disp > rm.POSITION_ERROR_THRESHOLD
                else rm.RETURNS,
                "derived_class": rm.classify_release(
                    int(_f(row, "act_reversals")),
                    _f(row, "act_persistence"),
                    _f(row, "act_final_displacement_m"),
                    _f(row, "act_max_displacement_m"),
                ),
                "thesis_class": rm.UNCONTROLLED,
            }
        )
    geometry = press_geometry()
    k_h = _human_stiffness(PRESS_REGION)
    capacity = _capacity(geometry)
    for k, _ in THESIS_TABLE_8:
        press = runs["table8_press"].row(admittance__stiffness=k)
        move = runs["table9_move"].row(admittance__stiffness=k)
        peak = _f(press, "peak_contact_force_N")
        error = _f(move, "final_error_m")
        force_cf = min(rm.series_force(geometry.depth, k, KP_POSITION, k_h), capacity)
        error_cf = predicted_move_error(plan, THESIS_TABLE_8_DAMPING, k)
        rows.append(
            {
                "B_Ns_per_m": THESIS_TABLE_8_DAMPING,
                "K_N_per_m": k,
                "source": "table8_press + table9_move",
                "reversals": None,
                "persistence": None,
                "final_displacement_m": None,
                "peak_force_N": peak,
                "final_error_m": error,
                "closed_form": f"force {force_cf:.3g} N, error {error_cf * 1e3:.3g} mm",
                "closed_form_class": rm.classify_stiffness(force_cf, error_cf)[2],
                "derived_class": rm.classify_stiffness(peak, error)[2],
                "thesis_class": _thesis_class_for_k(k),
            }
        )
    return rows


def _analyse_table9(ctx: _Context) -> ExperimentReport:
    from hrisafe.analysis import reproduce_plots as rp

    rows = table9_rows(ctx.runs, ctx.plan)
    comparisons, checks = [], []
    for r in rows:
        label = f"B = {r['B_Ns_per_m']:g}, K = {r['K_N_per_m']:g}"
        thesis = r["thesis_class"]
        agree = None if thesis is None else r["derived_class"] == thesis
        cause = ""
        if thesis is None:
            cause = (
                "K = 300 is the edge of the thesis's classes ('from 50 to a value near to 300'); "
                "no class to compare."
            )
        elif not agree and r["source"] == "b0":
            cause = "the run's oscillation died out (see the b0 experiment)"
        elif not agree and r["source"] == "k0":
            cause = "the run returned towards home (see the k0 experiment)"
        elif not agree:
            safe, error, _ = rm.classify_stiffness(r["peak_force_N"], r["final_error_m"])
            parts = []
            if thesis == rm.SAFE_WITH_ERROR and not error:
                parts.append(
                    f"the move's final error {_mm(r['final_error_m'])} is below 1 mm: after the "
                    f"move the thesis law relaxes with the slow pole K / B "
                    f"({r['K_N_per_m'] / r['B_Ns_per_m']:.3g} 1/s); the error class depends on "
                    "how long one waits"
                )
            if thesis == rm.UNSAFE_WITHOUT_ERROR and safe:
                parts.append(
                    f"the press force {_n(r['peak_force_N'])} stays under 35 N for this depth"
                )
            if thesis == rm.UNSAFE_WITHOUT_ERROR and error:
                parts.append(
                    f"the move's final error {_mm(r['final_error_m'])} is above 1 mm: the "
                    "lag B v / K has not relaxed by the end of the run"
                )
            if thesis == rm.SAFE_WITH_ERROR and not safe:
                parts.append(f"the press force {_n(r['peak_force_N'])} exceeds 35 N")
            cause = "; ".join(parts)
        comparisons.append(Comparison(label, thesis or "-", r["derived_class"], agree, cause))
    figures = []
    points = [
        (f"K = {r['K_N_per_m']:g}", r["peak_force_N"], r["final_error_m"])
        for r in rows
        if r["peak_force_N"] is not None
    ]
    figures.append(
        ctx.figure(
            rp.plot_classes(
                points,
                rm.SAFE_FORCE,
                rm.POSITION_ERROR_THRESHOLD,
                "Table 9: K rows at B = 250 (press force vs move error)",
            ),
            "table9_classes.png",
        )
    )
    display = [["B", "K", "derived class", "closed-form class", "thesis class"]]
    for r in rows:
        display.append(
            [
                f"{r['B_Ns_per_m']:g}",
                f"{r['K_N_per_m']:g}",
                r["derived_class"],
                r["closed_form_class"],
                r["thesis_class"] or "- (boundary)",
            ]
        )
    same = sum(1 for r in rows if r["derived_class"] == r["closed_form_class"])
    notes = [f"derived class = closed-form class in {same} of {len(rows)} rows"]
    move_time = _duration(0.5, ctx.plan.move_distance, SPEED, ctx.plan.move_settle)
    setup = (
        "Classes derived from the runs, not typed in. B = 0 rows: the 6.1.1 runs "
        "(oscillation rule there). K = 0 rows: the 6.1.2 runs. K rows (B = 250): 'safe' = the "
        f"Table 8 press peaks at or below {rm.SAFE_FORCE:g} N (the clamping case, thesis's 35 N "
        f"stop threshold); 'error' = the final position error of the move to position "
        f"({plan_goal_text(ctx.plan)}, run {move_time:g} s, i.e. "
        f"{ctx.plan.move_settle:g} s after the desired line ends) is above "
        f"{_mm(rm.POSITION_ERROR_THRESHOLD)}. The closed-form class uses the same thresholds on "
        "the model's closed forms (undamped amplitude, J / B, series force capped by the push "
        "capacity, exact thesis-law relaxation)."
    )
    return ExperimentReport(
        "table9",
        "Table 9: behaviour by B and K (thesis 6.1.4)",
        setup,
        list(rows[0]),
        rows,
        comparisons,
        checks=checks,
        display=display,
        figures=figures,
        notes=notes,
    )


def table10_rows(runs: dict[str, FamilyRuns], plan: Plan) -> list[dict]:
    """Table 10's simulated rows (three thesis rows and the analytic K = 9000 design)."""
    geometry = clamp_geometry(plan)
    k_h = _human_stiffness(CLAMP_REGION)
    capacity = _capacity(geometry)
    rows = []
    specs = list(THESIS_TABLE_10) + [(THESIS_ANALYTIC_K, None, None, "1 mm (Figure 41)", None)]
    for k, force_txt, force_band, error_txt, _ in specs:
        move = runs["table10_move"].row(admittance__stiffness=k)
        r = {
            "B_Ns_per_m": THESIS_TABLE_10_DAMPING,
            "K_N_per_m": k,
            "thesis_force": force_txt or "-",
            "thesis_position_error": error_txt,
            "error_end_of_line_m": _f(move, "error_end_of_line_m"),
            "admittance_error_end_of_line_m": _f(move, "admittance_error_end_of_line_m"),
            "tracking_error_end_of_line_m": _f(move, "tracking_error_end_of_line_m"),
            "final_error_m": _f(move, "final_error_m"),
            "closed_form_lag_m": rm.ramp_lag(THESIS_TABLE_10_DAMPING, SPEED, k),
            "overshoot_past_goal_m": _f(move, "overshoot_past_goal_m"),
            "damping_ratio": THESIS_TABLE_10_DAMPING / (2.0 * math.sqrt(k * MASS)),
        }
        if force_band is not None:
            off = runs["table10_clamp"].row(admittance__stiffness=k, safety__stop=False)
            on = runs["table10_clamp"].row(admittance__stiffness=k, safety__stop=True)
            series = rm.series_force(geometry.depth, k, KP_POSITION, k_h)
            r.update(
                {
                    "peak_force_no_stop_N": _f(off, "peak_contact_force_N"),
                    "quasi_static_force_no_stop_N": _f(off, "quasi_static_force_N"),
                    "series_closed_form_N": series,
                    "push_capacity_N": capacity,
                    "saturation_fraction_no_stop": _f(off, "saturation_fraction"),
                    "max_lateral_drift_no_stop_m": _f(off, "max_lateral_drift_m"),
                    "peak_force_with_stop_N": _f(on, "peak_contact_force_N"),
                    "stopped": bool(on.get("stopped")),
                    "stop_time_s": on.get("stop_time_s"),
                    "final_force_with_stop_N": _f(on, "final_contact_force_N"),
                }
            )
        rows.append(r)
    return rows


def _analyse_table10(ctx: _Context) -> ExperimentReport:
    from hrisafe.analysis import reproduce_plots as rp

    rows = table10_rows(ctx.runs, ctx.plan)
    geometry = clamp_geometry(ctx.plan)
    k_h = _human_stiffness(CLAMP_REGION)
    comparisons, checks = [], []
    by_k = {r["K_N_per_m"]: r for r in rows}
    for k, force_txt, force_band, error_txt, error_band in THESIS_TABLE_10:
        r = by_k[k]
        e_end = r["error_end_of_line_m"]
        ok = _in_band(e_end, error_band)
        cause = ""
        if ok and k == 36.0:
            cause = (
                f"The thesis's error is the lag at the end of the motion, B v / K = "
                f"{_mm(r['closed_form_lag_m'])}. In the simulation it then relaxes (slow pole "
                f"K / B = {k / THESIS_TABLE_10_DAMPING:.3g} 1/s) to {_mm(r['final_error_m'])} by "
                "the end of the run; on the real arm the residual pull K e = "
                f"{k * e_end:.2g} N is likely below the joints' static friction, so the arm stays "
                "put (our joints have viscous damping only)."
            )
        elif ok and k == 150.0:
            inside = _in_band(e_end, (error_band[0], error_band[1] / (1.0 + BAND_TOLERANCE)))
            cause = (
                f"{_mm(e_end)} = the admittance lag B v / K = {_mm(r['closed_form_lag_m'])} (the "
                f"band's upper edge) plus {_mm(r['tracking_error_end_of_line_m'])} of PD tracking "
                + ("lag." if inside else "lag: inside the band only with its 10% edge tolerance.")
                + f" It relaxes to {_mm(r['final_error_m'])} afterwards."
            )
        elif not ok:
            cause = (
                f"The admittance reference lags B v / K = {_mm(r['closed_form_lag_m'])} as the "
                f"thesis law predicts (simulated {_mm(r['admittance_error_end_of_line_m'])}); the "
                f"simulated arm adds {_mm(r['tracking_error_end_of_line_m'])} of its own PD "
                "tracking lag at 3 cm/s (mostly the actuators' viscous joint damping, 1 N m s/rad "
                "in ActuatorModel, resisting the motion through Kp = 1800 N/m; a little from the "
                "null-space posture term), which puts the sum outside the thesis's "
                f"band. By the end of the run the error is {_mm(r['final_error_m'])}. The real "
                "arm's Kortex loop evidently tracked its reference more tightly."
            )
        comparisons.append(
            Comparison(
                f"B = 25, K = {k:g}: position error",
                error_txt,
                f"{_mm(e_end)} when p_d reaches the goal; {_mm(r['final_error_m'])} at the end",
                ok,
                cause,
            )
        )
        f_sim = r["peak_force_no_stop_N"]
        lo, hi = force_band
        if lo is not None and lo == hi:
            f_ok = _agree_value(lo, f_sim)
        else:
            f_ok = _in_band(f_sim, force_band)
        if f_ok:
            f_cause = ""
        elif r["series_closed_form_N"] >= r["push_capacity_N"]:
            f_cause = (
                f"The printed force equals K x 1 m ({k:g} N for K = {k:g} N/m), which suggests "
                "it was computed, not measured. In the simulation the press "
                f"{geometry.depth:.3g} m past the touch would need the series closed form's "
                f"{_n(r['series_closed_form_N'])}, beyond the arm's "
                f"{_n(r['push_capacity_N'])} push capacity along y: the command saturated on "
                f"{100 * r['saturation_fraction_no_stop']:.3g}% of the ticks; "
                + _saturation_story(r["max_lateral_drift_no_stop_m"], f_sim)
                + " No Gen3 reading of 1500 N is possible at p_home."
            )
        else:
            f_cause = (
                f"The printed force equals K x 1 m ({k:g} N for K = {k:g} N/m), which suggests "
                "it was computed, not measured. The simulated clamping force for this geometry "
                f"is depth / (1/K + 1/Kp + 1/k_H) = {_n(r['series_closed_form_N'])} "
                f"(depth {geometry.depth:.3g} m, k_H {k_h / 1000:g} N/mm)."
            )
        comparisons.append(
            Comparison(
                f"B = 25, K = {k:g}: wrench force",
                force_txt,
                f"peak {_n(f_sim)} (quasi-static {_n(r['quasi_static_force_no_stop_N'])}) with "
                f"the stop disarmed; {_n(r['peak_force_with_stop_N'])} with the 35 N stop ("
                + (
                    f"stopped at {r['stop_time_s']:.3f} s, {_n(r['final_force_with_stop_N'])} "
                    "left at the end)"
                    if r["stopped"]
                    else "never triggered)"
                ),
                f_ok,
                f_cause,
            )
        )
        if r["series_closed_form_N"] < r["push_capacity_N"]:
            checks.append(
                Check(
                    f"K = {k:g}: quasi-static clamping force, series springs",
                    r["series_closed_form_N"],
                    r["quasi_static_force_no_stop_N"],
                    CHECK_RELATIVE,
                    "N",
                )
            )
        checks.append(
            Check(
                f"K = {k:g}: admittance lag at the end of the line, B v / K",
                r["closed_form_lag_m"],
                _f(
                    ctx.runs["table10_move"].row(admittance__stiffness=k),
                    "admittance_error_end_of_line_m",
                ),
                0.10,
                "m",
            )
        )
    r9 = by_k[THESIS_ANALYTIC_K]
    comparisons.append(
        Comparison(
            "Figure 41 (K = 9000, B = 25): final position error of the mass-spring-damper",
            "1 mm",
            f"admittance reference {_mm(r9['admittance_error_end_of_line_m'])} behind when p_d "
            f"reaches the goal (real tool {_mm(r9['error_end_of_line_m'])}, PD lag included)",
            _agree_value(1e-3, r9["admittance_error_end_of_line_m"]),
            "Eq. 6.4's lag balance gives p_d - p_adm = 2 zeta v sqrt(M / K): for 1 mm with "
            "zeta = 0.1 it needs K = 72 N/m, not 9000 (see optimization.gain_design); with "
            f"K = 9000 the lag is B v / K = {_mm(r9['closed_form_lag_m'])}.",
        )
    )
    comparisons.append(
        Comparison(
            "Figure 41: overshoot",
            "less than 0.1",
            f"the reference passes the goal by {_mm(r9['overshoot_past_goal_m'])}; damping ratio "
            f"B / (2 sqrt(K M)) = {r9['damping_ratio']:.3g}",
            None,
            "The thesis's 'xi = overshoot = 0.1' is a damping ratio, not an overshoot: a step "
            f"response with zeta = {r9['damping_ratio']:.3g} overshoots by "
            f"{100 * math.exp(-math.pi * r9['damping_ratio'] / math.sqrt(1 - r9['damping_ratio'] ** 2)):.0f}%;"  # noqa: E501
            " the ramp's stop excites a smaller swing.",
        )
    )
    figures = []
    mv = ctx.runs["table10_move"]
    order = [36.0, 150.0, 1500.0]
    traces = [mv.trace(mv.row(admittance__stiffness=k)) for k in order]
    tr9 = mv.trace(mv.row(admittance__stiffness=THESIS_ANALYTIC_K))
    if tr9 is not None:
        goal_y = THESIS_P_HOME[1] - ctx.plan.move_distance
        figures.append(
            ctx.figure(
                rp.plot_final_position(
                    tr9,
                    1,
                    goal_y,
                    0.5 + ctx.plan.move_distance / SPEED,
                    "Figure 41: final position, K = 9000, B = 25",
                ),
                "fig41_final_position.png",
            )
        )
    if all(tr is not None for tr in traces):
        for number, axis in ((42, 0), (43, 1), (44, 2)):
            figures.append(
                ctx.figure(
                    rp.plot_axis_positions(
                        traces,
                        [f"K = {k:g}" for k in order],
                        axis,
                        f"Figure {number}: {'XYZ'[axis]} position by increasing K (B = 25)",
                    ),
                    f"fig{number}_{'xyz'[axis]}_position.png",
                )
            )
    cl = ctx.runs["table10_clamp"]
    ctraces, clabels, cstyles = [], [], []
    for i, k in enumerate(order):
        for stop in (True, False):
            tr = cl.trace(cl.row(admittance__stiffness=k, safety__stop=stop))
            if tr is not None:
                ctraces.append(tr)
                clabels.append(f"K = {k:g}, stop {'armed' if stop else 'off'}")
                cstyles.append(
                    {
                        "color": rp.LINE_COLOURS[i % len(rp.LINE_COLOURS)],
                        "ls": "-" if stop else "--",
                        "lw": 1.8 if stop else 1.1,
                    }
                )
    if ctraces:
        figures.append(
            ctx.figure(
                rp.plot_force_traces(
                    ctraces,
                    clabels,
                    rm.SAFE_FORCE,
                    "Table 10: clamping force (B = 25)",
                    styles=cstyles,
                ),
                "table10_forces.png",
            )
        )
    display = [
        [
            "B",
            "K",
            "thesis force",
            "sim force (no stop)",
            "sim force (35 N stop)",
            "closed form",
            "thesis error",
            "sim error at goal time",
            "sim final error",
        ]
    ]
    for k, force_txt, _, error_txt, _ in THESIS_TABLE_10:
        r = by_k[k]
        display.append(
            [
                "25",
                f"{k:g}",
                force_txt,
                _n(r["peak_force_no_stop_N"]),
                _n(r["peak_force_with_stop_N"]),
                _n(r["series_closed_form_N"]),
                error_txt,
                _mm(r["error_end_of_line_m"]),
                _mm(r["final_error_m"]),
            ]
        )
    display.append(
        [
            "25",
            f"{THESIS_ANALYTIC_K:g}",
            "-",
            "-",
            "-",
            "-",
            "1 mm (Figure 41)",
            _mm(r9["error_end_of_line_m"]),
            _mm(r9["final_error_m"]),
        ]
    )
    setup = (
        f"Error: the move to position (p_home -> {plan_goal_text(ctx.plan)} along -y at "
        f"{SPEED * 100:g} cm/s, B = 25), measured when p_d reaches the goal (where the thesis's "
        f"numbers fit the lag B v / K) and at the end of the run ({ctx.plan.move_settle:g} s "
        "later). Force: the same approach into the built-in clamping region (thesis Table 1 "
        f"neck front/larynx, CC {k_h / 1000:g} N/mm, backed), face "
        f"{geometry.gap * 1000:.3g} mm ahead of the tool tip, the line ending "
        f"{geometry.depth:.3g} m past the touch, approach at {ctx.plan.contact_speed * 100:g} "
        "cm/s; once with the 35 N stop of section 6.2.2 armed, once disarmed (the force the "
        "gains alone produce, which is what Table 10 discusses). The thesis's K = 150 row is "
        "from the text after Table 10 ('between 1 mm and 5 mm ... not greater than 40 N')."
    )
    return ExperimentReport(
        "table10",
        "Table 10 and Figures 41-44: move to position (thesis 6.2)",
        setup,
        list(dict.fromkeys(c for r in rows for c in r)),
        rows,
        comparisons,
        checks=checks,
        display=display,
        figures=figures,
    )


@dc.dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    families: tuple[str, ...]
    analyse: Callable[[_Context], ExperimentReport]


EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        Experiment("table7", "Table 7", ("table7_row1", "table7_rows23"), _analyse_table7),
        Experiment("figures25_27", "Figures 25-27", ("figures25_27",), _analyse_figures25_27),
        Experiment("b0", "6.1.1 (B = 0)", ("b0",), _analyse_b0),
        Experiment("k0", "6.1.2 (K = 0)", ("k0",), _analyse_k0),
        Experiment("table8", "Table 8", ("table8_press",), _analyse_table8),
        Experiment(
            "table9", "Table 9", ("b0", "k0", "table8_press", "table9_move"), _analyse_table9
        ),
        Experiment("table10", "Table 10", ("table10_move", "table10_clamp"), _analyse_table10),
    )
}


def experiment_names() -> list[str]:
    """The ``--only`` names, in report order."""
    return list(EXPERIMENTS)


# ----------------------------------------------------------------------------------------------
# Running


@dc.dataclass
class ReproduceResult:
    """What :func:`reproduce` wrote and found.

    Attributes:
        out_dir: the output folder.
        reports: one :class:`ExperimentReport` per experiment run, in report order.
        wall_time_s: wall time of the whole call [s].
        runs: simulations run; failed_runs: of which raised or diverged (see the CSVs).
        paths: ``markdown``, ``json`` (with ``write_json_file``), and per experiment its CSV.
        document: the JSON document (also when it is not written).
        family_runs: the sweeps' rows by family id (:class:`FamilyRuns`).
    """

    out_dir: Path
    reports: list[ExperimentReport]
    wall_time_s: float
    runs: int
    failed_runs: int
    paths: dict[str, Path]
    document: dict
    family_runs: dict = dc.field(default_factory=dict)


def check_only(only: Sequence[str] | None) -> list[str]:
    """The experiments to run, in report order; raise UnknownNameError on a bad name."""
    if only is None or len(only) == 0:
        return experiment_names()
    for name in only:
        if name not in EXPERIMENTS:
            raise UnknownNameError("experiment (--only)", name, experiment_names())
    return [n for n in experiment_names() if n in set(only)]


def check_reproduce_out_dir(out_dir: str | Path) -> Path:
    """Raise ConfigError when ``out_dir`` holds files that are not an earlier reproduction."""
    path = Path(out_dir)
    if path.exists():
        if not path.is_dir():
            raise ConfigError(f"--out {str(path)!r} exists and is not a folder")
        entries = [p for p in path.iterdir() if not p.name.startswith(".")]
        ours = {"reproduce.md", "reproduce.json", "runs"} | set(EXPERIMENTS)
        if entries and not any(p.name in ("reproduce.md", "runs") for p in entries):
            raise ConfigError(
                f"--out {str(path)!r} exists and holds files that are not a hrisafe reproduction"
                f" (expected some of {', '.join(sorted(ours))}); choose another folder"
            )
    return path


def _check_workers(workers) -> int | None:
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"--workers must be an integer >= 1; got {workers!r}")
    return workers


def reproduce(
    out_dir: str | Path,
    only: Sequence[str] | None = None,
    *,
    workers: int | None = None,
    quick: bool = False,
    progress: bool = False,
    write_json_file: bool = True,
) -> ReproduceResult:
    """Re-run the thesis's experiments and write their tables, figures and the summary.

    Args:
        out_dir: output folder: ``<experiment>/`` (CSV + PNG), ``runs/<family>/`` (sweeps),
            ``reproduce.md`` and ``reproduce.json``.
        only: experiment names (:func:`experiment_names`); default all. Runs an experiment
            depends on (Table 9 uses 6.1.1, 6.1.2 and Table 8's runs) are run too.
        workers: worker processes of the sweeps (default: the CPU count).
        quick: the shortened plan (:func:`make_plan`), for tests.
        progress: a line per family and the sweeps' progress bars on stderr.
        write_json_file: also write ``reproduce.json``.

    Returns:
        The :class:`ReproduceResult`.

    Raises:
        HrisafeError: a bad experiment name, ``workers`` or ``out_dir``, or a config that does
            not validate (before anything runs).
    """
    from hrisafe.analysis.reproduce_runs import TraceRunner
    from hrisafe.analysis.sweep import resolve_points, run_sweep

    wall0 = time.perf_counter()
    names = check_only(only)
    workers = _check_workers(workers)
    out = check_reproduce_out_dir(out_dir)
    plan = make_plan(quick)
    fams = families(plan)
    needed = []
    for name in names:
        for fid in EXPERIMENTS[name].families:
            if fid not in needed:
                needed.append(fid)
    for fid in needed:  # every config validates before anything runs
        f = fams[fid]
        resolve_points(f.scenario, f.grid, overrides=f.overrides)
    runs: dict[str, FamilyRuns] = {}
    n_runs = failed = 0
    for i, fid in enumerate(needed):
        f = fams[fid]
        folder = out / "runs" / fid
        if progress:
            n = math.prod(len(v) for v in f.grid.values())
            print(f"[{i + 1}/{len(needed)}] {f.title}: {n} run(s)", file=sys.stderr)
        res = run_sweep(
            f.scenario,
            f.grid,
            overrides=f.overrides,
            workers=workers,
            out_dir=folder,
            progress=progress,
            runner=TraceRunner(str(folder / "traces")),
        )
        runs[fid] = FamilyRuns(f, res.rows, folder)
        n_runs += len(res.rows)
        failed += sum(1 for r in res.rows if _failed(r))
    reports = []
    paths: dict[str, Path] = {}
    for name in names:
        folder = out / name
        folder.mkdir(parents=True, exist_ok=True)
        ctx = _Context(plan, runs, folder)
        try:
            report = EXPERIMENTS[name].analyse(ctx)
        except (KeyError, ValueError, TypeError) as err:  # a failed run leaves metrics out
            report = ExperimentReport(
                name,
                EXPERIMENTS[name].title,
                "",
                [],
                [],
                [],
                notes=[f"analysis failed: {type(err).__name__}: {err} (see runs/*/results.csv)"],
            )
        if report.rows:
            report.csv = f"{name}.csv"
            paths[name] = write_text(folder / report.csv, _csv_text(report.columns, report.rows))
        reports.append(report)
    wall = time.perf_counter() - wall0
    document = {
        "quick": quick,
        "plan": dc.asdict(plan),
        "experiments": [r.as_dict() for r in reports],
        "runs": n_runs,
        "failed_runs": failed,
        "wall_time_s": wall,
        "workers": workers,
        "agreement_rules": {
            "relative": AGREE_RELATIVE,
            "band_tolerance": BAND_TOLERANCE,
            "closed_form_check_relative": CHECK_RELATIVE,
        },
    }
    paths["markdown"] = write_text(out / "reproduce.md", render_markdown(reports, document))
    if write_json_file:
        paths["json"] = write_json(out / "reproduce.json", document)
    return ReproduceResult(out, reports, wall, n_runs, failed, paths, document, runs)


def _csv_text(columns: Sequence[str], rows: Sequence[dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        cells = []
        for c in columns:
            v = row.get(c)
            if v is None:
                cells.append("")
            elif isinstance(v, bool):
                cells.append("true" if v else "false")
            elif isinstance(v, float):
                cells.append(repr(v) if np.isfinite(v) else "")
            else:
                cells.append(str(v))
        w.writerow(cells)
    return buf.getvalue()


def _md_cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _md_table(rows: Sequence[Sequence[str]]) -> str:
    head, *body = rows
    lines = ["| " + " | ".join(_md_cell(c) for c in head) + " |"]
    lines.append("|" + "|".join(" --- " for _ in head) + "|")
    lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in body]
    return "\n".join(lines)


def render_markdown(reports: Sequence[ExperimentReport], document: dict) -> str:
    """The ``reproduce.md`` text."""
    agree = sum(1 for r in reports for c in r.comparisons if c.agree is True)
    disagree = sum(1 for r in reports for c in r.comparisons if c.agree is False)
    other = sum(1 for r in reports for c in r.comparisons if c.agree is None)
    lines = [
        "# The thesis's experiments, re-run in simulation",
        "",
        "Thesis: 000_7a30b0b52b2b1847.txt, chapters 5.3.1 and 6. It measured a real Kinova Gen3 "
        "with a person pushing the tool by hand; here the arm is the Drake model (1 kHz, SAP), "
        "the person a force profile or an ISO/TS 15066 Annex A body-region spring, and the "
        "force the ground truth of the simulated contact.",
        "",
        f"{'Quick plan (shortened runs, for tests): numbers differ from a full run. ' if document['quick'] else ''}"  # noqa: E501
        f"{document['runs']} simulations ({document['failed_runs']} failed or diverged), "
        f"{document['wall_time_s']:.0f} s wall. Comparisons: {agree} agree, {disagree} disagree, "
        f"{other} with nothing to compare.",
        "",
        f"Agreement rules: numbers within {100 * AGREE_RELATIVE:g}%; bands with edges widened "
        f"by {100 * BAND_TOLERANCE:g}%; words when the class derived with stated thresholds is "
        "the same. 'Checks' compare each run with the closed form of the simulated model "
        f"itself (within {100 * CHECK_RELATIVE:g}% unless stated).",
        "",
    ]
    for r in reports:
        lines += [f"## {r.title}", ""]
        if r.setup:
            lines += [r.setup, ""]
        if r.display:
            lines += [_md_table(r.display), ""]
        if r.comparisons:
            table = [["quantity", "thesis", "simulated", "agree", "likely cause / mechanism"]]
            for c in r.comparisons:
                mark = {True: "agree", False: "DISAGREE", None: "-"}[c.agree]
                table.append([c.quantity, c.thesis, c.simulated, mark, c.cause])
            lines += [_md_table(table), ""]
        if r.checks:
            table = [["closed-form check", "closed form", "simulated", "tolerance", "passed"]]
            for c in r.checks:
                table.append(
                    [
                        c.quantity,
                        f"{c.closed_form:.4g} {c.unit}".strip(),
                        f"{c.simulated:.4g} {c.unit}".strip(),
                        f"{100 * c.tolerance:g}%",
                        "yes" if c.passed else "NO",
                    ]
                )
            lines += [_md_table(table), ""]
        files = ([r.csv] if r.csv else []) + r.figures
        if files:
            lines += ["Files: " + ", ".join(f"[{f}]({r.name}/{f})" for f in files), ""]
        for note in r.notes:
            lines += [f"Note: {note}", ""]
    return "\n".join(lines).rstrip() + "\n"
