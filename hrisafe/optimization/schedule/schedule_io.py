"""The schedule folder: ``schedule.json``, ``schedule.yaml`` and one design folder per region.

* ``schedule.json``: the record (:func:`schedule_record`): the request, one entry per region
  (gains, stop threshold, limits, predicted peaks, certificates and verdict, or the reason it
  has no design and its fallback), the conservative gains, the switching certificate and the
  schedule's verdict (:func:`hrisafe.analysis.assessment.assess`);
* ``schedule.yaml``: the scenario section ``schedule`` (``hrisafe simulate region_switch
  --config schedule.yaml``), what a controller switching the gains needs, per region: the admittance
  (M, B, K, law) and stop threshold, or ``protective_stop``; the fallback region and the
  smallest time between two gain changes (the dwell time the certificate needs);
* ``regions/<region>/``: each designed region's design folder (design.json, design.yaml), which
  ``hrisafe simulate --config``, ``hrisafe verify`` and ``hrisafe export`` read, and its
  ``scheduled/<scenario>.yaml``, the runs of the schedule's campaign
  (:mod:`hrisafe.optimization.schedule.schedule_runs`).
"""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path

from pydrake.common.yaml import yaml_dump

from hrisafe.analysis.assessment import assess
from hrisafe.errors import ConfigError
from hrisafe.io import write_json, write_text
from hrisafe.optimization.design import design_io
from hrisafe.optimization.schedule.schedule import GainSchedule, ScheduleEntry
from hrisafe.optimization.schedule.schedule_runs import scheduled_configs, write_scheduled_configs
from hrisafe.provenance import versions

#: What identifies a schedule record (``kind``).
SCHEDULE_KIND = "schedule"
#: Keys of schedule.json.
SCHEDULE_KEYS = (
    "kind",
    "table",
    "speed_m_s",
    "law",
    "force_limit_N",
    "regions",
    "conservative",
    "switching",
    "min_switch_interval_s",
    "versions",
)
SCHEDULE_YAML_HEADER = (
    "# hrisafe optimize --schedule: admittance gains per body region "
    "(hrisafe.optimization.schedule.schedule).\n"
    "# Use with: hrisafe simulate region_switch --config schedule.yaml\n"
    "# regions.<name>: the gains while that region is nearest the tool; protective_stop: no\n"
    "# contact admitted (hold). fallback: the region whose gains serve while the perception is\n"
    "# uncertain or stale. min_switch_interval_s: keep each gain set at least this long (the\n"
    "# switching certificate's dwell time; 0: arbitrary switching is certified).\n"
)


def entry_record(entry: ScheduleEntry) -> dict:
    """One region of schedule.json."""
    out = {
        "region": entry.region,
        "status": entry.status,
        "reason": entry.reason,
        "action": entry.action,
        "design_dir": None,
    }
    if not entry.designed:
        return out
    d, rec = entry.design, entry.record
    return {
        **out,
        "design_dir": f"regions/{entry.region}",
        "gains": rec["gains"],
        "law": d.law,
        "stop_threshold_N": d.stop_threshold,
        "force_limits_N": rec["force_limits_N"],
        "predicted": rec["predicted"],
        "spectral_radius": rec["spectral_radius"],
        "certificates": rec["certificates"],
        "assessment": rec["assessment"],
        "record": rec,
    }


def schedule_record(schedule: GainSchedule) -> dict:
    """The schedule.json object, with its ``assessment``."""
    sw = schedule.switching
    c = schedule.conservative
    record = {
        "kind": SCHEDULE_KIND,
        "table": schedule.table,
        "speed_m_s": schedule.speed,
        "law": schedule.law,
        "force_limit_N": schedule.force_limit,
        "regions": [entry_record(e) for e in schedule.entries],
        "conservative": {
            "region": c.region,
            "safe_for_all": c.safe_for_all,
            "why": c.why,
            "checks": [{**dc.asdict(x), "margin": x.margin} for x in c.checks],
        },
        "switching": None if sw is None else sw.to_dict(),
        "min_switch_interval_s": None if sw is None else sw.dwell_time_s,
        "versions": versions(),
    }
    record["assessment"] = assess(record).to_dict()
    return record


def schedule_yaml(record: dict) -> str:
    """schedule.yaml: the runtime schedule of :data:`SCHEDULE_YAML_HEADER`."""
    regions = {}
    for e in record["regions"]:
        if e["action"] != "own_gains":
            regions[e["region"]] = {"action": e["action"]}
            continue
        regions[e["region"]] = {
            "action": e["action"],
            "admittance": {
                "mass": e["gains"]["mass"],
                "damping": e["gains"]["damping"],
                "stiffness": e["gains"]["stiffness"],
                "law": e["law"],
            },
            "stop_threshold": e["stop_threshold_N"],
        }
    body = {
        "table": record["table"],
        "speed": record["speed_m_s"],
        "fallback": record["conservative"]["region"],
        "min_switch_interval_s": record["min_switch_interval_s"],
        "regions": regions,
    }
    return SCHEDULE_YAML_HEADER + yaml_dump({"schedule": body})


def write_schedule_files(folder: Path, schedule: GainSchedule) -> str:
    """Write schedule.json, schedule.yaml and ``regions/<region>/`` into ``folder``.

    Returns:
        The schedule.json text.
    """
    folder = Path(folder)
    record = schedule_record(schedule)
    for entry in schedule.designed:
        design_io.write_design_files(folder / "regions" / entry.region, entry.design, entry.record)
    write_scheduled_configs(folder, scheduled_configs(schedule, record))
    write_text(folder / "schedule.yaml", schedule_yaml(record))
    write_json(folder / "schedule.json", record)
    return (folder / "schedule.json").read_text(encoding="utf-8")


def is_schedule_folder(path) -> bool:
    """Whether ``path`` is a folder holding a schedule.json."""
    return (Path(path) / "schedule.json").is_file()


def schedule_yaml_hash(path, what: str = "SCHEDULE_DIR") -> str:
    """sha256 of the folder's schedule.yaml: the schedule a campaign of it ran, as a design
    folder's design.yaml is the design's (:func:`hrisafe.analysis.campaign_checks.design_check`)."""
    yaml_path = Path(path) / "schedule.yaml"
    if not yaml_path.is_file():
        raise ConfigError(f"{what}: {str(yaml_path)!r} is missing")
    return design_io.sha256_text(yaml_path.read_text(encoding="utf-8"))


def load_schedule(path, what: str = "SCHEDULE_DIR") -> dict:
    """schedule.json of a schedule folder, checked (ConfigError naming the file and problem)."""
    json_path = Path(path) / "schedule.json"
    record = design_io.read_json(json_path, what)
    design_io.require_keys(record, SCHEDULE_KEYS, json_path, what)
    if record["kind"] != SCHEDULE_KIND:
        raise ConfigError(
            f"{what}: {str(json_path)!r} kind must be {SCHEDULE_KIND!r}; got {record['kind']!r}"
        )
    if not isinstance(record["regions"], list) or not record["regions"]:
        raise ConfigError(f"{what}: {str(json_path)!r} 'regions' must be a non-empty list")
    return record
