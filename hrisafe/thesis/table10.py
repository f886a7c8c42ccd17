"""Table 10 and Figures 41-44 (the thesis, section 6.2): the move to position for the thesis's
(B, K) pairs and its analytic K = 9000 beside the thesis law's lag; the clamping half is in
:mod:`hrisafe.thesis.table10_clamping`."""

from __future__ import annotations

import math

from hrisafe.defaults import SPEED, THESIS_P_HOME, VIRTUAL_MASS
from hrisafe.thesis import metrics as tm
from hrisafe.thesis import plots as tp
from hrisafe.thesis import table10_clamping as clamping
from hrisafe.thesis.constants import (
    THESIS_ANALYTIC_K,
    THESIS_TABLE_10,
    THESIS_TABLE_10_DAMPING,
    Table10Row,
)
from hrisafe.thesis.prose import mm, newton, templates
from hrisafe.thesis.results import (
    BAND_TOLERANCE,
    Check,
    Comparison,
    Context,
    ExperimentReport,
    FamilyRuns,
    agree_value,
    in_band,
    value,
)
from hrisafe.thesis.setup import (
    START_TIME,
    Family,
    Plan,
    family,
    human_stiffness,
    move_overrides,
    plan_goal_text,
)

#: The analytic design of section 6.2.1 as a row (no force printed; Figure 41's 1 mm).
ANALYTIC_ROW = Table10Row(THESIS_ANALYTIC_K, "-", None, "1 mm (Figure 41)", None)
FAMILY_IDS = ("table10_move", "table10_clamp")
TITLE = "Table 10 and Figures 41-44: move to position (thesis 6.2)"
DISPLAY_HEADER = [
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
_T = templates("table10")


def families(plan: Plan) -> list[Family]:
    """The move over K (Table 10's and the analytic one) and the clamping over K and the stop."""
    overrides = move_overrides("thesis_table10_move", plan) + [
        f"admittance.damping={THESIS_TABLE_10_DAMPING}"
    ]
    grid = {"admittance.stiffness": [r.stiffness for r in THESIS_TABLE_10] + [THESIS_ANALYTIC_K]}
    move = family("table10_move", "Table 10 move to position", overrides, grid)
    return [move, clamping.clamp_family(plan)]


def table10_rows(runs: dict[str, FamilyRuns], plan: Plan) -> list[dict]:
    """Table 10's simulated rows (three thesis rows and the analytic K = 9000 design)."""
    rows = []
    for spec in (*THESIS_TABLE_10, ANALYTIC_ROW):
        k = spec.stiffness
        move = runs["table10_move"].row(admittance__stiffness=k)
        r = {
            "B_Ns_per_m": THESIS_TABLE_10_DAMPING,
            "K_N_per_m": k,
            "thesis_force": spec.force_text,
            "thesis_position_error": spec.error_text,
            "error_end_of_line_m": value(move, "error_end_of_line_m"),
            "admittance_error_end_of_line_m": value(move, "admittance_error_end_of_line_m"),
            "tracking_error_end_of_line_m": value(move, "tracking_error_end_of_line_m"),
            "final_error_m": value(move, "final_error_m"),
            "closed_form_lag_m": tm.ramp_lag(THESIS_TABLE_10_DAMPING, SPEED, k),
            "overshoot_past_goal_m": value(move, "overshoot_past_goal_m"),
            "damping_ratio": THESIS_TABLE_10_DAMPING / (2.0 * math.sqrt(k * VIRTUAL_MASS)),
        }
        if spec.force_band is not None:
            r.update(clamping.clamp_columns(runs, k, plan))
        rows.append(r)
    return rows


def _error_comparison(spec: Table10Row, r: dict) -> Comparison:
    k, e_end = spec.stiffness, r["error_end_of_line_m"]
    ok = in_band(e_end, spec.error_band)
    cause = ""
    if ok and k == 36.0:
        cause = _T(
            "lag_relaxes",
            lag=r["closed_form_lag_m"],
            pole=k / THESIS_TABLE_10_DAMPING,
            final=r["final_error_m"],
            pull=k * e_end,
        )
    elif ok and k == 150.0:
        lo, hi = spec.error_band
        inside = in_band(e_end, (lo, hi / (1.0 + BAND_TOLERANCE)))
        cause = _T(
            "lag_plus_tracking",
            error=e_end,
            lag=r["closed_form_lag_m"],
            tracking=r["tracking_error_end_of_line_m"],
            edge=_T("edge_inside" if inside else "edge_tolerance"),
            final=r["final_error_m"],
        )
    elif not ok:
        cause = _T(
            "tracking_outside",
            lag=r["closed_form_lag_m"],
            admittance=r["admittance_error_end_of_line_m"],
            tracking=r["tracking_error_end_of_line_m"],
            final=r["final_error_m"],
        )
    return Comparison(
        f"B = 25, K = {k:g}: position error",
        spec.error_text,
        _T("error_simulated", error=e_end, final=r["final_error_m"]),
        ok,
        cause,
    )


def _lag_check(r: dict) -> Check:
    return Check(
        f"K = {r['K_N_per_m']:g}: admittance lag at the end of the line, B v / K",
        r["closed_form_lag_m"],
        r["admittance_error_end_of_line_m"],
        0.10,
        "m",
    )


def _figure41_comparisons(r9: dict) -> list[Comparison]:
    zeta = r9["damping_ratio"]
    step_overshoot = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    return [
        Comparison(
            _T("figure41_quantity"),
            "1 mm",
            _T(
                "figure41_simulated",
                admittance=r9["admittance_error_end_of_line_m"],
                error=r9["error_end_of_line_m"],
            ),
            agree_value(1e-3, r9["admittance_error_end_of_line_m"]),
            _T("figure41_cause", lag=r9["closed_form_lag_m"]),
        ),
        Comparison(
            "Figure 41: overshoot",
            "less than 0.1",
            _T("overshoot_simulated", overshoot=r9["overshoot_past_goal_m"], zeta=zeta),
            None,
            _T(
                "overshoot_cause",
                zeta=zeta,
                step_overshoot_percent=100 * step_overshoot,
            ),
        ),
    ]


def _figures(ctx: Context) -> list[str]:
    figures = []
    mv = ctx.runs["table10_move"]
    traces = [mv.trace(mv.row(admittance__stiffness=k)) for k in clamping.FIGURE_ORDER]
    tr9 = mv.trace(mv.row(admittance__stiffness=THESIS_ANALYTIC_K))
    if tr9 is not None:
        goal_y = THESIS_P_HOME[1] - ctx.plan.move_distance
        arrive = START_TIME + ctx.plan.move_distance / SPEED
        title = "Figure 41: final position, K = 9000, B = 25"
        fig = tp.plot_final_position(tr9, 1, goal_y, arrive, title)
        figures.append(ctx.figure(fig, "fig41_final_position.png"))
    if all(tr is not None for tr in traces):
        labels = [f"K = {k:g}" for k in clamping.FIGURE_ORDER]
        for number, axis in ((42, 0), (43, 1), (44, 2)):
            title = f"Figure {number}: {'XYZ'[axis]} position by increasing K (B = 25)"
            fig = tp.plot_axis_positions(traces, labels, axis, title)
            figures.append(ctx.figure(fig, f"fig{number}_{'xyz'[axis]}_position.png"))
    return figures + clamping.clamp_figure(ctx)


def _display(by_k: dict[float, dict]) -> list[list[str]]:
    display = [DISPLAY_HEADER]
    for spec in THESIS_TABLE_10:
        r = by_k[spec.stiffness]
        display.append(
            [
                "25",
                f"{spec.stiffness:g}",
                spec.force_text,
                newton(r["peak_force_no_stop_N"]),
                newton(r["peak_force_with_stop_N"]),
                newton(r["series_closed_form_N"]),
                spec.error_text,
                mm(r["error_end_of_line_m"]),
                mm(r["final_error_m"]),
            ]
        )
    r9 = by_k[THESIS_ANALYTIC_K]
    display.append(
        ["25", f"{THESIS_ANALYTIC_K:g}", "-", "-", "-", "-", ANALYTIC_ROW.error_text]
        + [mm(r9["error_end_of_line_m"]), mm(r9["final_error_m"])]
    )
    return display


def analyse(ctx: Context) -> ExperimentReport:
    """Table 10's errors and forces, and Figure 41's analytic design, against the runs."""
    rows = table10_rows(ctx.runs, ctx.plan)
    geometry = clamping.clamp_geometry(ctx.plan)
    k_h = human_stiffness(clamping.CLAMP_REGION)
    by_k = {r["K_N_per_m"]: r for r in rows}
    comparisons, checks = [], []
    for spec in THESIS_TABLE_10:
        r = by_k[spec.stiffness]
        comparisons.append(_error_comparison(spec, r))
        comparisons.append(clamping.force_comparison(spec, r, ctx.plan))
        checks += clamping.force_check(r) + [_lag_check(r)]
    comparisons += _figure41_comparisons(by_k[THESIS_ANALYTIC_K])
    setup = _T(
        "setup",
        goal=plan_goal_text(ctx.plan),
        speed_cm=SPEED * 100,
        settle=ctx.plan.move_settle,
        human_n_per_mm=k_h / 1000,
        gap_mm=geometry.gap * 1000,
        depth=geometry.depth,
        contact_speed_cm=ctx.plan.contact_speed * 100,
    )
    return ExperimentReport(
        "table10",
        TITLE,
        setup,
        list(dict.fromkeys(c for r in rows for c in r)),
        rows,
        comparisons,
        checks=checks,
        display=_display(by_k),
        figures=_figures(ctx),
    )
