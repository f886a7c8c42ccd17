"""Package-wide defaults: the control period, the task, the PD gains, the admittance and the stop.

Each value cites where it comes from (most from the thesis, whose reproduction lives in
:mod:`hrisafe.thesis`). This module imports nothing from hrisafe, so every layer may import it.
"""

from __future__ import annotations

# The set-up every experiment shares

#: Default period of the controller and of the discrete plant [s] (the ``controller.period`` and
#: ``plant.time_step`` keys; the systems' default arguments): the Gen3's low-level loop, the
#: thesis, section 5.1 ("low-level ... at a frequency of 1000 Hz") and Table 2 ("real-time 1 kHz
#: control").
CONTROL_PERIOD = 1e-3
#: Start and end of the move to position [m], world frame: the thesis, section 6.2.
THESIS_P_HOME = (0.447, 0.003, 0.431)
THESIS_P_DESIRED = (0.447, -0.251, 0.431)
#: Speed of the move to position [m/s]: the thesis, section 6.2 ("v_desired = 3 cm/sec").
SPEED = 0.03
#: Cartesian PD stiffness kept through chapter 6: the thesis, chapter 6 (k_pPos, k_pOri).
KP_POSITION = 1800.0  # [N/m]
KP_ORIENTATION = 200.0  # [N m/rad]
#: Cartesian PD damping as a multiple of sqrt(stiffness): the thesis, eqs. 5.9 and 5.10
#: (k_DPos = 1.6 sqrt(k_PPos), k_DOri = 0.4 sqrt(k_POri)); the thesis's reproductions use both.
KD_POSITION_FACTOR = 1.6
THESIS_KD_ORIENTATION_FACTOR = 0.4
#: hrisafe's orientation damping, half the thesis's: its derivative term, acting through a delayed
#: measurement on the wrist's small inertia, makes joint 7 oscillate with the thesis's 0.4 from 4
#: samples of extra measurement latency at 1 ms (and with 2 at a 2 ms period); with 0.2 the first
#: latency that oscillates is 7 samples, and tracking is unchanged (ASSUMPTION: measured in Drake
#: on move_to_position, stop off; tests/diagrams/test_orientation_latency.py).
KD_ORIENTATION_FACTOR = 0.2
#: Virtual mass of the admittance per axis [kg]: the thesis, Table 7 (kept in all of chapter 6).
VIRTUAL_MASS = 2.0
#: The final admittance design [N s/m], [N/m]: the thesis, section 6.2.3 (B = 25 and the K = 150
#: of the text after Table 10).
DAMPING = 25.0
STIFFNESS = 150.0
#: The thesis's contact-force limit [N] and the stop threshold its code trips at: section 6.2.2
#: ("stop the movement of the arm whenever the force sensor perceives a force greater than
#: 35 N").
FORCE_LIMIT = 35.0
#: How far the safe hold backs away from the person after a stop [m]. ASSUMPTION (not the
#: thesis's, whose arm held its pose): 1 cm, more than a clamped region is compressed at its
#: limit (35 N at the thesis's 10 N/mm neck: 3.5 mm), so the tool leaves the skin.
RETRACT_DISTANCE = 0.01
#: The admittance laws: "thesis" (damping on the admittance velocity, the code of the thesis,
#: section 5.4.5) and "tracking" (damping on the velocity error, the thesis, eq. 6.1).
ADMITTANCE_LAWS = ("thesis", "tracking")

# What a command runs without --force (the command line states them in its --help)

#: Longest simulated duration a command runs without ``--force`` [s]: ten times the longest
#: built-in scenario (12 s). A typo such as ``duration=1e9`` would otherwise run for days.
MAX_DURATION = 120.0
#: Runs a command starts without ``--force``. ASSUMPTION: about an hour and a half on two
#: workers at a 2 s run (:mod:`hrisafe.analysis.batch.plan`'s constants); a mistyped size is
#: rarely smaller.
MAX_RUNS = 2000

#: The faults of the force estimate (``faults.estimate``): intact, stuck at zero, frozen at its
#: value when the fault starts; the compiled loop codes each by its index here.
ESTIMATE_FAULTS = ("none", "zero", "frozen")
