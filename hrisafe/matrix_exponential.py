"""The matrix exponential of a small dense matrix, with numpy alone.

:func:`expm` is the scaling-and-squaring method with diagonal Padé approximants of degree 3, 5,
7, 9 or 13 chosen by the 1-norm (N. J. Higham, "The scaling and squaring method for the matrix
exponential revisited", SIAM J. Matrix Anal. Appl. 26(4), 2005, Algorithm 2.3; the degrees'
thresholds theta_m are its Table 2.3, the coefficients b_j of the [m/m] approximant its eq.
(2.2), b_j = (2m - j)! m! / ((2m)! j! (m - j)!)). Its relative error is of the order of the
unit roundoff times the condition of the exponential.

It exists so that building a diagram does not import ``scipy.linalg`` (whose ``expm`` is the
same method refined by Al-Mohy and Higham, 2009): a run's admittance law is discretised with it
on every build, and scipy.linalg's import is a large part of a lone command's start-up.
"""

from __future__ import annotations

import math

import numpy as np

from hrisafe.errors import ParameterError


def _pade_coefficients(m: int) -> tuple[float, ...]:
    """b_0..b_m of the [m/m] Padé approximant of exp (Higham 2005, eq. 2.2)."""
    return tuple(
        math.factorial(2 * m - j)
        * math.factorial(m)
        / (math.factorial(2 * m) * math.factorial(j) * math.factorial(m - j))
        for j in range(m + 1)
    )


#: theta_m: the largest 1-norm for which the [m/m] approximant is accurate to the unit roundoff
#: in double precision without scaling (Higham 2005, Table 2.3).
THETA = {
    3: 1.495585217958292e-2,
    5: 2.539398330063230e-1,
    7: 9.504178996162932e-1,
    9: 2.097847961257068e0,
    13: 5.371920351148152e0,
}
_COEFFICIENTS = {m: _pade_coefficients(m) for m in THETA}


def expm(a) -> np.ndarray:
    """exp(``a``) of a square real matrix ``a`` (a new array; entries beyond the double range
    are infinite).

    Raises ParameterError if ``a`` is not a finite square matrix, or its 1-norm overflows.
    """
    a = np.array(a, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ParameterError(f"expm needs a square matrix; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ParameterError("expm needs a finite matrix; got a non-finite entry")
    with np.errstate(over="ignore"):
        norm = float(np.abs(a).sum(axis=0).max()) if a.size else 0.0
    if not math.isfinite(norm):
        raise ParameterError("expm needs a matrix whose 1-norm is finite; got one that overflows")
    for m in (3, 5, 7, 9):
        if norm <= THETA[m]:
            return _pade(a, m)
    squarings = max(0, math.ceil(math.log2(norm / THETA[13])))
    result = _pade(a / 2.0**squarings, 13)
    for _ in range(squarings):
        result = result @ result
    return result


def _pade(a: np.ndarray, m: int) -> np.ndarray:
    """The [m/m] Padé approximant r_m(a) = (V - U)^-1 (V + U), U odd and V even in a."""
    b = _COEFFICIENTS[m]
    eye = np.eye(a.shape[0])
    a2 = a @ a
    if m < 13:
        powers = [eye, a2]
        for _ in range(2, m // 2 + 1):
            powers.append(powers[-1] @ a2)
        u = a @ sum(b[2 * i + 1] * powers[i] for i in range(len(powers)))
        v = sum(b[2 * i] * powers[i] for i in range(len(powers)))
    else:  # Higham 2005, eq. (2.10): three products for the high powers
        a4 = a2 @ a2
        a6 = a4 @ a2
        u = a @ (
            a6 @ (b[13] * a6 + b[11] * a4 + b[9] * a2)
            + b[7] * a6
            + b[5] * a4
            + b[3] * a2
            + b[1] * eye
        )
        v = a6 @ (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2
        v = v + b[0] * eye
    return np.linalg.solve(v - u, v + u)
