"""The report's one number formatter, against hand-written expected strings."""

import math

import numpy as np
import pytest

from hrisafe.formatting import fmt, verdict


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (None, "-"),
        (True, "yes"),
        (False, "no"),
        (np.bool_(True), "yes"),
        (7, "7"),
        (np.int64(-3), "-3"),
        # 5 significant digits, trailing zeros dropped.
        (34.957352, "34.957"),
        (3955.386, "3955.4"),
        (124.51953, "124.52"),
        (0.0027075688, "0.0027076"),
        (35.0, "35"),
        (-1234.5678, "-1234.6"),
        (np.float64(0.5), "0.5"),
        (0.0001, "0.0001"),
        (99999.4, "99999"),
        # Rounding carries into a new digit: 9.99996 -> 10.000 -> "10".
        (9.99996, "10"),
        # Outside [1e-4, 1e5): scientific with 5 significant digits.
        (2.7049054e-06, "2.7049e-06"),
        (123456.0, "1.2346e+05"),
        (99999.6, "1e+05"),  # rounds up to 1e5: scientific, not "100000"
        (0.0, "0"),
        (-0.0, "0"),
        (math.inf, "inf"),
        (-math.inf, "-inf"),
        (math.nan, "nan"),
        ([1.0, 2.5, 3955.386], "[1, 2.5, 3955.4]"),
        (np.array([0.5, 2.0]), "[0.5, 2]"),
        ("neck", "neck"),
    ],
)
def test_fmt(value, text):
    assert fmt(value) == text


def test_fmt_unit_is_appended_except_to_missing_values():
    assert fmt(34.957352, "N") == "34.957 N"
    assert fmt(None, "N") == "-"


def test_verdict_words():
    assert (verdict(True), verdict(False), verdict(None)) == ("PASS", "FAIL", "-")
