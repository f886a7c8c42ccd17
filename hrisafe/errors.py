"""Exceptions raised on bad input.

Every message names the parameter, the bound it breaks and the value received, so a user can fix
the input without reading the code. All are ``ValueError`` subclasses so callers that only know
the standard library still catch them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


class HrisafeError(ValueError):
    """Base class of every error hrisafe raises on bad input.

    ``key`` is the parameter or config key the message is about (``None`` when there is no
    single one), so a loader can say where that key was set (a file's line, a ``--set``).
    """

    def __init__(self, message: str, *, key: str | None = None):
        super().__init__(message)
        self.key = key

    def at(self, where: str) -> HrisafeError:
        """This error with ``where`` (a file position, a flag) in front of its message."""
        self.args = (f"{where}: {self.args[0]}", *self.args[1:])
        return self


class ParameterError(HrisafeError):
    """A numeric parameter is out of bounds, non-finite or of the wrong shape."""


class UnknownNameError(HrisafeError, KeyError):
    """A name (body region, table, scenario, config key, law) is not one of the known ones."""

    def __init__(self, kind: str, name: str, known: Iterable[str], *, key: str | None = None):
        self.kind = kind
        self.name = name
        self.known = sorted(known)
        super().__init__(f"unknown {kind} {name!r}; known: {', '.join(self.known)}", key=key)

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return self.args[0]


class ConfigError(HrisafeError):
    """A scenario or design file is malformed."""


class InfeasibleError(HrisafeError):
    """An optimisation request that no admissible design can meet."""


def require_finite(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array, raising if any entry is NaN or infinite."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite; got {_fmt(value)}", key=_key(name))
    return arr


def require_vector(name: str, value, size: int, *, broadcast_scalar: bool = False) -> np.ndarray:
    """Return ``value`` as a finite float vector of length ``size``.

    With ``broadcast_scalar`` a scalar is repeated ``size`` times.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            f"{name} must be a numeric vector of length {size}; got {value!r}", key=_key(name)
        ) from None
    if broadcast_scalar and arr.ndim == 0:
        arr = np.full(size, float(arr))
    if arr.shape != (size,):
        raise ParameterError(
            f"{name} must have length {size}; got shape {arr.shape} ({_fmt(value)})", key=_key(name)
        )
    return require_finite(name, arr)


def require_in_range(
    name: str,
    value,
    *,
    lower: float | None = None,
    upper: float | None = None,
    lower_inclusive: bool = True,
    upper_inclusive: bool = True,
) -> np.ndarray:
    """Check every entry of ``value`` lies within the bounds; return it as a float array."""
    arr = require_finite(name, value)
    if lower is not None:
        bad = arr < lower if lower_inclusive else arr <= lower
        if np.any(bad):
            op = ">=" if lower_inclusive else ">"
            raise ParameterError(
                f"{name} must be {op} {lower:g}; got {_fmt(value)}", key=_key(name)
            )
    if upper is not None:
        bad = arr > upper if upper_inclusive else arr >= upper
        if np.any(bad):
            op = "<=" if upper_inclusive else "<"
            raise ParameterError(
                f"{name} must be {op} {upper:g}; got {_fmt(value)}", key=_key(name)
            )
    return arr


def require_positive(name: str, value, *, allow_zero: bool = False) -> np.ndarray:
    """Check every entry of ``value`` is > 0 (or >= 0 with ``allow_zero``)."""
    return require_in_range(name, value, lower=0.0, lower_inclusive=allow_zero)


def require_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """Check ``value`` is one of ``choices``; the error lists them."""
    choices = tuple(choices)
    if value not in choices:
        raise UnknownNameError(name, value, choices, key=_key(name))
    return value


def require_integer(name: str, value, *, lower: int | None = None, upper: int | None = None):
    """Check ``value`` is an integer (not a bool) within the inclusive bounds; return it."""
    if lower is not None and upper is not None:
        span = f"an integer in {lower}..{upper}"
    elif lower is not None or upper is not None:
        span = (
            f"an integer {'>=' if lower is not None else '<='} {lower if upper is None else upper}"
        )
    else:
        span = "an integer"
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ParameterError(f"{name} must be {span}; got {value!r}", key=_key(name))
    if (lower is not None and value < lower) or (upper is not None and value > upper):
        raise ParameterError(f"{name} must be {span}; got {value}", key=_key(name))
    return int(value)


def _key(name: str) -> str:
    """The key a parameter's display name is about: its first word (``"duration [s]"``)."""
    return name.split()[0] if name.split() else name


def _fmt(value) -> str:
    arr = np.asarray(value, dtype=object)
    if arr.ndim == 0:
        v = arr.item()
        return f"{v:g}" if isinstance(v, float) and not math.isnan(v) else repr(v)
    # One line whatever the length: messages go to a single stderr line.
    return np.array2string(
        np.asarray(value, dtype=float), precision=6, separator=", ", max_line_width=10**6
    )
