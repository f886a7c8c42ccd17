"""How hard the Gen3 can push at its flange: the actuators' torque limits seen along a direction.

The Cartesian PD saturates by scaling its task torque (``CartesianPdController``: the largest
alpha in [0, 1] with ``alpha J^T F - tau_g`` inside the joints' peak torques, gravity kept
compensated), so a flange force F u along a unit direction u is delivered in full up to

    F_max(+u) = min_i (copysign(L_i, t_i) + g_i) / t_i   over the joints with t_i != 0,

t = J_v^T u the joint torques per newton, g = Drake's generalised gravity force, L the peak
torques (``EFFORT_LIMITS``, GEN3_URDF_V12); likewise F_max(-u) with t -> -t. Beyond it the arm
holds its force at F_max: the reduced model clips its PD force there
(``LoopParams.force_capacity``). The orientation-holding and null-space torques, which share
the same limits, are left out (zero in a steady press at the flange), so F_max is an upper bound.
"""

from __future__ import annotations

import dataclasses as dc
import functools

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.errors import require_positive, require_vector
from hrisafe.models.gen3 import EFFORT_LIMITS, HOME_Q, make_gen3_plant


@dc.dataclass(frozen=True)
class ForceCapacity:
    """The largest flange force along +u and along -u the actuators deliver [N]."""

    forward: float  # [N] along +u
    backward: float  # [N] along -u


def force_capacity(direction=(0.0, -1.0, 0.0), q=None) -> ForceCapacity:
    """:class:`ForceCapacity` of the default Gen3 at ``q`` (HOME_Q if None) along ``direction``."""
    u = require_vector("direction", direction, 3)
    norm = float(np.linalg.norm(u))
    require_positive("|direction|", norm)
    key_q = None if q is None else tuple(float(v) for v in require_vector("q", q, 7))
    return _capacity(tuple(float(c) for c in u / norm), key_q)


@functools.lru_cache(maxsize=32)
def _capacity(u: tuple, q: tuple | None) -> ForceCapacity:
    plant, gen3 = make_gen3_plant()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, HOME_Q if q is None else np.asarray(q))
    W = plant.world_frame()
    J = plant.CalcJacobianTranslationalVelocity(
        ctx, JacobianWrtVariable.kV, gen3.end_effector_frame, np.zeros(3), W, W
    )
    g = plant.CalcGravityGeneralizedForces(ctx)
    t = J.T @ np.asarray(u)
    return ForceCapacity(largest_force(t, g, EFFORT_LIMITS), largest_force(-t, g, EFFORT_LIMITS))


def largest_force(t: np.ndarray, gravity: np.ndarray, limits: np.ndarray) -> float:
    """Largest F >= 0 with F t - gravity inside +-limits on every joint (module docstring) [N].

    Args:
        t: joint torques per newton of flange force (7) [N m / N].
        gravity: Drake's generalised gravity force (7) [N m] (compensation subtracts it).
        limits: peak torques (7) [N m], > 0.
    """
    room = np.copysign(limits, t) + gravity
    used = np.abs(t) > 1e-12
    return float(np.min(room[used] / t[used])) if used.any() else float("inf")
