"""The clamping half of Table 10 (the thesis, section 6.2): the approach into the built-in
clamping region with the 35 N stop of section 6.2.2 armed and disarmed, its forces beside the
series springs and the arm's push capacity, and what the thesis's printed forces can be."""

from __future__ import annotations

from hrisafe.defaults import KP_POSITION, THESIS_P_DESIRED
from hrisafe.thesis import metrics as tm
from hrisafe.thesis import plots as tp
from hrisafe.thesis.constants import THESIS_TABLE_10, THESIS_TABLE_10_DAMPING, Table10Row
from hrisafe.thesis.prose import templates
from hrisafe.thesis.results import (
    CHECK_RELATIVE,
    Check,
    Comparison,
    Context,
    FamilyRuns,
    agree_value,
    in_band,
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
from hrisafe.thesis.table8 import saturation_story

#: The built-in clamping scenario's region (thesis Table 1 neck front/larynx, CSF 35 N, CC
#: 10 N/mm) with its face on the path at y = -0.12 m (ASSUMPTION: the thesis gives no position
#: for the 35 N case).
CLAMP_REGION = ("neck_front_larynx", "thesis_table_1")
CLAMP_FACE = (0.447, -0.12, 0.431)  # [m]
#: The clamping runs shown by increasing K.
FIGURE_ORDER = (36.0, 150.0, 1500.0)
_T = templates("table10_clamping")


def clamp_geometry(plan: Plan) -> ContactGeometry:
    """The clamping: the face at :data:`CLAMP_FACE` and the goal p_desired (full plan); the quick
    plan keeps the same depth past the touch with a ``clamp_gap`` start gap."""
    full = contact_geometry(face=CLAMP_FACE, goal=THESIS_P_DESIRED)
    if plan.clamp_gap is None:
        return full
    return contact_geometry(gap=plan.clamp_gap, depth=full.depth)


def clamp_family(plan: Plan) -> Family:
    """The clamping over Table 10's K, with the stop armed and disarmed."""
    overrides = contact_overrides(
        "thesis_table10_clamp",
        plan,
        clamp_geometry(plan),
        CLAMP_REGION,
        plan.contact_speed,
    ) + [f"admittance.damping={THESIS_TABLE_10_DAMPING}"]
    grid = {
        "admittance.stiffness": [r.stiffness for r in THESIS_TABLE_10],
        "safety.stop": [True, False],
    }
    return family("table10_clamp", "Table 10 clamping", overrides, grid)


def clamp_columns(runs: dict[str, FamilyRuns], k: float, plan: Plan) -> dict:
    """The clamping runs' columns of a Table 10 row (stop disarmed and armed)."""
    geometry = clamp_geometry(plan)
    k_h = human_stiffness(CLAMP_REGION)
    off = runs["table10_clamp"].row(admittance__stiffness=k, safety__stop=False)
    on = runs["table10_clamp"].row(admittance__stiffness=k, safety__stop=True)
    return {
        "peak_force_no_stop_N": value(off, "peak_contact_force_N"),
        "quasi_static_force_no_stop_N": value(off, "quasi_static_force_N"),
        "series_closed_form_N": tm.series_force(geometry.depth, k, KP_POSITION, k_h),
        "push_capacity_N": push_capacity(geometry),
        "saturation_fraction_no_stop": value(off, "saturation_fraction"),
        "max_lateral_drift_no_stop_m": value(off, "max_lateral_drift_m"),
        "peak_force_with_stop_N": value(on, "peak_contact_force_N"),
        "stopped": bool(on.get("stopped")),
        "stop_time_s": on.get("stop_time_s"),
        "final_force_with_stop_N": value(on, "final_contact_force_N"),
    }


def _force_cause(r: dict, geometry: ContactGeometry, k_h: float) -> str:
    k = r["K_N_per_m"]
    if r["series_closed_form_N"] >= r["push_capacity_N"]:
        start = _T(
            "beyond_capacity",
            stiffness=k,
            depth=geometry.depth,
            closed_form=r["series_closed_form_N"],
            capacity=r["push_capacity_N"],
            saturation_percent=100 * r["saturation_fraction_no_stop"],
        )
        story = saturation_story(r["max_lateral_drift_no_stop_m"], r["peak_force_no_stop_N"])
        return f"{start} {story} {_T('beyond_capacity_end')}"
    return _T(
        "computed_force",
        stiffness=k,
        closed_form=r["series_closed_form_N"],
        depth=geometry.depth,
        human_n_per_mm=k_h / 1000,
    )


def force_comparison(spec: Table10Row, r: dict, plan: Plan) -> Comparison:
    """A Table 10 row's printed wrench force against the clamping runs."""
    geometry = clamp_geometry(plan)
    k_h = human_stiffness(CLAMP_REGION)
    f_sim = r["peak_force_no_stop_N"]
    lo, hi = spec.force_band
    f_ok = (
        agree_value(lo, f_sim) if lo is not None and lo == hi else in_band(f_sim, spec.force_band)
    )
    if r["stopped"]:
        stop = _T("stopped", time=r["stop_time_s"], left=r["final_force_with_stop_N"])
    else:
        stop = _T("never_stopped")
    simulated = _T(
        "force_simulated",
        peak=f_sim,
        quasi_static=r["quasi_static_force_no_stop_N"],
        with_stop=r["peak_force_with_stop_N"],
        stop=stop,
    )
    cause = "" if f_ok else _force_cause(r, geometry, k_h)
    return Comparison(
        f"B = 25, K = {spec.stiffness:g}: wrench force",
        spec.force_text,
        simulated,
        f_ok,
        cause,
    )


def force_check(r: dict) -> list[Check]:
    """The series-springs check of a row's quasi-static clamping force (within the capacity)."""
    if r["series_closed_form_N"] >= r["push_capacity_N"]:
        return []
    return [
        Check(
            f"K = {r['K_N_per_m']:g}: quasi-static clamping force, series springs",
            r["series_closed_form_N"],
            r["quasi_static_force_no_stop_N"],
            CHECK_RELATIVE,
            "N",
        )
    ]


def clamp_figure(ctx: Context) -> list[str]:
    """Table 10's clamping forces, stop armed (solid) and off (dashed)."""
    cl = ctx.runs["table10_clamp"]
    traces, labels, styles = [], [], []
    for i, k in enumerate(FIGURE_ORDER):
        for stop in (True, False):
            tr = cl.trace(cl.row(admittance__stiffness=k, safety__stop=stop))
            if tr is not None:
                traces.append(tr)
                labels.append(f"K = {k:g}, stop {'armed' if stop else 'off'}")
                styles.append(
                    {
                        "color": tp.LINE_COLOURS[i % len(tp.LINE_COLOURS)],
                        "ls": "-" if stop else "--",
                        "lw": 1.8 if stop else 1.1,
                    }
                )
    if not traces:
        return []
    title = "Table 10: clamping force (B = 25)"
    fig = tp.plot_force_traces(traces, labels, tm.SAFE_FORCE, title, styles=styles)
    return [ctx.figure(fig, "table10_forces.png")]
