"""The schema check of a raw config layer, before Drake's ``yaml_load_typed`` merges it.

:func:`checked_mapping` walks a layer against the section dataclasses' type hints: unknown keys,
wrong types and a scalar given for a vector (repeated on every axis) are errors naming the key;
numbers written as YAML 1.1 text (``1e3``) become floats. :func:`yaml_marks` finds where each
key was written, for the error messages.
"""

import dataclasses as dc
import types
import typing

import yaml

from hrisafe.errors import ConfigError, UnknownNameError

#: Keys that moved, old dotted key -> the one that replaces it: an old file gets an error that
#: names the new key instead of an unknown-key list. The torque signal's imperfections are the
#: sensing section's (what the arm measures), not the estimator's.
MOVED_KEYS = {
    "estimator.noise_std": "sensing.torque_noise_std",
    "estimator.bias": "sensing.torque_bias",
}


def refuse_moved_key(path: str, value) -> None:
    """Raise the error naming the new key if dotted ``path`` is one of :data:`MOVED_KEYS`."""
    if path in MOVED_KEYS:
        raise ConfigError(
            f"{path} is now {MOVED_KEYS[path]} (the joint torque sensors' imperfections "
            f"live in the sensing section, one place for them): rename the key; got "
            f"{path}: {value!r}",
            key=path,
        )


def checked_mapping(schema, data, prefix: str) -> dict:
    """``data`` checked against the dataclass ``schema``: known keys, values of the right type.

    Returns a copy with numbers as floats (YAML 1.1 reads ``1e3`` as text) and a scalar given
    for a vector repeated to the default's length.
    """
    section = prefix.rstrip(".") or "the top level"
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{section} must be a mapping of keys; got {data!r}", key=prefix.rstrip(".")
        )
    hints = typing.get_type_hints(schema)
    defaults = schema()
    out = {}
    for key, value in data.items():
        path = f"{prefix}{key}"
        if key not in hints:
            refuse_moved_key(path, value)
            raise UnknownNameError(f"config key in {section}", str(key), hints, key=path)
        out[key] = _checked_value(path, hints[key], value, getattr(defaults, key))
    return out


def _checked_value(key: str, hint, value, default):
    if dc.is_dataclass(hint):
        return checked_mapping(hint, value, prefix=f"{key}.")
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        return _checked_value(key, args[0], value, default)
    if typing.get_origin(hint) is dict:
        _, item = typing.get_args(hint)
        if not isinstance(value, dict):
            raise ConfigError(f"{key} must be a mapping; got {_shown(value)}", key=key)
        return {k: _checked_value(f"{key}.{k}", item, v, None) for k, v in value.items()}
    if typing.get_origin(hint) is list:
        (item,) = typing.get_args(hint)
        if isinstance(value, list):
            return [_checked_value(f"{key}[{i}]", item, v, None) for i, v in enumerate(value)]
        size = len(default) if isinstance(default, list) else 0
        scalar = _number(value) if item is float and size else None
        if scalar is None:
            want = f"a list of {size} numbers (or one number for all)" if size else "a list"
            raise ConfigError(f"{key} must be {want}; got {_shown(value)}", key=key)
        return [scalar] * size
    if hint is float:
        number = _number(value)
        if number is None:
            raise ConfigError(f"{key} must be a number; got {_shown(value)}", key=key)
        return number
    if hint is int:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key} must be an integer; got {_shown(value)}", key=key)
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key} must be true or false; got {_shown(value)}", key=key)
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key} must be a name (text); got {_shown(value)}", key=key)
        return value
    return value


def _number(value) -> float | None:
    """``value`` as a float if it is a number or numeric text (not a bool), else None."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    return None


def _shown(value) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, dict):
        return f"a mapping {value!r:.60}"
    return f"{value!r:.60}"


def kind_of(value) -> str:
    return {list: "list", str: "text"}.get(type(value), type(value).__name__)


def yaml_marks(node, prefix: str = "") -> dict[str, str]:
    """Dotted key -> "line:column" (1-based) of its value, for every key of a YAML node."""
    out: dict[str, str] = {}
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = f"{prefix}{key_node.value}"
            out[key] = f"{value_node.start_mark.line + 1}:{value_node.start_mark.column + 1}"
            out.update(yaml_marks(value_node, f"{key}."))
    return out


def leaf_keys(data: dict, prefix: str = ""):
    for key, value in data.items():
        if isinstance(value, dict):
            yield from leaf_keys(value, f"{prefix}{key}.")
        yield f"{prefix}{key}"
