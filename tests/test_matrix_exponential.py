"""hrisafe.matrix_exponential.expm against closed forms and a high-precision reference."""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

import numpy as np
import pytest

from hrisafe.errors import ParameterError
from hrisafe.matrix_exponential import THETA, expm
from hrisafe.systems.admittance_law import MAX_RATE, discretise


def _decimal_expm(a: np.ndarray) -> np.ndarray:
    """exp(a) in 80-digit decimal arithmetic: the Taylor series of a / 2^j (norm <= 0.1, 40
    terms: truncation below 1e-80) squared j times; rounded to double at the end."""
    n = a.shape[0]
    norm = float(np.abs(a).sum(axis=0).max())
    j = max(0, math.ceil(math.log2(norm / 0.1))) if norm > 0.0 else 0
    with localcontext() as ctx:
        ctx.prec = 80
        scale = Decimal(2) ** j
        x = [[Decimal(float(v)) / scale for v in row] for row in a]

        def mul(p, q):
            return [[sum(p[i][k] * q[k][c] for k in range(n)) for c in range(n)] for i in range(n)]

        total = [[Decimal(int(i == c)) for c in range(n)] for i in range(n)]
        term = [row[:] for row in total]
        for order in range(1, 40):
            term = [[v / order for v in row] for row in mul(term, x)]
            total = [[total[i][c] + term[i][c] for c in range(n)] for i in range(n)]
        for _ in range(j):
            total = mul(total, total)
        return np.array([[float(v) for v in row] for row in total])


def _normwise_error(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.abs(got - want).sum(axis=0).max() / np.abs(want).sum(axis=0).max())


def test_a_rotation_generator_gives_cos_and_sin():
    for angle in (1e-9, 0.3, 2.0, 40.0):
        got = expm([[0.0, -angle], [angle, 0.0]])
        want = [[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]]
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-14 * max(1.0, angle))


def test_a_nilpotent_matrix_gives_its_finite_series_and_a_diagonal_its_exponentials():
    n = np.diag([2.0, -3.0, 5.0], k=1)  # n^4 = 0
    want = np.eye(4) + n + n @ n / 2.0 + n @ n @ n / 6.0
    np.testing.assert_allclose(expm(n), want, rtol=1e-15, atol=0.0)
    d = np.array([-30.0, -1e-3, 0.0, 0.7, 12.0])
    np.testing.assert_allclose(expm(np.diag(d)), np.diag(np.exp(d)), rtol=4e-15, atol=0.0)


@pytest.mark.parametrize("norm", [1e-6, 0.9 * THETA[3], 0.2, 0.9, 2.0, 5.0, 40.0])
def test_every_degree_and_the_squarings_match_a_high_precision_reference(norm):
    rng = np.random.default_rng(round(norm * 1e6))
    for size in (2, 5):
        a = rng.standard_normal((size, size))
        a *= norm / np.abs(a).sum(axis=0).max()
        # The exponential's relative condition grows with the norm (Higham 2005, section 1).
        assert _normwise_error(expm(a), _decimal_expm(a)) < 1e-14 * max(1.0, norm)


def test_a_stiff_admittance_law_matches_the_reference():
    """The augmented one-axis law of hrisafe.systems.admittance_law, scaled as it is there,
    for a stiff filter (sqrt(K/M) h = 10, B h / M = 40): a norm that needs squarings."""
    m, b, k, h = 2.0, 8e4, 5e7, 1e-3
    x = np.zeros((5, 5))
    x[0, 1] = 1.0
    x[1] = (-k / m, -b / m, k / m, 0.0, 1.0 / m)
    x[2, 3] = 1.0
    w = math.sqrt(k / m)
    t = np.array([1.0 / w, 1.0, 1.0 / w, 1.0, m])
    a = h * x * t[None, :] / t[:, None]
    assert np.abs(a).sum(axis=0).max() > THETA[13]
    assert _normwise_error(expm(a), _decimal_expm(a)) < 1e-13


def _augmented_law(m: float, b: float, k: float, tracking: bool) -> np.ndarray:
    """The continuous one-axis law augmented with its inputs (admittance_law's docstring)."""
    x = np.zeros((5, 5))
    x[0, 1] = 1.0
    x[1] = (-k / m, -b / m, 0.0 if tracking else k / m, 0.0, 1.0 / m)
    x[2, 3] = 1.0
    return x


@pytest.mark.parametrize(
    ("m", "b", "k"),
    [
        (1.0, MAX_RATE / 1e-3, 1e9),  # B h / M at the limit, sqrt(K/M) h = 31.6
        (1e-2, 1e3, 1e7),  # sqrt(K/M) h = 31.6, B h / M = 100
        (2.0, 124.5, 3955.0),  # a designed law
    ],
)
@pytest.mark.parametrize("tracking", [False, True])
def test_the_admittance_law_up_to_its_rate_limit_matches_the_reference(m, b, k, tracking):
    """discretise's A and B against the 80-digit exponential of the unscaled law, row by row
    (each row's error over its largest entry)."""
    h = 1e-3
    a, b_in = discretise(m, b, k, h, tracking)
    want = _decimal_expm(h * _augmented_law(m, b, k, tracking))[0:2]
    got = np.hstack([a, b_in])
    error = np.abs(got - want).max(axis=1) / np.abs(want).max(axis=1)
    assert error.max() < 1e-10


def test_a_law_past_the_rate_limit_is_refused():
    with pytest.raises(ParameterError, match=r"damping 2e\+09 .* <= 1e\+06; got 2e\+06"):
        discretise(1.0, 2e9, 1e9, 1e-3, False)


@pytest.mark.parametrize(
    ("value", "words"),
    [
        (np.zeros((2, 3)), "square matrix; got shape (2, 3)"),
        ([[0.0, np.nan], [0, 0]], "finite matrix"),
        ([[1e308, 1e308], [1e308, 1e308]], "1-norm is finite"),
    ],
)
def test_bad_matrices_are_refused(value, words):
    with pytest.raises(ParameterError, match=words.replace("(", r"\(").replace(")", r"\)")):
        expm(value)
