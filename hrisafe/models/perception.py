"""What a camera tells the loop about the person, and the gains scheduled on it (thesis 7.2).

Pure data, two sections of a scenario:

* ``perception`` (:class:`PerceptionConfig`): the world's truth (which body region is nearest
  the tool, a timeline) and how a camera and classifier report it: frame rate, latency,
  misclassification and frame-drop rates, how many agreeing frames make it certain, and when
  its report is stale. Applied by :mod:`hrisafe.systems.region_perception`.
* ``schedule`` (:class:`GainScheduleConfig`): the gains per region (the ``schedule.yaml`` of
  ``hrisafe optimize --schedule``, loadable with ``--config``), the fallback region for an
  uncertain or stale report, and the shortest time between two gain changes. Applied by
  :mod:`hrisafe.systems.gain_scheduler`.
"""

import dataclasses as dc

from hrisafe.defaults import ADMITTANCE_LAWS
from hrisafe.errors import (
    ConfigError,
    UnknownNameError,
    require_choice,
    require_in_range,
    require_integer,
    require_positive,
    require_vector,
)
from hrisafe.models.body_regions import canonical_name

#: Actions of a scheduled region: its own gains, or a protective stop (no contact admitted).
SCHEDULE_ACTIONS = ("own_gains", "protective_stop")
#: Largest agreeing-frame count a classifier may ask for.
MAX_VOTE_FRAMES = 30


@dc.dataclass
class NearestRegion:
    """From ``start`` [s] on, ``region`` is the body region nearest the tool (the truth)."""

    start: float = 0.0  # [s]
    region: str = "chest"


@dc.dataclass
class PerceptionConfig:
    """A simulated camera naming the region nearest the tool (off unless ``enabled``).

    Each frame (every 1 / ``frame_rate`` s) reports the true region of ``latency`` s earlier, or,
    with probability ``misclassification_rate``, another region of the schedule drawn uniformly;
    a frame is lost with probability ``drop_rate``. The report is certain when the last
    ``vote_frames`` frames agree; otherwise uncertain. It is stale when no frame arrived for
    ``stale_timeout`` s. Uncertain or stale: the schedule's fallback gains.
    """

    enabled: bool = False
    nearest: list[NearestRegion] = dc.field(default_factory=list)  # the truth, by start time
    frame_rate: float = 30.0  # [Hz] camera frames
    latency: float = 0.1  # [s] exposure to classification
    misclassification_rate: float = 0.0  # [-] probability that a frame names a wrong region
    drop_rate: float = 0.0  # [-] probability that a frame is lost
    vote_frames: int = 3  # [frames] agreeing frames for a certain report
    stale_timeout: float = 0.2  # [s] no frame for this long: the report is stale

    def validate(self, key: str = "perception") -> None:
        require_positive(f"{key}.frame_rate [Hz]", self.frame_rate)
        require_in_range(f"{key}.frame_rate [Hz]", self.frame_rate, lower=0.0, upper=1000.0)
        require_positive(f"{key}.latency [s]", self.latency, allow_zero=True)
        require_in_range(
            f"{key}.misclassification_rate", self.misclassification_rate, lower=0.0, upper=1.0
        )
        require_in_range(f"{key}.drop_rate", self.drop_rate, lower=0.0, upper=1.0)
        require_integer(f"{key}.vote_frames", self.vote_frames, lower=1, upper=MAX_VOTE_FRAMES)
        require_positive(f"{key}.stale_timeout [s]", self.stale_timeout)
        if self.enabled and not self.nearest:
            raise ConfigError(f"{key}.nearest must name at least one region when enabled")
        last = -1.0
        for i, entry in enumerate(self.nearest):
            require_positive(f"{key}.nearest[{i}].start [s]", entry.start, allow_zero=True)
            if entry.start <= last:
                raise ConfigError(
                    f"{key}.nearest[{i}].start must be later than the one before ({last:g} s); "
                    f"got {entry.start:g}"
                )
            last = entry.start


@dc.dataclass
class ScheduledAdmittance:
    """The admittance of one scheduled region (per axis x, y, z)."""

    mass: list[float] = dc.field(default_factory=lambda: [2.0] * 3)  # [kg]
    damping: list[float] = dc.field(default_factory=lambda: [25.0] * 3)  # [N s/m]
    stiffness: list[float] = dc.field(default_factory=lambda: [150.0] * 3)  # [N/m]
    law: str = "thesis"


@dc.dataclass
class ScheduledGains:
    """One region of a gain schedule: its admittance and stop threshold, or a protective stop."""

    action: str = "own_gains"  # own_gains | protective_stop
    admittance: ScheduledAdmittance | None = None
    stop_threshold: float | None = None  # [N]


@dc.dataclass
class GainScheduleConfig:
    """Gains per body region (``hrisafe optimize --schedule``'s ``schedule.yaml``)."""

    table: str = "iso_ts_15066"
    speed: float | None = None  # [m/s] the task speed the schedule was designed for
    fallback: str | None = None  # region whose gains serve an uncertain or stale report
    min_switch_interval_s: float | None = 0.0  # [s] shortest time between gain changes
    regions: dict[str, ScheduledGains] = dc.field(default_factory=dict)

    def validate(self, key: str = "schedule") -> None:
        if self.speed is not None:
            require_positive(f"{key}.speed [m/s]", self.speed)
        if self.min_switch_interval_s is not None:
            require_positive(
                f"{key}.min_switch_interval_s [s]", self.min_switch_interval_s, allow_zero=True
            )
        if not self.regions:
            return
        for name, gains in self.regions.items():
            where = f"{key}.regions.{name}"
            try:
                canonical_name(name, self.table)
            except UnknownNameError as err:
                err.key = where
                raise
            require_choice(f"{where}.action", gains.action, SCHEDULE_ACTIONS)
            if gains.action == "own_gains":
                _check_gains(where, gains)
        if self.fallback is None or self.fallback not in self.regions:
            raise ConfigError(
                f"{key}.fallback must be one of the scheduled regions "
                f"({', '.join(self.regions)}); got {self.fallback!r}"
            )
        if self.regions[self.fallback].action != "own_gains":
            raise ConfigError(f"{key}.fallback {self.fallback!r} must have its own gains")
        _check_one_law(key, self.regions)
        if self.min_switch_interval_s is None:
            raise ConfigError(
                f"{key}.min_switch_interval_s is null: the schedule's switching is not certified"
            )


def _check_gains(where: str, gains: ScheduledGains) -> None:
    adm = gains.admittance
    if adm is None:
        raise ConfigError(f"{where}.admittance must give mass, damping, stiffness and law")
    for name in ("mass", "damping", "stiffness"):
        values = require_vector(f"{where}.admittance.{name}", getattr(adm, name), 3)
        for i, v in enumerate(values):
            require_positive(f"{where}.admittance.{name}[{i}]", v, allow_zero=name != "mass")
    require_choice(f"{where}.admittance.law", adm.law, ADMITTANCE_LAWS)
    if gains.stop_threshold is None:
        raise ConfigError(f"{where}.stop_threshold must be a force [N]; got null")
    require_positive(f"{where}.stop_threshold [N]", gains.stop_threshold)


def _check_one_law(key: str, regions: dict[str, ScheduledGains]) -> None:
    """Every set runs one admittance law: the filter's state is p under ``thesis`` and the offset
    p - p_d under ``tracking``, so a switch between them would make the reference jump."""
    laws = {n: g.admittance.law for n, g in regions.items() if g.action == "own_gains"}
    if len(set(laws.values())) > 1:
        named = ", ".join(f"{n}: {law}" for n, law in laws.items())
        raise ConfigError(
            f"{key}.regions: every region's admittance.law must be the same (the filter's state "
            f"means p under 'thesis', p - p_d under 'tracking'); got {named}"
        )


def check_perception(perception: PerceptionConfig, schedule: GainScheduleConfig) -> None:
    """With ``perception.enabled``: a schedule, and every true nearest region in it."""
    if not perception.enabled:
        return
    if not schedule.regions:
        raise ConfigError(
            "perception.enabled needs a schedule (schedule.regions is empty): load one with "
            "--config SCHEDULE_DIR/schedule.yaml (hrisafe optimize --schedule)"
        )
    for i, entry in enumerate(perception.nearest):
        name = canonical_name(entry.region, schedule.table)
        if name not in schedule.regions:
            raise ConfigError(
                f"perception.nearest[{i}].region {entry.region!r} is not in the schedule "
                f"({', '.join(schedule.regions)})"
            )
        entry.region = name
