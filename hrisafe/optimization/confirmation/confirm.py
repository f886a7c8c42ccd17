"""Confirmation of a gain design in the full Drake scenarios, beside the reduced model's prediction.

:func:`confirm_design` runs the built-in scenarios ``move_to_position``, ``clamping`` and
``collision`` (:func:`hrisafe.diagrams.simulate.run_scenario`: the full 7-DoF Gen3 with SAP
contact at 1 kHz) with exactly the design's loop (:meth:`GainDesign.apply_to`), and compares,
per scenario, the steady error [m], the peak force on the body region [N] and the settling time
[s] with what the design predicted.

Like with like: the design assumes a constant disturbance F_d [N] on the tool
(:data:`reduced_model.DEFAULT_DISTURBANCE`) that the estimator also sees, and the Drake plant
has exact gravity compensation, so every run applies a constant push of |F_d| on the tool tip
from t = 0: against the motion in ``move_to_position``, along the motion into the body in
``clamping`` and ``collision`` (the signs the design's bounds take as the worst case).

If a confirmed peak breaks its limit, the design is re-solved against ``limit * (1 - margin)``
with a margin grown from the observed overshoot (``1 - (1 - margin) * limit / peak`` times
``1 - MARGIN_STEP``), at most ``max_redesigns`` times; every round is kept in ``history``.
The runs are :mod:`hrisafe.optimization.confirmation.runs`, the prediction
:mod:`hrisafe.optimization.design.prediction`; this module is the loop.
"""

from __future__ import annotations

import dataclasses as dc
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from pathlib import Path

from hrisafe.analysis.run_checks import RunEvidence
from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.simulate import run_finished
from hrisafe.errors import InfeasibleError, UnknownNameError, require_in_range, require_positive
from hrisafe.optimization.confirmation.runs import (
    SCENARIOS,
    make_jobs,
    run_confirmation_jobs,
)
from hrisafe.optimization.design import gain_design as gd
from hrisafe.optimization.design.design_spec import GainDesign
from hrisafe.optimization.design.prediction import prediction
from hrisafe.optimization.design.record import python_record
from hrisafe.optimization.model import reduced_model as rm

#: Extra tightening of each re-design beyond the observed overshoot [-].
MARGIN_STEP = 0.005


@dc.dataclass
class Confirmation:
    """Outcome of :func:`confirm_design`.

    Attributes:
        design: the design confirmed last (the re-designed one after a redesign).
        predicted: what the design predicts (keys in :func:`prediction`).
        confirmed: what the Drake runs gave: ``steady_error_m``, ``goal_error_m``,
            ``peak_contact_force_N`` (largest body-region force over the contact scenarios),
            ``settling_time_s`` and ``runs`` (scenario -> its ``summary.json`` keys plus the
            confirmation's own: ``peak_body_force_N``, ``limit_N``, ``within_design_limit``,
            ...); a metric whose scenario was not run is None.
        force_limits: scenario -> the limit its peak is checked against [N].
        within_limit: every contact scenario's peak body force is within its limit and no run
            diverged.
        redesigns: how many times the margin was tightened and the design re-solved.
        margin: the final margin (the design was made against limit * (1 - margin)).
        history: one entry per round: margin, stop threshold, gains and peaks.
        confirm_time_s: wall time of the whole confirmation, re-designs included [s].
        run_dirs: scenario -> run folder (when ``out_dir`` was given).
        configs: scenario -> the config its last run was built with.
        runs: the last round's runs as :class:`~hrisafe.analysis.run_checks.RunEvidence`
            (summary with the confirmation's extras, config, log), for
            :func:`~hrisafe.analysis.assessment.assess`.
        notes: what was done on the way (disturbance, shortening, re-runs, re-designs).
    """

    design: GainDesign
    predicted: dict
    confirmed: dict
    force_limits: dict[str, float]
    within_limit: bool
    redesigns: int
    margin: float
    history: list[dict]
    confirm_time_s: float
    run_dirs: dict[str, Path] = dc.field(default_factory=dict)
    configs: dict[str, ScenarioConfig] = dc.field(default_factory=dict)
    runs: list[RunEvidence] = dc.field(default_factory=list)
    notes: list[str] = dc.field(default_factory=list)

    @property
    def diverged(self) -> bool:
        """True if any confirmation run diverged."""
        return any(not run_finished(r) for r in self.confirmed["runs"].values())

    def record(self, certificates: dict | None = None) -> dict:
        """The design.json record of :attr:`design` with this confirmation, for
        :func:`hrisafe.assess` (which judges :attr:`runs` with it).

        Runs no Drake simulation.

        Args:
            certificates: name -> certificate of :attr:`design`; computed when None.
        """
        return python_record(self.design, self, certificates)


def _limits(design: GainDesign, margin0: float, scenarios) -> dict[str, float]:
    scale = 1.0 / (1.0 - margin0)
    out = {}
    if "clamping" in scenarios:
        out["clamping"] = design.force_limit_clamping * scale
    if "collision" in scenarios:
        out["collision"] = design.force_limit_collision * scale
    return out


def _confirmed(results: list[dict], limits: dict[str, float]) -> tuple[dict, bool]:
    runs = {}
    for r in results:
        runs[r["scenario"]] = {**r["summary"], **r["extras"]}
    move = runs.get("move_to_position", {})
    contact = [runs[n] for n in ("clamping", "collision") if n in runs]
    ok = all(run["within_design_limit"] for run in contact)
    ok = ok and all(run_finished(run) for run in runs.values())
    confirmed = {
        "steady_error_m": move.get("steady_error_m"),
        "goal_error_m": move.get("goal_error_m"),
        "peak_contact_force_N": max((run["peak_body_force_N"] for run in contact), default=None),
        "settling_time_s": move.get("settling_time_2pct_s"),
        "within_limit": bool(ok),
        "runs": runs,
    }
    return confirmed, bool(ok)


def confirm_design(
    design: GainDesign,
    scenarios: Sequence[str] = SCENARIOS,
    out_dir: str | os.PathLike | None = None,
    max_redesigns: int = 3,
    *,
    disturbance: float | None = None,
    clamp_position: float | None = None,
    collision_position: float | None = None,
    shorten: bool = True,
    workers: int = 0,
    scheduler: str | None = None,
    pool: Executor | None = None,
    progress: Callable[[str], None] | None = None,
    meanwhile: Callable[[], None] | None = None,
) -> Confirmation:
    """Run the Drake scenarios with the design; re-design with a growing margin if a peak breaks.

    Runs Drake simulations (one per scenario and round, where the execution options say).

    Args:
        design: from :func:`gain_design.design_gains`.
        scenarios: any of :data:`SCENARIOS`.
        out_dir: folder whose ``runs/<scenario>/`` receive the run folders; None: none written.
        max_redesigns: bound on the re-design loop (0: confirm only).
        disturbance: |F_d| pushed on the tool in the runs [N]; the design's by default.
        clamp_position, collision_position: where the body meets the tool [m] (module
            docstring); the design spec's by default.
        shorten: shorten the runs where the answer cannot change (module docstring).
        workers, scheduler, pool: where the runs go, as for every batch of runs
            (:func:`hrisafe.analysis.batch.run_jobs`): ``workers`` local processes (0: in this
            process), or the Dask cluster at ``scheduler``, or a warm ``pool``
            (:func:`~hrisafe.optimization.confirmation.runs.confirmation_workers`).
        progress: called with one line per event (design, each run started and finished).
        meanwhile: called once while the first round's runs are running (other work to
            overlap with them, e.g. the Pareto front); before them when ``workers`` is 0.

    Returns:
        The :class:`Confirmation`.

    Raises:
        UnknownNameError: a scenario not in :data:`SCENARIOS`.
        ParameterError: a negative ``max_redesigns`` or ``workers``, positions off the path.
    """
    for name in scenarios:
        if name not in SCENARIOS:
            raise UnknownNameError("confirmation scenario", name, SCENARIOS)
    if not scenarios:
        raise UnknownNameError("confirmation scenario", "(none)", SCENARIOS)
    require_positive("max_redesigns", max_redesigns, allow_zero=True)
    require_positive("workers", workers, allow_zero=True)
    margin = float(design.spec.limit_margin)
    clamp = float(design.spec.clamp_position if clamp_position is None else clamp_position)
    coll = design.spec.collision_position if collision_position is None else collision_position
    coll = float(coll)
    require_in_range("clamp_position", clamp, lower=0.0, upper=rm.PATH_LENGTH)
    require_in_range("collision_position", coll, lower=0.0, upper=rm.PATH_LENGTH)
    f_d = float(design.disturbance if disturbance is None else disturbance)
    require_positive("disturbance magnitude", abs(f_d), allow_zero=True)
    limits = _limits(design, margin, scenarios)
    say = progress or (lambda _msg: None)
    notes = [
        f"disturbance: a constant {abs(f_d):g} N push on the tool tip from t = 0, against the "
        "motion in move_to_position and into the body in clamping/collision (the design's "
        f"F_d = {design.disturbance:g} N; Drake's gravity compensation is exact)"
    ]
    t0 = time.perf_counter()
    history: list[dict] = []
    redesigns = 0
    while True:
        jobs = make_jobs(design, scenarios, out_dir, f_d, clamp, coll, limits, shorten)
        overlap = meanwhile if not history else None
        results = run_confirmation_jobs(jobs, say, overlap, workers, scheduler, pool)
        confirmed, ok = _confirmed(results, limits)
        peaks = {n: confirmed["runs"][n]["peak_body_force_N"] for n in limits}
        history.append(
            {
                "margin": margin,
                "stop_threshold_N": design.stop_threshold,
                "damping": design.damping,
                "stiffness": design.stiffness,
                "peaks_N": peaks,
                "within_limit": ok,
            }
        )
        diverged = any(not run_finished(r["summary"]) for r in results)
        if ok or diverged or redesigns >= max_redesigns:
            break
        ratio = min(limits[n] / max(peaks[n], 1e-12) for n in limits)
        new_margin = 1.0 - (1.0 - margin) * ratio * (1.0 - MARGIN_STEP)
        say(
            f"confirm: peak {max(peaks.values()):.3f} N breaks the limit; re-design with margin "
            f"{100 * new_margin:.2f} % (was {100 * margin:.2f} %)"
        )
        try:
            t_d = time.perf_counter()
            new = gd.design_gains(dc.replace(design.spec, limit_margin=new_margin))
        except InfeasibleError as err:
            notes.append(f"re-design with margin {100 * new_margin:.2f} % is infeasible: {err}")
            break
        margin, design = new_margin, new
        redesigns += 1
        threshold = "none" if design.stop_threshold is None else f"{design.stop_threshold:.2f} N"
        say(
            f"design: re-solved in {time.perf_counter() - t_d:.2f} s, K = "
            f"{design.stiffness:.1f} N/m, B = {design.damping:.2f} N s/m, stop {threshold}"
        )
    for r in results:
        e = r["extras"]
        if e["shortened"]:
            notes.append(
                f"{r['scenario']}: shortened to {e['duration_s']:.2f} s simulated (scenario: "
                f"{e['full_duration_s']:g} s)"
            )
        if e.get("rerun"):
            notes.append(f"{e['rerun']}; re-run at the full {e['full_duration_s']:g} s")
    if redesigns:
        notes.append(
            f"re-designed {redesigns} time(s): margin {100 * margin:.2f} % after Drake peaks "
            + ", ".join(f"{n} {p:.3f} N" for h in history[:-1] for n, p in h["peaks_N"].items())
        )
    if not ok:
        notes.append("confirmation FAILED: a peak breaks its limit or a run diverged")
    return Confirmation(
        design=design,
        predicted=prediction(design),
        confirmed=confirmed,
        force_limits=limits,
        within_limit=ok,
        redesigns=redesigns,
        margin=margin,
        history=history,
        confirm_time_s=time.perf_counter() - t0,
        run_dirs={r["scenario"]: Path(r["out_dir"]) for r in results if r["out_dir"]},
        configs={r["scenario"]: r["config"] for r in results},
        runs=[
            RunEvidence(
                r["scenario"], confirmed["runs"][r["scenario"]], r["config"], r["log"], True
            )
            for r in results
        ],
        notes=notes,
    )
