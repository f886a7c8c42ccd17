"""What an uncertainty set does to the stop: the worst estimate error, extra delay and bands.

The stop trips when the estimated force |F_hat| passes the threshold T. Over an uncertainty set
(:mod:`hrisafe.analysis.uncertainty`, e.g. the built-in ``gen3_realistic``) the threshold is
squeezed from both sides:

* **below** (no false stop): in free motion nobody touches the arm, yet the estimate reads the
  design's disturbance F_d, an unmodelled payload (weight and inertia), unmodelled Coulomb
  friction, the torque sensors' bias and noise, and the inertia the model gets wrong. Their
  magnitudes add (triangle inequality) into the **floor**; T must lie above it;
* **above** (the limit holds): in clamping the estimate may read low by the bias and the noise
  along the task axis, and it arrives ``latency`` samples late, during which the force keeps
  rising at the quasi-static rate r; so the peak may exceed the nominal one by
  ``r * latency * dt + bias + k sigma``. The region's stiffness and mass bands raise r and the
  collision peak: the design's reduced loop takes their largest values.

A joint-torque error tau maps to the tool as the estimator maps it: F = (J J^T + l^2 I)^-1 J tau
(``external_wrench_estimator.DLS_DAMPING``) with J the flange Jacobian, evaluated at the start,
middle and end of the task's path (the largest value is kept). A per-joint bound |tau_i| <= b
maps to at most ``b max_s |A s|`` over the sign vectors s (a box's image is largest at a vertex).
Noise of std sigma per joint passes the observer's first-order filter (weight alpha = 1 -
exp(-g dt)): its std is sigma sqrt(alpha / (2 - alpha)) |row| per axis.

Every bound comes from the set's own ``low``/``high``; keys the bounds do not model are listed
(``unmodelled``), so the campaign (``hrisafe verify``) stays the judge of them.
"""

from __future__ import annotations

import dataclasses as dc
import functools
import itertools
import math

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.analysis.uncertainty import UncertaintySet, load_uncertainty
from hrisafe.defaults import THESIS_P_DESIRED, THESIS_P_HOME
from hrisafe.diagrams.ik import solve_flange_position
from hrisafe.errors import require_positive
from hrisafe.models.gen3 import HOME_Q, NUM_JOINTS, ActuatorModel, make_gen3_plant
from hrisafe.optimization.model.arm_axis import arm_axis
from hrisafe.systems.external_wrench_estimator import DLS_DAMPING

#: Standard gravity [m/s^2] (ISO 80000-3).
GRAVITY = 9.80665
#: Noise sigmas in the overshoot bound [-] (one-sided 3 sigma: the estimate reads low by more
#: at the crossing with probability 0.13 %).
OVERSHOOT_SIGMAS = 3.0
#: Noise sigmas in the false-stop floor [-]. ASSUMPTION: 4.5 sigma, a one-sided 3.4e-6 chance
#: per independent sample; a 12 s run at the observer's 5 ms correlation holds ~2,400 of them.
FLOOR_SIGMAS = 4.5

#: The floor's terms that come from the torque sensors (scaled by ``RobustBounds.scaled``).
SENSOR_FLOOR_PARTS = ("bias", "noise")

#: Which set keys each bound reads (the torque samples are corrupted in one place: the sensors).
LATENCY_KEYS = ("sensing.latency_steps",)
BIAS_KEYS = ("sensing.torque_bias",)
NOISE_KEYS = ("sensing.torque_noise_std",)
PAYLOAD_KEYS = ("world.payload_mass",)
FRICTION_KEYS = ("world.coulomb_friction",)
ROTOR_KEYS = ("world.rotor_inertia_scale",)
STIFFNESS_KEYS = ("human.stiffness_scale",)
MASS_KEYS = ("human.mass_scale",)
MODELLED = (
    LATENCY_KEYS
    + BIAS_KEYS
    + NOISE_KEYS
    + PAYLOAD_KEYS
    + FRICTION_KEYS
    + ROTOR_KEYS
    + STIFFNESS_KEYS
    + MASS_KEYS
)


@dc.dataclass(frozen=True)
class TorqueToForce:
    """How joint-torque errors reach the estimated tool force, worst over the path's poses.

    Attributes:
        vertex_axis: max over sign vectors s of |a . s| for the task-axis row a [N per N m].
        vertex_norm: max over s of |A s| for the 3 force rows A [N per N m].
        row_axis: |a|, the task-axis std per unit joint noise [N per N m].
        row_norm: the Frobenius norm of A, the force-vector std per unit noise [N per N m].
    """

    vertex_axis: float
    vertex_norm: float
    row_axis: float
    row_norm: float


@dc.dataclass(frozen=True)
class RobustBounds:
    """The worst case of an uncertainty set as the design uses it (module docstring).

    Attributes:
        set_name: the uncertainty set.
        latency_steps: largest latency beyond the loop's own sample [samples].
        stiffness_scale, mass_scale: largest factors on the region's k_H and m_H [-].
        bias_axis: largest bias of the estimate along the task axis [N].
        noise_axis: std of the estimate's noise along the task axis [N].
        floor: bound on |F_hat| in free motion at rest acceleration, the sum of
            ``floor_parts`` [N] (:meth:`floor_at` adds the unmodelled mass times the
            acceleration).
        floor_parts: the floor's terms [N] by name (disturbance, payload weight, friction,
            bias, noise).
        unmodelled: keys of the set these bounds do not cover.
        dt: control period [s].
    """

    set_name: str
    latency_steps: int
    stiffness_scale: float
    mass_scale: float
    bias_axis: float  # [N]
    noise_axis: float  # [N]
    floor: float  # [N]
    floor_parts: dict
    unmodelled: tuple[str, ...]
    dt: float  # [s]
    unmodelled_mass: float = 0.0  # [kg] payload plus the rotor inertia's error at the tool

    def floor_at(self, peak_acceleration: float) -> float:
        """The floor [N] with the unmodelled mass seen at a free-motion peak acceleration."""
        require_positive("peak_acceleration", peak_acceleration, allow_zero=True)
        return self.floor + self.unmodelled_mass * peak_acceleration

    def overshoot(self, rate: float) -> float:
        """Peak clamping force above the nominal loop's [N] for a force rising at ``rate`` [N/s].

        The estimate arrives ``latency_steps`` samples late and may read low by the bias plus
        :data:`OVERSHOOT_SIGMAS` noise sigmas; meanwhile the force keeps rising.
        """
        late = rate * self.latency_steps * self.dt
        return late + self.bias_axis + OVERSHOOT_SIGMAS * self.noise_axis

    def scaled(
        self, latency_steps: int | None = None, estimate_error_scale: float = 1.0
    ) -> RobustBounds:
        """These bounds with another latency [samples] and the torque sensors' bias and noise
        scaled by ``estimate_error_scale`` [-] (what a robustness front sweeps)."""
        require_positive("estimate_error_scale", estimate_error_scale, allow_zero=True)
        parts = dict(self.floor_parts)
        for key in SENSOR_FLOOR_PARTS:
            parts[key] = estimate_error_scale * parts.get(key, 0.0)
        latency = self.latency_steps if latency_steps is None else int(latency_steps)
        require_positive("latency_steps", latency, allow_zero=True)
        return dc.replace(
            self,
            latency_steps=latency,
            bias_axis=estimate_error_scale * self.bias_axis,
            noise_axis=estimate_error_scale * self.noise_axis,
            floor=float(sum(parts.values())),
            floor_parts=parts,
        )

    def summary(self) -> dict:
        """JSON-ready record (design.json ``robustness``)."""
        out = dc.asdict(self)
        out["unmodelled"] = list(self.unmodelled)
        out["overshoot_sigmas"] = OVERSHOOT_SIGMAS
        out["floor_sigmas"] = FLOOR_SIGMAS
        return out


def _largest(uset: UncertaintySet, keys: tuple[str, ...], nominal: float = 0.0) -> float:
    """Largest |value| the set allows over ``keys`` (``nominal`` if none is uncertain)."""
    values = [max(abs(b) for b in p.bounds()) for p in uset.parameters if p.key in keys]
    return max(values) if values else nominal


def _largest_deviation(uset: UncertaintySet, keys: tuple[str, ...]) -> float:
    """Largest |factor - 1| over ``keys`` (a scale's band) [-]."""
    values = [max(abs(b - 1.0) for b in p.bounds()) for p in uset.parameters if p.key in keys]
    return max(values) if values else 0.0


def force_map(q) -> np.ndarray:
    """The estimator's map from joint torques to the tool force at ``q`` (3x7) [N per N m].

    The force rows of F = (J J^T + l^2 I)^-1 J tau, J the flange's spatial Jacobian in W.
    """
    plant, gen3 = make_gen3_plant()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, np.asarray(q, dtype=float))
    J = plant.CalcJacobianSpatialVelocity(
        ctx,
        JacobianWrtVariable.kV,
        gen3.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    return np.linalg.solve(J @ J.T + DLS_DAMPING**2 * np.eye(6), J)[3:]


def path_poses() -> list[np.ndarray]:
    """Joint positions at the start, middle and end of the thesis task's line [rad]."""
    start, end = np.asarray(THESIS_P_HOME), np.asarray(THESIS_P_DESIRED)
    middle_and_end = [
        solve_flange_position(start + f * (end - start), seed=HOME_Q) for f in (0.5, 1.0)
    ]
    return [np.asarray(HOME_Q)] + middle_and_end


@functools.lru_cache(maxsize=4)
def torque_to_force(direction: tuple[float, float, float] = (0.0, -1.0, 0.0)) -> TorqueToForce:
    """The estimator's torque-to-force map along ``direction``, worst over the path's poses."""
    u = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=NUM_JOINTS)))  # (128, 7)
    best = np.zeros(4)
    for q in path_poses():
        A = force_map(q)
        a = u @ A
        values = (
            float(np.max(np.abs(signs @ a))),
            float(np.max(np.linalg.norm(signs @ A.T, axis=1))),
            float(np.linalg.norm(a)),
            float(np.linalg.norm(A)),
        )
        best = np.maximum(best, values)
    return TorqueToForce(*(float(v) for v in best))


def observer_noise_factor(estimator_gain: float, dt: float) -> float:
    """Std of the first-order observer's output per unit std of white input noise [-]."""
    alpha = 1.0 - math.exp(-estimator_gain * dt)
    return math.sqrt(alpha / (2.0 - alpha))


@functools.lru_cache(maxsize=1)
def rotor_share_of_arm_mass() -> float:
    """The reflected rotor inertia's share of the operational-space mass at the tool [kg]."""
    no_rotor = dc.replace(ActuatorModel(), rotor_inertia=[0.0] * NUM_JOINTS)
    return arm_axis().mass - arm_axis(actuator=no_rotor).mass


def robust_bounds(
    uncertainty: str | UncertaintySet,
    *,
    disturbance: float,
    estimator_gain: float,
    dt: float,
) -> RobustBounds:
    """The bounds of ``uncertainty`` (a built-in name, a YAML path or a parsed set).

    Args:
        uncertainty: the set.
        disturbance: the design's |F_d| [N], which the estimate also reads in free motion.
        estimator_gain: the observer's bandwidth g [1/s]; dt: control period [s].
    """
    uset = uncertainty if isinstance(uncertainty, UncertaintySet) else load_uncertainty(uncertainty)
    m = torque_to_force()
    bias = _largest(uset, BIAS_KEYS)  # [N m] per joint
    noise = _largest(uset, NOISE_KEYS) * observer_noise_factor(estimator_gain, dt)  # [N m]
    payload = _largest(uset, PAYLOAD_KEYS)  # [kg]
    inertia_error = _largest_deviation(uset, ROTOR_KEYS) * rotor_share_of_arm_mass()  # [kg]
    parts = {
        "disturbance": abs(disturbance),
        "payload weight": payload * GRAVITY,
        "friction": _largest(uset, FRICTION_KEYS) * m.vertex_norm,
        "bias": bias * m.vertex_norm,
        "noise": FLOOR_SIGMAS * noise * m.row_norm,
    }
    return RobustBounds(
        set_name=uset.name,
        latency_steps=int(round(_largest(uset, LATENCY_KEYS))),
        stiffness_scale=max(1.0, _largest(uset, STIFFNESS_KEYS, nominal=1.0)),
        mass_scale=max(1.0, _largest(uset, MASS_KEYS, nominal=1.0)),
        bias_axis=bias * m.vertex_axis,
        noise_axis=noise * m.row_axis,
        floor=float(sum(parts.values())),
        floor_parts={k: float(v) for k, v in parts.items()},
        unmodelled_mass=payload + inertia_error,
        unmodelled=tuple(sorted({p.key for p in uset.parameters} - set(MODELLED))),
        dt=float(dt),
    )
