"""The Gen3 seen at its flange along one Cartesian direction: the reduced model's arm.

Along a unit direction u the arm is a mass and a damper (:class:`ArmAxis`): its
operational-space mass ``Lambda_u = 1 / (u^T J_v M(q)^-1 J_v^T u)`` [kg], computed from the
Drake plant (M(q) includes the reflected rotor inertia of
:class:`hrisafe.models.gen3.ActuatorModel`), and the joint viscous damping D seen at the flange
in a steady motion along u with the orientation held (:func:`steady_damping`) [N s/m].
"""

from __future__ import annotations

import dataclasses as dc
import functools

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.errors import require_positive, require_vector
from hrisafe.models.gen3 import HOME_Q, ActuatorModel, make_gen3_plant


@dc.dataclass(frozen=True)
class ArmAxis:
    """The Gen3 seen at its flange along one unit direction.

    Attributes:
        direction: unit vector u in the world frame [-].
        mass: operational-space mass Lambda_u = 1/(u^T J_v M^-1 J_v^T u) [kg].
        damping: joint viscous damping seen at the flange along u in a steady motion [N s/m]:
            the flange moves at constant velocity along u with its orientation held (the
            controller holds it), and the joints take the least-dissipation velocities that do
            it, min qd^T D qd subject to J qd = [0; u] (J the 6x7 spatial Jacobian, D the joint
            damping): b = [0; u]^T (J D^-1 J^T)^-1 [0; u]. This is the force the PD must supply
            per unit speed, so the ramp lag is b v / Kp. (The inertia-weighted projection
            Lambda^2 u^T J_v M^-1 D M^-1 J_v^T u, which the first version used, describes an
            impulse, not a steady motion: 8.8 against 34.7 N s/m along -y at home; Drake's
            ramp lag follows the steady value.) The null-space term adds damping only to self-
            motion, which the constraint rules out, so it does not enter.
        q: the configuration [rad].
    """

    direction: tuple[float, float, float]
    mass: float  # [kg]
    damping: float  # [N s/m]
    q: tuple[float, ...]


def arm_axis(direction=(0.0, -1.0, 0.0), q=None, actuator=None) -> ArmAxis:
    """Operational-space mass and damping of the Gen3's ``end_effector`` along ``direction``.

    Computed from :func:`hrisafe.models.gen3.make_gen3_plant` (reflected rotor inertia in the
    mass matrix, joint damping from the same :class:`ActuatorModel`), at ``HOME_Q`` by default.

    Args:
        direction: a non-zero 3-vector; normalised here. Default -y, the thesis task's motion.
        q: joint positions [rad] (7); ``HOME_Q`` if None.
        actuator: an ``ActuatorModel``; the default one if None.
    """
    u = require_vector("direction", direction, 3)
    norm = float(np.linalg.norm(u))
    require_positive("|direction|", norm)
    key_q = None if q is None else tuple(float(v) for v in require_vector("q", q, 7))
    if actuator is None:
        return _arm_axis_cached(tuple(u / norm), key_q)
    return _arm_axis(u / norm, key_q, actuator)


@functools.lru_cache(maxsize=32)
def _arm_axis_cached(u: tuple, q: tuple | None) -> ArmAxis:
    return _arm_axis(np.asarray(u), q, None)


def _arm_axis(u: np.ndarray, q: tuple | None, actuator) -> ArmAxis:
    actuator = ActuatorModel() if actuator is None else actuator
    plant, gen3 = make_gen3_plant(actuator)
    ctx = plant.CreateDefaultContext()
    qv = HOME_Q if q is None else np.asarray(q)
    plant.SetPositions(ctx, qv)
    M = plant.CalcMassMatrix(ctx)  # includes gear_ratio^2 * rotor_inertia on the diagonal
    W = plant.world_frame()
    flange = (ctx, JacobianWrtVariable.kV, gen3.end_effector_frame, np.zeros(3), W, W)
    J = plant.CalcJacobianTranslationalVelocity(*flange)
    Minv_Jt_u = np.linalg.solve(M, J.T @ u)
    lam = 1.0 / float(u @ J @ Minv_Jt_u)
    J6 = plant.CalcJacobianSpatialVelocity(*flange)
    damping = steady_damping(J6, np.asarray(actuator.joint_damping), u)
    return ArmAxis(tuple(float(c) for c in u), lam, damping, tuple(float(c) for c in qv))


def steady_damping(J6: np.ndarray, joint_damping: np.ndarray, u: np.ndarray) -> float:
    """Least viscous force per unit speed to move the flange along u with orientation held.

    Solves min qd^T D qd subject to J6 qd = [0; u] through its KKT system (valid when some joint
    dampings are zero, where (J D^-1 J^T)^-1 is not defined): the multiplier is the flange
    wrench, and b = [0; u] . wrench [N s/m].

    Args:
        J6: 6x7 spatial-velocity Jacobian of the flange ([w; v] rows) [-, m].
        joint_damping: viscous damping per joint (7) [N m s/rad], >= 0.
        u: unit direction (3).
    """
    if not np.any(joint_damping > 0.0):
        return 0.0
    n = J6.shape[1]
    e = np.concatenate([np.zeros(3), u])
    kkt = np.zeros((n + 6, n + 6))
    kkt[:n, :n] = np.diag(joint_damping)  # D qd - J^T w = 0
    kkt[:n, n:] = -J6.T
    kkt[n:, :n] = J6  # J qd = e
    sol = np.linalg.lstsq(kkt, np.concatenate([np.zeros(n), e]), rcond=None)[0]
    return float(e @ sol[n:])
