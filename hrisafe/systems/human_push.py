"""A person pushing the tool: a force profile applied to the tool tip.

Thesis section 6.1 (static interaction): with the robot holding p_home, a person pushes the tool
along Y, first briefly ("an instantaneous force"), then steadily, and in 6.1.1 releases it
suddenly. The profiles, with F the force vector [N] in W, t0 = ``start`` [s] and
T = ``duration`` [s]:

* ``impulse``: a half-sine pulse, F sin(pi (t - t0) / T) for t0 <= t < t0 + T, else 0
  (impulse 2 F T / pi [N s]);
* ``constant``: F for t >= t0 (held until the end of the run; T unused);
* ``hold_release``: F for t0 <= t < t0 + T, then released at once;
* ``none``: no force.

The force is sampled every ``time_step`` and held over each step (zero-order hold, as a 1 kHz
loop sees it): the plant applies the profile's value at t_k during its step [t_k, t_k + dt).
Sample instants are snapped to the grid k dt. The ``force`` output leads by one step: between
t_(k-1) and t_k it already holds the value for the step starting at t_k (see ``__init__``).

Speed: the system has no per-tick callback. Its outputs are its state, which changes only through
one-shot unrestricted-update events at the instants where the profile changes (two for
``hold_release``, one for ``constant``, one per step inside an ``impulse``), so on the other
ticks Drake serves both outputs from C++ without calling Python.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem

from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.errors import UnknownNameError, require_positive, require_vector

PROFILES = ("none", "impulse", "constant", "hold_release")

#: Period of a one-shot event: longer than any run, so each event fires once [s].
_ONE_SHOT_PERIOD = 1.0e9


def push_force(
    profile: str, force, start: float, duration: float, t: float, time_step: float = CONTROL_PERIOD
) -> np.ndarray:
    """The profile's force at time ``t`` [s], as :class:`HumanPush` applies it (held samples).

    Args:
        profile: one of :data:`PROFILES`.
        force: force vector F [N] in W (the peak for ``impulse``).
        start: t0 [s]. duration: T [s]. t: time [s]. time_step: sample period dt [s].

    Returns:
        The 3-vector [N] applied during the step that contains ``t``.
    """
    force = np.asarray(force, dtype=float)
    k = math.floor(t / time_step + 1e-9)  # index of the step holding t
    return _sample(profile, force, start, duration, k, time_step)


def _sample(profile, force, start, duration, k, dt) -> np.ndarray:
    t = k * dt
    k0 = round(start / dt)
    t0 = k0 * dt
    kend = k0 + max(1, round(duration / dt))
    if profile == "none" or k < k0:
        return np.zeros(3)
    if profile == "constant":
        return force.copy()
    if k >= kend:
        return np.zeros(3)
    if profile == "hold_release":
        return force.copy()
    # impulse: half-sine over [t0, t0 + T)
    return force * math.sin(math.pi * (t - t0) / ((kend - k0) * dt))


class HumanPush(LeafSystem):
    """The force of a person's hand on the tool tip, as a world-frame force profile.

    .. code-block:: yaml

        name: human_push
        output_ports:
        - force
        - spatial_forces

    ``force`` (3) [N]: the force on the tool in W (positive y: pushed towards +y).
    ``spatial_forces``: ``list[ExternallyAppliedSpatialForce]`` for the plant's
    ``applied_spatial_force`` input, the same force applied at ``p_BoBq_B`` on body ``body_index``.
    """

    def __init__(
        self,
        profile: str,
        force,
        start: float,
        duration: float,
        body_index: BodyIndex,
        p_BoBq_B=(0.0, 0.0, 0.0),
        time_step: float = CONTROL_PERIOD,
    ):
        """Build the source.

        Args:
            profile: ``none``, ``impulse``, ``constant`` or ``hold_release`` (module docstring).
            force: F [N], 3-vector in W.
            start: t0 [s], >= 0.
            duration: T [s], > 0 (impulse width or hold time).
            body_index: the body pushed (the tool: the Gen3's ``end_effector`` body).
            p_BoBq_B: where on that body the hand pushes, in the body frame [m].
            time_step: sample period [s], > 0 (1e-3: the arm's 1 kHz loop).
        """
        super().__init__()
        if profile not in PROFILES:
            raise UnknownNameError("push.profile", profile, PROFILES)
        self._profile = profile
        self._force = require_vector("push.force", force, 3)
        self._start = float(require_positive("push.start", start, allow_zero=True))
        self._duration = float(require_positive("push.duration", duration))
        self._dt = float(require_positive("time_step", time_step))
        self._p_BoBq_B = require_vector("p_BoBq_B", p_BoBq_B, 3)
        self._body_index = body_index

        initial = self._value(0)
        self._force_state = self.DeclareDiscreteState(initial)
        self._spatial_state = self.DeclareAbstractState(
            AbstractValue.Make([self._spatial_force(initial)])
        )
        self.force_output = self.DeclareStateOutputPort("force", self._force_state)
        self.spatial_forces_output = self.DeclareStateOutputPort(
            "spatial_forces", self._spatial_state
        )
        # The discrete MultibodyPlant advances with an unrestricted update too, and unrestricted
        # updates at one instant all see the state before that instant. So the value the plant
        # must apply over [t_k, t_k + dt) is put in place one step earlier, at t_(k-1).
        for k in self._change_steps():
            if k >= 1:
                self.DeclarePeriodicUnrestrictedUpdateEvent(
                    _ONE_SHOT_PERIOD, (k - 1) * self._dt, self._make_update(k)
                )

    def _change_steps(self) -> list[int]:
        """Step indices k at which the held force changes."""
        if self._profile == "none":
            return []
        k0 = round(self._start / self._dt)
        kend = k0 + max(1, round(self._duration / self._dt))
        if self._profile == "constant":
            return [k0]
        if self._profile == "hold_release":
            return [k0, kend]
        return list(range(k0, kend + 1))

    def _spatial_force(self, f_W: np.ndarray) -> ExternallyAppliedSpatialForce:
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body_index
        applied.p_BoBq_B = self._p_BoBq_B
        applied.F_Bq_W = SpatialForce(np.zeros(3), f_W)
        return applied

    def _value(self, k: int) -> np.ndarray:
        return _sample(self._profile, self._force, self._start, self._duration, k, self._dt)

    def _make_update(self, k: int):
        value = self._value(k)
        spatial = [self._spatial_force(value)]

        def update(context, state):
            state.get_mutable_discrete_state(self._force_state).SetFromVector(value)
            state.get_mutable_abstract_state(self._spatial_state).set_value(spatial)

        return update


__all__ = ["HumanPush", "PROFILES", "push_force"]
