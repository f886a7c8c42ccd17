"""Sweep grids: ``KEY=VALUES`` parsing, the Cartesian product, and one validated config per point.

Grid syntax (command line, ``--grid KEY=VALUES``): VALUES is a list separated by commas or
semicolons *outside brackets*; each item is a YAML value, as ``--set`` parses it, so a bracketed
item is one vector value and a scalar given for a 3-vector key is repeated on every axis (as
:mod:`hrisafe.config` does)::

    --grid admittance.stiffness=50,150,300,750,3000        # five points, each [K, K, K]
    --grid 'admittance.stiffness=[50,50,300];[150,150,600]'  # two vector points
    --grid 'admittance.stiffness=[50,50,300],[150,150,600]'  # the same two points
    --grid admittance.law=thesis,tracking

A number in exponent notation (``1e3``) is read as a number, not as the string YAML 1.1 makes
of it. In Python, pass ``{"admittance.stiffness": [50, 150], "admittance.damping": [25, 250]}``
(values are Python objects, vectors as lists) or the same ``KEY=VALUES`` strings. Every point is
resolved into a validated :class:`~hrisafe.config.ScenarioConfig` before anything runs, so a bad
key or value anywhere raises an error naming the point.
"""

from __future__ import annotations

import dataclasses as dc
import hashlib
import itertools
import json
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from pydrake.common.yaml import yaml_load

from hrisafe.analysis.batch.tables import cell_text, plain
from hrisafe.config import ScenarioConfig, dump_scenario, load_scenario
from hrisafe.errors import ConfigError, HrisafeError, ParameterError

_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+$")

#: A grid: ``{key: [(value, text handed to load_scenario), ...]}``, keys in grid order.
Grid = dict[str, list[tuple[Any, str]]]


def parse_grid_spec(spec: str) -> tuple[str, list[tuple[Any, str]]]:
    """Parse one ``KEY=VALUES`` grid argument.

    Args:
        spec: ``"dotted.key=v1,v2,..."``; items separated by ``,`` or ``;`` outside brackets,
            each a YAML value (``[50,50,300]`` is one vector value).

    Returns:
        ``(key, [(value, text), ...])``: each item's parsed value and the text handed to
        :func:`hrisafe.config.load_scenario` as the override's value.

    Raises:
        ConfigError: no ``=``, an empty key or item, unbalanced brackets or unparsable YAML.
    """
    if not isinstance(spec, str) or "=" not in spec:
        raise ConfigError(
            f"--grid takes KEY=VALUES (e.g. admittance.stiffness=50,150); got {spec!r}"
        )
    key, _, text = spec.partition("=")
    key = key.strip()
    if not key:
        raise ConfigError(f"--grid key must not be empty; got {spec!r}")
    items = _split_top_level(text, spec)
    if not items:
        raise ConfigError(f"--grid {key} needs at least one value; got {spec!r}")
    parsed = []
    for item in items:
        value = _parse_item(key, item)
        # 1e3 goes on as 1000.0: YAML 1.1 (and so --set) would read the text as a string.
        parsed.append((value, value_text(value) if _NUMBER.match(item) else item))
    return key, parsed


def _split_top_level(text: str, spec: str) -> list[str]:
    items, depth, current = [], 0, []
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
            if depth < 0:
                raise ConfigError(f"--grid has an unmatched {ch!r}; got {spec!r}")
        if ch in ",;" and depth == 0:
            items.append("".join(current).strip())
            current = []
        else:
            current.append(ch)
    if depth != 0:
        raise ConfigError(f"--grid has an unclosed bracket; got {spec!r}")
    items.append("".join(current).strip())
    if items == [""]:
        return []
    if any(item == "" for item in items):
        raise ConfigError(f"--grid has an empty value between separators; got {spec!r}")
    return items


def _parse_item(key: str, text: str) -> Any:
    if _NUMBER.match(text):
        number = float(text)
        return int(number) if number.is_integer() and abs(number) < 2**53 else number
    try:
        return yaml_load(data=f"value: {text}")["value"]
    except Exception as err:  # Drake's RuntimeError, or PyYAML's parser errors
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ConfigError(f"--grid {key}: cannot parse value {text!r} ({first})") from None


def value_text(value: Any) -> str:
    """A Python grid value as the YAML text of a ``--set`` override (JSON is YAML flow)."""
    if isinstance(value, float | np.floating) and not math.isfinite(value):
        raise ParameterError(f"grid values must be finite; got {value!r}")
    return json.dumps(plain(value))


def normalize_grid(grid) -> Grid:
    """Turn a grid given as a mapping or as ``KEY=VALUES`` strings into ``{key: [(value, text)]}``.

    Args:
        grid: ``{"dotted.key": [values...]}`` (Python objects) or a sequence of ``KEY=VALUES``
            strings (see :func:`parse_grid_spec`).

    Raises:
        ConfigError: an empty grid, a key given twice, or a key with no values.
    """
    out: Grid = {}
    if isinstance(grid, Mapping):
        pairs = []
        for key, values in grid.items():
            if isinstance(values, str) or not isinstance(values, Iterable):
                raise ConfigError(
                    f"grid values of {key!r} must be a list of values; got {values!r}"
                )
            pairs.append((str(key), [(plain(v), value_text(v)) for v in values]))
    elif isinstance(grid, str):
        pairs = [parse_grid_spec(grid)]
    else:
        pairs = [parse_grid_spec(spec) for spec in grid]
    for key, items in pairs:
        if key in out:
            raise ConfigError(f"grid key {key!r} is given twice")
        if not items:
            raise ConfigError(f"grid key {key!r} needs at least one value; got none")
        out[key] = items
    if not out:
        raise ConfigError("a sweep needs at least one grid key (--grid KEY=VALUES); got none")
    return out


def _combinations(norm: Grid) -> Iterable[tuple[dict[str, Any], tuple[str, ...]]]:
    """Each point's ``{key: value}`` and its ``key=text`` overrides, first key slowest."""
    keys = list(norm)
    for combo in itertools.product(*norm.values()):
        values = {k: item[0] for k, item in zip(keys, combo, strict=True)}
        yield values, tuple(f"{k}={item[1]}" for k, item in zip(keys, combo, strict=True))


def expand_grid(grid) -> list[dict[str, Any]]:
    """The Cartesian product of a grid, first key varying slowest.

    Args:
        grid: ``{"dotted.key": [values...]}`` or ``KEY=VALUES`` strings (module docstring).

    Returns:
        One ``{key: value}`` dict per point, keys in grid order. Example:
        ``expand_grid({"a": [1, 2], "b": [3, 4]})`` is
        ``[{"a": 1, "b": 3}, {"a": 1, "b": 4}, {"a": 2, "b": 3}, {"a": 2, "b": 4}]``.
    """
    return [values for values, _ in _combinations(normalize_grid(grid))]


def config_key(cfg: ScenarioConfig) -> str:
    """SHA-256 of a config's resolved YAML: its identity in a run journal."""
    return hashlib.sha256(dump_scenario(cfg).encode()).hexdigest()


@dc.dataclass(frozen=True)
class SweepPoint:
    """One resolved grid point.

    Attributes:
        index: position in grid order (0-based).
        values: ``{grid key: value}``.
        overrides: the full override list handed to ``load_scenario`` (``--set`` then grid).
        config: the validated config of this point.
        key: :func:`config_key` of the config: the point's identity in the journal.
    """

    index: int
    values: dict[str, Any]
    overrides: tuple[str, ...]
    config: ScenarioConfig
    key: str


def resolve_points(
    scenario: str | os.PathLike,
    grid,
    *,
    config_file: str | os.PathLike | None = None,
    overrides: Sequence[str] = (),
) -> list[SweepPoint]:
    """Resolve and validate every grid point; raise before anything has run.

    Raises:
        HrisafeError: a grid key also given in ``overrides``, an unknown key or a bad value at
            any point (the message names the point and its values).
    """
    norm = normalize_grid(grid)
    overrides = tuple(overrides)
    set_keys = {o.partition("=")[0].strip() for o in overrides}
    for key in norm:
        if key in set_keys:
            raise ConfigError(f"grid key {key!r} is also given by --set; give it in one place")
    points = []
    for index, (values, grid_overrides) in enumerate(_combinations(norm)):
        point_overrides = overrides + grid_overrides
        try:
            cfg = load_scenario(scenario, config_file, overrides=point_overrides)
        except (ValueError, TypeError) as err:  # HrisafeError, or a value the config lets by
            raise _point_error(index, values, err) from None
        points.append(SweepPoint(index, values, point_overrides, cfg, config_key(cfg)))
    return points


def _point_error(index: int, values: Mapping[str, Any], err: Exception) -> HrisafeError:
    where = ", ".join(f"{k}={cell_text(v)}" for k, v in values.items())
    cls = ParameterError if isinstance(err, ParameterError) else ConfigError
    return cls(f"grid point {index + 1} ({where}): {err}")
