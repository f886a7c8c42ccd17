"""Pareto fronts of precision: the worst position error against the force limit and against
robustness (the latency and the torque sensors' estimate error the design must tolerate).

Each point re-solves the request with one thing changed (:func:`design_gains`): the force
limit; the extra latency of the uncertainty set [samples]; or the set's torque bias and noise
scaled by a factor. Its **predicted** error is the design's objective; its **confirmed** error
is the largest |p_WE - p_d| of the ``move_to_position`` run in full Drake
(:func:`confirm_fronts`; points with the same gains share one run). Where the error does not
change along a front, :func:`flat_reason` says which bound holds the gains there: when K sits on
its upper bound the stop threshold absorbs the change, so the precision cannot.
"""

from __future__ import annotations

import dataclasses as dc
import math
import textwrap
from collections.abc import Sequence

from matplotlib.figure import Figure

from hrisafe.analysis.assessment import require_permitted
from hrisafe.analysis.batch import Job, run_jobs
from hrisafe.analysis.campaign import CampaignRunner
from hrisafe.config import load_scenario
from hrisafe.errors import InfeasibleError
from hrisafe.optimization.confirmation.runs import scenario_config
from hrisafe.optimization.design.design_problem import make_problem
from hrisafe.optimization.design.design_spec import DesignSpec, GainDesign
from hrisafe.optimization.design.gain_design import design_gains

#: The fronts' axes and their default values.
LIMITS = (20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 70.0, 100.0, 140.0)  # [N]
LATENCIES = (0, 1, 2, 3, 4, 6)  # [samples] beyond the loop's own
ERROR_SCALES = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)  # [-] on the torque bias and noise
AXES = {
    "force_limit": "force limit [N]",
    "latency_steps": "tolerated latency [samples]",
    "estimate_error_scale": "tolerated torque bias and noise [x the set's]",
}
#: Relative spread of the errors below which a front reads as flat [-].
FLAT_SPREAD = 0.01
#: An axis label wider than this wraps [characters] (three panels share a page's width).
FRONT_LABEL_WIDTH = 28


@dc.dataclass
class FrontPoint:
    """One re-solved request of a front (gains None where it is infeasible)."""

    axis: str  # a key of AXES
    value: float
    stiffness: float | None = None  # [N/m]
    damping: float | None = None  # [N s/m]
    stop_threshold: float | None = None  # [N]
    predicted_error_m: float | None = None
    confirmed_error_m: float | None = None
    infeasible: str | None = None  # the refusal's message
    design: GainDesign | None = dc.field(default=None, repr=False)  # not written

    @property
    def feasible(self) -> bool:
        return self.infeasible is None


def _spec_at(spec: DesignSpec, axis: str, value: float) -> DesignSpec:
    if axis == "force_limit":
        return dc.replace(spec, force_limit=float(value))
    overrides = dict(spec.robust_overrides or {})
    overrides[axis] = int(value) if axis == "latency_steps" else float(value)
    return dc.replace(spec, robust_overrides=overrides)


def front(spec: DesignSpec, axis: str, values: Sequence[float]) -> list[FrontPoint]:
    """Re-solve ``spec`` at each value of ``axis`` (reduced model; no Drake)."""
    points = []
    for value in values:
        point = FrontPoint(axis, float(value))
        try:
            if axis == "force_limit":
                require_permitted(spec.region, spec.table, float(value))
            d = design_gains(_spec_at(spec, axis, value))
        except InfeasibleError as err:
            point.infeasible = str(err)
        else:
            point.stiffness, point.damping = d.stiffness, d.damping
            point.stop_threshold, point.predicted_error_m = d.stop_threshold, d.steady_error
            point.design = d
        points.append(point)
    return points


def design_fronts(spec: DesignSpec, *, with_robustness: bool = True) -> dict[str, list]:
    """The three fronts of ``spec`` (the robustness ones only with an uncertainty set)."""
    out = {"force_limit": front(spec, "force_limit", LIMITS)}
    if with_robustness and spec.uncertainty is not None:
        out["latency_steps"] = front(spec, "latency_steps", LATENCIES)
        out["estimate_error_scale"] = front(spec, "estimate_error_scale", ERROR_SCALES)
    return out


def confirm_fronts(fronts: dict[str, list], *, workers: int = 2, pool=None) -> None:
    """Fill every feasible point's ``confirmed_error_m`` from a Drake ``move_to_position`` run."""
    points = [p for pts in fronts.values() for p in pts if p.feasible]
    configs = {}
    for p in points:
        configs.setdefault(_gains_key(p.design), scenario_config(p.design, "move_to_position"))
    keys = list(configs)
    full = {"move_to_position": float(load_scenario("move_to_position").duration)}
    jobs = [Job(configs[k], {"gains": str(k)}) for k in keys]
    results = run_jobs(jobs, CampaignRunner(full), workers=workers, pool=pool)
    error = {
        k: (r.summary or {}).get("max_tracking_error_m") if r.error is None else None
        for k, r in zip(keys, results, strict=True)
    }
    for p in points:
        p.confirmed_error_m = error[_gains_key(p.design)]


def _gains_key(d: GainDesign) -> tuple:
    return (round(d.stiffness, 6), round(d.damping, 6), d.law, d.speed)


def flat_span(points: Sequence[FrontPoint]) -> list[FrontPoint]:
    """The longest run of consecutive feasible points with the same gains (at least 2)."""
    best: list[FrontPoint] = []
    run: list[FrontPoint] = []
    for p in points:
        same = run and p.feasible and _gains_key(p.design) == _gains_key(run[-1].design)
        run = run + [p] if same else ([p] if p.feasible else [])
        if len(run) > len(best):
            best = run
    return best if len(best) >= 2 else []


def _holding_bound(spec: DesignSpec, point: FrontPoint) -> str:
    """Which bound holds the point's K: the coupled loop's robustly stable interval or the
    stiffness box."""
    problem = make_problem(spec)
    M, B, K = problem.loop.mass, point.damping, point.stiffness
    k_loop = problem.boundary.interval(M, B).high  # [N/m]
    k_box = problem.bounds["stiffness"][1]  # [N/m]
    if math.isclose(K, k_box, rel_tol=1e-3):  # the boundary's table starts at the box
        return f"the stiffness box's upper end ({k_box:g} N/m)"
    if math.isclose(K, k_loop, rel_tol=1e-2):
        return f"the coupled loop's robust stability bound (K = {k_loop:.4g} N/m)"
    return f"K = {K:.4g} N/m, B = {B:.4g} N s/m"


def flat_reason(spec: DesignSpec, points: Sequence[FrontPoint]) -> str | None:
    """Why the error does not change over part of a front (None where it changes throughout)."""
    span = flat_span(points)
    if not span:
        return None
    bound = _holding_bound(spec, span[0])
    thresholds = [p.stop_threshold for p in span if p.stop_threshold is not None]
    absorbed = ""
    if thresholds:
        absorbed = (
            f"; the stop threshold absorbs the change ({min(thresholds):.2f} to "
            f"{max(thresholds):.2f} N)"
        )
    return (
        f"flat over {AXES[span[0].axis]} {span[0].value:g} to {span[-1].value:g}: the same "
        f"gains, held by {bound}{absorbed}; the error depends on K and B only"
    )


def front_records(spec: DesignSpec, fronts: dict[str, list]) -> dict:
    """design.json ``fronts``: per axis its points and why it is flat (or null)."""
    out = {}
    for axis, points in fronts.items():
        out[axis] = {
            "label": AXES[axis],
            "points": [
                {f.name: getattr(p, f.name) for f in dc.fields(FrontPoint) if f.name != "design"}
                for p in points
            ],
            "flat_reason": flat_reason(spec, points),
        }
    return out


def fronts_figure(records: dict):
    """Predicted and confirmed worst error along each front (one panel per axis)."""
    fig = Figure(figsize=(3.2 * len(records) + 0.8, 3.2), layout="constrained")
    draw_fronts(fig, records)
    return fig


def draw_fronts(fig, records: dict) -> None:
    """Draw the fronts into ``fig`` (a matplotlib Figure or SubFigure), one panel per axis."""
    axes = fig.subplots(1, len(records), squeeze=False)[0]
    if fig.get_layout_engine() is None:  # a report's sub-figure: room for every panel's labels
        fig.subplots_adjust(left=0.08, right=0.99, bottom=0.24, top=0.96, wspace=0.42)
    for ax, rec in zip(axes, records.values(), strict=True):
        pts = [p for p in rec["points"] if p["infeasible"] is None]
        x = [p["value"] for p in pts]
        ax.plot(x, [1e3 * p["predicted_error_m"] for p in pts], "o-", label="predicted")
        confirmed = [(p["value"], p["confirmed_error_m"]) for p in pts if p["confirmed_error_m"]]
        if confirmed:
            ax.plot(
                [v[0] for v in confirmed], [1e3 * v[1] for v in confirmed], "s--", label="Drake"
            )
        for p in rec["points"]:
            if p["infeasible"] is not None:
                ax.axvline(p["value"], color="#c62828", lw=0.6, ls=":")
        ax.set_xlabel(textwrap.fill(rec["label"], FRONT_LABEL_WIDTH), fontsize=8)
        ax.set_ylabel("worst position error [mm]", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
