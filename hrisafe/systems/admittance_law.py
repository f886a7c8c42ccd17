"""The admittance law as a value: per-axis M, B, K, the law, the period; its exact discretisation.

Per axis a virtual mass-spring-damper driven by the external force F [N], M [kg], B [N s/m],
K [N/m]:

* ``law="thesis"`` (thesis section 5.4.5, eq. 5.6) on x = [p_adm; v_adm]:
  ``M a = F - B v_adm - K (p_adm - p_d)``;
* ``law="tracking"`` (thesis eq. 6.1) on the offset x = [e; e'], e = p_adm - p_d:
  ``M e'' + B e' + K e = F``, ``p_adm = p_d + e``, ``v_adm = v_d + e'``.

So x' = A_c x + B_c u, u = [p_d; v_d; F]. The discrete law x_{k+1} = A x_k + B u_k is the exact
discretisation over the period h with F held and p_d moving at v_d (the matrix exponential of
the augmented matrix [[A_c, B_c], [0, G]], G the input's own dynamics p_d' = v_d): exact at the
sampling instants, eigenvalues exp(h s) of the continuous poles s, so asymptotically stable for
every M, B, K > 0 and every period (marginal at B = 0 or K = 0, as the continuous law). The
output y = [p_adm; v_adm; a] = C x + D u, a the continuous law's acceleration at (x_k, u_k).
The three axes are one set of matrices (x 6, u 9, y 9, ordered [x y z] within each block).
Derivation: docs/derivations.md, section "Admittance filter".
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np

from hrisafe.defaults import ADMITTANCE_LAWS, CONTROL_PERIOD
from hrisafe.errors import ParameterError, require_choice, require_positive, require_vector
from hrisafe.matrix_exponential import expm

NUM_AXES = 3
#: The discrete matrices' shapes (x 6, u 9, y 9), in the order :func:`flatten_matrices` lays
#: them out.
MATRIX_SHAPES = {"A": (6, 6), "B": (6, 9), "C": (9, 6), "D": (9, 9)}
#: Entries of the flattened matrices.
MATRICES_SIZE = sum(rows * cols for rows, cols in MATRIX_SHAPES.values())
#: The one-axis matrices' shapes (x 2, u 3, y 3), in the order :meth:`AxisLaw.entries` gives.
AXIS_SHAPES = {"A": (2, 2), "B": (2, 3), "C": (3, 2), "D": (3, 3)}
#: Entries of one axis's matrices.
AXIS_ENTRIES = sum(rows * cols for rows, cols in AXIS_SHAPES.values())
#: Largest sqrt(K/M) h and B h / M the matrix exponential is taken of. The squarings of the
#: scaled exponential lose accuracy as the rate grows (tests/test_matrix_exponential.py
#: holds the law to an 80-digit reference up to this rate); past 1e3 the filter is a static
#: spring, or a pure damper, anyway.
MAX_RATE = 1e6


@dc.dataclass(frozen=True)
class AxisLaw:
    """The discrete law on one axis: x = [p; v] (thesis) or [e; e'] (tracking),
    u = [p_d; v_d; F], y = [p_adm; v_adm; a]; x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k.

    Entries are numbers or CasADi expressions (the reduced model runs this law on its
    parameters); rows are tuples.
    """

    A: tuple  # 2 x 2
    B: tuple  # 2 x 3
    C: tuple  # 3 x 2
    D: tuple  # 3 x 3

    def next_state(self, x, u) -> tuple:
        """x_{k+1} = A x_k + B u_k (x: 2 entries, u: 3)."""
        return tuple(_dot(a, x) + _dot(b, u) for a, b in zip(self.A, self.B, strict=True))

    def output(self, x, u) -> tuple:
        """y_k = C x_k + D u_k = (p_adm, v_adm, a)."""
        return tuple(_dot(c, x) + _dot(d, u) for c, d in zip(self.C, self.D, strict=True))

    def entries(self) -> list:
        """A, B, C, D row-major, in that order (:data:`AXIS_ENTRIES` entries)."""
        return [e for M in (self.A, self.B, self.C, self.D) for row in M for e in row]

    @classmethod
    def from_entries(cls, entries) -> AxisLaw:
        """The inverse of :meth:`entries` (numbers or CasADi symbols)."""
        out, start = [], 0
        for rows, cols in AXIS_SHAPES.values():
            out.append(
                tuple(
                    tuple(entries[start + r * cols + c] for c in range(cols)) for r in range(rows)
                )
            )
            start += rows * cols
        return cls(*out)


def _dot(row, vector):
    total = row[0] * vector[0]
    for r, v in zip(row[1:], vector[1:], strict=True):
        total = total + r * v
    return total


def discretise(mass: float, damping: float, stiffness: float, period: float, tracking: bool):
    """(A 2x2, B 2x3) of one axis: the matrix exponential of the augmented continuous law
    (module docstring; raises ParameterError past :data:`MAX_RATE`).

    The exponential is taken of the similar matrix T^-1 X T, T = diag(1/w, 1, 1/w, 1, M) with
    w = sqrt(K/M) (1/h when K = 0), whose entries are all of order w, B/M or 1, and mapped
    back: exp(X) = T exp(T^-1 X T) T^-1 exactly, so the scaling changes only the rounding.
    """
    m, b, k, h = float(mass), float(damping), float(stiffness), float(period)
    for name, value, rate in (
        ("stiffness", k, math.sqrt(k / m) * h),
        ("damping", b, b / m * h),
    ):
        if not rate <= MAX_RATE:
            raise ParameterError(
                f"{name} {value:g} with mass {m:g} kg over the period {h:g} s is beyond what the "
                f"discretisation can represent: sqrt(K/M) h and B h / M must be <= {MAX_RATE:g}; "
                f"got {rate:g}"
            )
    c = 1.0 if tracking else 0.0
    X = np.zeros((5, 5))
    X[0, 1] = 1.0
    X[1, 0:5] = (-k / m, -b / m, (1.0 - c) * k / m, 0.0, 1.0 / m)
    X[2, 3] = 1.0  # p_d' = v_d over the period
    w = math.sqrt(k / m) if k > 0.0 else 1.0 / h
    t = np.array([1.0 / w, 1.0, 1.0 / w, 1.0, m])
    scaled = X * t[None, :] / t[:, None]
    E = expm(h * scaled) * t[:, None] / t[None, :]
    return E[0:2, 0:2], E[0:2, 2:5]


@dc.dataclass(frozen=True)
class AdmittanceLaw:
    """Per-axis virtual mass-spring-damper gains, the law and the period it runs at.

    Attributes:
        mass: M per axis [kg], > 0 (a scalar is repeated on the three axes).
        damping: B per axis [N s/m], >= 0.
        stiffness: K per axis [N/m], >= 0.
        law: ``"thesis"`` (damping on the admittance velocity) or ``"tracking"`` (on the
            velocity error, in error coordinates); module docstring.
        period: h [s], > 0: the update period of the controller running it.

    Raises:
        ParameterError: an entry out of its bound or not finite (the message names the field,
            the bound and the value); UnknownNameError: an unknown law.
    """

    mass: tuple[float, float, float]
    damping: tuple[float, float, float]
    stiffness: tuple[float, float, float]
    law: str = "thesis"
    period: float = CONTROL_PERIOD

    def __post_init__(self):
        for name, allow_zero in (("mass", False), ("damping", True), ("stiffness", True)):
            v = require_vector(name, getattr(self, name), NUM_AXES, broadcast_scalar=True)
            require_positive(name, v, allow_zero=allow_zero)
            object.__setattr__(self, name, tuple(float(e) for e in v))
        require_choice("admittance law", self.law, ADMITTANCE_LAWS)
        h = require_positive("period", self.period)
        if np.ndim(h) != 0:
            raise ParameterError(f"period must be a number [s]; got {self.period!r}")
        object.__setattr__(self, "period", float(h))

    @classmethod
    def from_config(cls, admittance, period: float) -> AdmittanceLaw:
        """The law of an ``admittance`` config section (mass, damping, stiffness, law)."""
        return cls(
            admittance.mass, admittance.damping, admittance.stiffness, admittance.law, period
        )

    def replace(self, **changes) -> AdmittanceLaw:
        """A copy with some fields changed (validated again)."""
        return dc.replace(self, **changes)

    @property
    def tracking(self) -> bool:
        """Whether this is the tracking law (its state the offset from the desired motion)."""
        return self.law == "tracking"

    # -- discrete law -----------------------------------------------------------------------

    def axis(self, i: int) -> AxisLaw:
        """The discrete law on axis ``i`` (0 x, 1 y, 2 z), numbers."""
        m, b, k = self.mass[i], self.damping[i], self.stiffness[i]
        c = 1.0 if self.tracking else 0.0
        A, B = discretise(m, b, k, self.period, self.tracking)
        ca = (-k / m, -b / m)
        da = ((1.0 - c) * k / m, 0.0, 1.0 / m)
        return AxisLaw(
            A=tuple(tuple(float(e) for e in row) for row in A),
            B=tuple(tuple(float(e) for e in row) for row in B),
            C=((1.0, 0.0), (0.0, 1.0), ca),
            D=((c, 0.0, 0.0), (0.0, c, 0.0), da),
        )

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A 6x6, B 6x9, C 9x6, D 9x9) of the three axes: x = [p; v], u = [p_d; v_d; F],
        y = [p_adm; v_adm; a], each per-axis entry a diagonal 3x3 block."""
        axes = [self.axis(i) for i in range(NUM_AXES)]
        out = []
        for name, (rows, cols) in AXIS_SHAPES.items():
            out.append(
                np.block(
                    [
                        [np.diag([getattr(a, name)[r][c] for a in axes]) for c in range(cols)]
                        for r in range(rows)
                    ]
                )
            )
        return tuple(out)

    def flattened(self) -> np.ndarray:
        """:meth:`matrices` as one vector (:func:`flatten_matrices`)."""
        return flatten_matrices(*self.matrices())

    def initial_state(self, position=None) -> np.ndarray:
        """x_0 (6): [p_0; 0] [m; m/s] for the thesis law (``position`` p_0, default the
        origin), the zero offset for the tracking law (which starts on the desired motion and
        takes no ``position``)."""
        if self.tracking:
            if position is not None:
                raise ParameterError(
                    "initial_position: the tracking law's state is the offset from the desired "
                    "motion and starts at zero (the reference starts at p_d); give none"
                )
            return np.zeros(2 * NUM_AXES)
        p0 = np.zeros(NUM_AXES) if position is None else position
        return np.concatenate([require_vector("initial_position", p0, NUM_AXES), np.zeros(3)])

    def spectral_radius(self) -> float:
        """max |eig(A)| of the discrete law over the axes [-] (< 1 for B, K > 0)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.matrices()[0]))))

    # -- continuous law ---------------------------------------------------------------------

    def continuous_poles(self) -> np.ndarray:
        """(3, 2) roots s of M s^2 + B s + K per axis [1/s] (complex)."""
        return np.array(
            [np.roots([m, b, k]) if k > 0.0 else np.array([0.0, -b / m]) for m, b, k in
             zip(self.mass, self.damping, self.stiffness, strict=True)],
            dtype=complex,
        )  # fmt: skip

    def natural_frequency(self) -> np.ndarray:
        """sqrt(K/M) per axis [rad/s]."""
        return np.sqrt(np.array(self.stiffness) / np.array(self.mass))

    def damping_ratio(self) -> np.ndarray:
        """B / (2 sqrt(K M)) per axis [-] (inf where K = 0)."""
        root = 2.0 * np.sqrt(np.array(self.stiffness) * np.array(self.mass))
        safe = np.where(root > 0.0, root, 1.0)
        return np.where(root > 0.0, np.array(self.damping) / safe, np.inf)


def flatten_matrices(A, B, C, D) -> np.ndarray:
    """(A, B, C, D) as one vector: each matrix column-major, in that order (``MATRICES_SIZE``)."""
    return np.concatenate([np.asarray(M, dtype=float).reshape(-1, order="F") for M in (A, B, C, D)])


def unflatten_matrices(vector) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The inverse of :func:`flatten_matrices`: (A, B, C, D) from their vector."""
    v = np.asarray(vector, dtype=float)
    if v.shape != (MATRICES_SIZE,):
        raise ParameterError(f"matrices must be {MATRICES_SIZE} numbers; got shape {v.shape}")
    out, start = [], 0
    for rows, cols in MATRIX_SHAPES.values():
        out.append(v[start : start + rows * cols].reshape(rows, cols, order="F"))
        start += rows * cols
    return tuple(out)
