"""Table 8 (the thesis, section 6.1.3): force against K at B = 250, reproduced as a press of the
tool into a person's hand, beside three springs in series and the arm's push capacity."""

from __future__ import annotations

from hrisafe.defaults import KP_POSITION
from hrisafe.thesis import metrics as tm
from hrisafe.thesis import plots as tp
from hrisafe.thesis.constants import THESIS_TABLE_8, THESIS_TABLE_8_DAMPING
from hrisafe.thesis.prose import newton, templates
from hrisafe.thesis.results import (
    CHECK_RELATIVE,
    Check,
    Comparison,
    Context,
    ExperimentReport,
    FamilyRuns,
    agree_value,
    failure,
    value,
)
from hrisafe.thesis.setup import (
    ContactGeometry,
    Family,
    Plan,
    contact_geometry,
    contact_overrides,
    family,
    human_stiffness,
    push_capacity,
)

#: How far the reference is driven past the first touch of the hand [m]. ASSUMPTION: the
#: thesis does not give the person's displacement; 0.10 m is what makes the series closed form
#: give the thesis's 5 N at K = 50 N/m (5 N x (1/50 + 1/1800 + 1/75000) m/N = 0.103 m).
PRESS_DEPTH = 0.10
#: Gap between the tool tip and the hand at the start [m] (ASSUMPTION: small, so the press
#: starts at once).
PRESS_GAP = 0.005
#: The person's hand (ISO/TS 15066 Table A.3, hands and fingers: 75 N/mm, 0.6 kg).
PRESS_REGION = ("hand_fingers", "iso_ts_15066")
FAMILY_IDS = ("table8_press",)
TITLE = "Table 8: force against K (thesis 6.1.3)"
DISPLAY_HEADER = [
    "K [N/m]",
    "thesis force",
    "simulated peak",
    "simulated quasi-static",
    "closed form",
    "note",
]
_T = templates("table8")


def press_geometry() -> ContactGeometry:
    """The press against the hand (:data:`PRESS_GAP`, :data:`PRESS_DEPTH`)."""
    return contact_geometry(gap=PRESS_GAP, depth=PRESS_DEPTH)


def families(plan: Plan) -> list[Family]:
    """The press at B = 250, over Table 8's K."""
    overrides = contact_overrides(
        "thesis_table8_press", plan, press_geometry(), PRESS_REGION, plan.contact_speed
    ) + [f"admittance.damping={THESIS_TABLE_8_DAMPING}"]
    grid = {"admittance.stiffness": [k for k, _ in THESIS_TABLE_8]}
    return [family("table8_press", "Table 8 press against a hand", overrides, grid)]


def saturation_story(drift: float, peak: float) -> str:
    """What a saturated press did, from the run: held its line, or slid along the face."""
    if drift > 1e-3:  # [m]
        return _T("slid", drift=drift, peak=peak)
    return _T("held_line", drift=drift, peak=peak)


def table8_rows(runs: FamilyRuns) -> list[dict]:
    """Table 8's simulated forces with the closed forms beside them (one dict per K)."""
    geometry = press_geometry()
    k_h = human_stiffness(PRESS_REGION)
    capacity = push_capacity(geometry)
    rows = []
    for k, thesis_force in THESIS_TABLE_8:
        row = runs.row(admittance__stiffness=k)
        series = tm.series_force(geometry.depth, k, KP_POSITION, k_h)
        rows.append(
            {
                "K_N_per_m": k,
                "B_Ns_per_m": THESIS_TABLE_8_DAMPING,
                "thesis_force_N": thesis_force,
                "peak_force_N": value(row, "peak_contact_force_N"),
                "quasi_static_force_N": value(row, "quasi_static_force_N"),
                "series_closed_form_N": series,
                "push_capacity_N": capacity,
                "saturation_fraction": value(row, "saturation_fraction"),
                "max_lateral_drift_m": value(row, "max_lateral_drift_m"),
                "within_capacity": bool(series < capacity),
                "max_joint_speed_rad_per_s": value(row, "max_joint_speed_rad_per_s"),
                "thesis_implied_depth_m": thesis_force * (1.0 / k + 1.0 / KP_POSITION + 1.0 / k_h),
                "error": failure(row) or "",
            }
        )
    return rows


def _cause(r: dict, geometry: ContactGeometry) -> str:
    k = r["K_N_per_m"]
    if k == THESIS_TABLE_8[0][0]:
        return _T(
            "by_construction",
            depth=geometry.depth,
            thesis_force=r["thesis_force_N"],
            stiffness=k,
        )
    if r["within_capacity"]:
        return _T(
            "unknown_displacement",
            depth=geometry.depth,
            thesis_force=r["thesis_force_N"],
            implied_depth=r["thesis_implied_depth_m"],
            stiffness=k,
        )
    start = _T(
        "beyond_capacity",
        capacity=r["push_capacity_N"],
        lever=geometry.lever,
        closed_form=r["series_closed_form_N"],
        saturation_percent=100 * r["saturation_fraction"],
    )
    end = _T(
        "beyond_capacity_end",
        joint_speed=r["max_joint_speed_rad_per_s"],
        thesis_force=r["thesis_force_N"],
        joint1_torque=r["thesis_force_N"] * geometry.lever,
    )
    return f"{start} {saturation_story(r['max_lateral_drift_m'], r['peak_force_N'])} {end}"


def _force_comparison(r: dict, geometry: ContactGeometry) -> Comparison:
    k = r["K_N_per_m"]
    ok = agree_value(r["thesis_force_N"], r["peak_force_N"])
    return Comparison(
        f"K = {k:g}: force",
        f"{r['thesis_force_N']:g} N",
        _T(
            "force_simulated",
            peak=r["peak_force_N"],
            quasi_static=r["quasi_static_force_N"],
            closed_form=r["series_closed_form_N"],
        ),
        ok,
        "" if ok and k != THESIS_TABLE_8[0][0] else _cause(r, geometry),
    )


def _trend_comparison(rows: list[dict], geometry: ContactGeometry, k_h: float) -> Comparison:
    peaks = [r["peak_force_N"] for r in rows]
    monotone = bool(all(b > a for a, b in zip(peaks, peaks[1:], strict=False)))
    ratio = peaks[-1] / peaks[0] if peaks[0] > 0 else float("nan")
    return Comparison(
        "trend of the force with K",
        _T("trend_thesis"),
        _T(
            "trend_simulated",
            monotone="monotone" if monotone else "not monotone",
            stiffness_ratio=3000 / 50,
            force_ratio=ratio,
        ),
        monotone and ratio < 3000.0 / 50.0,
        _T(
            "trend_cause",
            limit=geometry.depth / (1.0 / KP_POSITION + 1.0 / k_h),
            capacity=rows[0]["push_capacity_N"],
        ),
    )


def _figures(ctx: Context, fam: FamilyRuns, rows: list[dict]) -> list[str]:
    series = {
        "thesis Table 8": [r["thesis_force_N"] for r in rows],
        "simulated peak": [r["peak_force_N"] for r in rows],
        "simulated quasi-static": [r["quasi_static_force_N"] for r in rows],
        "series closed form": [r["series_closed_form_N"] for r in rows],
    }
    ks = [r["K_N_per_m"] for r in rows]
    fig = tp.plot_force_vs_k(
        ks,
        series,
        rows[0]["push_capacity_N"],
        tm.SAFE_FORCE,
        "Table 8: force against K (B = 250)",
    )
    figures = [ctx.figure(fig, "table8_force_vs_k.png")]
    traces = [fam.trace(fam.row(admittance__stiffness=k)) for k in ks]
    if all(tr is not None for tr in traces):
        fig = tp.plot_force_traces(
            traces,
            [f"K = {k:g}" for k in ks],
            tm.SAFE_FORCE,
            "Table 8: contact force on the hand",
        )
        figures.append(ctx.figure(fig, "table8_forces.png"))
    return figures


def _display(rows: list[dict]) -> list[list[str]]:
    display = [DISPLAY_HEADER]
    for r in rows:
        note = "within push capacity"
        if not r["within_capacity"]:
            note = _T(
                "saturated_note",
                capacity=r["push_capacity_N"],
                drift=r["max_lateral_drift_m"],
            )
        display.append(
            [
                f"{r['K_N_per_m']:g}",
                f"{r['thesis_force_N']:g} N",
                newton(r["peak_force_N"]),
                newton(r["quasi_static_force_N"]),
                newton(r["series_closed_form_N"]),
                note,
            ]
        )
    return display


def analyse(ctx: Context) -> ExperimentReport:
    """Table 8's forces against the press runs and the closed forms."""
    fam = ctx.runs["table8_press"]
    geometry = press_geometry()
    k_h = human_stiffness(PRESS_REGION)
    rows = table8_rows(fam)
    comparisons = [_force_comparison(r, geometry) for r in rows]
    comparisons.append(_trend_comparison(rows, geometry, k_h))
    checks = [
        Check(
            f"K = {r['K_N_per_m']:g}: quasi-static force, series springs",
            r["series_closed_form_N"],
            r["quasi_static_force_N"],
            CHECK_RELATIVE,
            "N",
        )
        for r in rows
        if r["within_capacity"]
    ]
    setup = _T(
        "setup",
        speed_cm=ctx.plan.contact_speed * 100,
        human_n_per_mm=k_h / 1000,
        gap_mm=geometry.gap * 1000,
        depth=geometry.depth,
        lever=geometry.lever,
        capacity=rows[0]["push_capacity_N"],
    )
    return ExperimentReport(
        "table8",
        TITLE,
        setup,
        list(rows[0]),
        rows,
        comparisons,
        checks=checks,
        display=_display(rows),
        figures=_figures(ctx, fam, rows),
    )
