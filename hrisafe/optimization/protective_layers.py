"""The design's protective layers, each shown to hold the force limit with the others failed.

A design names four layers (single-fault tolerance: any one protective measure may fail):

* ``compliance``: the stop failed and no force cap. The reference runs the over-travel
  delta = L - s_c past the contact; filter, PD and body are springs in series, so the
  quasi-static clamp force is ``(delta + F_d (1/K + 1/Kp) + e / K) / (1/K + 1/Kp + 1/k_H)``
  (:func:`closed_forms.compliance_force`; e: how far the estimate may read low), checked on
  the discrete reduced model. It relies on the estimate.
* ``stop``: the stop alone (threshold T, detection delay, the worst world's overshoot), on an
  over-travel long enough for the force to reach T. It relies on the estimate and the stop.
* ``force_cap``: the estimate failed (no yield, no stop). The PD's translational force is
  capped at F_cap, the limit less the disturbance and the world's forces (payload weight,
  friction), with :data:`CAP_MARGIN` over what free motion needs. It relies on nothing.
* ``speed``: the estimate failed and the capped PD accelerates the free arm; the cap bounds
  its force, not its momentum (ISO/TS 15066 Annex A: F = v sqrt(mu k_H)). The stop latches
  when the tool tip's speed from the encoders passes :func:`speed_bound`, whose transient
  peak is (1 - :data:`SPEED_MARGIN`) of the collision limit. It relies on the encoders.

A stop threshold must be reachable: quasi-statically the estimate reads the PD force (F_hat =
F_d - f, f = u + F_d), so a press reads at most min(F_cap, the capacity less
:data:`CAPACITY_MARGIN`) less the estimate's error; T stays :data:`REACH_MARGIN` under it.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from hrisafe.config.sections import MAX_TOOL_SPEED
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.optimization.model.robust_bounds import OVERSHOOT_SIGMAS, RobustBounds

#: Layer names, in the order design.json lists them.
LAYERS = ("compliance", "stop", "force_cap", "speed")
#: What each layer relies on to work (design.json ``layers[].relies_on``).
RELIES_ON = {
    "compliance": "estimate",
    "stop": "stop",
    "force_cap": "nothing",
    "speed": "encoders",
}
#: Share of the collision limit the speed bound leaves to what its transient peak leaves out
#: [-]. ASSUMPTION: half, for the capped PD's drive during the impact (the drive moves the
#: relative coordinate with up to m_H / (m_H + Lambda) of the cap, 46 % of 21.3 N for the
#: default design) and the speed's growth over the tick the trip takes and the hold's braking.
SPEED_MARGIN = 0.5
#: The speed bound is never below this multiple of the task speed [-], so that free motion does
#: not trip it. ASSUMPTION: the default design's runs reach 1.9 x its 0.03 m/s task speed when
#: the admittance yields to the disturbance at the start (0.057 m/s at 0.16 s).
SPEED_HEADROOM = 2.0
#: ASSUMPTION: the force cap must exceed what free motion needs by 25 % (the PD's tracking
#: stays linear below the cap; margin for a payload or friction above the set's bounds).
CAP_MARGIN = 0.25
#: A stop threshold stays 2 % under the largest estimate a press produces [-] (ASSUMPTION:
#: beyond the estimate's own bias and 3 sigma noise, already subtracted).
REACH_MARGIN = 0.02
#: The actuators' capacity (``force_capacity``) is an upper bound: it leaves out the
#: orientation and null-space torques and is taken at the home pose. A threshold counts on
#: 85 % of it (ASSUMPTION, from one Drake run: the wrist request's design pressed at most
#: 58.8 N in ``clamping`` where the capacity gives 65.6 N, 10 % less).
CAPACITY_MARGIN = 0.15
#: The world's forces on the tool the cap adds to (robust_bounds floor parts) [-].
WORLD_FORCE_PARTS = ("disturbance", "payload weight", "friction")


@dc.dataclass(frozen=True)
class Layer:
    """One protective layer with the other layers failed.

    Attributes:
        name: a name of :data:`LAYERS`.
        relies_on: ``estimate``, ``stop`` or ``nothing``.
        peak_N: predicted peak body force with the other layers failed [N] (None: not built).
        limit_N: the limit it must hold [N].
        required: the design rule requires this layer (``--single-layer``: the stop only).
        detail: how the peak was found, in words.
    """

    name: str
    relies_on: str
    peak_N: float | None
    limit_N: float
    required: bool
    detail: str

    @property
    def holds(self) -> bool:
        return self.peak_N is not None and self.peak_N <= self.limit_N

    def record(self) -> dict:
        """design.json ``layers[]`` entry."""
        return {**dc.asdict(self), "holds": self.holds}


def world_force(robust: RobustBounds | None, disturbance: float) -> float:
    """Largest unmodelled force on the tool besides the PD's [N]: F_d, payload weight, friction.

    Without an uncertainty set only |F_d|.
    """
    if robust is None:
        return abs(float(disturbance))
    return float(sum(robust.floor_parts.get(k, 0.0) for k in WORLD_FORCE_PARTS))


def estimate_error(robust: RobustBounds | None) -> float:
    """How far the estimate may read low at a crossing [N]: bias + 3 sigma noise (0 nominal)."""
    if robust is None:
        return 0.0
    return float(robust.bias_axis + OVERSHOOT_SIGMAS * robust.noise_axis)


def force_cap_for(limit: float, robust: RobustBounds | None, disturbance: float) -> float:
    """The cap on the PD's translational force [N]: the limit less the world's forces."""
    return float(limit - world_force(robust, disturbance))


def reachable_threshold(
    force_cap: float | None, capacity: float, robust: RobustBounds | None
) -> float:
    """Highest stop threshold a press reaches with :data:`REACH_MARGIN` [N] (module docstring)."""
    press = (1.0 - CAPACITY_MARGIN) * capacity
    if force_cap is not None:
        press = min(force_cap, press)
    return float((1.0 - REACH_MARGIN) * (press - estimate_error(robust)))


def free_motion_force(loop: rm.LoopParams, robust: RobustBounds | None) -> float:
    """The PD force free motion needs [N]: the reduced model's largest |u| along the path (F_d,
    the arm's acceleration and joint damping), plus the world's payload weight and friction and
    the unmodelled mass times the peak acceleration."""
    run = rm.simulate(loop.replace(stop_threshold=None, force_capacity=None), "free")
    u = float(np.max(np.abs(run.column("u"))))
    if robust is None:
        return u
    accel = float(np.max(np.abs(np.diff(run.column("v"))))) / loop.dt  # [m/s^2]
    extra = world_force(robust, 0.0) - robust.floor_parts.get("disturbance", 0.0)
    return u + extra + robust.unmodelled_mass * accel


def speed_bound(limit: float, human_mass: float | None, arm_mass: float, k_h: float) -> float:
    """The speed supervision's ``max_tool_speed`` [m/s]: the speed whose Annex A transient peak
    v sqrt(mu k_H) is (1 - :data:`SPEED_MARGIN`) ``limit`` [N].

    Args:
        limit: the collision's force limit [N], > 0.
        human_mass: the region's effective mass m_H [kg] (None: a fixed body, mu = Lambda).
        arm_mass: the arm's effective mass Lambda along the motion [kg], > 0.
        k_h: the region's effective spring constant [N/m], > 0.
    """
    mu = float(arm_mass) if human_mass is None else cf.reduced_mass(human_mass, arm_mass)
    return float((1.0 - SPEED_MARGIN) * limit / np.sqrt(mu * k_h))


def supervised_speed(bound: float, task_speed: float) -> float:
    """The ``max_tool_speed`` a design sets [m/s]: ``bound`` (:func:`speed_bound`), but at least
    :data:`SPEED_HEADROOM` x the task speed (no false trips in free motion) and at most the
    arm's own :data:`MAX_TOOL_SPEED`."""
    return float(min(MAX_TOOL_SPEED, max(bound, SPEED_HEADROOM * float(task_speed))))
