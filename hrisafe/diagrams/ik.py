"""Start configurations: inverse kinematics of the flange pose near a seed configuration.

A damped-least-squares Newton iteration on the robot-only plant (deterministic, ~1 ms):

    e  = [e_o; p_target - p_WE(q)]          (e_o: thesis eq. 4.11 orientation error)
    dq = J^T (J J^T + lambda^2 I)^-1 e,     q <- clip(q + dq, joint limits)

from the seed (the Kinova home pose), with the flange orientation of the seed held unless another
is given. The result is re-checked (position and orientation error, joint limits) rather than
trusting the iteration: an unreachable pose raises a ``ParameterError`` naming the key.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.errors import ParameterError, require_vector
from hrisafe.models.gen3 import HOME_Q, NUM_JOINTS, make_gen3_plant

#: Acceptance tolerances of a solution: position [m] and orientation error [rad].
POSITION_TOLERANCE = 1e-6
ORIENTATION_TOLERANCE = 1e-6
#: Damping lambda of the least-squares step [-]. ASSUMPTION: small next to J's smallest
#: singular value near home (0.16), large enough to pass singular poses without blowing up.
DLS_DAMPING = 0.02
#: Largest joint step per iteration [rad] (keeps the Newton steps inside the linear region).
MAX_STEP = 0.2
MAX_ITERATIONS = 200


def _orientation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """1/2 (n x n_d + s x s_d + a x a_d) (thesis eq. 4.11)."""
    return 0.5 * (
        np.cross(R[:, 0], R_d[:, 0]) + np.cross(R[:, 1], R_d[:, 1]) + np.cross(R[:, 2], R_d[:, 2])
    )


def flange_pose(q, actuator=None) -> tuple[np.ndarray, np.ndarray]:
    """(p_WE [m], R_WE 3x3) of the flange ``end_effector`` at joint positions ``q`` [rad]."""
    plant, gen3 = make_gen3_plant(actuator)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, require_vector("q", q, NUM_JOINTS))
    X = plant.CalcRelativeTransform(ctx, plant.world_frame(), gen3.end_effector_frame)
    return X.translation().copy(), X.rotation().matrix().copy()


def solve_flange_position(
    p_target,
    *,
    seed=None,
    R_target: np.ndarray | None = None,
    key: str = "trajectory.start",
    actuator=None,
) -> np.ndarray:
    """Joint positions [rad] that put the flange at ``p_target`` with orientation ``R_target``.

    Args:
        p_target: desired p_WE [m] (3).
        seed: start of the iteration [rad] (7); default ``HOME_Q``.
        R_target: desired R_WE (3x3); default the flange orientation at ``seed``.
        key: config key named in the error message.
        actuator: unused by the kinematics; accepted so callers can pass their model.

    Returns:
        q (7) [rad] within the joint limits.

    Raises:
        ParameterError: the pose is not reached within the tolerances (unreachable, or a joint
            limit is in the way).
    """
    p_target = require_vector(key, p_target, 3)
    plant, gen3 = make_gen3_plant(actuator)
    ctx = plant.CreateDefaultContext()
    q = require_vector("seed", HOME_Q if seed is None else seed, NUM_JOINTS).copy()
    lower = plant.GetPositionLowerLimits()
    upper = plant.GetPositionUpperLimits()
    world, frame_E = plant.world_frame(), gen3.end_effector_frame
    plant.SetPositions(ctx, q)
    if R_target is None:
        R_target = plant.CalcRelativeTransform(ctx, world, frame_E).rotation().matrix()
    R_target = np.asarray(R_target, dtype=float)
    damping = DLS_DAMPING**2 * np.eye(6)
    e = np.zeros(6)
    for _ in range(MAX_ITERATIONS):
        plant.SetPositions(ctx, q)
        X = plant.CalcRelativeTransform(ctx, world, frame_E)
        e[0:3] = _orientation_error(X.rotation().matrix(), R_target)
        e[3:6] = p_target - X.translation()
        if np.linalg.norm(e[3:6]) < 0.1 * POSITION_TOLERANCE and np.linalg.norm(e[0:3]) < (
            0.1 * ORIENTATION_TOLERANCE
        ):
            break
        J = plant.CalcJacobianSpatialVelocity(
            ctx, JacobianWrtVariable.kV, frame_E, np.zeros(3), world, world
        )
        dq = J.T @ np.linalg.solve(J @ J.T + damping, e)
        step = float(np.max(np.abs(dq)))
        if step > MAX_STEP:
            dq *= MAX_STEP / step
        q = np.clip(q + dq, lower, upper)
    plant.SetPositions(ctx, q)
    X = plant.CalcRelativeTransform(ctx, world, frame_E)
    pos_err = float(np.linalg.norm(p_target - X.translation()))
    ori_err = float(np.linalg.norm(_orientation_error(X.rotation().matrix(), R_target)))
    if pos_err > POSITION_TOLERANCE or ori_err > ORIENTATION_TOLERANCE:
        raise ParameterError(
            f"{key} {np.round(p_target, 4).tolist()} is not reachable with the flange "
            f"orientation held (inverse kinematics from the home pose ends {pos_err:.4f} m and "
            f"{ori_err:.4f} rad away; tolerance {POSITION_TOLERANCE:g} m)"
        )
    return q
