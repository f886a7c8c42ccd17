"""Stability of the interaction loop while its gains switch between those of a schedule.

A gain schedule changes (B, K, stop threshold) when the perceived body region changes, so the
loop is a switched linear system ``z+ = A_sigma(k) z`` with ``sigma`` the scheduled gain set in
use and k the body stiffness. Each ``A_i`` being Schur stable does not make the switched system
stable: two lightly damped admittances switched at the right phase pump energy in (tested).

Two certificates, tried in this order (cvxpy + Clarabel, re-checked with numpy eigenvalues):

* **Arbitrary switching**: one quadratic Lyapunov function ``V = z^T P z`` decreasing for every
  scheduled gain set at both ends of each piece of the stiffness range (P >= I,
  P - A_i^T P A_i >= I for every i; :func:`certificates.piecewise_common_lyapunov`). It holds for
  any switching sequence and any stiffness varying within the piece.
* **Dwell time** when no common P exists: the smallest number of ticks N such that there are
  P_i > 0 with ``A_i^T P_i A_i < P_i`` and ``(A_i^N)^T P_j A_i^N < P_i`` for every i != j.
  Then every switching that keeps each gain set for at least N ticks is stable: V_sigma
  decreases inside a mode and, over the last N ticks before a switch from i to j, V_j after is
  below V_i before (the discrete-time form of Geromel and Colaneri's dwell-time condition,
  2006). Feasibility is monotone in N (``(A^(N+1))^T P_j A^(N+1) = A^T (...) A < A^T P_i A <
  P_i``), so N is found by doubling and bisection. It is computed at constant body stiffnesses
  (the grid named in the result), where ``A_i^N`` is a fixed matrix.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Callable, Sequence

import cvxpy as cp
import numpy as np
import scipy.linalg

from hrisafe.errors import ParameterError, require_positive
from hrisafe.optimization.certificates import (
    EIG_TOL,
    piecewise_common_lyapunov,
    solve_clarabel,
    state_scaling,
)
from hrisafe.optimization.model import loop_matrices as lm
from hrisafe.optimization.model import loop_stability as ls
from hrisafe.optimization.model import reduced_model as rm

#: Longest dwell time searched [ticks] (20 s at 1 kHz).
MAX_DWELL_STEPS = 20000
#: Bisection depth of the arbitrary-switching certificate over the stiffness range.
MAX_DEPTH = 5

ClosedLoop = Callable[[rm.LoopParams, float], np.ndarray]
#: States of the coupled loop that are forces [N] (scaled by 1 / Kp to metres).
FORCE_STATES = ("u", "f_hat", "f_lp")


def reduced_closed_loop(params: rm.LoopParams, k: float) -> np.ndarray:
    """The reduced interaction loop's tick at body stiffness k [N/m], states scaled to metres
    (:func:`certificates.state_scaling`)."""
    S = state_scaling(params)
    return S @ lm.interaction_matrices(params, k)[0] @ np.linalg.inv(S)


def coupled_closed_loop(params: rm.LoopParams, k: float) -> np.ndarray:
    """The coupled 1 kHz loop's tick (:func:`loop_stability.tick_matrix`: the filter, the PD
    delayed on Lambda, the observer with the arm's velocity history, the wall-backed person) at
    body stiffness k [N/m], nominal arm and no extra latency, force states scaled by 1 / Kp."""
    loop = ls.AxisLoop(
        mass=params.mass,
        damping=params.damping,
        stiffness=params.stiffness,
        arm_mass=params.arm_mass,
        arm_damping=params.arm_damping,
        human_stiffness=float(k),
        kp=params.kp,
        kd=params.kd,
        estimator_alpha=1.0 - math.exp(-params.estimator_gain * params.dt),
        dt=params.dt,
    )
    scale = [1.0 / params.kp if n in FORCE_STATES else 1.0 for n in ls.state_names(loop)]
    return np.diag(scale) @ ls.tick_matrix(loop) @ np.diag(1.0 / np.asarray(scale))


@dc.dataclass(frozen=True)
class SwitchingCertificate:
    """Outcome of :func:`switching_certificate`.

    Attributes:
        holds: the schedule is stable under the switching it allows (arbitrary switching, or
            switching no faster than ``dwell_time_s``).
        kind: ``arbitrary`` (a common quadratic Lyapunov function), ``dwell_time`` (stable when
            each gain set is kept at least ``dwell_steps`` ticks) or ``none``.
        margin: certified decay per step of the common P (``arbitrary``), else NaN.
        dwell_steps, dwell_time_s: the computed dwell time [ticks], [s]; 0 for ``arbitrary``,
            None for ``none``.
        stiffnesses: body stiffnesses [N/m] the dwell time was computed at ([] for arbitrary).
        spectral_radius: largest spectral radius of any gain set over the stiffness grid.
        detail: what was checked, the solver status and the re-checks.
    """

    holds: bool
    kind: str
    margin: float
    dwell_steps: int | None
    dwell_time_s: float | None
    stiffnesses: list[float]
    spectral_radius: float
    detail: str

    def to_dict(self) -> dict:
        """JSON-ready (the ``switching`` block of schedule.json)."""
        return dc.asdict(self)


def switching_certificate(
    loops: Sequence[rm.LoopParams],
    k_max: float,
    *,
    stiffnesses: Sequence[float] = (),
    closed_loop: ClosedLoop = reduced_closed_loop,
    tol: float = EIG_TOL,
    max_depth: int = MAX_DEPTH,
    max_dwell_steps: int = MAX_DWELL_STEPS,
) -> SwitchingCertificate:
    """Certificate of stability under switching between the gain sets ``loops``.

    Args:
        loops: one :class:`reduced_model.LoopParams` per scheduled gain set (same arm, PD and
            time step).
        k_max: largest body stiffness the tool may meet [N/m].
        stiffnesses: body stiffnesses [N/m] (e.g. the scheduled regions') at which a dwell time
            is computed, beside 0 and ``k_max``.
        closed_loop: ``(params, k) -> A``, the loop's tick in scaled states (affine in k);
            :func:`reduced_closed_loop` or :func:`coupled_closed_loop`.
        tol: eigenvalue tolerance of the re-checks (relative to max eig(P)).
        max_depth: bisection depth of the arbitrary-switching search.
        max_dwell_steps: longest dwell time searched [ticks].
    """
    if not loops:
        raise ParameterError("switching certificate needs at least one gain set; got none")
    require_positive("k_max", k_max, allow_zero=True)

    # One balancing similarity for every set (LAPACK's gebal on the first set at k_max): it
    # changes neither whether a common P exists nor the dwell-time LMIs, only Clarabel's
    # accuracy, which the filter's fast states otherwise spoil at stiff bodies.
    _, (scale, _) = scipy.linalg.matrix_balance(
        closed_loop(loops[0], float(k_max)), permute=False, separate=True
    )

    def matrices(k: float) -> list[np.ndarray]:
        return [closed_loop(p, k) * scale[None, :] / scale[:, None] for p in loops]

    grid = sorted({0.0, float(k_max), *(float(k) for k in stiffnesses if 0.0 <= k <= k_max)})
    rho = max(_rho(A) for k in np.linspace(0.0, k_max, 51) for A in matrices(float(k)))
    rho = max(rho, *(_rho(A) for k in grid for A in matrices(k)))
    indep = (
        f"largest spectral radius of one gain set over k in [0, {k_max:g}] N/m: {rho:.6f} "
        f"(loop model {closed_loop.__name__})"
    )
    if len(loops) == 1 and rho < 1.0:
        return SwitchingCertificate(
            True,
            "arbitrary",
            math.nan,
            0,
            0.0,
            [],
            rho,
            f"one distinct gain set: nothing switches (the stop thresholds differ, which the "
            f"linear loop does not see); its stability over the stiffness range is the design's "
            f"robust_stability certificate; {indep}",
        )
    found = piecewise_common_lyapunov(matrices, k_max, tol, max_depth)
    if found.holds:
        return SwitchingCertificate(
            True,
            "arbitrary",
            found.margin,
            0,
            0.0,
            [],
            rho,
            f"common quadratic Lyapunov function for all {len(loops)} gain set(s) on "
            f"{len(found.pieces)} piece(s) of [0, {k_max:g}] N/m (Clarabel optimal, re-checked:"
            f" P >= I, P - A_i^T P A_i > 0 at tol {tol:g}): stable under arbitrary switching;"
            f" smallest certified decay per step {found.margin:.3e}; {indep}",
        )
    a, b = found.failed_piece
    no_common = f"no common quadratic Lyapunov function on k in [{a:g}, {b:g}] N/m"
    if rho >= 1.0:
        why = "a gain set is unstable by itself, which no dwell time restores"
        return _no_certificate(grid, rho, f"{no_common}; {why}; {indep}")
    dt = loops[0].dt
    steps = [min_dwell_steps(matrices(k), tol, max_dwell_steps) for k in grid]
    if any(n is None for n in steps):
        worst = grid[steps.index(None)]
        why = f"no dwell time up to {max_dwell_steps} ticks certifies k = {worst:g} N/m"
        return _no_certificate(grid, rho, f"{no_common}; {why}; {indep}")
    n = max(steps)
    at = ", ".join(f"{k:g}: {s}" for k, s in zip(grid, steps, strict=True))
    return SwitchingCertificate(
        True,
        "dwell_time",
        math.nan,
        int(n),
        float(n * dt),
        grid,
        rho,
        f"{no_common} (arbitrary switching not certified); stable when each gain set is kept "
        f"at least {n} ticks ({n * dt:g} s): dwell-time LMIs P_i - A_i^T P_i A_i > 0, "
        f"P_i - (A_i^N)^T P_j A_i^N > 0 (Clarabel optimal, re-checked at tol {tol:g}) at the "
        f"constant body stiffnesses [N/m]: ticks {{{at}}}; {indep}",
    )


def _no_certificate(grid: list[float], rho: float, detail: str) -> SwitchingCertificate:
    return SwitchingCertificate(False, "none", math.nan, None, None, grid, rho, detail)


def min_dwell_steps(
    matrices: Sequence[np.ndarray], tol: float = EIG_TOL, max_steps: int = MAX_DWELL_STEPS
) -> int | None:
    """Smallest dwell time N [ticks] certified by the dwell-time LMIs (module docstring).

    Returns None when none up to ``max_steps`` is certified (or a matrix is unstable).
    """
    if any(_rho(A) >= 1.0 for A in matrices):
        return None
    if dwell_lmis_hold(matrices, 1, tol):
        return 1
    lo, hi = 1, 2
    while not dwell_lmis_hold(matrices, hi, tol):
        lo, hi = hi, 2 * hi
        if hi > max_steps:
            if not dwell_lmis_hold(matrices, max_steps, tol):
                return None
            hi = max_steps
            break
    while hi - lo > 1:  # lo fails, hi holds
        mid = (lo + hi) // 2
        if dwell_lmis_hold(matrices, mid, tol):
            hi = mid
        else:
            lo = mid
    return hi


def dwell_lmis_hold(matrices: Sequence[np.ndarray], steps: int, tol: float = EIG_TOL) -> bool:
    """Whether P_i exist with the dwell-time LMIs for ``steps`` ticks (solved and re-checked)."""
    n = matrices[0].shape[0]
    eye = np.eye(n)
    powers = [np.linalg.matrix_power(A, int(steps)) for A in matrices]
    P = [cp.Variable((n, n), symmetric=True) for _ in matrices]
    s = cp.Variable()
    cons = []
    for i, A in enumerate(matrices):
        cons += [P[i] >> eye, P[i] << s * eye, _sym(P[i] - A.T @ P[i] @ A) >> eye]
        for j in range(len(matrices)):
            if j != i:
                cons.append(_sym(P[i] - powers[i].T @ P[j] @ powers[i]) >> eye)
    status = solve_clarabel(cp.Problem(cp.Minimize(s), cons))
    if status != cp.OPTIMAL or any(p.value is None for p in P):
        return False
    Pv = [0.5 * (p.value + p.value.T) for p in P]
    scale = max(float(np.linalg.eigvalsh(p).max()) for p in Pv)
    gaps = [float(np.linalg.eigvalsh(p).min()) for p in Pv]
    for i, A in enumerate(matrices):
        gaps.append(float(np.linalg.eigvalsh(Pv[i] - A.T @ Pv[i] @ A).min()))
        for j in range(len(matrices)):
            if j != i:
                Q = Pv[i] - powers[i].T @ Pv[j] @ powers[i]
                gaps.append(float(np.linalg.eigvalsh(0.5 * (Q + Q.T)).min()))
    return min(gaps) > tol * scale


def switched_trajectory(
    matrices: Sequence[np.ndarray], sequence: Sequence[int], z0: np.ndarray
) -> np.ndarray:
    """States of ``z+ = A_sigma z`` for the switching ``sequence`` (one mode index per tick).

    Returns:
        (len(sequence) + 1, n) array, row 0 = ``z0``.
    """
    out = [np.asarray(z0, dtype=float)]
    for mode in sequence:
        out.append(matrices[mode] @ out[-1])
    return np.vstack(out)


def periodic_sequence(steps: Sequence[int], periods: int) -> list[int]:
    """Mode i held ``steps[i]`` ticks, the modes in turn, ``periods`` times."""
    one = [i for i, n in enumerate(steps) for _ in range(int(n))]
    return one * int(periods)


def _sym(M):
    return 0.5 * (M + M.T)


def _rho(A) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())
