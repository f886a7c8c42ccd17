"""Section 6.1.1 of the thesis (B = 0): the robot holds p_home, a person pushes and lets go; the
undamped reference swings, beside its closed-form amplitude."""

from __future__ import annotations

from hrisafe.defaults import VIRTUAL_MASS
from hrisafe.thesis import metrics as tm
from hrisafe.thesis.prose import mm, templates
from hrisafe.thesis.release import ReleaseExperiment, ReleaseParts, analyse_release, release_class
from hrisafe.thesis.results import Comparison, Context, ExperimentReport, value
from hrisafe.thesis.setup import PUSH_FORCE, Family, Plan

#: Hold before the release [s] (ASSUMPTION: 0.25 s, releasing both K = 150 and K = 600
#: references mid-swing, |sin(omega T / 2)| = 0.88 and 0.83).
HOLD = 0.25
#: Stiffness [N/m]: the built-in value and one above the thesis's "K > 500".
STIFFNESS = (150.0, 600.0)
FAMILY_IDS = ("b0",)
TITLE = "6.1.1: damping equal to zero (B = 0)"
DISPLAY_HEADER = [
    "K",
    "closed-form amplitude",
    "real: first",
    "real: last second",
    "persistence",
    "reversals",
    "derived class",
]
_T = templates("b0")
EXPERIMENT = ReleaseExperiment(
    name="b0",
    title=TITLE,
    family_title="6.1.1 B = 0",
    zero="admittance.damping=0",
    swept="admittance.stiffness",
    values=STIFFNESS,
    hold=HOLD,
    run_label="B = 0, K = {:g} N/m",
    check=(
        "K = {K_N_per_m:g}: reference amplitude after the release",
        "closed_form_amplitude_m",
        "admittance_first_amplitude_m",
    ),
    closed_form_legend="+- closed-form amplitude 2F/K |sin(wT/2)|",
    figure_title="6.1.1 (B = 0): push and release (thesis Figure 35)",
)


def families(plan: Plan) -> list[Family]:
    """The push and release at B = 0, over K."""
    return EXPERIMENT.families(plan)


def release_amplitude(stiffness: float) -> float:
    """Closed-form amplitude [m] of the reference after the release (B = 0)."""
    return tm.b0_release_amplitude(PUSH_FORCE, stiffness, VIRTUAL_MASS, HOLD)


def _result_row(k: float, row: dict) -> dict:
    return {
        "K_N_per_m": k,
        "B_Ns_per_m": 0.0,
        "push_N": PUSH_FORCE,
        "hold_s": HOLD,
        "closed_form_amplitude_m": release_amplitude(k),
        "admittance_first_amplitude_m": value(row, "adm_first_amplitude_m"),
        "admittance_last_second_amplitude_m": value(row, "adm_last_amplitude_m"),
        "admittance_persistence": value(row, "adm_persistence"),
        "real_first_amplitude_m": value(row, "act_first_amplitude_m"),
        "real_last_second_amplitude_m": value(row, "act_last_amplitude_m"),
        "real_persistence": value(row, "act_persistence"),
        "real_reversals": int(value(row, "act_reversals")),
        "max_real_vs_admittance_before_release_m": value(
            row, "max_real_vs_admittance_before_release_m"
        ),
        "max_real_vs_admittance_after_release_m": value(
            row, "max_real_vs_admittance_after_release_m"
        ),
        "derived_class": release_class(row),
    }


def _comparisons(rows: list[dict]) -> list[Comparison]:
    lo, hi = rows
    after = lo["max_real_vs_admittance_after_release_m"]
    before = lo["max_real_vs_admittance_before_release_m"]
    return [
        Comparison(
            f"K = {lo['K_N_per_m']:g}: after the release",
            "undesired oscillations",
            _T(
                "release_simulated",
                cls=lo["derived_class"],
                reversals=lo["real_reversals"],
                first=lo["real_first_amplitude_m"],
                last=lo["real_last_second_amplitude_m"],
            ),
            lo["derived_class"] == tm.OSCILLATION,
            "",
        ),
        Comparison(
            "real vs admittance after the release (region A of Figure 35)",
            "a big difference",
            _T("gap_simulated", after=after, before=before, stiffness=lo["K_N_per_m"]),
            after > before,
            _T("gap_cause"),
        ),
        Comparison(
            f"K = {hi['K_N_per_m']:g} (> 500): oscillation amplitude",
            "minimal",
            _T(
                "amplitude_simulated",
                first=hi["real_first_amplitude_m"],
                low_first=lo["real_first_amplitude_m"],
                low_stiffness=lo["K_N_per_m"],
                closed_form=hi["closed_form_amplitude_m"],
            ),
            hi["real_first_amplitude_m"] <= tm.OSCILLATION_AMPLITUDE,
            _T("amplitude_cause", push=PUSH_FORCE, stiffness_1mm=2 * PUSH_FORCE / 1e-3),
        ),
        Comparison(
            f"K = {hi['K_N_per_m']:g} (> 500): how long the oscillation lasts",
            "short propagation time",
            _T(
                "persistence_simulated",
                persistence=hi["real_persistence"],
                cls=hi["derived_class"],
            ),
            hi["real_persistence"] < tm.OSCILLATION_PERSISTENCE,
            _T("persistence_cause"),
        ),
    ]


def _display_row(r: dict) -> list[str]:
    return [
        f"{r['K_N_per_m']:g}",
        mm(r["closed_form_amplitude_m"]),
        mm(r["real_first_amplitude_m"]),
        mm(r["real_last_second_amplitude_m"]),
        f"{r['real_persistence']:.3g}",
        str(r["real_reversals"]),
        r["derived_class"],
    ]


def analyse(ctx: Context) -> ExperimentReport:
    """The two release runs against the thesis's oscillation words."""
    setup = _T(
        "setup",
        mass=VIRTUAL_MASS,
        push=PUSH_FORCE,
        hold=HOLD,
        reversals=tm.OSCILLATION_MIN_REVERSALS,
        amplitude=tm.OSCILLATION_AMPLITUDE,
        persistence=tm.OSCILLATION_PERSISTENCE,
    )
    parts = ReleaseParts(_result_row, _comparisons, DISPLAY_HEADER, _display_row, setup)
    return analyse_release(ctx, EXPERIMENT, parts)
