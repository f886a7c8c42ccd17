"""Figures 25-27 (the thesis, section 5.3.1): the move along Y with K_P,pos = 200, 1800 and
3200 N/m, and whether 1800 and 3200 differ as little as the thesis says."""

from __future__ import annotations

import math

from hrisafe.defaults import KD_POSITION_FACTOR, KP_ORIENTATION, THESIS_KD_ORIENTATION_FACTOR
from hrisafe.thesis import metrics as tm
from hrisafe.thesis import plots as tp
from hrisafe.thesis.constants import THESIS_FIGURE_KP, THESIS_TABLE_7
from hrisafe.thesis.prose import mm, templates
from hrisafe.thesis.results import Comparison, Context, ExperimentReport, value
from hrisafe.thesis.setup import Family, Plan, family, move_overrides

FAMILY_IDS = ("figures25_27",)
TITLE = "Figures 25-27: K_P position along Y (thesis 5.3.1)"
DISPLAY_HEADER = [
    "K_P,pos",
    "K_D,pos (eq. 5.9)",
    "max real-desired",
    "max real-admittance",
    "final error",
    "max z sag",
]
_T = templates("figures25_27")


def families(plan: Plan) -> list[Family]:
    """The move with the admittance of Table 7's last row, over K_P,pos."""
    r3 = THESIS_TABLE_7[2]
    overrides = move_overrides("thesis_figures25_27", plan) + [
        f"admittance.damping={r3.damping}",
        f"admittance.stiffness={r3.stiffness}",
        f"cartesian_pd.kp_orientation={KP_ORIENTATION}",
    ]
    grid = {"cartesian_pd.kp_position": list(THESIS_FIGURE_KP)}
    return [family("figures25_27", "Figures 25-27", overrides, grid)]


def _result_row(kp: float, row: dict) -> dict:
    return {
        "kp_position_N_per_m": kp,
        "kp_orientation_Nm_per_rad": KP_ORIENTATION,
        "kd_position_Ns_per_m": KD_POSITION_FACTOR * math.sqrt(kp),
        "kd_orientation_Nms_per_rad": THESIS_KD_ORIENTATION_FACTOR * math.sqrt(KP_ORIENTATION),
        "max_error_to_desired_m": value(row, "max_error_to_desired_m"),
        "max_error_to_admittance_m": value(row, "max_error_to_admittance_m"),
        "error_end_of_line_m": value(row, "error_end_of_line_m"),
        "final_error_m": value(row, "final_error_m"),
        "max_z_sag_m": value(row, "max_z_sag_m"),
        "max_orientation_error_deg": math.degrees(value(row, "max_orientation_error_rad")),
        "diverged": bool(row.get("diverged")),
    }


def _comparisons(rows: list[dict]) -> list[Comparison]:
    e = {r["kp_position_N_per_m"]: r["max_error_to_admittance_m"] for r in rows}
    low, kept, high = THESIS_FIGURE_KP  # [N/m] 200, 1800 (the thesis keeps it), 3200
    diff = abs(e[kept] - e[high])
    small = diff < tm.POSITION_ERROR_THRESHOLD
    return [
        Comparison(
            "difference between K_P,pos = 1800 and 3200",
            "minimal",
            _T(
                "difference_simulated",
                e1800=e[kept],
                e3200=e[high],
                difference=diff,
            ),
            small,
            "" if small else _T("difference_cause"),
        ),
        Comparison(
            "K_P,pos = 200 against 1800 (why 1800 was kept)",
            "worse (implied by the choice)",
            _T(
                "low_kp_simulated",
                e200=e[low],
                e1800=e[kept],
                ratio=e[low] / max(e[kept], 1e-12),
            ),
            e[low] > 2.0 * e[kept],
            "",
        ),
    ]


def _figures(ctx: Context, traces: list) -> list[str]:
    figures = []
    for number, kp, tr in zip((25, 26, 27), THESIS_FIGURE_KP, traces, strict=True):
        if tr is not None:
            fig = tp.plot_tracking(tr, 1, f"Figure {number}: Y axis, K_P,pos = {kp:g} N/m")
            figures.append(ctx.figure(fig, f"fig{number}_kp{kp:g}.png"))
    if all(tr is not None for tr in traces):
        labels = [f"K_P,pos = {kp:g} N/m" for kp in THESIS_FIGURE_KP]
        fig = tp.plot_error_overlay(traces, labels, "Figures 25-27: tracking errors")
        figures.append(ctx.figure(fig, "figures25_27_errors.png"))
    return figures


def analyse(ctx: Context) -> ExperimentReport:
    """The three K_P,pos runs against Figures 25-27's 'minimal' difference."""
    fam = ctx.runs["figures25_27"]
    runs = [fam.row(cartesian_pd__kp_position=kp) for kp in THESIS_FIGURE_KP]
    rows = [_result_row(kp, row) for kp, row in zip(THESIS_FIGURE_KP, runs, strict=True)]
    display = [DISPLAY_HEADER]
    for r in rows:
        display.append(
            [
                f"{r['kp_position_N_per_m']:g}",
                f"{r['kd_position_Ns_per_m']:.3g}",
                mm(r["max_error_to_desired_m"]),
                mm(r["max_error_to_admittance_m"]),
                mm(r["final_error_m"]),
                mm(r["max_z_sag_m"]),
            ]
        )
    return ExperimentReport(
        "figures25_27",
        TITLE,
        _T("setup"),
        list(rows[0]),
        rows,
        _comparisons(rows),
        display=display,
        figures=_figures(ctx, [fam.trace(row) for row in runs]),
    )
