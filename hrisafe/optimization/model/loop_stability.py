"""The coupled 1 kHz interaction loop along one axis, and the upper bound on K it sets.

The admittance filter (M [kg], B [N s/m], K [N/m]) feeds the Cartesian PD (Kp, Kd), which acts
with one sample of delay (plus ``latency`` samples) on the arm's operational-space mass Lambda
[kg] along the axis (:func:`arm_axis.arm_axis`); the person presses back with the region's
spring k [N/m], and the momentum observer closes the loop, reporting the contact force plus
what its model of the arm gets wrong. Linearised with the contact engaged (the stop off), one
tick is ``z+ = A z``; the loop is stable iff the spectral radius of A is below 1. The filter
runs the arm's discrete law (:class:`~hrisafe.systems.admittance_law.AdmittanceLaw`), stable
alone for every positive M, B, K; A is affine in k and K enters only the filter's two rows.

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

from hrisafe.defaults import CONTROL_PERIOD, KP_POSITION
from hrisafe.errors import require_in_range, require_positive
from hrisafe.models.gen3 import ActuatorModel
from hrisafe.optimization.model.arm_axis import arm_axis
from hrisafe.optimization.model.closed_forms import ESTIMATOR_GAIN
from hrisafe.optimization.model.reduced_model import KD_POSITION
from hrisafe.systems.admittance_law import discretise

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
#: Largest K the scan looks at [N/m] (ten times the design's stiffness box).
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
    estimator_alpha: float = 1.0 - math.exp(-ESTIMATOR_GAIN * CONTROL_PERIOD)  # [-] per tick
    lowpass_alpha: float = 0.0  # [-] per tick, 1 - exp(-2 pi f_c dt); 0: no low-pass
    latency: int = 0  # [samples] of measurement delay beyond the loop's own one
    dt: float = CONTROL_PERIOD  # [s]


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


@dc.dataclass(frozen=True)
class _Parts:
    """The tick of a loop as A0 + k A_k with the filter's rows (zero in A0) set per K."""

    A0: np.ndarray
    Ak: np.ndarray
    rows: tuple[int, int]  # filter_p, filter_v
    cols: tuple[int, int, int]  # filter_p, filter_v, the filter's force input
    free_body: bool


def _filter_blocks(mass: float, damping: float, stiffnesses, dt: float) -> np.ndarray:
    """(n, 2, 3): per K, the filter's rows [A | B_F] of the arm's discrete law (reference 0)."""
    out = np.empty((len(stiffnesses), 2, 3))
    for i, K in enumerate(stiffnesses):
        A, B = discretise(mass, damping, float(K), dt, tracking=False)
        out[i, :, 0:2] = A
        out[i, :, 2] = B[:, 2]
    return out


def _parts(loop: AxisLoop) -> _Parts:
    """The tick without the filter's rows, its k part and where the filter's rows go."""
    lay = _Layout(loop.latency, loop.lowpass_alpha > 0.0, loop.human_mass is not None)
    ix = lay.index()
    n = len(ix)
    dt, lam = loop.dt, loop.arm_mass
    d_mass = (loop.arm_mass if loop.model_arm_mass is None else loop.model_arm_mass) - lam
    d_damp = (
        loop.arm_damping if loop.model_arm_damping is None else loop.model_arm_damping
    ) - loop.arm_damping
    mats = {name: np.zeros((n, n)) for name in ("0", "k")}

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
    # Filter (reference at 0, where either law's state is (p_adm, v_adm)): its rows are the
    # discrete law's [A | B_F], set per K (_filter_blocks).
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
    return _Parts(
        mats["0"],
        mats["k"],
        (ix["filter_p"], ix["filter_v"]),
        (ix["filter_p"], ix["filter_v"], ix[force_in]),
        lay.body,
    )


def state_names(loop: AxisLoop) -> tuple[str, ...]:
    """Names of the state of ``loop``'s tick, in the order of :func:`tick_matrix`."""
    return _Layout(loop.latency, loop.lowpass_alpha > 0.0, loop.human_mass is not None).names


def tick_matrix(loop: AxisLoop) -> np.ndarray:
    """The closed-loop tick ``z+ = A z`` of ``loop`` (states :func:`state_names`)."""
    parts = _parts(loop)
    A = parts.A0 + loop.human_stiffness * parts.Ak
    block = _filter_blocks(loop.mass, loop.damping, [loop.stiffness], loop.dt)[0]
    A[np.ix_(parts.rows, parts.cols)] = block
    return A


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
    estimator_alpha: float = 1.0 - math.exp(-ESTIMATOR_GAIN * CONTROL_PERIOD)
    lowpass_alpha: float = 0.0
    dt: float = CONTROL_PERIOD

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


def _batched_radius(parts, blocks: np.ndarray, human: np.ndarray, margin: float = 0.0):
    """Robust margin radius for each K of the filter's ``blocks`` (max over corners and
    ``human``).

    The radius of an eigenvalue is |z|, except that a positive real one counts as
    ``z - margin``: slow real modes (an overdamped filter creeping back, time constant B/K)
    need only be inside the unit circle, while oscillating and alternating modes, the ones
    that go unstable in this loop, must keep the margin. ``margin = 0`` gives the spectral
    radius. A free body (``parts`` of a loop with a body mass) is checked at k > 0 only:
    detached, it drifts (two eigenvalues at 1), which is no property of the loop.
    """
    worst = np.zeros(blocks.shape[0])
    for part in parts:
        k = human[human > 0.0] if part.free_body else human
        A = np.repeat(
            (part.A0[None] + k[:, None, None] * part.Ak[None])[None], blocks.shape[0], axis=0
        )
        rows, cols = np.ix_(part.rows, part.cols)
        A[:, :, rows, cols] = blocks[:, None]
        z = np.linalg.eigvals(A)
        radius = np.abs(z)
        slow = (np.abs(z.imag) <= 1e-12) & (z.real > 0.0)
        radius = np.where(slow, radius - margin, radius)
        worst = np.maximum(worst, radius.max(axis=-1).max(axis=-1))
    return worst


def _corner_parts(bands: LoopBands, mass: float, damping: float) -> list[_Parts]:
    return [_parts(loop) for loop in bands.loops(mass, damping)]


def robust_radius(bands: LoopBands, mass: float, damping: float, stiffness: float) -> float:
    """Largest spectral radius over the bands' corners and the person's stiffness range [-]."""
    parts = _corner_parts(bands, mass, damping)
    blocks = _filter_blocks(mass, damping, [stiffness], bands.dt)
    return float(_batched_radius(parts, blocks, _human_grid(bands))[0])


def robustly_stable(
    bands: LoopBands, mass: float, damping: float, stiffness: float, margin: float = DECAY_MARGIN
) -> bool:
    """Every corner and sampled k keeps every oscillating mode within ``1 - margin`` (and every
    real one inside the unit circle)."""
    parts = _corner_parts(bands, mass, damping)
    blocks = _filter_blocks(mass, damping, [stiffness], bands.dt)
    radius = _batched_radius(parts, blocks, _human_grid(bands), margin)
    return bool(radius[0] <= 1.0 - margin)


@dc.dataclass(frozen=True)
class StiffnessInterval:
    """The first robustly stable interval of K at fixed (M, B) [N/m]; empty if low > high."""

    low: float  # [N/m]
    high: float  # [N/m]

    @property
    def empty(self) -> bool:
        return self.low > self.high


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
    (:data:`SCAN_PER_DECADE`) from ``k_min`` to ``k_top``; both ends are bisected in log K to
    ``resolution`` (inwards: every K of the returned interval passed). Below ``low`` the damping
    is too small for the lagged contact stiffness (B under about k_eff times the estimator's
    and the loop's delays); above ``high`` the filter's mode meets the PD's contact mode.
    """
    require_positive("mass", mass)
    require_positive("damping", damping, allow_zero=True)
    require_in_range("margin", margin, lower=0.0, upper=1.0, upper_inclusive=False)
    require_positive("resolution", resolution)
    top = float(k_top)
    if top <= k_min:
        return StiffnessInterval(math.inf, 0.0)
    parts = _corner_parts(bands, mass, damping)
    human = _human_grid(bands)

    def radius(stiffnesses) -> np.ndarray:
        blocks = _filter_blocks(mass, damping, stiffnesses, bands.dt)
        return _batched_radius(parts, blocks, human, margin)

    def stable(k: float) -> bool:
        return bool(radius([k])[0] <= 1.0 - margin)

    def edge(good: float, bad: float) -> float:
        while max(good, bad) / min(good, bad) > 1.0 + resolution:
            mid = math.sqrt(good * bad)
            good, bad = (mid, bad) if stable(mid) else (good, mid)
        return good

    num = max(2, int(math.ceil(SCAN_PER_DECADE * math.log10(top / k_min))) + 1)
    grid = np.geomspace(k_min, top, num)
    ok = radius(grid) <= 1.0 - margin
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
