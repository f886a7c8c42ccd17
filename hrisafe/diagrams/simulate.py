"""Run a scenario: build its station, simulate, summarise, and optionally write the run folder.

:func:`run_scenario` is the one entry point for the CLI (``hrisafe simulate``), the demo, sweeps
and the optimiser's confirmation. It returns a :class:`RunResult` with

* ``summary``: the ``summary.json`` keys (module :data:`SUMMARY_KEYS`);
* ``log``: ``{"time": (N,), signal: (N, k)}`` numpy arrays (the signals of docs/outputs.md,
  section "Logged signals");
* ``config``: the resolved :class:`~hrisafe.config.ScenarioConfig`.

With ``out_dir`` the run folder holds ``scenario.yaml`` (resolved), ``log.npz``, ``log.csv``,
``summary.json``, PNG plots and, with ``replay``, ``replay.html`` (a self-contained Meshcat
recording framed on the tool and the person, :mod:`hrisafe.diagrams.replay`). The folder is
written into a temporary sibling and renamed into place at the end, so a failure leaves nothing
half-written; an existing folder that holds anything is refused, or with ``overwrite`` moved
aside (the policy of :mod:`hrisafe.io`).

Divergence: the run ends the moment a bounded signal (joint positions and speeds, the tool's
speed, the commanded position and velocity, the estimate, the body region's state) leaves its
physical bound (:mod:`hrisafe.diagrams.state_bounds`: the first step outside it), or when a state of
any system is not finite; a solver or geometry error ends it as failed. The log is kept up
to the last finite sample, and ``summary["diverged"]`` / ``["failed"]`` / ``["divergence"]`` /
``["message"]`` say what happened; the force verdicts of such a run are null.
"""

from __future__ import annotations

import csv
import io
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.systems.analysis import Simulator

from hrisafe import metrics
from hrisafe.config import ScenarioConfig, dump_scenario
from hrisafe.diagrams.end_rule import CHECK_PERIOD, EndRule
from hrisafe.diagrams.link_summary import isolation_summary
from hrisafe.diagrams.plot_helper import PlotHelper
from hrisafe.diagrams.replay import recording_meshcat, replay_html
from hrisafe.diagrams.schedule_plots import schedule_summary
from hrisafe.diagrams.state_bounds import BoundMonitor
from hrisafe.diagrams.station import build_station
from hrisafe.diagrams.station_parts import true_flange_positions
from hrisafe.io import atomic_folder, check_out_dir, write_json, write_npz, write_text
from hrisafe.models.body_regions import load_region
from hrisafe.models.contact_classification import classify_contact
from hrisafe.models.gen3 import NUM_JOINTS, VELOCITY_LIMITS
from hrisafe.models.gen3.links import TOOL
from hrisafe.progress import ProgressBar

#: Simulated time between the checks that every state is finite, and progress updates [s].
CHUNK = 0.25
#: Runs of at least this simulated duration get a progress bar when ``progress`` is on [s].
PROGRESS_MIN_DURATION = 3.0

#: The body force a person counts as freed below, as a fraction of the force limit: a clamped
#: person is to be freed within 1 s of the stop, their body force below 10 % of the limit
#: (ASSUMPTION: the project's release criterion, not a figure of ISO/TS 15066). The run's
#: ``freed_time_s`` and a fault run's time to the safe state both use it.
FREED_FRACTION = 0.1

#: The summary keys every run's summary.json starts with (more may follow them).
SUMMARY_KEYS = (
    "scenario",
    "sim_time_s",
    "wall_time_s",
    "realtime_factor",
    "start_position_m",
    "final_position_m",
    "final_position_error_m",
    "max_tracking_error_m",
    "max_admittance_deviation_m",
    "max_deviation_from_start_m",
    "settling_time_s",
    "peak_contact_force_N",
    "peak_estimated_force_N",
    "contact_type",
    "stopped",
    "stop_time_s",
    "max_joint_torque_Nm",
    "body_region",
    "stop_threshold_N",
    "force_limit_N",
    "within_force_limit",
)


@dataclass
class RunResult:
    """What :func:`run_scenario` returns (module docstring)."""

    config: ScenarioConfig
    summary: dict
    log: dict = field(default_factory=dict)
    out_dir: Path | None = None
    #: The run's verdict when the caller asked for one (``run_scenario(assessment=...)``); the
    #: folder then holds it as ``assessment.json``.
    assessment: Any = None

    @property
    def diverged(self) -> bool:
        """A state left its physical bound (:mod:`hrisafe.diagrams.state_bounds`)."""
        return bool(self.summary.get("diverged", False))

    @property
    def failed(self) -> bool:
        """The simulation raised (a solver or geometry error)."""
        return bool(self.summary.get("failed", False))

    @property
    def finished(self) -> bool:
        """Neither diverged nor failed: the run reached its duration."""
        return run_finished(self.summary)


def run_finished(summary) -> bool:
    """A run summary's run reached its duration: it neither diverged nor failed."""
    return not (bool(summary.get("diverged", False)) or bool(summary.get("failed", False)))


# ----------------------------------------------------------------------------------------------
# Running


def _nonfinite_state(diagram, context) -> str | None:
    """The first system with a NaN or infinite discrete state, in words, or None."""
    for system in diagram.GetSystems():
        sub = system.GetMyContextFromRoot(context)
        for i in range(sub.num_discrete_state_groups()):
            if not np.all(np.isfinite(sub.get_discrete_state(i).value())):
                return f"the state of {system.get_name()} became NaN or infinite"
    return None


def simulate_station(station, *, progress: bool = False) -> tuple[dict, dict]:
    """Advance a built station to ``config.duration``; return (log, run info).

    The run ends early when a bounded signal leaves its physical bound (every step is
    recorded; :class:`~hrisafe.diagrams.state_bounds.BoundMonitor` scans the record at each
    check, and the run, its time and its log, ends at the first step outside a bound, also when
    the simulation raised after it), when any system's discrete state is not finite (checked
    every :data:`CHUNK`), or when the simulation raises (a solver or geometry error).

    With ``config.end_when_decided`` the run also ends at the first check where its outcome is
    decided (:class:`~hrisafe.diagrams.end_rule.EndRule`, checked every
    :data:`~hrisafe.diagrams.end_rule.CHECK_PERIOD`).

    The run info holds ``sim_time_s``, ``wall_time_s`` and ``cpu_time_s`` (this process's, while
    stepping), ``realtime_factor``, ``diverged`` (a state left its bound), ``failed`` (the
    simulation raised), ``divergence`` (the bound left: :meth:`Violation.to_dict`, or None),
    ``message`` (None unless diverged or failed) and ``ended_early`` (the end rule's reason, or
    None).
    """
    cfg = station.config
    simulator = Simulator(station.diagram)
    context = simulator.get_mutable_context()
    scan = (
        (lambda: None) if station.bounded is None else BoundMonitor(station.bounded, context).scan
    )
    visualizer = station.systems.get("visualizer")
    if visualizer is not None:
        visualizer.StartRecording()
    bar = ProgressBar(
        cfg.duration, unit="s simulated", enabled=progress and cfg.duration >= PROGRESS_MIN_DURATION
    )
    rule = EndRule(station) if cfg.end_when_decided else None
    reason = failure = decided = None
    wall0, cpu0 = time.perf_counter(), time.process_time()
    violation = None
    try:
        simulator.Initialize()
        violation = scan()  # the initial state
        t = 0.0
        step = CHECK_PERIOD if rule is not None else CHUNK
        while violation is None and t < cfg.duration - 1e-12:
            t = min(t + step, cfg.duration)
            simulator.AdvanceTo(t)
            bar.update(float(context.get_time()))
            violation = scan()
            if violation is not None:
                break
            reason = _nonfinite_state(station.diagram, context)
            if reason is not None:
                break
            if rule is not None:
                decided = rule.decided(context)
                if decided is not None:
                    break
    except RuntimeError as err:  # SAP failure, a geometry error or a NaN caught by Drake
        # A step that left a bound before the failure ends the run there, as a divergence.
        violation = scan()
        if violation is None:
            failure = " ".join(str(err).split())[:300]
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    bar.close()
    sim_time = float(context.get_time()) if violation is None else violation.time_s
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
    log = _collect(station, context)
    if violation is not None:  # the run ends at the step that left the bound
        keep = int(np.searchsorted(log["time"], sim_time, side="right"))
        log = {k: v[:keep] for k, v in log.items()}
    log = _truncate_at_nonfinite(log)
    if "measured_position" in log:  # imperfect sensing: the true flange position, from the state
        log["actual_position"] = true_flange_positions(station, log["robot_state"])
    last = float(log["time"][-1]) if log["time"].size else 0.0
    message = None
    if failure is not None:
        message = (
            f"the simulation failed at t = {sim_time:.3f} s: {failure}; log kept to {last:.3f} s"
        )
    elif violation is not None:
        message = (
            f"simulation diverged at t = {violation.time_s:.3f} s: {violation.sentence()}; "
            f"log kept to {last:.3f} s"
        )
    elif reason is not None:
        message = f"simulation diverged by t = {sim_time:.3f} s: {reason}; log kept to {last:.3f} s"
    info = dict(
        sim_time_s=sim_time,
        wall_time_s=wall,
        cpu_time_s=cpu,
        realtime_factor=sim_time / wall if wall > 0 else math.inf,
        diverged=failure is None and (violation is not None or reason is not None),
        failed=failure is not None,
        divergence=None if violation is None else violation.to_dict(),
        message=message,
        ended_early=decided,
    )
    return log, info


def _collect(station, context) -> dict:
    times = None
    data = {}
    for name, sink in station.loggers.items():
        log = sink.FindLog(context)
        t = log.sample_times().copy()
        if times is None or t.size < times.size:
            times = t
        data[name] = log.data().T.copy()
    n = 0 if times is None else times.size
    out = {"time": np.zeros(0) if times is None else times}
    for name, values in data.items():
        out[name] = values[:n]
    return out


def _truncate_at_nonfinite(log: dict) -> dict:
    n = log["time"].size
    good = np.ones(n, dtype=bool)
    for name, values in log.items():
        if name != "time":
            good &= np.all(np.isfinite(values.reshape(n, -1)), axis=1)
    bad = np.flatnonzero(~good)
    keep = int(bad[0]) if bad.size else n
    return {k: v[:keep] for k, v in log.items()}


# ----------------------------------------------------------------------------------------------
# Summary


def _contact_type(times, forces) -> str:
    magnitude = metrics.norms(forces)
    if times.size < 2 or not np.any(magnitude > 0):
        return "none"
    episodes = classify_contact(times, magnitude)
    if not episodes:
        return "none"
    worst = max(episodes, key=lambda e: e.peak_force)
    return str(worst.kind)


#: The contact kind each human mode is designed for: its limit applies before any contact.
MODE_KINDS = {"clamping": "quasi_static", "collision": "transient"}
#: Each contact kind as ``force_limit_source`` words it.
KIND_WORDS = {"quasi_static": "quasi-static", "transient": "transient"}


def _kind_limit(given: float | None, region, kind: str) -> tuple[float | None, str | None]:
    """(the force limit of a contact of ``kind`` [N] or None, where it comes from): ``given``
    (``safety.force_limit``) when not None, else the body region's limit for that kind;
    ``None`` without a region, or when the region permits no transient contact."""
    if given is not None:
        return float(given), "safety.force_limit"
    if region is None:
        return None, None
    where = f"{region.name} ({region.table})"
    if kind == "quasi_static":
        return region.quasi_static_force, f"quasi-static limit of {where}"
    if region.transient_force is None:
        return None, f"transient contact with {where} not permitted"
    return region.transient_force, f"transient limit of {where}"


@dataclass(frozen=True)
class _Binding:
    """The contact episode the run's force verdict rests on."""

    kind: str  # "none", "quasi_static" or "transient"
    limit: float | None  # [N] the limit of its kind (None: none given, or not permitted)
    source: str | None  # where the limit comes from
    within: bool | None  # every episode within its own kind's limit (None: no region)


def _episodes(t: np.ndarray, body: np.ndarray) -> list:
    """The contact episodes of the body force (IFA classification of its magnitude)."""
    return classify_contact(t, metrics.norms(body)) if t.size > 1 else []


def _binding_contact(given: float | None, mode: str, region, episodes: list) -> _Binding:
    """Each contact episode of the body force (IFA classification) against its own kind's
    limit; the binding one is the episode nearest its limit (one not permitted binds first).

    Without contact the limit is that of the kind the mode is designed for (quasi-static for
    clamping, transient for collision), so the stop threshold can still be compared with it.
    """
    if not episodes:
        limit, source = _kind_limit(given, region, MODE_KINDS.get(mode, "transient"))
        return _Binding("none", limit, source, None if region is None else True)
    judged = []
    for e in episodes:
        limit, source = _kind_limit(given, region, str(e.kind))
        ratio = math.inf if limit is None else float(e.peak_force) / max(limit, 1e-300)
        judged.append((ratio, e, limit, source))
    within = all(limit is not None and e.peak_force <= limit for _, e, limit, _ in judged)
    _, e, limit, source = max(judged, key=lambda j: j[0])
    return _Binding(str(e.kind), limit, source, within)


def _body_force_summary(t: np.ndarray, body: np.ndarray, episodes: list | None = None) -> dict:
    """The body region's force: overall peak, the impact (the first contact episode) and what
    came after it, and the force left at the end (e.g. a person still clamped after a stop).
    ``episodes``: :func:`_episodes` of ``body``, if already classified."""
    peak, peak_t = metrics.peak(t, body) if t.size else (0.0, None)
    episodes = _episodes(t, body) if episodes is None else episodes
    impact = episodes[0] if episodes else None
    later = max(episodes[1:], key=lambda e: e.peak_force, default=None)
    return {
        "peak_body_force_N": peak,
        "peak_body_force_time_s": peak_t,
        "impact_peak_body_force_N": None if impact is None else float(impact.peak_force),
        "impact_time_s": None if impact is None else float(impact.peak_time),
        "after_impact_peak_body_force_N": None if later is None else float(later.peak_force),
        "after_impact_peak_time_s": None if later is None else float(later.peak_time),
        "final_body_force_N": float(metrics.norms(body)[-1]) if t.size else 0.0,
    }


def _freed_time(
    t: np.ndarray, body: np.ndarray, stop_time: float | None, limit: float | None
) -> float | None:
    """Time from the stop until the body force falls below ``FREED_FRACTION`` of the limit and
    stays there to the end of the log [s]; None without a stop or a limit, or when it does not
    (a force that dips under the bound and comes back has not freed the person)."""
    if stop_time is None or limit is None or not t.size:
        return None
    pressed = np.flatnonzero(metrics.norms(body) >= FREED_FRACTION * limit)
    first = 0 if not pressed.size else int(pressed[-1]) + 1  # first sample of the last run below
    if first >= t.size:
        return None
    return float(max(t[first], stop_time) - stop_time)


def _oscillation_summary(t: np.ndarray, state: np.ndarray) -> dict:
    """The sustained-oscillation verdict on the joint speeds (``metrics.sustained_oscillation``)."""
    if t.size < 2:
        return {"sustained_oscillation": False, "oscillation_amplitude_rad_s": 0.0}
    osc = metrics.sustained_oscillation(t, state[:, :NUM_JOINTS], state[:, NUM_JOINTS:])
    return {
        "sustained_oscillation": osc.sustained,
        "oscillation_amplitude_rad_s": osc.amplitude,
        "oscillation_joint": osc.component + 1 if osc.sustained else None,
        "oscillation_resolved_in_log": osc.resolved if osc.sustained else None,
    }


def summarize(station, log: dict, info: dict) -> dict:
    """The summary dict (keys :data:`SUMMARY_KEYS` first, then extras).

    Values that overflow (a diverged run's huge, still finite samples) come out as inf and are
    written as null in ``summary.json``.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return _summarize(station, log, info)


def _summarize(station, log: dict, info: dict) -> dict:
    cfg = station.config
    t = log["time"]
    n = t.size
    actual = log.get("actual_position", np.zeros((n, 3)))
    desired = log.get("desired_position", np.zeros((n, 3)))
    admittance = log.get("admittance_position", desired)
    contact = log.get("contact_force", np.zeros((n, 3)))
    estimated = log.get("estimated_force", np.zeros((n, 3)))
    torque = log.get("joint_torque", np.zeros((n, 7)))
    stop = log.get("stop", np.zeros((n, 1)))
    speed = np.abs(log.get("robot_state", np.zeros((n, 14)))[:, NUM_JOINTS:])  # [rad/s]
    max_speed = np.max(speed, axis=0, initial=0.0)
    start = station.start_position
    final = actual[-1] if n else start
    goal = desired[-1] if n else start
    body = log.get("body_force", np.zeros((n, 3)))
    peak_contact = metrics.peak(t, contact)[0] if n else 0.0
    peak_est = metrics.peak(t, estimated)[0] if n else 0.0
    latch_time = metrics.first_crossing(t, stop, 0.5) if n else None
    # The log's stop is the latch; the arm obeys it only with the stop enabled (or the link
    # reaction's own stop, which the log then holds).
    stop_armed = bool(cfg.safety.stop or (cfg.task == "cartesian" and cfg.reaction.stops))
    stop_time = latch_time if stop_armed else None
    r = None
    if cfg.human.mode != "none":
        r = load_region(cfg.human.region, cfg.human.table)
    region = None if r is None else r.name
    finished = not (info["diverged"] or info.get("failed", False))
    given = cfg.safety.force_limit
    episodes = _episodes(t, body) if r is not None else []
    binding = _binding_contact(given, cfg.human.mode, r, episodes) if r is not None else None
    own = _binding_contact(None, cfg.human.mode, r, episodes) if r is not None else None
    body_summary = _body_force_summary(t, body, episodes) if region else {}
    push = log.get("push_force")
    threshold = float(cfg.safety.stop_threshold)
    limit = None if binding is None else binding.limit
    state = log.get("robot_state", np.zeros((n, 2 * NUM_JOINTS)))
    summary = {
        "scenario": cfg.name,
        "sim_time_s": info["sim_time_s"],
        "wall_time_s": info["wall_time_s"],
        "realtime_factor": info["realtime_factor"],
        "start_position_m": np.asarray(start).tolist(),
        "final_position_m": np.asarray(final).tolist(),
        "final_position_error_m": float(np.linalg.norm(final - goal)),
        "max_tracking_error_m": metrics.max_error(actual, desired),
        "max_admittance_deviation_m": metrics.max_error(admittance, desired),
        "max_deviation_from_start_m": metrics.max_deviation(actual, start),
        # When the tool comes to rest: within 1 mm of where it ends up, for good (whether or
        # not that is the goal: a held push settles off it; final_position_error_m says how far).
        "settling_time_s": metrics.settling_time(t, actual, final) if n > 1 else None,
        "peak_contact_force_N": peak_contact,
        "peak_estimated_force_N": peak_est,
        # The kind of the binding episode of the body-region force (the one nearest its
        # kind's limit), so contact_type and force_limit_source name the same contact.
        "contact_type": binding.kind if binding is not None else _contact_type(t, contact),
        "stopped": stop_time is not None,
        "stop_time_s": stop_time,
        "max_joint_torque_Nm": np.max(np.abs(torque), axis=0, initial=0.0).tolist(),
        "body_region": region,
        # The stop acts on the estimate; the limit it protects applies to the body region's
        # own force, peak_body_force_N (contact_force is body force + push, as vectors).
        "stop_threshold_N": threshold if cfg.safety.stop else None,
        "force_limit_N": limit,
        # Every contact episode within its kind's limit; None for a run that did not finish.
        "within_force_limit": binding.within if binding is not None and finished else None,
        # Extras.
        "force_limit_source": None if binding is None else binding.source,
        "completed": finished,
        "stop_enabled": bool(cfg.safety.stop),
        "stop_latched": latch_time is not None,
        "stop_latch_time_s": latch_time,
        # The design check's rule: a stop at the limit cannot hold it (the force overshoots).
        "stop_threshold_below_force_limit": (
            None if limit is None or not cfg.safety.stop else bool(threshold < limit)
        ),
        "peak_push_force_N": metrics.peak(t, push)[0] if push is not None and n else 0.0,
        "task": cfg.task,
        "human_mode": cfg.human.mode,
        "contact_part": cfg.human.link if region else None,  # tool, or the link met
        **(isolation_summary(cfg, log) if region and cfg.human.link != TOOL else {}),
        "body_region_table": r.table if r is not None else None,
        "body_region_limit_N": None if own is None else own.limit,
        **body_summary,
        # A stop the arm obeyed (safety.stop), not the latch logged with the stop disabled.
        "freed_time_s": (
            _freed_time(t, body, stop_time, limit) if region and cfg.safety.stop else None
        ),
        "within_body_region_limit": own.within if own is not None and finished else None,
        **_oscillation_summary(t, state),
        "final_estimation_error_N": float(np.linalg.norm(estimated[-1] - contact[-1]))
        if n
        else None,
        "joint": int(cfg.joint_admittance.joint) if cfg.task == "joint_admittance" else None,
        # The Gen3 faults above its joint speed limits; the simulated arm does not, so a run
        # that needed more than the limits is flagged here (not a numerical divergence).
        "max_joint_speed_rad_s": max_speed.tolist(),
        "joint_speed_limit_exceeded": bool(np.any(max_speed > VELOCITY_LIMITS)),
        "samples": int(n),
        "log_period_s": float(cfg.log_period),
        "diverged": bool(info["diverged"]),
        "failed": bool(info.get("failed", False)),
        "divergence": info.get("divergence"),
        "message": info["message"],
        # The end rule (hrisafe.diagrams.end_rule): why the run ended before its duration.
        "planned_duration_s": float(cfg.duration),
        "ended_early": info.get("ended_early"),
    }
    return summary


# ----------------------------------------------------------------------------------------------
# Output folder


def log_csv_text(log: dict) -> str:
    """All logged signals as one CSV table: ``time`` then ``name[i]`` columns."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    names = [k for k in log if k != "time"]
    header = ["time"]
    for name in names:
        header += [f"{name}[{i}]" for i in range(log[name].shape[1])]
    writer.writerow(header)
    n = log["time"].size
    table = np.column_stack([log["time"]] + [log[k].reshape(n, -1) for k in names])
    row_format = ",".join(["%.9g"] * len(header)) + "\n"  # numbers need no CSV quoting
    buf.writelines(row_format % tuple(row) for row in table.tolist())
    return buf.getvalue()


def write_run_folder(
    result: RunResult,
    out_dir: str | os.PathLike,
    replay_html: str | None,
    overwrite: bool = False,
    plots: PlotHelper | None = None,
    assessment: Callable[[RunResult], Any] | None = None,
) -> Path:
    """Write the run folder atomically (``hrisafe.io.atomic_folder``: a temporary sibling,
    renamed into place, usual umask permissions; an earlier folder moved aside with
    ``overwrite``). The plots are drawn by ``plots`` (helper processes,
    :mod:`hrisafe.diagrams.plot_helper`) while the rest is written, or here when there is no
    helper or it did not draw them. ``assessment``, when given, sets ``result.assessment``
    (written as ``assessment.json``) while the helpers draw."""
    final = check_out_dir(out_dir, overwrite=overwrite)
    with atomic_folder(final, overwrite=overwrite) as tmp:
        has_plots = result.log["time"].size > 1
        asked = has_plots and plots is not None and plots.request(tmp, result.log, result.summary)
        try:
            if assessment is not None:
                result.assessment = assessment(result)
            write_npz(tmp / "log.npz", **result.log)
            write_text(tmp / "scenario.yaml", dump_scenario(result.config))
            write_text(tmp / "log.csv", log_csv_text(result.log))
            write_json(tmp / "summary.json", result.summary)
            if result.assessment is not None:
                write_json(tmp / "assessment.json", result.assessment.to_dict())
            if replay_html is not None:
                write_text(tmp / "replay.html", replay_html)
            drawn = asked and plots.wait()
        except BaseException:
            if asked:  # the helper ends before the temporary folder it draws into is removed
                plots.close()
            raise
        if has_plots and not drawn:
            from hrisafe.diagrams.plots import save_run_plots  # matplotlib: only to draw here

            save_run_plots(result.log, result.summary, tmp)
    return final


def run_scenario(
    cfg: ScenarioConfig,
    out_dir: str | os.PathLike | None = None,
    progress: bool = False,
    replay: bool = False,
    overwrite: bool = False,
    plots: PlotHelper | None = None,
    assessment: Callable[[RunResult], Any] | None = None,
) -> RunResult:
    """Build, simulate and summarise ``cfg``; write the run folder if ``out_dir`` is given.

    Runs one Drake simulation, in this process.

    Bad input (any ``HrisafeError``) is raised before anything is written. A diverged simulation
    is not an exception: ``result.summary["diverged"]`` is True and ``["message"]`` says why.

    Args:
        cfg: the scenario (``hrisafe.config.load_scenario``).
        out_dir: run folder to write, or ``None`` for none.
        progress: show a progress bar on stderr for runs of >= 3 s simulated.
        replay: record a Meshcat replay (``replay.html`` in the folder; needs ``out_dir``).
        overwrite: move an ``out_dir`` that holds anything aside (``<out>.old-<time>``) instead
            of refusing it.
        plots: a helper process that draws the folder's plots (:func:`write_run_folder`).
        assessment: gives the run's verdict (an object with ``to_dict()``), kept as
            ``result.assessment`` and written into the folder with the rest, so that a folder
            under its final name always holds it.

    Returns:
        The :class:`RunResult`.
    """
    cfg.validate()
    if out_dir is not None:
        check_out_dir(out_dir, overwrite=overwrite)
    meshcat = recording_meshcat() if replay else None
    station = build_station(cfg, meshcat=meshcat)
    log, info = simulate_station(station, progress=progress)
    summary = summarize(station, log, info)
    summary.update(schedule_summary(station.config, log))
    result = RunResult(config=cfg, summary=summary, log=log)
    if out_dir is None:
        if assessment is not None:
            result.assessment = assessment(result)
        return result
    html = replay_html(meshcat, cfg, log) if meshcat is not None else None
    result.out_dir = write_run_folder(
        result, out_dir, html, overwrite=overwrite, plots=plots, assessment=assessment
    )
    return result
