"""Verification of a gain design in the full Drake scenarios, beside the reduced model's prediction.

:func:`verify_design` runs the built-in scenarios ``move_to_position``, ``clamping`` and
``collision`` (:func:`hrisafe.diagrams.simulate.run_scenario`, the full 7-DoF Gen3 with SAP
contact at 1 kHz) with exactly the design's loop (:meth:`GainDesign.apply_to`: admittance M, B,
K and law, ``trajectory.speed``, the body region, the stop threshold the design assumes as
``safety.stop_threshold``, and the disturbance push below; :func:`scenario_config` builds each
run's config), and compares, per scenario, the steady error, the peak force on the body
region and the settling time with what the design predicted.

Like with like. The design assumes a constant disturbance F_d on the tool (payload or
gravity-compensation error, :data:`reduced_model.DEFAULT_DISTURBANCE`, 2 N) that the estimator
also sees; the Drake plant has exact gravity compensation. So every verification run applies a
**constant push** of |F_d| on the tool tip from t = 0 (``push.profile: constant``, the person
model of :mod:`hrisafe.systems.human_push`; the tool settles into its offset during the 0.5 s
hold before the motion starts):

* ``move_to_position``: the push **opposes the motion** (the sign for which the design's error
  bound F_d (1/K + 1/Kp) + B v / K + b v / Kp is the worst case);
* ``clamping`` and ``collision``: the push points **along the motion, into the body** (the sign
  the design's force bounds assume: the clamping force reaches the threshold plus F_d before
  the estimate, which sees F_d - f, trips the stop).

The body region is the design's (``human.region`` / ``human.table``); its face is placed on the
path as the design assumed: for clamping ``clamp_position`` past the tool tip's start (0 by
default, the worst case; Drake needs a gap, so at least :data:`MIN_CLAMP_GAP`), for collision
``collision_position`` (default half the path) ahead of the tool tip's **rest** position, i.e. the
start offset by the push, F_d (1/K + 1/Kp).

What is measured (metrics of :mod:`hrisafe.metrics` on the run's log):

* **steady error** [m]: ``move_to_position``'s largest |p_WE - p_d| over the run, the quantity
  the design's objective bounds (the worst position error over the task, ramp lag plus the
  disturbance offset); ``goal_error_m`` is the error at the end of the run;
* **peak force** [N]: the largest force of the **body region** on the tool,
  |contact_force - push_force| (the logged ``contact_force`` is the sum of every external force
  on the tool, push included), checked against the limit of its scenario: the region's
  quasi-static limit in clamping, its transient limit in collision (both the ``--force-limit``
  when one is given); ``collision`` also reports the transient peak within
  :data:`TRANSIENT_WINDOW` of the first contact;
* **settling time** [s]: after the end of the motion, the time until the flange stays within
  :data:`SETTLE_FRACTION` (2 %) of the end-of-motion transient around its final position (at least
  :data:`SETTLE_FLOOR`), for :data:`metrics.SETTLING_HOLD`. The reduced model's prediction
  (``predicted.reduced_model``) is the same metric on its own simulated trajectory; the design's
  ``settling_time`` (the 2 % decay time of the slowest discrete mode) is kept beside it.
* the stop timing (``clamping``, logged at 1 ms): estimator lag from the true external force
  crossing the threshold to the estimate crossing it (the reduced model: ~1/g), and the latch
  delay from the estimate crossing to the stop (the design assumes one sample).

Shortened runs (so that ``hrisafe optimize`` verifies in seconds), only where the answer cannot
change, and re-run at full length when a shortened run is inconclusive:

* ``clamping`` ends :data:`CLAMP_TAIL` after the stop the reduced model predicts (after the
  latched hold the force can only relax); inconclusive if Drake did not stop or the peak falls in
  the last :data:`metrics.SETTLING_HOLD` of the run. A design whose force never reaches the stop
  runs the scenario's full duration.
* ``move_to_position`` and ``collision`` run the whole path and end :data:`MOVE_TAIL` /
  :data:`COLLISION_TAIL` after the motion (the scenarios keep 3 s); ``move_to_position`` is
  inconclusive if it has not settled by then.

If a verified peak breaks its limit, the design is re-solved against ``limit * (1 - margin)``
with a margin grown from the observed overshoot (``1 - (1 - margin) * limit / peak`` times
``1 - MARGIN_STEP``), at most ``max_redesigns`` times; every round is kept in ``history``.

Runs go to ``out_dir/runs/<scenario>/`` (``run_scenario``'s own writer), in parallel spawn-started
processes when ``workers > 1`` (Drake's Python systems hold the GIL).
"""

from __future__ import annotations

import dataclasses as dc
import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path

import numpy as np

from hrisafe.analysis.assessment import RunEvidence
from hrisafe.analysis.batch import Job, run_jobs
from hrisafe.config import ScenarioConfig, load_scenario
from hrisafe.diagrams.ik import flange_pose
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.diagrams.station import approach_direction
from hrisafe.errors import InfeasibleError, UnknownNameError, require_in_range, require_positive
from hrisafe.models.gen3 import HOME_Q, TOOL_TIP_OFFSET, TOOL_TIP_RADIUS
from hrisafe.optimization import gain_design as gd
from hrisafe.optimization import reduced_model as rm
from hrisafe.processes import SIMULATION_MODULES, start_pool, stop_pool

#: The scenarios a design is verified in (built-in scenario names).
SCENARIOS = ("move_to_position", "clamping", "collision")
#: Simulated time after the end of the motion [s]. ASSUMPTION: enough for the 2 % settling plus
#: its 0.5 s hold (the reduced model settles in ~0.15 s, Drake in ~0.4 s for the default design);
#: a run that has not settled is re-run at the scenario's full duration.
MOVE_TAIL = 1.5
COLLISION_TAIL = 1.0
#: Simulated time after the predicted stop of the clamping run [s].
CLAMP_TAIL = 1.0
#: Smallest gap between the tool tip and the clamping face at the start [m] (Drake's scenario
#: check needs the face strictly ahead of the tip; 10 um shifts a quasi-static clamping force by
#: 10 um / (1/K + 1/Kp + 1/k_H), 0.01 N for the default design).
MIN_CLAMP_GAP = 1e-5
#: Settling band: a fraction of the end-of-motion transient [-], with a floor [m].
SETTLE_FRACTION = 0.02
SETTLE_FLOOR = 1e-6
#: Window after the first contact in which the collision's transient peak is taken [s].
TRANSIENT_WINDOW = 0.2
#: Extra tightening of each re-design beyond the observed overshoot [-].
MARGIN_STEP = 0.005
#: Log period of the clamping run [s]: 1 ms, so the stop timing is resolved to one sample.
CLAMP_LOG_PERIOD = 1e-3


@dc.dataclass
class Verification:
    """Outcome of :func:`verify_design`.

    Attributes:
        design: the design verified last (the re-designed one after a redesign).
        predicted: what the design predicts (keys in :func:`prediction`).
        verified: what the Drake runs gave: ``steady_error_m``, ``goal_error_m``,
            ``peak_contact_force_N`` (largest body-region force over the contact scenarios),
            ``settling_time_s`` and ``runs`` (scenario -> its ``summary.json`` keys plus the
            verification's own: ``peak_body_force_N``, ``limit_N``, ``within_design_limit``,
            ...); a metric whose scenario was not run is None.
        force_limits: scenario -> the limit its peak is checked against [N].
        within_limit: every contact scenario's peak body force is within its limit and no run
            diverged.
        redesigns: how many times the margin was tightened and the design re-solved.
        margin: the final margin (the design was made against limit * (1 - margin)).
        history: one entry per round: margin, stop threshold, gains and peaks.
        verify_time_s: wall time of the whole verification, re-designs included [s].
        run_dirs: scenario -> run folder (when ``out_dir`` was given).
        configs: scenario -> the config its last run was built with.
        runs: the last round's runs as :class:`~hrisafe.analysis.assessment.RunEvidence`
            (summary with the verification's extras, config, log), for
            :func:`~hrisafe.analysis.assessment.assess`.
        notes: what was done on the way (disturbance, shortening, re-runs, re-designs).
    """

    design: gd.GainDesign
    predicted: dict
    verified: dict
    force_limits: dict[str, float]
    within_limit: bool
    redesigns: int
    margin: float
    history: list[dict]
    verify_time_s: float
    run_dirs: dict[str, Path] = dc.field(default_factory=dict)
    configs: dict[str, ScenarioConfig] = dc.field(default_factory=dict)
    runs: list[RunEvidence] = dc.field(default_factory=list)
    notes: list[str] = dc.field(default_factory=list)

    @property
    def diverged(self) -> bool:
        """True if any verification run diverged."""
        return any(r.get("diverged", False) for r in self.verified["runs"].values())


# ----------------------------------------------------------------------------------------------
# Prediction (reduced model)


def design_loop(design: gd.GainDesign, disturbance: float | None = None) -> rm.LoopParams:
    """The reduced loop of a design along its motion axis, with its body region.

    Args:
        design: the design.
        disturbance: F_d along the motion [N] (signed); the design's by default.
    """
    from hrisafe.models.body_regions import load_region

    region = load_region(design.region, design.table)
    return rm.LoopParams(
        mass=design.mass[1],
        damping=design.damping[1],
        stiffness=design.stiffness[1],
        law=design.law,
        speed=design.speed,
        disturbance=design.disturbance if disturbance is None else float(disturbance),
        arm_mass=design.arm_mass,
        human_stiffness=region.spring_constant,
        human_mass=region.effective_mass,
        stop_threshold=design.stop_threshold if design.rely_on_stop else None,
    )


def _settling_after(t, x, t_end) -> float | None:
    """2 % settling time after ``t_end`` [s] (module docstring), or None."""
    from hrisafe import metrics

    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    i = int(np.searchsorted(t, t_end))
    if i >= t.size - 1:
        return None
    final = x[-1]
    amplitude = float(metrics.norms(np.atleast_1d(x[i] - final)).max())
    band = max(SETTLE_FRACTION * amplitude, SETTLE_FLOOR)
    ts = metrics.settling_time(t[i:], x[i:], final, band=band)
    return None if ts is None else float(ts - t_end)


def prediction(design: gd.GainDesign, tail: float = MOVE_TAIL) -> dict:
    """What the design predicts, in the verification's terms.

    Keys: ``steady_error_m`` (the design's objective, worst error over the task),
    ``goal_error_m``, ``peak_contact_force_N`` (max of the two simulated peaks below),
    ``peak_force_clamping_N``, ``peak_force_collision_N``, ``settling_time_s`` (the reduced
    model's 2 % settling after the motion, the metric applied to Drake),
    ``settling_time_slowest_mode_s`` (the design's), ``stop_threshold_N`` and ``reduced_model``:
    the reduced model's own free-motion simulation with F_d against the motion, measured like
    the Drake run (``steady_error_m``, ``goal_error_m``, ``settling_time_s``).
    """
    loop = design_loop(design, disturbance=-abs(design.disturbance)).replace(stop_threshold=None)
    t_move = loop.path_length / loop.speed  # [s]
    n = int(math.ceil((t_move + tail) / loop.dt))
    traj = rm.simulate(loop, "free", num_steps=n)
    s_ref = np.clip(loop.speed * traj.time, 0.0, loop.path_length)
    err = np.abs(s_ref - traj.column("x"))
    settle = _settling_after(traj.time, traj.column("x"), t_move)
    return {
        "steady_error_m": float(design.steady_error),
        "goal_error_m": float(design.goal_error),
        "peak_contact_force_N": float(max(design.peak_force_clamping, design.peak_force_collision)),
        "peak_force_clamping_N": float(design.peak_force_clamping),
        "peak_force_collision_N": float(design.peak_force_collision),
        "settling_time_s": settle,
        "settling_time_slowest_mode_s": float(design.settling_time),
        "stop_threshold_N": design.stop_threshold,
        "reduced_model": {
            "steady_error_m": float(err.max()),
            "goal_error_m": float(err[-1]),
            "settling_time_s": settle,
        },
    }


def _predicted_stop_time(design: gd.GainDesign, clamp_position: float) -> float | None:
    """Time from the start of the motion to the latched stop in the reduced clamping run [s]."""
    if not design.rely_on_stop or design.stop_threshold is None:
        return None
    traj = rm.simulate(design_loop(design), "clamping", clamp_position)
    stop = np.flatnonzero(traj.column("stop") > 0.5)
    return float(traj.time[stop[0]]) if stop.size else None


# ----------------------------------------------------------------------------------------------
# Jobs (one Drake run each; picklable, run in spawned workers)


@dc.dataclass
class _Job:
    scenario: str
    config: ScenarioConfig  # the design applied, face placed, run length set
    full_duration: float  # [s] the scenario's own
    limit: float | None  # [N] limit of the body force
    out_dir: str | None

    @property
    def duration(self) -> float:
        """Simulated time of the (possibly shortened) run [s]."""
        return float(self.config.duration)


def _motion_end(cfg: ScenarioConfig) -> float:
    """Time the tool reaches the goal [s]."""
    t = cfg.trajectory
    return t.start_time + float(np.linalg.norm(np.subtract(t.goal, t.start))) / t.speed


def scenario_config(
    design: gd.GainDesign,
    scenario: str,
    *,
    disturbance: float | None = None,
    clamp_position: float | None = None,
    collision_position: float | None = None,
) -> ScenarioConfig:
    """The built-in ``scenario`` as the verification runs it, at the scenario's full length.

    :meth:`GainDesign.apply_to` (gains, region, stop, the disturbance push, of magnitude
    ``disturbance`` if given), and the body's face placed as the design assumed (module
    docstring): ``clamp_position`` / ``collision_position`` [m], the spec's by default.
    """
    spec = design.spec
    clamp = spec.clamp_position if clamp_position is None else float(clamp_position)
    coll = spec.collision_position if collision_position is None else float(collision_position)
    f_d = design.disturbance if disturbance is None else float(disturbance)
    cfg = design.apply_to(load_scenario(scenario))
    cfg = dc.replace(cfg, push=design.disturbance_push(cfg, f_d))
    if scenario == "collision":
        rest = abs(f_d) * (1.0 / design.stiffness[1] + 1.0 / cfg.cartesian_pd.kp_position)
        cfg = place_face(cfg, coll + rest)  # ahead of the tool's rest position
    elif scenario == "clamping":
        cfg = dc.replace(place_face(cfg, max(clamp, MIN_CLAMP_GAP)), log_period=CLAMP_LOG_PERIOD)
    return cfg


def _shortened(design: gd.GainDesign, name: str, cfg: ScenarioConfig, clamp: float) -> float:
    """Run length [s] after which the answer of scenario ``name`` cannot change."""
    t_end = _motion_end(cfg)
    if name == "move_to_position":
        return t_end + MOVE_TAIL
    if name == "collision":
        return t_end + COLLISION_TAIL
    t_stop = _predicted_stop_time(design, clamp)
    if t_stop is None:
        return float(cfg.duration)
    return cfg.trajectory.start_time + t_stop + CLAMP_TAIL


def _jobs(
    design: gd.GainDesign,
    scenarios: Sequence[str],
    out_dir: Path | None,
    disturbance: float,
    clamp_position: float,
    collision_position: float,
    limits: dict[str, float],
    shorten: bool,
) -> list[_Job]:
    jobs = []
    for name in scenarios:
        cfg = scenario_config(
            design,
            name,
            disturbance=disturbance,
            clamp_position=clamp_position,
            collision_position=collision_position,
        )
        full = float(cfg.duration)
        duration = min(_shortened(design, name, cfg, clamp_position), full) if shorten else full
        run_dir = None if out_dir is None else str(Path(out_dir) / "runs" / name)
        jobs.append(
            _Job(name, dc.replace(cfg, duration=float(duration)), full, limits.get(name), run_dir)
        )
    return jobs


def place_face(cfg: ScenarioConfig, gap: float) -> ScenarioConfig:
    """``cfg`` with the body region's face ``gap`` [m] ahead of the tool tip along the motion."""
    u = approach_direction(cfg)
    R_WE = flange_pose(HOME_Q, cfg.actuator)[1]  # the station holds this orientation
    tip = np.asarray(cfg.trajectory.start) + R_WE @ np.array([0.0, 0.0, TOOL_TIP_OFFSET])
    face = tip + (gap + TOOL_TIP_RADIUS) * u
    return dc.replace(cfg, human=dc.replace(cfg.human, position=[float(v) for v in face]))


def _run_job(job: _Job) -> dict:
    """Run one verification scenario (a worker's task); re-run at full length if inconclusive."""
    durations = [job.duration] + ([job.full_duration] if job.duration < job.full_duration else [])
    rerun = None
    for k, duration in enumerate(durations):
        cfg = dc.replace(job.config, duration=float(duration))
        wall0 = time.perf_counter()
        result = run_scenario(cfg, out_dir=job.out_dir)
        wall = time.perf_counter() - wall0
        extras, conclusive = analyse_run(
            job.scenario, result, job.limit, shortened=duration < job.full_duration
        )
        if conclusive is True or k == len(durations) - 1 or result.diverged:
            break
        rerun = f"{job.scenario}: a {duration:g} s run was inconclusive ({conclusive!r})"
    extras.update(
        duration_s=float(duration),
        shortened=bool(duration < job.full_duration),
        full_duration_s=float(job.full_duration),
        wall_s=float(wall),
        rerun=rerun,
    )
    return {
        "scenario": job.scenario,
        "summary": dict(result.summary),
        "extras": extras,
        "config": cfg,
        "log": result.log,
        "out_dir": None if result.out_dir is None else str(result.out_dir),
    }


def analyse_run(
    scenario: str, result, limit: float | None, shortened: bool = False
) -> tuple[dict, bool | str]:
    """Verification metrics of one run's log (module docstring).

    Args:
        scenario: which of :data:`SCENARIOS` the run is.
        result: its :class:`~hrisafe.diagrams.simulate.RunResult`.
        limit: the limit of the body force [N], or None.
        shortened: the run was shortened (a clamping run must then show its stop).

    Returns:
        (extras, conclusive): ``conclusive`` is True, or a string saying why the run cannot
        decide (then it is re-run at full length).
    """
    from hrisafe import metrics

    log, cfg = result.log, result.config
    t = log["time"]
    n = t.size
    push = log.get("push_force", np.zeros((n, 3)))
    body = log.get("contact_force", np.zeros((n, 3))) - push  # [N] force of the region on the tool
    f_body = metrics.norms(body) if n else np.zeros(0)
    i_peak = int(np.argmax(f_body)) if n else 0
    peak = float(f_body[i_peak]) if n else 0.0
    out: dict = {
        "peak_body_force_N": peak,
        "peak_body_force_time_s": float(t[i_peak]) if n and peak > 0 else None,
        "disturbance_force_N": [float(v) for v in (push[-1] if n else np.zeros(3))],
        "limit_N": limit,
        "within_design_limit": None if limit is None else bool(peak <= limit),
    }
    conclusive: bool | str = True
    t_end = _motion_end(cfg)
    if scenario == "move_to_position" and n:
        actual, desired = log["actual_position"], log["desired_position"]
        err = metrics.norms(actual - desired)
        out["steady_error_m"] = float(err.max())
        out["goal_error_m"] = float(err[-1])
        out["settling_time_2pct_s"] = _settling_after(t, actual, t_end)
        if out["settling_time_2pct_s"] is None:
            conclusive = "not settled before the end of the run"
    if scenario == "collision" and n:
        touching = np.flatnonzero(f_body > 0.0)
        if touching.size:
            t_c = float(t[touching[0]])
            window = (t >= t_c) & (t <= t_c + TRANSIENT_WINDOW)
            out["first_contact_s"] = t_c
            out["transient_peak_N"] = float(f_body[window].max())
        else:
            out["first_contact_s"] = None  # the tool never met the region
            out["transient_peak_N"] = 0.0
    if scenario == "clamping" and n:
        threshold = float(cfg.safety.stop_threshold)
        f_ext = metrics.norms(log["contact_force"])  # what the estimator should see
        f_hat = metrics.norms(log["estimated_force"])
        stop = log["stop"][:, 0]
        t_true = metrics.first_crossing(t, f_ext, threshold)
        t_est = metrics.first_crossing(t, f_hat, threshold)
        t_stop = metrics.first_crossing(t, stop, 0.5)
        out["estimator_lag_s"] = None if None in (t_true, t_est) else float(t_est - t_true)
        out["latch_delay_s"] = None if None in (t_est, t_stop) else float(t_stop - t_est)
        t_peak = out["peak_body_force_time_s"]
        if shortened and cfg.safety.stop and t_stop is None:
            conclusive = "no stop within the shortened run"
        elif shortened and t_peak is not None and t[-1] - t_peak < metrics.SETTLING_HOLD:
            conclusive = "the peak falls at the end of the run"
    return out, conclusive


def verification_workers(workers: int = 2) -> ProcessPoolExecutor:
    """A warm worker pool for :func:`verify_design` (``executor=``): Drake imported once each.

    Start it early (e.g. before the design solve): its workers import Drake meanwhile. The
    caller ends it: ``shutdown()`` when done, :func:`stop_workers` on an error or interrupt.
    """
    require_positive("workers", workers)
    return start_pool(int(workers), SIMULATION_MODULES)


#: Cancel queued runs and end the pool's workers now (on an error or an interrupt).
stop_workers = stop_pool


def _run_jobs(jobs, workers: int, executor: Executor | None, progress, meanwhile) -> list[dict]:
    """Run the jobs on the run engine, longest first; call ``meanwhile`` once they run; report
    each as it ends. Results in the order of ``jobs``."""
    order = sorted(jobs, key=lambda j: -j.duration)
    say = progress or (lambda _msg: None)
    for job in order:
        say(f"verify {job.scenario}: queued, {job.duration:.2f} s to simulate")
    results = run_jobs(
        [Job(job, {"scenario": job.scenario}) for job in order],
        _run_job,
        workers=0 if workers <= 1 else workers,
        pool=executor,
        preload=SIMULATION_MODULES,
        on_result=lambda r: say(_done_line(r.summary)),
        meanwhile=meanwhile,
        capture_errors=False,
    )
    by_scenario = {r.job.config.scenario: r.summary for r in results}
    return [by_scenario[job.scenario] for job in jobs]


def _done_line(r: dict) -> str:
    e, s = r["extras"], r["summary"]
    text = f"verify {r['scenario']}: done, {e['duration_s']:.2f} s simulated in {e['wall_s']:.1f} s"
    if e.get("limit_N") is not None:
        text += f", peak body force {e['peak_body_force_N']:.2f} N (limit {e['limit_N']:g} N)"
    if "steady_error_m" in e:
        text += f", worst error {1e3 * e['steady_error_m']:.3f} mm"
    if e.get("rerun"):
        text += f" (re-run at full length: {e['rerun']})"
    if s.get("diverged"):
        text += f"; DIVERGED: {s.get('message')}"
    return text


# ----------------------------------------------------------------------------------------------
# The loop


def _limits(design: gd.GainDesign, margin0: float, scenarios) -> dict[str, float]:
    scale = 1.0 / (1.0 - margin0)
    out = {}
    if "clamping" in scenarios:
        out["clamping"] = design.force_limit_clamping * scale
    if "collision" in scenarios:
        out["collision"] = design.force_limit_collision * scale
    return out


def _verified(results: list[dict], limits: dict[str, float]) -> tuple[dict, bool]:
    runs = {}
    for r in results:
        runs[r["scenario"]] = {**r["summary"], **r["extras"]}
    move = runs.get("move_to_position", {})
    contact = [runs[n] for n in ("clamping", "collision") if n in runs]
    ok = all(run["within_design_limit"] for run in contact)
    ok = ok and not any(run.get("diverged", False) for run in runs.values())
    verified = {
        "steady_error_m": move.get("steady_error_m"),
        "goal_error_m": move.get("goal_error_m"),
        "peak_contact_force_N": max((run["peak_body_force_N"] for run in contact), default=None),
        "settling_time_s": move.get("settling_time_2pct_s"),
        "within_limit": bool(ok),
        "runs": runs,
    }
    return verified, bool(ok)


def verify_design(
    design: gd.GainDesign,
    scenarios: Sequence[str] = SCENARIOS,
    out_dir: str | os.PathLike | None = None,
    max_redesigns: int = 3,
    *,
    disturbance: float | None = None,
    clamp_position: float | None = None,
    collision_position: float | None = None,
    shorten: bool = True,
    workers: int = 1,
    executor: Executor | None = None,
    progress: Callable[[str], None] | None = None,
    meanwhile: Callable[[], None] | None = None,
) -> Verification:
    """Run the Drake scenarios with the design; re-design with a growing margin if a peak breaks.

    Args:
        design: from :func:`gain_design.design_gains`.
        scenarios: any of :data:`SCENARIOS`.
        out_dir: folder whose ``runs/<scenario>/`` receive the run folders; None: none written.
        max_redesigns: bound on the re-design loop (0: verify only).
        disturbance: |F_d| pushed on the tool in the runs [N]; the design's by default.
        clamp_position, collision_position: where the body meets the tool [m] (module
            docstring); the design spec's by default.
        shorten: shorten the runs where the answer cannot change (module docstring).
        workers: processes for the runs when no ``executor`` is given (1: in this process).
        executor: a pool from :func:`verification_workers` to run them on.
        progress: called with one line per event (design, each run started and finished).
        meanwhile: called once while the first round's runs are running (other work to
            overlap with them, e.g. the Pareto front); before them when ``workers`` is 1.

    Returns:
        The :class:`Verification`.

    Raises:
        UnknownNameError: a scenario not in :data:`SCENARIOS`.
        ParameterError: a negative ``max_redesigns`` or ``workers``, positions off the path.
    """
    for name in scenarios:
        if name not in SCENARIOS:
            raise UnknownNameError("verification scenario", name, SCENARIOS)
    if not scenarios:
        raise UnknownNameError("verification scenario", "(none)", SCENARIOS)
    require_positive("max_redesigns", max_redesigns, allow_zero=True)
    require_positive("workers", workers)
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
        jobs = _jobs(design, scenarios, out_dir, f_d, clamp, coll, limits, shorten)
        results = _run_jobs(jobs, workers, executor, say, meanwhile if not history else None)
        verified, ok = _verified(results, limits)
        peaks = {n: verified["runs"][n]["peak_body_force_N"] for n in limits}
        history.append(
            {
                "margin": margin,
                "stop_threshold_N": design.stop_threshold,
                "damping": design.damping[1],
                "stiffness": design.stiffness[1],
                "peaks_N": peaks,
                "within_limit": ok,
            }
        )
        diverged = any(r["summary"].get("diverged", False) for r in results)
        if ok or diverged or redesigns >= max_redesigns:
            break
        ratio = min(limits[n] / max(peaks[n], 1e-12) for n in limits)
        new_margin = 1.0 - (1.0 - margin) * ratio * (1.0 - MARGIN_STEP)
        say(
            f"verify: peak {max(peaks.values()):.3f} N breaks the limit; re-design with margin "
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
            f"{design.stiffness[1]:.1f} N/m, B = {design.damping[1]:.2f} N s/m, stop {threshold}"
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
        notes.append("verification FAILED: a peak breaks its limit or a run diverged")
    return Verification(
        design=design,
        predicted=prediction(design),
        verified=verified,
        force_limits=limits,
        within_limit=ok,
        redesigns=redesigns,
        margin=margin,
        history=history,
        verify_time_s=time.perf_counter() - t0,
        run_dirs={r["scenario"]: Path(r["out_dir"]) for r in results if r["out_dir"]},
        configs={r["scenario"]: r["config"] for r in results},
        runs=[
            RunEvidence(r["scenario"], verified["runs"][r["scenario"]], r["config"], r["log"], True)
            for r in results
        ],
        notes=notes,
    )
