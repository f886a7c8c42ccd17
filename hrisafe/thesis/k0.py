"""Section 6.1.2 of the thesis (K = 0): the robot holds p_home, a person pushes and lets go; the
reference stays where the push left it, J / B away."""

from __future__ import annotations

from hrisafe.defaults import CONTROL_PERIOD, KP_POSITION, VIRTUAL_MASS
from hrisafe.thesis import metrics as tm
from hrisafe.thesis.prose import mm, templates
from hrisafe.thesis.release import ReleaseExperiment, ReleaseParts, analyse_release, release_class
from hrisafe.thesis.results import Comparison, Context, ExperimentReport, value
from hrisafe.thesis.setup import PUSH_FORCE, Family, Plan

#: Hold before the release [s] (ASSUMPTION; the thesis gives no timing).
HOLD = 0.6
#: Damping [N s/m] (6.1.2: "a variation of B ... does not affect").
DAMPING = (25.0, 100.0)
FAMILY_IDS = ("k0",)
TITLE = "6.1.2: stiffness equal to zero (K = 0)"
DISPLAY_HEADER = [
    "B",
    "closed form J/B",
    "real final",
    "real max",
    "overshoot",
    "derived class",
]
_T = templates("k0")
EXPERIMENT = ReleaseExperiment(
    name="k0",
    title=TITLE,
    family_title="6.1.2 K = 0",
    zero="admittance.stiffness=0",
    swept="admittance.damping",
    values=DAMPING,
    hold=HOLD,
    run_label="K = 0, B = {:g} N s/m",
    check=(
        "B = {B_Ns_per_m:g}: final displacement J / B",
        "closed_form_displacement_m",
        "real_final_displacement_m",
    ),
    closed_form_legend="closed form J / B",
    figure_title="6.1.2 (K = 0): push and release (thesis Figures 36-37)",
)


def families(plan: Plan) -> list[Family]:
    """The push and release at K = 0, over B."""
    return EXPERIMENT.families(plan)


def impulse(hold: float = HOLD, force: float = PUSH_FORCE, dt: float = CONTROL_PERIOD) -> float:
    """Impulse [N s] of the hold_release push as HumanPush applies it (whole 1 ms samples)."""
    return force * max(1, round(hold / dt)) * dt


def final_displacement(damping: float) -> float:
    """Closed-form final displacement [m] of the reference after the push, J / B."""
    return tm.k0_displacement(impulse(), damping)


def _result_row(b: float, row: dict) -> dict:
    final = value(row, "act_final_displacement_m")
    peak = value(row, "act_max_displacement_m")
    return {
        "B_Ns_per_m": b,
        "K_N_per_m": 0.0,
        "push_N": PUSH_FORCE,
        "hold_s": HOLD,
        "closed_form_displacement_m": final_displacement(b),
        "admittance_final_displacement_m": value(row, "adm_final_displacement_m"),
        "real_final_displacement_m": final,
        "real_max_displacement_m": peak,
        "real_overshoot_fraction": (peak - final) / final if final > 0 else float("nan"),
        "real_drift_last_second_m": value(row, "act_drift_last_second_m"),
        "derived_class": release_class(row),
    }


def _overshoot_comparison(rows: list[dict]) -> Comparison:
    overs = [r["real_overshoot_fraction"] for r in rows]
    items = [
        _T("overshoot_item", percent=100 * o, damping=r["B_Ns_per_m"])
        for o, r in zip(overs, rows, strict=True)
    ]
    coasts = [
        _T(
            "coast_item",
            coast_mm=1e3 * PUSH_FORCE * VIRTUAL_MASS / r["B_Ns_per_m"] ** 2,
            damping=r["B_Ns_per_m"],
        )
        for r in rows
    ]
    return Comparison(
        "overshoot at the end of the push",
        "a small overshoot",
        ", ".join(items),
        any(0.01 < o < 0.2 for o in overs),
        _T(
            "overshoot_cause",
            lead_mm=1e3 * PUSH_FORCE / KP_POSITION,
            coasts=", ".join(coasts),
        ),
    )


def _comparisons(rows: list[dict]) -> list[Comparison]:
    lo, hi = rows
    return [
        Comparison(
            f"B = {lo['B_Ns_per_m']:g}: after the release",
            "stays in the reached position (no return)",
            _T(
                "stays_simulated",
                cls=lo["derived_class"],
                final=lo["real_final_displacement_m"],
                closed_form=lo["closed_form_displacement_m"],
                drift=lo["real_drift_last_second_m"],
            ),
            lo["derived_class"] == tm.UNCONTROLLED,
            "",
        ),
        Comparison(
            f"another B (B = {hi['B_Ns_per_m']:g})",
            "does not change the (lack of) return",
            _T(
                "other_damping_simulated",
                cls=hi["derived_class"],
                final=hi["real_final_displacement_m"],
                closed_form=hi["closed_form_displacement_m"],
            ),
            hi["derived_class"] == tm.UNCONTROLLED,
            "",
        ),
        _overshoot_comparison(rows),
    ]


def _display_row(r: dict) -> list[str]:
    return [
        f"{r['B_Ns_per_m']:g}",
        mm(r["closed_form_displacement_m"]),
        mm(r["real_final_displacement_m"]),
        mm(r["real_max_displacement_m"]),
        f"{100 * r['real_overshoot_fraction']:.3g}%",
        r["derived_class"],
    ]


def analyse(ctx: Context) -> ExperimentReport:
    """The two release runs against the thesis's 'no return'."""
    setup = _T(
        "setup",
        mass=VIRTUAL_MASS,
        push=PUSH_FORCE,
        hold=HOLD,
        impulse=impulse(),
        threshold=tm.POSITION_ERROR_THRESHOLD,
        kept=tm.NO_RETURN_FRACTION,
    )
    parts = ReleaseParts(_result_row, _comparisons, DISPLAY_HEADER, _display_row, setup)
    return analyse_release(ctx, EXPERIMENT, parts)
