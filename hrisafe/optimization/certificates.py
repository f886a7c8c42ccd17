"""Certificates of a gain design: robust stability and passivity, as SDPs (cvxpy + Clarabel).

* Robust stability of the interaction loop: the discretised loop in contact with a
  wall-backed body of stiffness k [N/m] (:func:`loop_matrices.interaction_matrices`, 1 kHz, one
  sample of PD delay, estimator lag) is ``z+ = A(k) z`` with ``A(k) = A0 + k A1``. A common
  quadratic Lyapunov function ``V = z^T P z`` with

      P >= I,   P - A_i^T P A_i >= I   at the vertices A(k_a), A(k_b)

  certifies every constant stiffness in [k_a, k_b] (and, within a piece, a stiffness varying in
  time); [0, k_max] is bisected into pieces when one P cannot serve the whole interval.
* Passivity of the admittance port (force F [N] held over the step to the filter's mean
  velocity over it, y = (p_k+1 - p_k) / dt [m/s]): the discrete KYP lemma in output-strict
  form, ``Delta V <= F y - t y^2``, an LMI in (P, t); maximise t [N s/m]. t >= 0 is passivity,
  t > 0 output-strict passivity; the closed form is t = B.

Every certificate passes ``solver=cp.CLARABEL``; any status other than ``optimal`` (also
``optimal_inaccurate``) is a failure, and the LMIs are re-checked with numpy eigenvalues at the
tolerance :data:`EIG_TOL`. Why the vertices suffice, the state balancing and the passivity
closed form: docs/derivations.md, section "Certificates".
"""

from __future__ import annotations

import dataclasses as dc

import cvxpy as cp
import numpy as np
import scipy.linalg

from hrisafe.errors import require_positive
from hrisafe.models.body_regions import load_region
from hrisafe.optimization.model import loop_matrices as lm
from hrisafe.optimization.model import reduced_model as rm

#: Tolerance of the eigenvalue re-check of an LMI (relative to the size of its terms).
EIG_TOL = 1e-7


@dc.dataclass(frozen=True)
class Certificate:
    """Outcome of one certificate.

    Attributes:
        holds: True when the solver reported ``optimal`` and the re-checked LMIs hold.
        margin: the certified margin (robust stability: certified decay per step
            min eig(P - A_i^T P A_i) / max eig(P); passivity: the output-strict passivity
            index t [N s/m]); negative or NaN when the certificate fails.
        detail: what was checked, the solver status and the independent check.
        stiffness_max: the certificate covers body stiffness in [0, stiffness_max] [N/m];
            None for one that does not depend on the body (passivity of the arm's port).
    """

    holds: bool
    margin: float
    detail: str
    stiffness_max: float | None = None  # [N/m]


def state_scaling(params: rm.LoopParams) -> np.ndarray:
    """Scaling of the interaction loop's states to metres (forces divided by Kp)."""
    # p_adm, v_adm, x, v in m, m/s; u and f_hat in N -> divide by Kp (N/m) to get metres.
    return np.diag([1.0, 1.0, 1.0, 1.0, 1.0 / params.kp, 1.0 / params.kp])


def balanced_scaling(params: rm.LoopParams, k_max: float) -> np.ndarray:
    """Diagonal S with S A S^-1 balanced (LAPACK's gebal on A(k_max), powers of 2).

    :func:`state_scaling` is not enough once K reaches 1e6 N/m (v_adm ~ 1e3 p_adm at the
    filter's 1000 rad/s): Clarabel then reports the LMIs inaccurate. A similarity does not
    change whether a common P exists.
    """
    A = lm.interaction_matrices(params, k_max)[0]
    _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return np.diag(1.0 / scale)


def robust_stability(
    params: rm.LoopParams,
    k_max: float | None = None,
    tol: float = EIG_TOL,
    max_depth: int = 7,
) -> Certificate:
    """Quadratic Lyapunov certificate of the interaction loop for every k in [0, k_max].

    One common P for the whole interval may not exist (the loop at k = 0 and at k = 10 kN/m are
    far apart), so the interval is bisected until each piece [k_a, k_b] has its own common P
    (vertices A(k_a), A(k_b)), at most ``2**max_depth`` pieces. This certifies every constant
    stiffness in [0, k_max]; the stiffness varying in time between pieces is not covered.

    Per piece, the SDP is: P >= I, P <= s I, P - A_i^T P A_i >= I at both vertices, minimise s.
    The LMI is homogeneous in P, so this is feasible iff a common P exists; the margin is the
    certified decay per step, ``min eig(P - A^T P A) / max eig(P)`` (V+ <= (1 - margin) V),
    re-computed with numpy; the smallest over the pieces is reported.

    Args:
        params: the loop (gains, arm, estimator).
        k_max: largest body stiffness [N/m]; ``params.human_stiffness`` by default.
        tol: eigenvalue tolerance of the re-check (relative to max eig(P)).
        max_depth: bisection depth.
    """
    k_max = params.human_stiffness if k_max is None else float(k_max)
    require_positive("k_max", k_max, allow_zero=True)
    S = balanced_scaling(params, k_max)
    Si = np.linalg.inv(S)

    def A_of(k):
        return S @ lm.interaction_matrices(params, k)[0] @ Si

    rho = _spectral_radius_grid(params, k_max)
    indep = f"independent check: max spectral radius over 201 k in [0, {k_max:g}] = {rho:.6f}"
    found = piecewise_common_lyapunov(lambda k: [A_of(k)], k_max, tol, max_depth)
    if not found.holds:
        a, b = found.failed_piece
        rho_ab = max(_rho(A_of(a)), _rho(A_of(b)))
        return Certificate(
            False,
            found.margin,
            f"no common quadratic Lyapunov function on k in [{a:g}, {b:g}] N/m after "
            f"{found.depth} bisections (Clarabel {found.status}); spectral radius at its ends "
            f"{rho_ab:.6f}; {indep}",
            k_max,
        )
    worst, a, b = min(found.pieces)
    detail = (
        f"{len(found.pieces)} piece(s) of [0, {k_max:g}] N/m each with a common P (Clarabel "
        f"optimal, re-checked: P >= I, P - A_i^T P A_i > 0 at tol {tol:g}); smallest certified "
        f"decay per step {worst:.3e} on [{a:g}, {b:g}]; {indep}"
    )
    return Certificate(True, float(worst), detail, k_max)


@dc.dataclass(frozen=True)
class PiecewiseLyapunov:
    """Outcome of :func:`piecewise_common_lyapunov`.

    Attributes:
        holds: every piece of [0, k_max] has a common P.
        pieces: (certified decay per step, k_a [N/m], k_b [N/m]) of every certified piece.
        margin: the smallest certified decay (NaN or <= 0 when it fails).
        failed_piece: (k_a, k_b) [N/m] of the piece without a common P at the depth limit.
        depth: bisections of the failed piece; status: the solver's status there.
    """

    holds: bool
    pieces: tuple[tuple[float, float, float], ...]
    margin: float
    failed_piece: tuple[float, float] | None = None
    depth: int = 0
    status: str = ""


def piecewise_common_lyapunov(
    vertices_at, k_max: float, tol: float = EIG_TOL, max_depth: int = 7
) -> PiecewiseLyapunov:
    """A common quadratic Lyapunov function per piece of the stiffness range [0, k_max].

    ``vertices_at(k)`` gives the closed-loop matrices (scaled states) at body stiffness k
    [N/m]: one per gain set. A piece [k_a, k_b] is certified when one P serves every matrix at
    both ends (each matrix is affine in k, so by the convexity argument of the module docstring
    it serves every k in the piece, and every switching among the gain sets there); a piece
    without one is bisected, at most ``max_depth`` times.
    """
    pieces = [(0.0, float(k_max), 0)]
    certified = []
    while pieces:
        a, b, depth = pieces.pop()
        ok, margin, status = _common_lyapunov([*vertices_at(a), *vertices_at(b)], tol)
        if ok:
            certified.append((margin, a, b))
        elif depth < max_depth and b > a:
            mid = 0.5 * (a + b)
            pieces += [(mid, b, depth + 1), (a, mid, depth + 1)]
        else:
            failed = float("nan") if margin is None else min(margin, 0.0)
            return PiecewiseLyapunov(False, tuple(certified), failed, (a, b), depth, status)
    return PiecewiseLyapunov(True, tuple(certified), float(min(certified)[0]))


def _common_lyapunov(vertices, tol):
    n = vertices[0].shape[0]
    eye = np.eye(n)
    P = cp.Variable((n, n), symmetric=True)
    s = cp.Variable()
    cons = [P >> eye, P << s * eye]
    for A in vertices:
        lhs = P - A.T @ P @ A
        cons.append(0.5 * (lhs + lhs.T) >> eye)
    status = solve_clarabel(cp.Problem(cp.Minimize(s), cons))
    if status != cp.OPTIMAL or P.value is None:
        return False, None, status
    Pv = 0.5 * (P.value + P.value.T)
    ev = np.linalg.eigvalsh(Pv)
    decay = min(float(np.linalg.eigvalsh(Pv - A.T @ Pv @ A).min()) for A in vertices)
    ok = ev.min() > 0 and decay > tol * ev.max()
    return bool(ok), decay / float(ev.max()), status


def _rho(A) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


def passivity(params: rm.LoopParams, tol: float = EIG_TOL) -> Certificate:
    """Discrete KYP (output-strict) certificate of the admittance port F -> v_adm."""
    A, B, C, D = lm.admittance_port_matrices(params)
    # Scale to O(1): input F = (M/dt) F~, storage V = (M/dt) V~, index t = (M/dt) t~; and
    # for a fast filter (omega dt > 0.1, omega = sqrt(K/M)) the state p = p~ / omega (p~ in
    # m/s, as v): at K = 1e6 N/m the LMI's entries otherwise span six orders and Clarabel is
    # inaccurate (the KYP LMI is invariant under the state change).
    omega = (params.stiffness / params.mass) ** 0.5  # [rad/s]
    T = np.diag([1.0 / omega if omega * params.dt > 0.1 else 1.0, 1.0])
    A, B, C = np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T
    unit = params.mass / params.dt  # [N s/m]
    Bs, Ds = B * unit, D * unit
    P = cp.Variable((2, 2), symmetric=True)
    ts = cp.Variable()
    lmi = _kyp(A, Bs, C, Ds, P, ts)
    prob = cp.Problem(cp.Maximize(ts), [P >> 0, lmi << 0, ts <= 4.0])
    status = solve_clarabel(prob)
    Bd = params.damping  # [N s/m]
    closed = Bd  # the module docstring
    indep = f"closed form t_max = B = {closed:.6g} N s/m"
    if status != cp.OPTIMAL or P.value is None:
        return Certificate(False, float("nan"), f"Clarabel status {status!r}; {indep}")
    Pv = 0.5 * (P.value + P.value.T)
    L = _kyp(A, Bs, C, Ds, Pv, float(ts.value), xp=np)
    scale = max(1.0, float(np.abs(Pv).max()))
    tv = float(ts.value) * unit  # [N s/m]
    worst = float(np.linalg.eigvalsh(L).max())
    lam_p = float(np.linalg.eigvalsh(Pv).min())
    lmi_ok = worst <= tol * scale and lam_p >= -tol * scale
    holds = lmi_ok and float(ts.value) > tol * scale
    if holds:
        what = "passive (output-strict)"
    elif lmi_ok and float(ts.value) > -tol * scale:
        what = "lossless at best: not strictly passive"
    else:
        what = "NOT passive: the filter can return more energy than it absorbed"
    detail = (
        f"port F -> v_adm(k+1), KYP LMI: Clarabel {status}, index t = {tv:.6g} N s/m; "
        f"re-check (scaled by M/dt) max eig(LMI) = {worst:.2e}, min eig(P) = {lam_p:.2e} "
        f"(tol {tol * scale:.1e});"
        f" {indep}; {what}"
    )
    return Certificate(bool(holds), tv, detail)


def certify(params: rm.LoopParams, k_max: float | None = None) -> dict[str, Certificate]:
    """All certificates of a loop: ``{"robust_stability": ..., "passivity": ...}``."""
    return {"robust_stability": robust_stability(params, k_max), "passivity": passivity(params)}


def certify_design(design, k_max: float | None = None) -> dict[str, Certificate]:
    """Certificates of a :class:`gain_design.GainDesign` (its motion axis, its body region),
    over body stiffness [0, ``k_max``] [N/m]: by default :func:`certified_stiffness`."""
    return certify(design_loop(design), certified_stiffness(design) if k_max is None else k_max)


def certified_stiffness(design) -> float:
    """The stiffest body the design's certificates must cover [N/m]: its region's k_H (the
    table's), times the uncertainty set's band on it (``robustness["stiffness_scale"]``, e.g.
    1.25 for ``gen3_realistic``) when the design is robust over a set."""
    k = load_region(design.region, design.table).spring_constant  # [N/m]
    band = (design.robustness or {}).get("stiffness_scale", 1.0)
    return float(k * max(1.0, float(band)))


def design_loop(design, disturbance: float | None = None) -> rm.LoopParams:
    """The reduced loop of a design along its motion axis, with its region's k_H and m_H.

    Args:
        design: a :class:`~hrisafe.optimization.design.design_spec.GainDesign`.
        disturbance: F_d along the motion [N] (signed); the design's by default.

    The stop threshold is the design's when it relies on the stop, else none (the certificates'
    linear loop has no stop, so it does not change them); the PD force is held at the design's
    force capacity (the linear loop has no saturation either).
    """
    region = load_region(design.region, design.table)
    return rm.LoopParams(
        mass=design.mass,
        damping=design.damping,
        stiffness=design.stiffness,
        law=design.law,
        speed=design.speed,
        disturbance=design.disturbance if disturbance is None else float(disturbance),
        arm_mass=design.arm_mass,
        human_stiffness=region.spring_constant,
        human_mass=region.effective_mass,
        stop_threshold=design.stop_threshold if design.rely_on_stop else None,
        force_capacity=design.force_capacity,
        dt=design.period,
    )


# ----------------------------------------------------------------------------------------------


def _kyp(A, B, C, D, P, t, xp=cp):
    """Discrete KYP matrix of Delta V - F y + t y^2 (must be <= 0), affine in (P, t).

    ``xp`` stacks the blocks: ``cp`` for the SDP's variables, ``np`` for the value at a solution.
    """
    top = xp.hstack([A.T @ P @ A - P, A.T @ P @ B])
    bot = xp.hstack([B.T @ P @ A, B.T @ P @ B])
    supply = np.block([[np.zeros((2, 2)), 0.5 * C.T], [0.5 * C, D]])
    CD = np.hstack([C, D])
    M = xp.vstack([top, bot]) - supply + t * (CD.T @ CD)
    return 0.5 * (M + M.T)


def solve_clarabel(prob: cp.Problem) -> str:
    """Solve with Clarabel; its status, or the solver error as text."""
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as err:
        return f"solver error: {err}"
    return str(prob.status)


def _spectral_radius_grid(params: rm.LoopParams, k_max: float, num: int = 201) -> float:
    return max(
        float(np.abs(np.linalg.eigvals(lm.interaction_matrices(params, k)[0])).max())
        for k in np.linspace(0.0, k_max, num)
    )
