"""Gains that follow the body region (thesis 7.2): perception, scheduler and the loop's gains.

With ``perception.enabled`` the station adds a :class:`RegionPerception` (the camera naming the
region nearest the tool, from the ``perception`` section) and a :class:`GainScheduler` over the
``schedule`` section's regions. The scheduler serves each gain set as the compiled loop's
parameter vector (:func:`~hrisafe.systems.loop_kernels.loop_parameters`, the one meaning of a
set): the compiled loop reads it whole every tick; on the Python systems path C++
demultiplexers hand its admittance matrices to the ``AdmittanceFilter`` and its stop threshold
to the stop latch (:func:`scheduled_parts`). A protective stop (a region the table permits no
contact with) is a gain set whose stop threshold is 0 N: the stop latches on the first
estimated force. Until the first certain report, and whenever the report is uncertain or
stale, the fallback region's gains serve.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import Demultiplexer

from hrisafe.config import AdmittanceConfig, ScenarioConfig
from hrisafe.diagrams.station_parts import Station, log_signal
from hrisafe.errors import ParameterError
from hrisafe.systems.admittance_law import AdmittanceLaw
from hrisafe.systems.gain_scheduler import GainScheduler
from hrisafe.systems.kernel_laws import ADM_PARAMS, LOOP_PARAMS
from hrisafe.systems.region_perception import RegionPerception

#: Stop threshold of a protective-stop gain set [N]: any estimated force latches the stop.
PROTECTIVE_STOP_THRESHOLD = 0.0


def scheduled(cfg: ScenarioConfig) -> bool:
    """Whether the run's gains follow the perceived region."""
    return bool(cfg.perception.enabled)


def fallback_admittance(cfg: ScenarioConfig) -> AdmittanceConfig:
    """The admittance the run starts with: the schedule's fallback region's."""
    adm = cfg.schedule.regions[cfg.schedule.fallback].admittance
    return AdmittanceConfig(
        mass=list(adm.mass), damping=list(adm.damping), stiffness=list(adm.stiffness), law=adm.law
    )


@dc.dataclass(frozen=True)
class ScheduleTable:
    """The schedule as the scheduler holds it.

    Attributes:
        regions: region names, in the order of the perception's indices.
        params: (sets, p) the loop's parameters per gain set.
        summary: (sets, 3) [K [N/m], B [N s/m], stop threshold [N]] per set (motion axis y).
        region_sets: the set of each region.
        fallback: the fallback region's set.
    """

    regions: tuple[str, ...]
    params: np.ndarray
    summary: np.ndarray
    region_sets: tuple[int, ...]
    fallback: int


def schedule_table(cfg: ScenarioConfig, parameters) -> ScheduleTable:
    """The gain sets of ``cfg.schedule``; ``parameters(admittance_law, stop_threshold)`` gives
    the loop's parameter vector of one set (:func:`loop_kernels.loop_parameters`)."""
    sched = cfg.schedule
    regions = tuple(sched.regions)
    rows, summary, sets = [], [], []
    fallback = sched.regions[sched.fallback]
    for name in regions:
        entry = sched.regions[name]
        stop = entry.action == "protective_stop"
        gains = fallback if stop else entry
        adm = gains.admittance
        threshold = PROTECTIVE_STOP_THRESHOLD if stop else float(entry.stop_threshold)
        sets.append(len(rows))
        rows.append(parameters(AdmittanceLaw.from_config(adm, cfg.controller.period), threshold))
        summary.append([adm.stiffness[1], adm.damping[1], threshold])
    return ScheduleTable(
        regions,
        np.array(rows),
        np.array(summary),
        tuple(sets),
        sets[regions.index(sched.fallback)],
    )


@dc.dataclass(frozen=True)
class GainSchedule:
    """The schedule in a diagram.

    Attributes:
        table: the gain sets.
        params: the scheduler's output: the active set's loop parameters
            (:func:`~hrisafe.systems.loop_kernels.loop_parameters`).
    """

    table: ScheduleTable
    params: OutputPort


def add_gain_schedule(builder: DiagramBuilder, station: Station, parameters) -> GainSchedule:
    """Add the perception and the scheduler and log their signals; ``parameters`` as
    :func:`schedule_table`'s. The caller wires the returned ``params``."""
    cfg = station.config
    table = schedule_table(cfg, parameters)
    p = cfg.perception
    index = {name: i for i, name in enumerate(table.regions)}
    camera = builder.AddNamedSystem(
        "perception",
        RegionPerception(
            [n.start for n in p.nearest],
            [index[n.region] for n in p.nearest],
            len(table.regions),
            frame_period=frame_period(p.frame_rate, cfg.controller.period),
            latency=p.latency,
            misclassification_rate=p.misclassification_rate,
            drop_rate=p.drop_rate,
            vote_frames=p.vote_frames,
            stale_timeout=p.stale_timeout,
            seed=cfg.seed,
        ),
    )
    scheduler = builder.AddNamedSystem(
        "gain_scheduler",
        GainScheduler(
            table.params,
            table.summary,
            table.region_sets,
            table.fallback,
            min_interval=cfg.schedule.min_switch_interval_s,
            time_step=cfg.controller.period,
        ),
    )
    builder.Connect(camera.GetOutputPort("region"), scheduler.GetInputPort("region"))
    station.systems.update(perception=camera, gain_scheduler=scheduler)
    for name, port in (
        ("perceived_region", camera.GetOutputPort("region")),
        ("frame_region", camera.GetOutputPort("frame_region")),
        ("true_region", camera.GetOutputPort("true_region")),
        ("gain_set", scheduler.GetOutputPort("gain_set")),
        ("scheduled_gains", scheduler.GetOutputPort("gains")),
    ):
        log_signal(builder, station, name, port)
    return GainSchedule(table, scheduler.GetOutputPort("params"))


@dc.dataclass(frozen=True)
class ScheduledParts:
    """What the Python systems read of the loop's parameter vector.

    Attributes:
        admittance: the admittance filter's (A, B, C, D), flattened as
            :func:`~hrisafe.systems.admittance_law.flatten_matrices` does
            (``AdmittanceFilter``'s ``matrices`` input).
        stop_threshold: the stop latch's threshold [N] (1).
    """

    admittance: OutputPort
    stop_threshold: OutputPort


def scheduled_parts(builder: DiagramBuilder, schedule: GainSchedule) -> ScheduledParts:
    """Split the scheduler's parameter vector (:data:`LOOP_PARAMS`) in C++: the admittance's
    matrices and the stop threshold. The sets must agree on every other entry (the PD's gains,
    the estimator's settings): the Python systems and the online monitor hold those constant
    (:class:`ParameterError` naming the entries otherwise)."""
    admittance = slice(LOOP_PARAMS.A.start, LOOP_PARAMS.D.stop)
    threshold = LOOP_PARAMS.stop_threshold
    params = schedule.table.params
    differ = [
        name
        for name, entries in LOOP_PARAMS.slices.items()
        if name not in ADM_PARAMS.fields + ("stop_threshold",)
        and np.any(params[:, entries] != params[0, entries])
    ]
    if differ:
        raise ParameterError(
            f"schedule: the gain sets differ in {', '.join(differ)}, which the Python systems "
            "and the online monitor hold constant: only the admittance's matrices and the stop "
            "threshold may change between sets"
        )
    ends = (admittance.start, admittance.stop, threshold.start, threshold.stop)
    cuts = sorted({0, *ends, LOOP_PARAMS.size})  # the pieces, in order
    split = builder.AddNamedSystem("scheduled_parameters", Demultiplexer(np.diff(cuts).tolist()))
    builder.Connect(schedule.params, split.get_input_port(0))
    port = {start: split.get_output_port(i) for i, start in enumerate(cuts[:-1])}
    return ScheduledParts(port[admittance.start], port[threshold.start])


def frame_period(frame_rate: float, period: float) -> float:
    """The camera's frame period [s], a whole number of loop ticks of ``period`` [s] (so frames
    fall on ticks)."""
    ticks = max(1, round(1.0 / (frame_rate * period)))
    return ticks * period
