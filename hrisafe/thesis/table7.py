"""Table 7 (the thesis, section 5.3.1): its three preliminary gain rows re-run on the move along
-y, with the behaviour words derived from the runs, and row 1 again with eq. 5.10's K_D,ori as a
diagnostic of what makes it misbehave."""

from __future__ import annotations

import math

from hrisafe.defaults import SPEED
from hrisafe.thesis import metrics as tm
from hrisafe.thesis import plots as tp
from hrisafe.thesis.constants import THESIS_TABLE_7, Table7Row
from hrisafe.thesis.prose import mm, templates
from hrisafe.thesis.results import (
    Comparison,
    Context,
    ExperimentReport,
    FamilyRuns,
    value,
)
from hrisafe.thesis.setup import Family, Plan, family, move_overrides, plan_goal_text

#: Row 1 re-run with eq. 5.10's K_D,ori = 0.4 sqrt(100) = 4 N m s/rad (a diagnostic: is the
#: printed K_D,ori = 30 what makes row 1 misbehave?).
DIAGNOSTIC_KD_ORI = 4.0  # [N m s/rad]
FAMILY_IDS = ("table7_row1", "table7_rows23")
TITLE = "Table 7: preliminary gains (thesis 5.3.1)"
DISPLAY_HEADER = [
    "row",
    "thesis",
    "max real-desired",
    "max real-admittance",
    "final z error",
    "torque step RMS",
    "derived",
]
_T = templates("table7")


def _row_gains(spec: Table7Row, kd_orientation: bool = True) -> list[str]:
    gains = [
        f"admittance.damping={spec.damping}",
        f"cartesian_pd.kp_position={spec.kp[0]}",
        f"cartesian_pd.kp_orientation={spec.kp[1]}",
        f"cartesian_pd.kd_position={spec.kd[0]}",
    ]
    return gains + ([f"cartesian_pd.kd_orientation={spec.kd[1]}"] if kd_orientation else [])


def families(plan: Plan) -> list[Family]:
    """Row 1 (printed K_D,ori and the diagnostic one) and rows 2-3 (K = 100, 200)."""
    r1, r2, r3 = THESIS_TABLE_7
    return [
        family(
            "table7_row1",
            "Table 7 row 1",
            move_overrides("thesis_table7_row1", plan) + _row_gains(r1, kd_orientation=False),
            {"cartesian_pd.kd_orientation": [r1.kd[1], DIAGNOSTIC_KD_ORI]},
        ),
        family(
            "table7_rows23",
            "Table 7 rows 2-3",
            move_overrides("thesis_table7_rows23", plan) + _row_gains(r2),
            {"admittance.stiffness": [r2.stiffness, r3.stiffness]},
        ),
    ]


def _words(row: dict) -> tuple[str, str]:
    return tm.table7_words(
        value(row, "saturation_fraction"),
        value(row, "torque_step_rms_Nm"),
        value(row, "max_error_to_admittance_m"),
        value(row, "final_z_error_m"),
        bool(row.get("diverged")) or bool(row.get("error")),
    )


def _result_row(spec: Table7Row, row: dict) -> dict:
    follow, gravity = _words(row)
    per_joint_rms = [value(row, f"torque_step_rms_per_joint_Nm[{j}]") for j in range(7)]
    buzzing = [j + 1 for j in range(7) if per_joint_rms[j] > tm.CHATTER_RMS]
    return {
        "row": spec.row,
        "M_kg": spec.mass,
        "B_Ns_per_m": spec.damping,
        "K_N_per_m": spec.stiffness,
        "kp_position_N_per_m": spec.kp[0],
        "kp_orientation_Nm_per_rad": spec.kp[1],
        "kd_position_Ns_per_m": spec.kd[0],
        "kd_orientation_Nms_per_rad": spec.kd[1],
        "thesis_behaviour": spec.behaviour,
        "max_error_to_desired_m": value(row, "max_error_to_desired_m"),
        "max_error_to_admittance_m": value(row, "max_error_to_admittance_m"),
        "error_end_of_line_m": value(row, "error_end_of_line_m"),
        "final_error_m": value(row, "final_error_m"),
        "final_z_error_m": value(row, "final_z_error_m"),
        "max_z_sag_m": value(row, "max_z_sag_m"),
        "max_orientation_error_deg": math.degrees(value(row, "max_orientation_error_rad")),
        "saturation_fraction": value(row, "saturation_fraction"),
        "torque_step_rms_Nm": value(row, "torque_step_rms_Nm"),
        "buzzing_joints": " ".join(str(j) for j in buzzing),
        "derived_following": follow,
        "derived_gravity": gravity,
        "diverged": bool(row.get("diverged")),
    }


def _row1_comparison(a: dict, diag: dict) -> Comparison:
    if a["derived_following"] == tm.FOLLOW_BAD:
        within = abs(a["final_z_error_m"]) <= tm.GRAVITY_SAG_TOLERANCE
        cause = _T(
            "row1_mechanism",
            joints=a["buzzing_joints"] or "-",
            rms=a["torque_step_rms_Nm"],
            saturation_percent=100 * a["saturation_fraction"],
            diagnostic_kd=DIAGNOSTIC_KD_ORI,
            diagnostic_rms=value(diag, "torque_step_rms_Nm"),
            diagnostic_following=_words(diag)[0],
            final_z=a["final_z_error_m"],
        )
        cause += " " + _T("row1_gravity_kept" if within else "row1_gravity_lost")
    else:
        cause = _T("row1_smooth")
    return Comparison(
        _T("row1_quantity"),
        THESIS_TABLE_7[0].behaviour,
        _T(
            "row1_simulated",
            following=a["derived_following"],
            error=a["max_error_to_admittance_m"],
            rms=a["torque_step_rms_Nm"],
        ),
        a["derived_following"] == tm.FOLLOW_BAD,
        cause,
    )


def _rows23_comparisons(spec: Table7Row, r: dict, b: dict, c: dict) -> list[Comparison]:
    """Following and gravity of row 2 or 3 (``r``); ``b``, ``c``: rows 2 and 3."""
    follows = r["derived_following"] == tm.FOLLOW_GOOD
    following = Comparison(
        _T("following_quantity", row=spec.row, stiffness=spec.stiffness),
        tm.FOLLOW_GOOD,
        _T(
            "following_simulated",
            following=r["derived_following"],
            error=r["max_error_to_desired_m"],
            admittance_error=r["max_error_to_admittance_m"],
        ),
        follows,
        "" if follows else _T("following_lost"),
    )
    ok = r["derived_gravity"] == spec.gravity
    if spec.gravity == tm.GRAVITY_SAG and not ok:
        cause = _T(
            "gravity_sag_not_simulated",
            final_z_100=b["final_z_error_m"],
            final_z_200=c["final_z_error_m"],
        )
    elif ok:
        cause = ""
    else:
        cause = _T(
            "gravity_sag_saturated",
            final_z=r["final_z_error_m"],
            tolerance=tm.GRAVITY_SAG_TOLERANCE,
        )
    gravity = Comparison(
        _T("gravity_quantity", row=spec.row),
        spec.gravity,
        _T(
            "gravity_simulated",
            gravity=r["derived_gravity"],
            final_z=r["final_z_error_m"],
            sag=r["max_z_sag_m"],
        ),
        ok,
        cause,
    )
    return [following, gravity]


def _display(rows: list[dict]) -> list[list[str]]:
    display = [DISPLAY_HEADER]
    for r in rows:
        display.append(
            [
                str(r["row"]),
                r["thesis_behaviour"],
                mm(r["max_error_to_desired_m"]),
                mm(r["max_error_to_admittance_m"]),
                mm(r["final_z_error_m"]),
                f"{r['torque_step_rms_Nm']:.3g} N m",
                f"{r['derived_following']}; {r['derived_gravity']}",
            ]
        )
    return display


def _figures(ctx: Context, runs: list[tuple[Table7Row, FamilyRuns, dict]]) -> list[str]:
    traces, labels = [], []
    for spec, fam, row in runs:
        tr = fam.trace(row)
        if tr is not None:
            traces.append(tr)
            labels.append(
                f"row {spec.row}: B = {spec.damping:g} N s/m, K = {spec.stiffness:g} N/m, "
                f"K_P = [{spec.kp[0]:g} N/m, {spec.kp[1]:g} N m/rad], "
                f"K_D = [{spec.kd[0]:g} N s/m, {spec.kd[1]:g} N m s/rad]"
            )
    if len(traces) != 3:
        return []
    fig = tp.plot_table7(traces, labels, "Table 7 rows on the move along -y")
    return [ctx.figure(fig, "table7_rows.png")]


def analyse(ctx: Context) -> ExperimentReport:
    """Table 7's rows against the thesis's words."""
    r1, r23 = (ctx.runs[fid] for fid in FAMILY_IDS)
    row1, row2, row3 = THESIS_TABLE_7
    runs = [
        (row1, r1, r1.row(cartesian_pd__kd_orientation=row1.kd[1])),
        (row2, r23, r23.row(admittance__stiffness=row2.stiffness)),
        (row3, r23, r23.row(admittance__stiffness=row3.stiffness)),
    ]
    diag = r1.row(cartesian_pd__kd_orientation=DIAGNOSTIC_KD_ORI)
    rows = [_result_row(spec, row) for spec, _, row in runs]
    rows[0]["diagnostic_kd_orientation_4_torque_step_rms_Nm"] = value(diag, "torque_step_rms_Nm")
    a, b, c = rows
    comparisons = [_row1_comparison(a, diag)]
    for spec, r in ((row2, b), (row3, c)):
        comparisons += _rows23_comparisons(spec, r, b, c)
    setup = _T(
        "setup",
        goal=plan_goal_text(ctx.plan),
        speed_cm=SPEED * 100,
        follow_bad=tm.FOLLOW_BAD,
        saturation_percent=100 * tm.SATURATION_FRACTION,
        chatter_rms=tm.CHATTER_RMS,
        follow_tolerance=tm.FOLLOW_TOLERANCE,
        gravity_tolerance=tm.GRAVITY_SAG_TOLERANCE,
    )
    return ExperimentReport(
        "table7",
        TITLE,
        setup,
        list(rows[0]),
        rows,
        comparisons,
        display=_display(rows),
        figures=_figures(ctx, runs),
    )
