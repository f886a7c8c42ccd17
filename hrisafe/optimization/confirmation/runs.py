"""The Drake runs of a design's confirmation: one job per scenario, its config, its metrics.

Each job is a built-in scenario as :func:`scenario_config` builds it (the design applied by
:meth:`GainDesign.apply_to`, the disturbance push, the body's face placed on the path as the
design assumed), run by :func:`hrisafe.diagrams.simulate.run_scenario` in a worker process of
the run engine (:func:`hrisafe.analysis.batch.run_jobs`) and measured by :func:`analyse_run`:

* steady error [m]: ``move_to_position``'s largest |p_WE - p_d| over the run;
* peak force [N]: the body region's own force on the tool, |contact_force - push_force|,
  against its scenario's limit (quasi-static in clamping, transient in collision);
* settling time [s]: the flange's 2 % settling time after the end of the motion;
* the stop timing (``clamping``): estimator lag and latch delay [s].

Runs are shortened only where the answer cannot change (``clamping`` ends :data:`CLAMP_TAIL`
after the predicted stop, the others :data:`MOVE_TAIL` / :data:`COLLISION_TAIL` after the
motion) and re-run at :func:`full_duration` when a shortened run is inconclusive. They go to
``out_dir/runs/<scenario>/``, in parallel worker processes when ``workers > 1``. The metrics'
definitions, the face placement and when a run is inconclusive: docs/derivations.md, section
"Confirmation runs".
"""

from __future__ import annotations

import dataclasses as dc
import time
from collections.abc import Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path

import numpy as np

from hrisafe import metrics
from hrisafe.analysis.batch import Job, run_jobs
from hrisafe.config import ScenarioConfig, load_scenario
from hrisafe.diagrams.ik import flange_pose
from hrisafe.diagrams.placement import approach_direction, tip_start
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.errors import require_positive
from hrisafe.models.gen3 import HOME_Q, TOOL_TIP_RADIUS
from hrisafe.optimization.design.design_spec import GainDesign
from hrisafe.optimization.design.prediction import (
    MOVE_TAIL,
    predicted_stop_time,
    settling_after,
)
from hrisafe.processes import SIMULATION_MODULES, start_pool, stop_pool

#: The scenarios a design is confirmed in (built-in scenario names).
SCENARIOS = ("move_to_position", "clamping", "collision")
#: Simulated time after the end of the collision's motion [s].
COLLISION_TAIL = 1.0
#: Simulated time after the predicted stop of the clamping run [s].
CLAMP_TAIL = 1.0
#: Smallest gap between the tool tip and the clamping face at the start [m] (Drake's scenario
#: check needs the face strictly ahead of the tip; 10 um shifts a quasi-static clamping force by
#: 10 um / (1/K + 1/Kp + 1/k_H), 0.01 N for the default design).
MIN_CLAMP_GAP = 1e-5
#: Window after the first contact in which the collision's transient peak is taken [s].
TRANSIENT_WINDOW = 0.2
#: Log period of the clamping run [s]: 1 ms, so the stop timing is resolved to one sample.
CLAMP_LOG_PERIOD = 1e-3
#: Simulated time a full-length run keeps after the end of the motion, at any speed [s]: what
#: the built-in scenarios' 12 s leave after the thesis's 0.254 m at 3 cm/s from 0.5 s (3.03 s),
#: room for the settling and the stop's aftermath that the shortened runs' tails bound.
FULL_TAIL = 3.0


@dc.dataclass
class _Job:
    scenario: str
    config: ScenarioConfig  # the design applied, face placed, run length set
    full_duration: float  # [s] the run's full length (full_duration)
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


def full_duration(cfg: ScenarioConfig) -> float:
    """A confirmation run's full length [s]: the task's, its motion (start time + path length /
    speed) and :data:`FULL_TAIL` after it, and never less than the scenario's own duration; so a
    slow motion is never cut off mid-line (0.02 m/s needs 13.2 s for the thesis's path)."""
    return max(float(cfg.duration), _motion_end(cfg) + FULL_TAIL)


def scenario_config(
    design: GainDesign,
    scenario: str,
    *,
    disturbance: float | None = None,
    clamp_position: float | None = None,
    collision_position: float | None = None,
) -> ScenarioConfig:
    """The built-in ``scenario`` as the confirmation runs it, at its full length
    (:func:`full_duration`: the whole motion and its aftermath, at any speed).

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
        rest = abs(f_d) * (1.0 / design.stiffness + 1.0 / cfg.cartesian_pd.kp_position)
        cfg = place_face(cfg, coll + rest)  # ahead of the tool's rest position
    elif scenario == "clamping":
        cfg = dc.replace(place_face(cfg, max(clamp, MIN_CLAMP_GAP)), log_period=CLAMP_LOG_PERIOD)
    return dc.replace(cfg, duration=full_duration(cfg))


def _shortened(design: GainDesign, name: str, cfg: ScenarioConfig, clamp: float) -> float:
    """Run length [s] after which the answer of scenario ``name`` cannot change."""
    t_end = _motion_end(cfg)
    if name == "move_to_position":
        return t_end + MOVE_TAIL
    if name == "collision":
        return t_end + COLLISION_TAIL
    t_stop = predicted_stop_time(design, clamp)
    if t_stop is None:
        return full_duration(cfg)
    return cfg.trajectory.start_time + t_stop + CLAMP_TAIL


def make_jobs(
    design: GainDesign,
    scenarios: Sequence[str],
    out_dir: Path | None,
    disturbance: float,
    clamp_position: float,
    collision_position: float,
    limits: dict[str, float],
    shorten: bool,
) -> list[_Job]:
    """One job per scenario: its config (:func:`scenario_config`), run length and limit."""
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
    face = tip_start(cfg, R_WE) + (gap + TOOL_TIP_RADIUS) * u
    return dc.replace(cfg, human=dc.replace(cfg.human, position=[float(v) for v in face]))


def _run_job(job: _Job) -> dict:
    """Run one confirmation scenario (a worker's task); re-run at full length if inconclusive."""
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
        if conclusive is True or k == len(durations) - 1 or not result.finished:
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
    """Confirmation metrics of one run's log (module docstring).

    Args:
        scenario: which of :data:`SCENARIOS` the run is.
        result: its :class:`~hrisafe.diagrams.simulate.RunResult`.
        limit: the limit of the body force [N], or None.
        shortened: the run was shortened (a clamping run must then show its stop).

    Returns:
        (extras, conclusive): ``conclusive`` is True, or a string saying why the run cannot
        decide (then it is re-run at full length).
    """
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
        out["settling_time_2pct_s"] = settling_after(t, actual, t_end)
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


def confirmation_workers(workers: int = 2) -> ProcessPoolExecutor:
    """A warm worker pool for :func:`confirm_design` (``pool=``): Drake imported once each.

    Start it early (e.g. before the design solve): its workers import Drake meanwhile. The
    caller ends it: ``shutdown()`` when done, :func:`stop_workers` on an error or interrupt.
    """
    require_positive("workers", workers)
    return start_pool(int(workers), SIMULATION_MODULES)


#: Cancel queued runs and end the pool's workers now (on an error or an interrupt).
stop_workers = stop_pool


def run_confirmation_jobs(
    jobs,
    progress,
    meanwhile,
    workers: int = 0,
    scheduler: str | None = None,
    pool: Executor | None = None,
) -> list[dict]:
    """Run the jobs on the run engine (``workers``, ``scheduler``, ``pool`` as
    :func:`~hrisafe.analysis.batch.run_jobs` takes them), longest first; call ``meanwhile`` once
    they run; report each as it ends. Results in the order of ``jobs``."""
    order = sorted(jobs, key=lambda j: -j.duration)
    say = progress or (lambda _msg: None)
    for job in order:
        say(f"confirm {job.scenario}: queued, {job.duration:.2f} s to simulate")
    results = run_jobs(
        [Job(job, {"scenario": job.scenario}) for job in order],
        _run_job,
        workers=workers,
        scheduler=scheduler,
        pool=pool,
        preload=SIMULATION_MODULES,
        on_result=lambda r: say(_done_line(r.summary)),
        meanwhile=meanwhile,
        capture_errors=False,
    )
    by_scenario = {r.job.config.scenario: r.summary for r in results}
    return [by_scenario[job.scenario] for job in jobs]


def _done_line(r: dict) -> str:
    e, s = r["extras"], r["summary"]
    text = (
        f"confirm {r['scenario']}: done, {e['duration_s']:.2f} s simulated in {e['wall_s']:.1f} s"
    )
    if e.get("limit_N") is not None:
        text += f", peak body force {e['peak_body_force_N']:.2f} N (limit {e['limit_N']:g} N)"
    if "steady_error_m" in e:
        text += f", worst error {1e3 * e['steady_error_m']:.3f} mm"
    if e.get("rerun"):
        text += f" (re-run at full length: {e['rerun']})"
    if s.get("diverged") or s.get("failed"):
        text += f"; {'DIVERGED' if s.get('diverged') else 'FAILED'}: {s.get('message')}"
    return text
