"""The unit of a scenario key (``world.payload_mass`` -> ``kg``), read from where it is written:
the ``# [unit]`` comment on the key's field in its section's dataclass. A report that prints a
world's values (the campaign's worst run) then prints them with their units, and a key added
without a unit comment has none to show rather than a guessed one.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import re
import typing

from hrisafe.config.sections import ScenarioConfig

#: A field on one line with its unit comment: ``payload_mass: float = 0.0  # [kg] ...``.
_FIELD_UNIT = re.compile(r"^\s+(\w+)\s*:[^#]*#\s*\[([^\]]+)\]", re.MULTILINE)


@functools.cache
def _section_units(cls: type) -> dict[str, str]:
    """Field name -> unit of a section dataclass, from its source's comments."""
    return dict(_FIELD_UNIT.findall(inspect.getsource(cls)))


def key_unit(key: str) -> str | None:
    """The unit of a dotted scenario key (``sensing.torque_bias`` -> ``N m``; ``[-]`` keys ->
    ``-``), or None when the key is unknown or its field has no unit comment."""
    cls: type = ScenarioConfig
    *sections, name = key.split(".")
    for section in sections:
        hints = typing.get_type_hints(cls)
        if section not in hints or not dataclasses.is_dataclass(hints[section]):
            return None
        cls = hints[section]
    return _section_units(cls).get(name)
