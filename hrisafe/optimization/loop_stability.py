"""The coupled 1 kHz interaction loop along one axis, and the upper bound on K it sets.

The admittance filter (M [kg], B [N s/m], K [N/m]) feeds the Cartesian PD (Kp, Kd), which acts
with one sample of delay (plus ``latency`` samples) on the arm's operational-space mass Lambda
[kg] along the axis (:func:`arm_axis.arm_axis`); the person presses back with the region's
spring k [N/m], and the momentum observer closes the loop, reporting the contact force plus
what its model of the arm gets wrong. Linearised with the contact engaged (the stop off), one
tick is ``z+ = A z``; the loop is stable iff the spectral radius of A is below 1.

:func:`stiffness_interval` scans K upward at fixed (B, M) over every corner of
:class:`LoopBands` (arm-mass band, latency samples, body mass band) and a grid of the person's
stiffness range, and returns the first interval of K [N/m] where every oscillating mode stays
inside ``1 - margin`` (:data:`DECAY_MARGIN`) and every real one inside the unit circle, its
ends bisected to :data:`K_RESOLUTION`. :func:`axis_bands` builds the bands of any axis. Why the
interval has two ends, and the observer's model error: docs/derivations.md, section "Loop
stability".
"""

from __future__ import annotations

import dataclasses as dc
import functools
import math

import numpy as np

from hrisafe.defaults import KP_POSITION, TIME_STEP
from hrisafe.errors import require_in_range, require_positive
from hrisafe.models.gen3 import ActuatorModel
from hrisafe.optimization.arm_axis import arm_axis
from hrisafe.optimization.closed_forms import ESTIMATOR_GAIN
from hrisafe.optimization.reduced_model import KD_POSITION

#: Stated stability margin: every oscillating or alternating mode inside 1 - DECAY_MARGIN
#: per tick (its amplitude time constant under dt / DECAY_MARGIN = 10 s at 1 kHz); slow real
#: modes (an overdamped filter creeping back) need only be inside the unit circle.
DECAY_MARGIN = 1e-4
#: Relative resolution of the bisected stiffness bound [-].
K_RESOLUTION = 0.01
#: Samples of the person's stiffness range [0, k_max] checked per corner.
NUM_STIFFNESS_SAMPLES = 13
#: Points per decade of the coarse K scan before bisection (an unstable band narrower than a
#: factor 10**(1/SCAN_PER_DECADE) in K can fall between two points; the final design is
#: checked at its own gains by :func:`robust_radius` and certified by Clarabel).
SCAN_PER_DECADE = 6
#: Largest K the scan looks at [N/m] (beyond every filter's Jury bound for M <= 10 kg).
K_SCAN_MAX = 1e9


@dc.dataclass(frozen=True)
class AxisLoop:
    """One linear loop along an axis: the controller, the true arm, the estimator, the person.

    ``model_arm_mass`` / ``model_arm_damping`` are what the observer believes (None: the truth).
    """

    mass: float  # [kg] admittance M
    damping: float  # [N s/m] admittance B
    stiffness: float  # [N/m] admittance K
    arm_mass: float  # [kg] true operational-space mass Lambda along the axis
    arm_damping: float  # [N s/m] true joint damping seen at the tool
    human_stiffness: float  # [N/m] k, contact engaged
    human_mass: float | None = None  # [kg] m_H behind the spring; None: wall-backed (clamping)
    kp: float = KP_POSITION  # [N/m]
    kd: float = KD_POSITION  # [N s/m]
    model_arm_mass: float | None = None  # [kg] the observer's Lambda
    model_arm_damping: float | None = None  # [N s/m] the observer's b
    estimator_alpha: float = 1.0 - math.exp(-ESTIMATOR_GAIN * TIME_STEP)  # [-] per tick
    lowpass_alpha: float = 0.0  # [-] per tick, 1 - exp(-2 pi f_c dt); 0: no low-pass
    latency: int = 0  # [samples] of measurement delay beyond the loop's own one
    dt: float = TIME_STEP  # [s]


@dc.dataclass(frozen=True)
class _Layout:
    """Indices of the state of an :class:`AxisLoop` (module docstring)."""

    latency: int
    lowpass: bool
    body: bool

    @property
    def names(self) -> tuple[str, ...]:
        names = ["filter_p", "filter_v", "x", "v", "v_prev", "u", "f_hat"]
        names += ["f_lp"] if self.lowpass else []
        names += ["x_h", "v_h"] if self.body else []
        for i in range(1, self.latency + 1):
            names += [f"x_d{i}", f"v_d{i}", f"e_d{i}"]  # delayed x, v and observer input
        return tuple(names)

    def index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}


def _parts(loop: AxisLoop) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A0, A_K, A_k): the tick is A0 + K A_K + k A_k (module docstring)."""
    lay = _Layout(loop.latency, loop.lowpass_alpha > 0.0, loop.human_mass is not None)
    ix = lay.index()
    n = len(ix)
    dt, lam = loop.dt, loop.arm_mass
    d_mass = (loop.arm_mass if loop.model_arm_mass is None else loop.model_arm_mass) - lam
    d_damp = (
        loop.arm_damping if loop.model_arm_damping is None else loop.model_arm_damping
    ) - loop.arm_damping
    mats = {name: np.zeros((n, n)) for name in ("0", "K", "k")}

    def add(which, row, col, value):
        mats[which][ix[row], ix[col]] += value

    # Contact force f = k (x - x_h) as a row vector of the state (per unit k).
    f_row = {"x": 1.0} | ({"x_h": -1.0} if lay.body else {})
    # Observer input e = -f + d_mass (v - v_prev) / dt + d_damp v  (k part and k-free part).
    e0 = {"v": d_mass / dt + d_damp, "v_prev": -d_mass / dt}
    # Measured signals: the current ones, or the last entry of the delay line.
    last = loop.latency
    x_m, v_m = ("x", "v") if last == 0 else (f"x_d{last}", f"v_d{last}")
    a, beta = loop.estimator_alpha, loop.lowpass_alpha
    # Estimator: f_hat+ = (1 - a) f_hat + a e_m.
    add("0", "f_hat", "f_hat", 1.0 - a)
    if last == 0:
        for col, val in e0.items():
            add("0", "f_hat", col, a * val)
        for col, val in f_row.items():
            add("k", "f_hat", col, -a * val)
    else:
        add("0", "f_hat", f"e_d{last}", a)
    force_in = "f_hat"
    if lay.lowpass:  # f_lp+ = (1 - beta) f_lp + beta f_hat
        add("0", "f_lp", "f_lp", 1.0 - beta)
        add("0", "f_lp", "f_hat", beta)
        force_in = "f_lp"
    # Filter (semi-implicit Euler, reference at 0, where either law's state is (p_adm, v_adm)):
    # v+ = v + dt/M (F - B v - K p).
    M, B = loop.mass, loop.damping
    filter_v_row = {force_in: dt / M, "filter_v": 1.0 - dt * B / M}
    for col, val in filter_v_row.items():
        add("0", "filter_v", col, val)
        add("0", "filter_p", col, dt * val)
    add("0", "filter_p", "filter_p", 1.0)
    add("K", "filter_v", "filter_p", -dt / M)
    add("K", "filter_p", "filter_p", -dt * dt / M)
    # PD from the measured state, held for the next plant step.
    for col, val in {
        "filter_p": loop.kp,
        x_m: -loop.kp,
        "filter_v": loop.kd,
        v_m: -loop.kd,
    }.items():
        add("0", "u", col, val)
    # Plant: v+ = v + dt/Lambda (u - f - b v); x+ = x + dt v+.
    for col, val in {"v": 1.0 - dt * loop.arm_damping / lam, "u": dt / lam}.items():
        add("0", "v", col, val)
        add("0", "x", col, dt * val)
    add("0", "x", "x", 1.0)
    for col, val in f_row.items():
        add("k", "v", col, -dt / lam * val)
        add("k", "x", col, -dt * dt / lam * val)
    add("0", "v_prev", "v", 1.0)
    if lay.body:  # v_h+ = v_h + dt f / m_H; x_h+ = x_h + dt v_h+
        add("0", "v_h", "v_h", 1.0)
        add("0", "x_h", "v_h", dt)
        add("0", "x_h", "x_h", 1.0)
        for col, val in f_row.items():
            add("k", "v_h", col, dt / loop.human_mass * val)
            add("k", "x_h", col, dt * dt / loop.human_mass * val)
    # Delay lines: entry 1 takes the current value, entry i the previous entry i - 1.
    for i in range(1, last + 1):
        for sig, src in (("x", "x"), ("v", "v")):
            add("0", f"{sig}_d{i}", src if i == 1 else f"{sig}_d{i - 1}", 1.0)
        if i == 1:
            for col, val in e0.items():
                add("0", "e_d1", col, val)
            for col, val in f_row.items():
                add("k", "e_d1", col, -val)
        else:
            add("0", f"e_d{i}", f"e_d{i - 1}", 1.0)
    return mats["0"], mats["K"], mats["k"]


def state_names(loop: AxisLoop) -> tuple[str, ...]:
    """Names of the state of ``loop``'s tick, in the order of :func:`tick_matrix`."""
    return _Layout(loop.latency, loop.lowpass_alpha > 0.0, loop.human_mass is not None).names


def tick_matrix(loop: AxisLoop) -> np.ndarray:
    """The closed-loop tick ``z+ = A z`` of ``loop`` (states :func:`state_names`)."""
    A0, AK, Ak = _parts(loop)
    return A0 + loop.stiffness * AK + loop.human_stiffness * Ak


def spectral_radius(loop: AxisLoop) -> float:
    """Largest eigenvalue magnitude of :func:`tick_matrix` [-]."""
    return float(np.abs(np.linalg.eigvals(tick_matrix(loop))).max())


# ----------------------------------------------------------------------------------------------
# The uncertainty bands and the robust bound on K


@dc.dataclass(frozen=True)
class LoopBands:
    """What the bound must hold over, along one axis.

    Attributes:
        arm_masses: true operational-space masses [kg] checked (the band's ends); the observer
            always believes ``model_arm_mass``.
        model_arm_mass, arm_damping: the nominal Lambda [kg] and b [N s/m] (the observer's).
        latencies: measurement delays [samples] checked.
        human_stiffness_max: top of the person's stiffness range [N/m] (the range is [0, max]).
        human_masses: body masses [kg] checked behind the spring (None: wall-backed).
        kp, kd, estimator_alpha, lowpass_alpha, dt: the controller and estimator.
    """

    arm_masses: tuple[float, ...]
    model_arm_mass: float
    arm_damping: float
    latencies: tuple[int, ...]
    human_stiffness_max: float
    human_masses: tuple[float | None, ...] = (None,)
    kp: float = KP_POSITION
    kd: float = KD_POSITION
    estimator_alpha: float = 1.0 - math.exp(-ESTIMATOR_GAIN * TIME_STEP)
    lowpass_alpha: float = 0.0
    dt: float = TIME_STEP

    def loops(self, mass: float, damping: float) -> list[AxisLoop]:
        """One :class:`AxisLoop` per corner at K = 0, k = 0 (the affine parts carry K and k)."""
        return [
            AxisLoop(
                mass=mass,
                damping=damping,
                stiffness=0.0,
                arm_mass=lam,
                arm_damping=self.arm_damping,
                human_stiffness=0.0,
                human_mass=m_h,
                kp=self.kp,
                kd=self.kd,
                model_arm_mass=self.model_arm_mass,
                estimator_alpha=self.estimator_alpha,
                lowpass_alpha=self.lowpass_alpha,
                latency=lat,
                dt=self.dt,
            )
            for lam in self.arm_masses
            for lat in self.latencies
            for m_h in self.human_masses
        ]


def axis_bands(
    human_stiffness_max: float,
    human_mass: float | None = None,
    direction=(0.0, -1.0, 0.0),
    payload_max: float = 0.5,
    rotor_inertia_scale: tuple[float, float] = (0.7, 1.3),
    latencies: tuple[int, ...] = (0, 1, 2),
    human_mass_scale: tuple[float, float] = (0.75, 1.25),
    arm_mass: float | None = None,
    arm_damping: float | None = None,
    **controller,
) -> LoopBands:
    """The bands of the ``gen3_realistic`` uncertainty set along ``direction`` at HOME_Q.

    The true Lambda runs from the arm with the rotor inertia at its lowest scale to the arm at
    its highest scale plus the payload (a point mass at the flange adds exactly its mass to the
    translational operational-space mass matrix; along one axis this is an upper bound).
    ``human_stiffness_max`` [N/m] is the top of the person's range (the caller scales it);
    ``human_mass`` [kg] None: wall-backed only, else also the free body at its mass band.
    ``arm_mass`` / ``arm_damping``: the nominal Lambda [kg] and b [N s/m] if not the Drake
    arm's (the band keeps its ratios to the nominal). ``controller``: kp, kd,
    estimator_alpha, lowpass_alpha, dt for :class:`LoopBands`.
    """
    require_positive("human_stiffness_max", human_stiffness_max, allow_zero=True)
    require_positive("payload_max", payload_max, allow_zero=True)
    direction = tuple(float(c) for c in direction)
    nominal = arm_axis(direction)
    lam = nominal.mass if arm_mass is None else float(arm_mass)
    lo, hi = (_scaled_arm_mass(direction, s) * lam / nominal.mass for s in rotor_inertia_scale)
    masses: tuple[float | None, ...] = (None,)
    if human_mass is not None:
        masses = (None,) + tuple(human_mass * s for s in human_mass_scale)
    return LoopBands(
        arm_masses=(min(lo, hi), max(lo, hi) + payload_max),
        model_arm_mass=lam,
        arm_damping=nominal.damping if arm_damping is None else float(arm_damping),
        latencies=tuple(int(v) for v in latencies),
        human_stiffness_max=float(human_stiffness_max),
        human_masses=masses,
        **controller,
    )


@functools.lru_cache(maxsize=16)
def _scaled_arm_mass(direction: tuple, scale: float) -> float:
    base = ActuatorModel()
    scaled = dc.replace(base, rotor_inertia=[scale * r for r in base.rotor_inertia])
    return arm_axis(direction, actuator=scaled).mass


def _human_grid(bands: LoopBands) -> np.ndarray:
    return np.linspace(0.0, bands.human_stiffness_max, NUM_STIFFNESS_SAMPLES)


def _batched_radius(parts, stiffnesses: np.ndarray, human: np.ndarray, margin: float = 0.0):
    """Robust margin radius for each K of ``stiffnesses`` (max over corners and ``human``).

    The radius of an eigenvalue is |z|, except that a positive real one counts as
    ``z - margin``: slow real modes (an overdamped filter creeping back, time constant B/K)
    need only be inside the unit circle, while oscillating and alternating modes, the ones
    that go unstable in this loop, must keep the margin. ``margin = 0`` gives the spectral
    radius. A free body (``parts`` of a loop with a body mass) is checked at k > 0 only:
    detached, it drifts (two eigenvalues at 1), which is no property of the loop.
    """
    worst = np.zeros(stiffnesses.size)
    for A0, AK, Ak, free_body in parts:
        k = human[human > 0.0] if free_body else human
        A = (
            A0[None, None]
            + stiffnesses[:, None, None, None] * AK[None, None]
            + k[None, :, None, None] * Ak[None, None]
        )
        z = np.linalg.eigvals(A)
        radius = np.abs(z)
        slow = (np.abs(z.imag) <= 1e-12) & (z.real > 0.0)
        radius = np.where(slow, radius - margin, radius)
        worst = np.maximum(worst, radius.max(axis=-1).max(axis=-1))
    return worst


def _corner_parts(bands: LoopBands, mass: float, damping: float) -> list:
    return [(*_parts(loop), loop.human_mass is not None) for loop in bands.loops(mass, damping)]


def robust_radius(bands: LoopBands, mass: float, damping: float, stiffness: float) -> float:
    """Largest spectral radius over the bands' corners and the person's stiffness range [-]."""
    parts = _corner_parts(bands, mass, damping)
    return float(_batched_radius(parts, np.array([float(stiffness)]), _human_grid(bands))[0])


def robustly_stable(
    bands: LoopBands, mass: float, damping: float, stiffness: float, margin: float = DECAY_MARGIN
) -> bool:
    """Every corner and sampled k keeps every oscillating mode within ``1 - margin`` (and every
    real one inside the unit circle)."""
    parts = _corner_parts(bands, mass, damping)
    radius = _batched_radius(parts, np.array([float(stiffness)]), _human_grid(bands), margin)
    return bool(radius[0] <= 1.0 - margin)


def filter_jury_limit(mass: float, damping: float, dt: float = TIME_STEP) -> float:
    """K [N/m] at which the semi-implicit filter alone reaches the unit circle (Jury, order 2).

    Characteristic polynomial z^2 - (2 - b - kap) z + (1 - b), b = B dt/M, kap = K dt^2/M:
    stable iff b < 2 and kap < 4 - 2 b, so K < (4 - 2 B dt / M) M / dt^2 (0 when b >= 2).
    """
    b = damping * dt / mass
    return max(0.0, (4.0 - 2.0 * b) * mass / dt**2)


@dc.dataclass(frozen=True)
class StiffnessInterval:
    """The first robustly stable interval of K at fixed (M, B) [N/m]; empty if low > high."""

    low: float  # [N/m]
    high: float  # [N/m]

    @property
    def empty(self) -> bool:
        return self.low > self.high


def jury_stiffness_at_zeta(
    mass: float, zeta: float, margin: float = 0.0, dt: float = TIME_STEP
) -> float:
    """The K [N/m] where B = 2 zeta sqrt(K M) meets the filter's Jury bound with ``margin``.

    K dt^2/M = 4 - 2 B dt/M - margin with B = 2 zeta sqrt(K M): in x = sqrt(K),
    (dt^2/M) x^2 + (4 zeta dt / sqrt(M)) x - (4 - margin) = 0, the positive root squared.
    """
    a, b, c = dt**2 / mass, 4.0 * zeta * dt / math.sqrt(mass), -(4.0 - margin)
    return ((-b + math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)) ** 2


def stiffness_interval(
    bands: LoopBands,
    mass: float,
    damping: float,
    margin: float = DECAY_MARGIN,
    resolution: float = K_RESOLUTION,
    k_min: float = 1.0,
    k_top: float = K_SCAN_MAX,
) -> StiffnessInterval:
    """The lowest interval [low, high] of K in [``k_min``, top] where the loop is robustly stable.

    The test is :func:`robustly_stable` (every corner of ``bands``, the person's stiffness on
    :data:`NUM_STIFFNESS_SAMPLES` points of [0, max]), on a log grid of K
    (:data:`SCAN_PER_DECADE`) from ``k_min`` to top, the lower of ``k_top`` and the filter's
    Jury bound; both ends are bisected in log K to ``resolution`` (inwards: every K of the
    returned interval passed). Below ``low`` the damping is too small for the lagged contact
    stiffness (B under about k_eff times the estimator's and the loop's delays); above
    ``high`` the filter's mode meets the PD's contact mode, or the filter's Jury bound.
    """
    require_positive("mass", mass)
    require_positive("damping", damping, allow_zero=True)
    require_in_range("margin", margin, lower=0.0, upper=1.0, upper_inclusive=False)
    require_positive("resolution", resolution)
    top = min(k_top, filter_jury_limit(mass, damping, bands.dt))
    if top <= k_min:
        return StiffnessInterval(math.inf, 0.0)
    parts = _corner_parts(bands, mass, damping)
    human = _human_grid(bands)

    def stable(k: float) -> bool:
        radius = _batched_radius(parts, np.array([k]), human, margin)[0]
        return bool(radius <= 1.0 - margin)

    def edge(good: float, bad: float) -> float:
        while max(good, bad) / min(good, bad) > 1.0 + resolution:
            mid = math.sqrt(good * bad)
            good, bad = (mid, bad) if stable(mid) else (good, mid)
        return good

    num = max(2, int(math.ceil(SCAN_PER_DECADE * math.log10(top / k_min))) + 1)
    grid = np.geomspace(k_min, top, num)
    ok = _batched_radius(parts, grid, human, margin) <= 1.0 - margin
    if not ok.any():
        return StiffnessInterval(math.inf, 0.0)
    first = int(np.argmax(ok))
    low = float(grid[0]) if first == 0 else edge(float(grid[first]), float(grid[first - 1]))
    after = np.flatnonzero(~ok[first:])
    if after.size == 0:
        return StiffnessInterval(low, float(top))
    j = first + int(after[0])
    return StiffnessInterval(low, edge(float(grid[j - 1]), float(grid[j])))


def stiffness_limit(bands: LoopBands, mass: float, damping: float, **kwargs) -> float:
    """The top of :func:`stiffness_interval` [N/m] (0 when no K is robustly stable)."""
    interval = stiffness_interval(bands, mass, damping, **kwargs)
    return 0.0 if interval.empty else interval.high
