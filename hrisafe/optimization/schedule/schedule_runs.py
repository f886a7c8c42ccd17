"""The runs a gain schedule is confirmed with: each region's contact scenarios, gains from a camera.

For each designed region r the schedule folder holds ``regions/<r>/scheduled/<scenario>.yaml``
(``clamping``, ``collision``): the scenario as the region's own confirmation runs it
(:func:`runs.scenario_config`: the body region r, placed as its design assumed, the
disturbance push), with the loop's gains taken from the whole schedule through the perception
(``perception.enabled``, the truth "r is nearest" for the whole run, the camera's defaults).
``hrisafe verify SCHEDULE_DIR`` runs them over an uncertainty set whose keys may include the
perception's (``schedule_perception``: misclassification, latency, lost frames), so a frame
naming a region with a higher stop threshold than r's shows up as a violation of r's limit.
"""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path

from hrisafe.config import dump_scenario, load_scenario
from hrisafe.errors import ConfigError
from hrisafe.io import write_text
from hrisafe.models.perception import (
    GainScheduleConfig,
    NearestRegion,
    ScheduledAdmittance,
    ScheduledGains,
)
from hrisafe.optimization.confirmation.runs import scenario_config
from hrisafe.optimization.schedule.schedule import GainSchedule

#: Contact scenarios of a schedule's campaign, and the limit each is judged against.
SCHEDULED_SCENARIOS = {"clamping": "clamping", "collision": "collision"}
#: Folder of a region's scheduled scenarios, inside ``regions/<region>/``.
SCHEDULED_DIR = "scheduled"


def schedule_section(record: dict) -> GainScheduleConfig:
    """The ``schedule`` scenario section of a schedule record (what schedule.yaml holds)."""
    regions = {}
    for e in record["regions"]:
        if e["action"] != "own_gains":
            regions[e["region"]] = ScheduledGains(action=e["action"])
            continue
        g = e["gains"]
        adm = ScheduledAdmittance(
            mass=list(g["mass"]),
            damping=list(g["damping"]),
            stiffness=list(g["stiffness"]),
            law=e["law"],
        )
        regions[e["region"]] = ScheduledGains("own_gains", adm, e["stop_threshold_N"])
    return GainScheduleConfig(
        table=record["table"],
        speed=record["speed_m_s"],
        fallback=record["conservative"]["region"],
        min_switch_interval_s=record["min_switch_interval_s"],
        regions=regions,
    )


def scheduled_configs(schedule: GainSchedule, record: dict) -> dict[str, dict]:
    """region -> scenario -> the scheduled scenario config (module docstring)."""
    if record["min_switch_interval_s"] is None or record["conservative"]["region"] is None:
        return {}  # no certified switching or no fallback: nothing to run with the schedule
    section = schedule_section(record)
    out: dict[str, dict] = {}
    for entry in schedule.designed:
        out[entry.region] = {}
        for name in SCHEDULED_SCENARIOS:
            cfg = scenario_config(entry.design, name)
            perception = dc.replace(
                cfg.perception, enabled=True, nearest=[NearestRegion(0.0, entry.region)]
            )
            cfg = dc.replace(
                cfg, name=f"{entry.region}-{name}", perception=perception, schedule=section
            )
            out[entry.region][name] = cfg.validate()
    return out


def write_scheduled_configs(folder: Path, configs: dict[str, dict]) -> None:
    """``regions/<region>/scheduled/<scenario>.yaml`` for every scheduled config."""
    for region, by_name in configs.items():
        for name, cfg in by_name.items():
            path = Path(folder) / "regions" / region / SCHEDULED_DIR / f"{name}.yaml"
            write_text(path, dump_scenario(cfg))


@dc.dataclass(frozen=True)
class ScheduledRun:
    """One scheduled scenario of a schedule folder, with the limit it is judged against."""

    name: str  # <region>-<scenario>
    region: str
    scenario: str
    config: object  # ScenarioConfig
    limit: float  # [N] the region's limit for this contact kind


def load_scheduled_runs(folder: Path, record: dict) -> list[ScheduledRun]:
    """Every scheduled scenario of a schedule folder (ConfigError when there is none)."""
    runs = []
    for entry in record["regions"]:
        if entry.get("design_dir") is None:
            continue
        for name, kind in SCHEDULED_SCENARIOS.items():
            path = Path(folder) / entry["design_dir"] / SCHEDULED_DIR / f"{name}.yaml"
            if not path.is_file():
                continue
            cfg = load_scenario(path)
            limit = float(entry["force_limits_N"][kind])
            runs.append(ScheduledRun(cfg.name, entry["region"], name, cfg, limit))
    if not runs:
        raise ConfigError(
            f"SCHEDULE_DIR {str(folder)!r} has no scheduled scenarios "
            f"(regions/<region>/{SCHEDULED_DIR}/*.yaml); re-run hrisafe optimize --schedule"
        )
    return runs
