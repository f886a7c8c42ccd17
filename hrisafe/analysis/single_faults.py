"""Fault lists: named single faults of a design's protections, as config overrides.

A fault list is a strict YAML file beside the uncertainty sets (built-in ``single_faults``; its
format: docs/configuration.md, "Fault lists"). Each entry has a ``name`` (a word, unique in the
list), a one-line ``description``, the overrides that make it (``set``: config values, as
``--set`` gives them; ``scale``: factors of the config's own values), when it starts (``start``:
``run``, from the run's first tick, before any contact (a push may press the tool on the region
before the arm moves), the default; or ``contact``, when the planned path reaches the face) and
``disables``: the protective layers it takes away, from :data:`LAYERS` (``compliance``: the
admittance yielding to the estimated force; ``stop``: the force stop; ``force_cap``: the cap on
the Cartesian force the PD may command; ``speed``: the speed supervision latching the stop
from the joint encoders).
``faults.start_time`` is the campaign's (:meth:`Fault.start_time`), never an entry's.
"""

from __future__ import annotations

import dataclasses as dc
import math
import re
from importlib import resources
from pathlib import Path

import numpy as np

from hrisafe.config import ScenarioConfig, apply_layer, load_named_yaml, yaml_file_data
from hrisafe.config.layers import ConfigLayer
from hrisafe.diagrams.ik import flange_pose
from hrisafe.errors import ConfigError, HrisafeError, ParameterError, UnknownNameError
from hrisafe.models.gen3 import HOME_Q, TOOL_TIP_OFFSET, TOOL_TIP_RADIUS
from hrisafe.models.gen3.links import TOOL

#: The protective layers a design names (the ``design`` record's layer names).
LAYERS = ("compliance", "stop", "force_cap", "speed")
#: Layer -> the run checks (by what they check, after ``run <name>: ``) a fault that disables
#: it fails by design: with the stop taken away the true force passes the threshold unstopped.
#: Every other run check a fault run fails counts against the design.
EXPECTED_FAILURES = {"stop": ("no missed stop",)}
#: When a fault begins (:meth:`Fault.start_time`).
STARTS = ("run", "contact")
#: The built-in fault list ``verify`` runs.
DEFAULT_FAULT_LIST = "single_faults"
_TOP_KEYS = {"name", "description", "faults"}
_ENTRY_KEYS = {"name", "description", "set", "scale", "start", "disables"}
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")


def split_failed_checks(failed: str | None) -> list[str]:
    """A run's failed checks, one per item, from campaign.csv's ``failed_checks`` (the checks'
    ``what``, each beginning ``run <name>: ``, joined with ``; ``)."""
    return [part for part in re.split(r"; (?=run )", failed or "") if part]


def unexpected_failures(failed: str | None, disables) -> list[str]:
    """The failed run checks of a fault run that the fault's ``disables`` do not explain
    (:data:`EXPECTED_FAILURES`): each one fails the single-fault check."""
    excused = [what for layer in disables for what in EXPECTED_FAILURES.get(layer, ())]
    return [
        c
        for c in split_failed_checks(failed)
        if not any(c.partition(": ")[2].startswith(what) for what in excused)
    ]


@dc.dataclass(frozen=True)
class Fault:
    """One named single fault (module docstring)."""

    name: str
    description: str
    values: dict  # dotted key -> value (the ``set`` overrides)
    scale: dict  # dotted key -> factor of the config's own value (the ``scale`` overrides)
    disables: tuple[str, ...]
    start: str = "run"

    def overrides(self, cfg: ScenarioConfig) -> dict:
        """The dotted ``key: value`` pairs this fault sets on ``cfg`` (scales resolved)."""
        out = dict(self.values)
        for key, factor in self.scale.items():
            current = _get(cfg, key)
            if isinstance(current, list):
                out[key] = [float(factor) * float(v) for v in current]
            else:
                out[key] = float(factor) * float(current)
        return out

    def start_time(self, cfg: ScenarioConfig) -> float:
        """When this fault begins in ``cfg`` [s]: 0 (``run``), or (``contact``) the time the
        planned path meets the region's face (for a region met by the tool, when it is met;
        otherwise 0)."""
        if self.start == "run" or cfg.human.mode == "none" or cfg.human.link != TOOL:
            return 0.0
        arrival = path_arrival(cfg)
        return 0.0 if arrival is None else float(cfg.trajectory.start_time) + arrival

    def apply(self, cfg: ScenarioConfig, where: str = "fault list") -> ScenarioConfig:
        """``cfg`` with this fault: its overrides, and ``faults.start_time`` when it injects
        a ``faults`` fault (so a fault that changes nothing leaves ``cfg`` as it was),
        validated."""
        values = self.overrides(cfg)
        if any(key.startswith("faults.") for key in values):
            values["faults.start_time"] = self.start_time(cfg)
        data: dict = {}
        for key, value in values.items():
            node = data
            *head, last = key.split(".")
            for part in head:
                node = node.setdefault(part, {})
            node[last] = value
        layer = ConfigLayer(source=f"{where}: fault {self.name!r}", data=data)
        out = apply_layer(cfg, layer)
        try:
            return out.validate()
        except HrisafeError as err:
            raise err.at(layer.source) from None


@dc.dataclass(frozen=True)
class FaultList:
    """A parsed fault list (module docstring)."""

    name: str
    description: str
    faults: tuple[Fault, ...]

    def names(self) -> list[str]:
        return [f.name for f in self.faults]


def path_arrival(cfg: ScenarioConfig) -> float | None:
    """Time after the motion's start [s] at which the planned path brings the tool tip's
    sphere to the region's face point (the straight line at ``trajectory.speed``, the tool held
    at the home orientation, as the station holds it); None if the path never reaches it."""
    start = np.asarray(cfg.trajectory.start, dtype=float)
    goal = np.asarray(cfg.trajectory.goal, dtype=float)
    length = float(np.linalg.norm(goal - start))
    if length < 1e-9:
        return None
    u = (goal - start) / length
    R_home = flange_pose(HOME_Q, cfg.actuator)[1]
    tip = start + R_home @ np.array([0.0, 0.0, TOOL_TIP_OFFSET])
    face = np.add(cfg.human.position, cfg.human.contact_offset)
    gap = float((face - tip) @ u) - TOOL_TIP_RADIUS  # [m] along the path
    if gap <= 0.0 or gap > length:
        return None
    return gap / float(cfg.trajectory.speed)


def fault_list_dir() -> Path:
    """Folder of the built-in fault lists (package data, beside the uncertainty sets)."""
    return Path(str(resources.files("hrisafe").joinpath("uncertainty")))


def is_fault_list(path: Path) -> bool:
    """Whether the YAML file at ``path`` is a fault list (its top level has ``faults``)."""
    try:
        data = yaml_file_data(path, what="fault list")
    except HrisafeError:
        return False
    return isinstance(data, dict) and "faults" in data


def builtin_fault_lists() -> list[str]:
    """Names of the built-in fault lists, sorted."""
    return sorted(p.stem for p in fault_list_dir().glob("*.yaml") if is_fault_list(p))


def load_fault_list(name_or_path: str | Path, base: ScenarioConfig | None = None) -> FaultList:
    """A built-in fault list by name, or a YAML file; every entry checked against ``base``
    (default config, with a clamped person so that every key applies).

    Raises:
        UnknownNameError: an unknown built-in name, key, layer or start.
        ConfigError, ParameterError: a malformed entry or a value its key refuses; the message
            names the file and the entry.
    """
    return load_named_yaml(
        name_or_path,
        what="fault list",
        folder=fault_list_dir(),
        names=builtin_fault_lists(),
        parse=lambda data, where: parse_fault_list(data, base or ScenarioConfig(), where=where),
    )


def parse_fault_list(data, base: ScenarioConfig, where: str = "fault list") -> FaultList:
    """Build a :class:`FaultList` from a mapping; every entry checked (module docstring)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where} must hold a mapping with 'faults'")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise UnknownNameError(f"key of {where}", sorted(unknown)[0], _TOP_KEYS)
    raw = data.get("faults")
    if not isinstance(raw, list) or not raw:
        raise ConfigError(f"{where}: 'faults' must be a list of entries; got {raw!r:.60}")
    clamped = dc.replace(base, human=dc.replace(base.human, mode="clamping"))
    faults = []
    for i, entry in enumerate(raw):
        fault = _entry(entry, i)
        if fault.name in {f.name for f in faults}:
            raise ConfigError(f"faults[{i}]: the name {fault.name!r} is used twice")
        fault.apply(clamped)  # every key and value checked now, not mid-campaign
        faults.append(fault)
    return FaultList(
        str(data.get("name", Path(where).stem)), str(data.get("description", "")), tuple(faults)
    )


def _entry(entry, i: int) -> Fault:
    at = f"faults[{i}]"
    if not isinstance(entry, dict):
        raise ConfigError(f"{at} must be a mapping with name, description, set or scale")
    unknown = set(entry) - _ENTRY_KEYS
    if unknown:
        raise UnknownNameError(f"key of {at}", sorted(unknown)[0], _ENTRY_KEYS)
    name = entry.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        raise ConfigError(f"{at}.name must be a word (letters, digits, _ . + -); got {name!r}")
    at = f"faults[{i}] ({name})"
    description = entry.get("description")
    if not isinstance(description, str) or not description.strip():
        raise ConfigError(f"{at}.description must be a line of text; got {description!r}")
    values = _mapping(entry.get("set"), f"{at}.set")
    scale = _mapping(entry.get("scale"), f"{at}.scale")
    if not values and not scale:
        raise ConfigError(f"{at} must give 'set' or 'scale' (the overrides that make it)")
    for key in (*values, *scale):
        if key == "faults.start_time":
            raise ConfigError(
                f"{at}: faults.start_time is set by the campaign (before the contact); give "
                f"'start: {' | '.join(STARTS)}' instead",
                key=key,
            )
    both = set(values) & set(scale)
    if both:
        raise ConfigError(f"{at}: {sorted(both)[0]} is both set and scaled")
    for key, factor in scale.items():
        if isinstance(factor, bool) or not isinstance(factor, int | float):
            raise ParameterError(f"{at}.scale.{key} must be a number; got {factor!r}", key=key)
        if not (math.isfinite(factor) and factor > 0.0):
            raise ParameterError(f"{at}.scale.{key} must be > 0; got {factor!r}", key=key)
    start = entry.get("start", "run")
    if start not in STARTS:
        raise UnknownNameError(f"start of {at}", str(start), STARTS)
    disables = entry.get("disables")
    if not isinstance(disables, list):
        raise ConfigError(
            f"{at}.disables must be a list of layers ({', '.join(LAYERS)}; [] for none); "
            f"got {disables!r}"
        )
    for layer in disables:
        if layer not in LAYERS:
            raise UnknownNameError(f"layer in {at}.disables", str(layer), LAYERS)
    return Fault(name, description.strip(), values, scale, tuple(disables), start)


def _mapping(value, at: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(f"{at} must map dotted config keys to values; got {value!r:.60}")
    return {str(k): v for k, v in value.items()}


def _get(cfg, key: str):
    node = cfg
    for part in key.split("."):
        names = [f.name for f in dc.fields(node)] if dc.is_dataclass(node) else []
        if part not in names:
            raise UnknownNameError(f"config key in {key!r}", part, names, key=key)
        node = getattr(node, part)
    if isinstance(node, bool) or not isinstance(node, int | float | list):
        raise ConfigError(f"{key} is not a number a fault can scale; got {node!r}", key=key)
    return node
