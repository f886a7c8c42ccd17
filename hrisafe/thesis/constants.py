"""The thesis's numbers: the one copy of its poses, gains, speeds, limits and printed tables.

The package-wide defaults that come from the thesis (loop period, task, gains, stop) live in
:mod:`hrisafe.defaults`; this module keeps what only the reproduction needs: Table 7 and 9's
words, the figures' gains and the tables' rows, each citing the thesis.
"""

from __future__ import annotations

import dataclasses as dc

from hrisafe.defaults import DAMPING

# ----------------------------------------------------------------------------------------------
# Behaviour words, as the thesis uses them (Tables 7 and 9)

#: Table 7's following and gravity words.
FOLLOW_GOOD = "good following of the trajectory"
FOLLOW_BAD = "difficulty by moving along the path"
GRAVITY_OK = "gravity completely compensated"
GRAVITY_SAG = "gravity not completely compensated"
#: Table 9's classes (sections 6.1.1-6.1.4), and the one a stable return needs.
OSCILLATION = "oscillations (no safety condition)"
UNCONTROLLED = "non-controlled error in position"
SAFE_WITH_ERROR = "safety condition with error in position"
UNSAFE_WITHOUT_ERROR = "non safety condition without error in position"
SAFE_WITHOUT_ERROR = "safety condition without error in position"
UNSAFE_WITH_ERROR = "non safety condition with error in position"
RETURNS = "returns to the home position"

# ----------------------------------------------------------------------------------------------
# The printed tables


@dc.dataclass(frozen=True)
class Table7Row:
    """One row of the thesis's Table 7 (section 5.3.1), as printed.

    Attributes:
        row: the row number (1-3).
        mass, damping, stiffness: M [kg], B [N s/m], K [N/m] per axis.
        kp: K_P as (position [N/m], orientation [N m/rad]).
        kd: K_D as (position [N s/m], orientation [N m s/rad]), as printed (not eqs. 5.9-5.10).
        following, gravity: the behaviour words it reports (None: it says nothing).
        behaviour: its sentence.
    """

    row: int
    mass: float
    damping: float
    stiffness: float
    kp: tuple[float, float]
    kd: tuple[float, float]
    following: str
    gravity: str | None
    behaviour: str


THESIS_TABLE_7 = (
    Table7Row(
        row=1,
        mass=2.0,
        damping=20.0,
        stiffness=200.0,
        kp=(1000.0, 100.0),
        kd=(500.0, 30.0),
        following=FOLLOW_BAD,
        gravity=None,
        behaviour="Difficulty by moving along the path.",
    ),
    Table7Row(
        row=2,
        mass=2.0,
        damping=3.0,
        stiffness=100.0,
        kp=(1800.0, 50.0),
        kd=(130.0, 20.0),
        following=FOLLOW_GOOD,
        gravity=GRAVITY_SAG,
        behaviour="Good following of the trajectory. The gravity is not completely compensated.",
    ),
    Table7Row(
        row=3,
        mass=2.0,
        damping=3.0,
        stiffness=200.0,
        kp=(1800.0, 50.0),
        kd=(130.0, 20.0),
        following=FOLLOW_GOOD,
        gravity=GRAVITY_OK,
        behaviour="Good following of the trajectory. The gravity is completely compensated.",
    ),
)
#: Figures 25-27 (section 5.3.1): K_P,pos [N/m] along Y, with K_P,ori = 200 N m/rad.
THESIS_FIGURE_KP = (200.0, 1800.0, 3200.0)
#: Table 8 (section 6.1.3): (K [N/m], "actuator force" [N]) at B = THESIS_TABLE_8_DAMPING.
THESIS_TABLE_8 = ((50.0, 5.0), (300.0, 50.0), (750.0, 100.0), (3000.0, 150.0))
#: Table 8's damping [N s/m]: "the optimal parameter recommended by the Kinova guide".
THESIS_TABLE_8_DAMPING = 250.0


@dc.dataclass(frozen=True)
class Table10Row:
    """One row of the thesis's Table 10 (section 6.2.3), as printed, with the bands it implies.

    Attributes:
        stiffness: K [N/m] (B = THESIS_TABLE_10_DAMPING).
        force_text, error_text: the wrench force and position error as printed.
        force_band, error_band: (low, high) [N], [m], None on an open side; None: no band.
    """

    stiffness: float
    force_text: str
    force_band: tuple[float | None, float | None] | None
    error_text: str
    error_band: tuple[float | None, float | None] | None


#: Table 10's two rows and the K = 150 row of its closing text ("between 1 mm and 5 mm ... not
#: greater than 40 N").
THESIS_TABLE_10 = (
    Table10Row(1500.0, "1500 N", (1500.0, 1500.0), "< 1 mm", (None, 1e-3)),
    Table10Row(36.0, "36 N", (36.0, 36.0), "> 1 cm", (1e-2, None)),
    Table10Row(150.0, "<= 40 N", (None, 40.0), "1-5 mm", (1e-3, 5e-3)),
)
#: Table 10's damping [N s/m].
THESIS_TABLE_10_DAMPING = DAMPING
#: Section 6.2.1 / Figure 41: the analytic design K [N/m] (with B = 25: "1 mm of position error
#: ... and an overshoot less than 0.1").
THESIS_ANALYTIC_K = 9000.0
