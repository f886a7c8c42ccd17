"""Does a Drake neighbour dominate the design? Its gains scaled, in the nominal and the worst world.

The design and its four neighbours (K x 0.8 / 1.25 at the same B, B x 0.8 / 1.25 at the same K;
the same stop threshold and law) run the confirmation's scenarios (``move_to_position``,
``clamping``, ``collision``: :func:`hrisafe.optimization.confirmation.runs.scenario_config`)
in full
Drake, in the nominal world and in the uncertainty set's worst corner (``all_at_worst``, or the
set's first named corner). A neighbour **dominates** the design when it is admissible for the
request (its damping ratio within ``DesignSpec.zeta_bounds``) and, in every world, within the
limits (clamping and collision peaks, no divergence, no false stop in free motion) with a worst
position error lower than the design's. An optimal design has no dominating
neighbour; one that has is not optimal (the bound that shaped it is not a physical one).

Runs are shortened as the confirmation's (to the stop plus its tail, or the motion plus its
tail) and re-run at full length by the campaign's runner when a peak falls at the end.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Sequence

import numpy as np

from hrisafe.analysis.batch import Job, run_jobs
from hrisafe.analysis.campaign import CampaignRunner
from hrisafe.analysis.uncertainty import UncertaintySet, World, load_uncertainty
from hrisafe.config import ScenarioConfig, load_scenario
from hrisafe.errors import ConfigError
from hrisafe.optimization.confirmation.runs import (
    CLAMP_TAIL,
    COLLISION_TAIL,
    SCENARIOS,
    scenario_config,
)
from hrisafe.optimization.design.design_spec import GainDesign
from hrisafe.optimization.design.prediction import MOVE_TAIL, predicted_stop_time
from hrisafe.optimization.model.closed_forms import damping_ratio

#: (name, stiffness factor, damping factor) of the design and its neighbours.
NEIGHBOURS = (
    ("design", 1.0, 1.0),
    ("K x 0.8", 0.8, 1.0),
    ("K x 1.25", 1.25, 1.0),
    ("B x 0.8", 1.0, 0.8),
    ("B x 1.25", 1.0, 1.25),
)
#: The corner that stands for the worst world (if the set names it).
WORST_CORNER = "all_at_worst"


@dc.dataclass(frozen=True)
class NeighbourRow:
    """One gain set in one world: its Drake figures."""

    name: str
    stiffness: float  # [N/m]
    damping: float  # [N s/m]
    world: str
    error_m: float  # [m] move_to_position's largest |p_WE - p_d|
    clamping_N: float  # [N] peak body force
    collision_N: float  # [N]
    false_stop: bool  # the stop tripped in free motion
    diverged: bool
    within: bool  # within both limits, no divergence, no false stop
    admissible: bool = True  # damping ratio and stiffness within the request's bounds


def neighbour(design: GainDesign, k_factor: float, b_factor: float) -> GainDesign:
    """The design with K and B scaled (the rest, threshold included, kept)."""
    return dc.replace(
        design, stiffness=k_factor * design.stiffness, damping=b_factor * design.damping
    )


def worst_world(uncertainty: UncertaintySet) -> World:
    """The set's worst corner (``all_at_worst``, or its first named corner)."""
    corners = uncertainty.named_corners
    if not corners:
        raise ConfigError(
            f"uncertainty set {uncertainty.name!r} names no corner; the neighbour check needs "
            f"its worst world (a corner named {WORST_CORNER!r})"
        )
    name = WORST_CORNER if WORST_CORNER in corners else next(iter(corners))
    return World(name, None, dict(corners[name]))


def _short_duration(design: GainDesign, name: str, cfg: ScenarioConfig) -> float:
    """Run length [s] after which the scenario's answer cannot change (as the confirmation)."""
    t = cfg.trajectory
    t_end = t.start_time + float(np.linalg.norm(np.subtract(t.goal, t.start))) / t.speed
    if name == "move_to_position":
        return min(float(cfg.duration), t_end + MOVE_TAIL)
    if name == "collision":
        return min(float(cfg.duration), t_end + COLLISION_TAIL)
    t_stop = predicted_stop_time(design, design.spec.clamp_position)
    if t_stop is None:
        return float(cfg.duration)
    return min(float(cfg.duration), t.start_time + t_stop + CLAMP_TAIL)


def _configs(design: GainDesign, uncertainty: UncertaintySet, worlds: Sequence[World]):
    """(label, scenario config) per gain set, world and scenario, in table order."""
    out = []
    for label, kf, bf in NEIGHBOURS:
        variant = neighbour(design, kf, bf)
        for world in worlds:
            for name in SCENARIOS:
                cfg = scenario_config(variant, name)
                cfg = dc.replace(cfg, duration=_short_duration(variant, name, cfg))
                out.append(((label, world.name, name), uncertainty.apply(cfg, world)))
    return out


def neighbour_table(
    design: GainDesign,
    uncertainty: str | UncertaintySet | None = None,
    *,
    workers: int = 2,
    pool=None,
    progress: bool = False,
) -> list[NeighbourRow]:
    """Run the design and its neighbours in the nominal and the worst world (full Drake).

    Args:
        design: the design.
        uncertainty: the set whose worst corner is the worst world (default: the design's own,
            ``design.spec.uncertainty``, or ``gen3_realistic``).
        workers: worker processes (ignored with ``pool``).
        pool: a warm pool the caller owns (``runs.confirmation_workers``).
        progress: show a progress bar.
    """
    if uncertainty is None:
        uncertainty = design.spec.uncertainty or "gen3_realistic"
    uset = uncertainty if isinstance(uncertainty, UncertaintySet) else load_uncertainty(uncertainty)
    worlds = [World("nominal", None, {}), worst_world(uset)]
    planned = _configs(design, uset, worlds)
    # A shortened run whose peak falls at its end is re-run at the scenario's own length.
    full = {name: float(load_scenario(name).duration) for name in SCENARIOS}
    jobs = [Job(cfg, {"label": "/".join(key)}) for key, cfg in planned]
    results = run_jobs(jobs, CampaignRunner(full), workers=workers, pool=pool, progress=progress)
    by_key = {key: r for (key, _), r in zip(planned, results, strict=True)}
    limits = {"clamping": design.force_limit_clamping, "collision": design.force_limit_collision}
    rows = []
    for label, kf, bf in NEIGHBOURS:
        for world in worlds:
            rows.append(_row(design, label, kf, bf, world.name, by_key, limits))
    return rows


def _metric(result, key: str, default=math.nan):
    if result.error is not None or result.summary is None:
        return default
    value = result.summary.get(key)
    return default if value is None else value


def _row(design, label, kf, bf, world, by_key, limits) -> NeighbourRow:
    move = by_key[(label, world, "move_to_position")]
    clamp = by_key[(label, world, "clamping")]
    coll = by_key[(label, world, "collision")]
    error = float(_metric(move, "max_tracking_error_m"))
    peaks = {
        "clamping": float(_metric(clamp, "peak_body_force_N")),
        "collision": float(_metric(coll, "peak_body_force_N")),
    }
    diverged = any(
        bool(_metric(r, "diverged", True)) or bool(_metric(r, "failed", False))
        for r in (move, clamp, coll)
    )
    false_stop = bool(_metric(move, "false_stop", False))
    within = (
        not diverged
        and not false_stop
        and all(peaks[k] <= limits[k] for k in peaks)
        and math.isfinite(error)
    )
    K, B, M = kf * design.stiffness, bf * design.damping, design.mass
    zeta_min, zeta_max = design.spec.zeta_bounds
    zeta = damping_ratio(B, K, M)
    k_low, k_high = design.spec.box_bounds()["stiffness"]  # [N/m]
    return NeighbourRow(
        name=label,
        stiffness=K,
        damping=B,
        world=world,
        error_m=error,
        clamping_N=peaks["clamping"],
        collision_N=peaks["collision"],
        false_stop=false_stop,
        diverged=diverged,
        within=within,
        admissible=bool(
            zeta_min * (1 - 1e-6) <= zeta <= zeta_max * (1 + 1e-6)
            and k_low * (1 - 1e-6) <= K <= k_high * (1 + 1e-6)
        ),
    )


def dominating(rows: Sequence[NeighbourRow]) -> list[str]:
    """Admissible neighbours within the limits with a lower error than the design in every
    world."""
    design = {r.world: r for r in rows if r.name == "design"}
    out = []
    for name in dict.fromkeys(r.name for r in rows if r.name != "design"):
        mine = {r.world: r for r in rows if r.name == name}
        better = all(r.within and r.error_m < design[w].error_m for w, r in mine.items())
        if better and all(r.admissible for r in mine.values()):
            out.append(name)
    return out


def neighbour_record(rows: Sequence[NeighbourRow]) -> dict:
    """design.json ``neighbours``: the table and who dominates the design."""
    return {
        "rows": [dc.asdict(r) for r in rows],
        "dominated_by": dominating(rows),
        "better_but_inadmissible": [
            n
            for n in dict.fromkeys(r.name for r in rows if not r.admissible)
            if n in dominating([dc.replace(r, admissible=True) for r in rows])
        ],
        "worlds": list(dict.fromkeys(r.world for r in rows)),
    }
