"""Table 9 (the thesis, section 6.1.4): the behaviour class of every B and K the thesis tried,
derived from the runs of sections 6.1.1-6.1.3 and a move at B = 250, beside the class the
model's closed forms give."""

from __future__ import annotations

from hrisafe.defaults import KP_POSITION, SPEED, VIRTUAL_MASS
from hrisafe.thesis import b0, k0, table8
from hrisafe.thesis import metrics as tm
from hrisafe.thesis import plots as tp
from hrisafe.thesis.constants import THESIS_TABLE_8, THESIS_TABLE_8_DAMPING
from hrisafe.thesis.prose import templates
from hrisafe.thesis.release import release_class
from hrisafe.thesis.results import (
    Comparison,
    Context,
    ExperimentReport,
    FamilyRuns,
    value,
)
from hrisafe.thesis.setup import (
    START_TIME,
    Family,
    Plan,
    family,
    human_stiffness,
    move_duration,
    move_overrides,
    plan_goal_text,
    push_capacity,
)

FAMILY_IDS = ("b0", "k0", "table8_press", "table9_move")
TITLE = "Table 9: behaviour by B and K (thesis 6.1.4)"
DISPLAY_HEADER = ["B", "K", "derived class", "closed-form class", "thesis class"]
_T = templates("table9")


def families(plan: Plan) -> list[Family]:
    """The move at B = 250 over Table 8's K (the other rows reuse 6.1.1-6.1.3's runs)."""
    overrides = move_overrides("thesis_table9_move", plan) + [
        f"admittance.damping={THESIS_TABLE_8_DAMPING}"
    ]
    grid = {"admittance.stiffness": [k for k, _ in THESIS_TABLE_8]}
    return [family("table9_move", "Table 9 move at B = 250", overrides, grid)]


def thesis_class(stiffness: float) -> str | None:
    """The thesis's class of a K row at B = 250 (None at its boundary, K = 300 N/m)."""
    if stiffness < 300.0:
        return tm.SAFE_WITH_ERROR
    if stiffness > 300.0:
        return tm.UNSAFE_WITHOUT_ERROR
    return None


def predicted_move_error(plan: Plan, damping: float, stiffness: float) -> float:
    """Closed-form |p_adm - p_goal| [m] at the end of a move of the plan (thesis law)."""
    elapsed = move_duration(plan) - START_TIME
    error = tm.thesis_law_error(
        VIRTUAL_MASS, damping, stiffness, plan.move_distance, SPEED, elapsed
    )
    return abs(error)


def _release_row(row: dict, damping: float, stiffness: float, source: str) -> dict:
    return {
        "B_Ns_per_m": damping,
        "K_N_per_m": stiffness,
        "source": source,
        "reversals": int(value(row, "act_reversals")),
        "persistence": value(row, "act_persistence"),
        "final_displacement_m": value(row, "act_final_displacement_m"),
        "peak_force_N": None,
        "final_error_m": None,
    }


def _b0_row(row: dict, k: float) -> dict:
    amp = b0.release_amplitude(k)
    return _release_row(row, 0.0, k, "b0") | {
        "closed_form": _T("b0_closed_form", amplitude_mm=amp * 1e3),
        "closed_form_class": tm.OSCILLATION if amp > tm.OSCILLATION_AMPLITUDE else tm.RETURNS,
        "derived_class": release_class(row),
        "thesis_class": tm.OSCILLATION,
    }


def _k0_row(row: dict, b: float) -> dict:
    disp = k0.final_displacement(b)
    uncontrolled = disp > tm.POSITION_ERROR_THRESHOLD
    return _release_row(row, b, 0.0, "k0") | {
        "closed_form": _T("k0_closed_form", displacement_mm=disp * 1e3),
        "closed_form_class": tm.UNCONTROLLED if uncontrolled else tm.RETURNS,
        "derived_class": release_class(row),
        "thesis_class": tm.UNCONTROLLED,
    }


def table9_rows(runs: dict[str, FamilyRuns], plan: Plan) -> list[dict]:
    """Table 9's rows: the derived class of every run beside its closed-form class."""
    rows = [_b0_row(runs["b0"].row(admittance__stiffness=k), k) for k in b0.STIFFNESS]
    rows += [_k0_row(runs["k0"].row(admittance__damping=b), b) for b in k0.DAMPING]
    geometry = table8.press_geometry()
    k_h = human_stiffness(table8.PRESS_REGION)
    capacity = push_capacity(geometry)
    for k, _ in THESIS_TABLE_8:
        press = runs["table8_press"].row(admittance__stiffness=k)
        move = runs["table9_move"].row(admittance__stiffness=k)
        peak = value(press, "peak_contact_force_N")
        error = value(move, "final_error_m")
        force_cf = min(tm.series_force(geometry.depth, k, KP_POSITION, k_h), capacity)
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
                "closed_form": _T("stiffness_closed_form", force=force_cf, error_mm=error_cf * 1e3),
                "closed_form_class": tm.classify_stiffness(force_cf, error_cf)[2],
                "derived_class": tm.classify_stiffness(peak, error)[2],
                "thesis_class": thesis_class(k),
            }
        )
    return rows


def _stiffness_cause(r: dict, thesis: str) -> str:
    """Why a K row's derived class is not the thesis's."""
    safe, error, _ = tm.classify_stiffness(r["peak_force_N"], r["final_error_m"])
    parts = []
    if thesis == tm.SAFE_WITH_ERROR and not error:
        pole = r["K_N_per_m"] / r["B_Ns_per_m"]
        parts.append(_T("error_relaxed", error=r["final_error_m"], pole=pole))
    if thesis == tm.UNSAFE_WITHOUT_ERROR and safe:
        parts.append(_T("force_under_limit", force=r["peak_force_N"]))
    if thesis == tm.UNSAFE_WITHOUT_ERROR and error:
        parts.append(_T("error_not_relaxed", error=r["final_error_m"]))
    if thesis == tm.SAFE_WITH_ERROR and not safe:
        parts.append(_T("force_over_limit", force=r["peak_force_N"]))
    return "; ".join(parts)


def _comparison(r: dict) -> Comparison:
    thesis = r["thesis_class"]
    agree = None if thesis is None else r["derived_class"] == thesis
    if thesis is None:
        cause = _T("boundary")
    elif agree:
        cause = ""
    elif r["source"] == "b0":
        cause = _T("b0_died_out")
    elif r["source"] == "k0":
        cause = _T("k0_returned")
    else:
        cause = _stiffness_cause(r, thesis)
    label = f"B = {r['B_Ns_per_m']:g}, K = {r['K_N_per_m']:g}"
    return Comparison(label, thesis or "-", r["derived_class"], agree, cause)


def analyse(ctx: Context) -> ExperimentReport:
    """Every row's derived class against the thesis's and the closed-form one."""
    rows = table9_rows(ctx.runs, ctx.plan)
    points = [
        (f"K = {r['K_N_per_m']:g}", r["peak_force_N"], r["final_error_m"])
        for r in rows
        if r["peak_force_N"] is not None
    ]
    fig = tp.plot_classes(
        points,
        tm.SAFE_FORCE,
        tm.POSITION_ERROR_THRESHOLD,
        "Table 9: K rows at B = 250 (press force vs move error)",
    )
    display = [DISPLAY_HEADER]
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
    setup = _T(
        "setup",
        safe_force=tm.SAFE_FORCE,
        goal=plan_goal_text(ctx.plan),
        move_time=move_duration(ctx.plan),
        settle=ctx.plan.move_settle,
        threshold=tm.POSITION_ERROR_THRESHOLD,
    )
    return ExperimentReport(
        "table9",
        TITLE,
        setup,
        list(rows[0]),
        rows,
        [_comparison(r) for r in rows],
        checks=[],
        display=display,
        figures=[ctx.figure(fig, "table9_classes.png")],
        notes=[_T("same_class_note", same=same, rows=len(rows))],
    )
