"""The one number formatter of every text hrisafe prints: reports, verdicts and their checks.

It sits below every layer so that the assessment (``analysis``) and the report pages
(``reports``) word their numbers alike. Every number a report prints from ``summary.json`` /
``design.json`` goes through :func:`fmt`,
so the text of a report can be checked against the JSON files by formatting the same values
with the same function (``fmt(design["gains"]["damping"][1]) in text``).

Rules (all ASCII, so a PDF's extracted text matches exactly):

* ``None`` -> ``"-"``; ``True`` / ``False`` -> ``"yes"`` / ``"no"`` (:func:`verdict` gives
  ``"PASS"`` / ``"FAIL"``);
* integers as they are;
* floats with :data:`SIGNIFICANT` significant digits: fixed-point for magnitudes in
  [1e-4, 1e5), scientific (``2.7049e-06``) outside it; ``-0`` prints as ``0``; non-finite as
  ``inf``, ``-inf``, ``nan``;
* sequences as ``[a, b, c]``, each entry formatted by these rules; text as it is.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

#: Significant digits of every float in a report.
SIGNIFICANT = 5
#: Magnitudes in [FIXED_MIN, FIXED_MAX) print in fixed-point notation.
FIXED_MIN = 1e-4
FIXED_MAX = 1e5


def fmt(value, unit: str | None = None) -> str:
    """``value`` as report text (module docstring), followed by `` unit`` when given.

    Args:
        value: None, bool, int, float, numpy scalar or array, a sequence of those, or text.
        unit: unit appended after a space (``fmt(34.96, "N")`` -> ``"34.96 N"``); not appended
            to ``None`` (``"-"``).
    """
    text = _fmt(value)
    if unit and text != "-":
        return f"{text} {unit}"
    return text


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return _float(float(value))
    if isinstance(value, str):
        return value
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {_fmt(v)}" for k, v in value.items()) + "}"
    if isinstance(value, Sequence):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == 0.0:
        return "0"
    mag = abs(x)
    if FIXED_MIN <= mag < FIXED_MAX:
        exponent = math.floor(math.log10(mag))
        decimals = max(SIGNIFICANT - 1 - exponent, 0)
        text = f"{x:.{decimals}f}"
        # Rounding may carry into a new digit (9.99996 -> 10.0000): drop the extra decimal.
        if abs(float(text)) >= 10.0 ** (exponent + 1) and decimals > 0:
            text = f"{x:.{decimals - 1}f}"
        if abs(float(text)) < FIXED_MAX:  # else it rounded up to 1e5: scientific below
            if "." in text:
                text = text.rstrip("0").rstrip(".")
            return text
    mantissa, _, exp = f"{x:.{SIGNIFICANT - 1}e}".partition("e")
    if "." in mantissa:
        mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}e{exp}"


#: The verdict of evidence that holds so far but is short of its target (a campaign with too
#: few sampled worlds for its epsilon): never a PASS.
INCONCLUSIVE = "INCONCLUSIVE"


def verdict(passed: bool | None, inconclusive: bool = False) -> str:
    """``"PASS"`` for True, ``"FAIL"`` for False, ``"INCONCLUSIVE"`` for evidence short of its
    target (``inconclusive``, unless False), ``"-"`` for None (not assessed)."""
    if inconclusive and passed is not False:
        return INCONCLUSIVE
    if passed is None:
        return "-"
    return "PASS" if passed else "FAIL"
