"""Where a person meets a link of the arm instead of the tool (the thesis, section 7.1).

``human.link`` names the link and ``human.link_point`` a point on it (in the link's frame,
taken onto its collision capsule's axis). The region's face is placed across that point's
path: the approach u is the horizontal direction in which the point moves from the start pose
to the goal pose (the person stands, so the region moves horizontally; gravity does not act
along its joint); the face is centred on the capsule's surface at that point, large enough to
cover the whole link, and its plane lies ``human.link_gap`` ahead of the capsule at the start
(a tilted link's rounded end may lead the point), shifted by ``human.contact_offset``. The
placement is refused, before anything is built, when the point does not travel that far.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.human import BOX_SIZE
from hrisafe.diagrams.ik import solve_flange_position
from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import make_gen3_plant
from hrisafe.models.gen3.links import link_capsule


@dataclass(frozen=True)
class LinkPlacement:
    """The face a link meets.

    Attributes:
        link: the link's name.
        approach: unit direction of the link point's motion (horizontal), W [-].
        face_point: a point of the region's face, W [m].
        travel: how far the link point moves along ``approach`` during the move [m].
        gap: distance along ``approach`` from the link's surface to the face at the start [m].
        box_size: the region's box [m]: its depth, then a face twice the capsule's length on
            each side, so the capsule meets the face and not an edge of the box.
    """

    link: str
    approach: np.ndarray
    face_point: np.ndarray
    travel: float  # [m]
    gap: float  # [m]
    box_size: tuple[float, float, float]  # [m]


def link_pose(q, link: str) -> RigidTransform:
    """X_WL of ``link`` at joint positions ``q`` [rad] (the nominal arm's kinematics)."""
    plant, _ = make_gen3_plant()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q, dtype=float))
    return plant.GetBodyByName(link).EvalPoseInWorld(context)


def place_link_region(cfg: ScenarioConfig, q0: np.ndarray, R0: np.ndarray) -> LinkPlacement:
    """The face of ``cfg.human`` across the path of its link point (module docstring).

    Args:
        cfg: a validated scenario with ``human.link`` a moving link.
        q0: the start configuration [rad]; R0 the flange orientation held during the move.

    Raises:
        ParameterError: the link point does not move horizontally, or not as far as the gap.
    """
    h, t = cfg.human, cfg.trajectory
    capsule = link_capsule(h.link)
    q_goal = solve_flange_position(t.goal, seed=q0, R_target=R0, key="trajectory.goal")
    point_L = capsule.axis_point(h.link_point)  # [m] on the axis, in L
    X_start, X_goal = link_pose(q0, h.link), link_pose(q_goal, h.link)
    motion = X_goal @ point_L - X_start @ point_L  # [m] in W
    motion[2] = 0.0
    distance = float(np.linalg.norm(motion))
    if distance < 1e-3:
        raise ParameterError(
            f"human.link_point {list(h.link_point)} on {h.link} moves {distance:.4f} m "
            "horizontally from trajectory.start to trajectory.goal; a region cannot be placed "
            "on its path (choose another link or point)"
        )
    u = motion / distance
    surface_W = X_start @ capsule.surface_point(h.link_point, X_start.rotation().inverse() @ u)
    ends_W = capsule.ends_L @ X_start.rotation().matrix().T + X_start.translation()
    lead = float((ends_W @ u).max()) + capsule.radius - float(surface_W @ u)  # [m]
    travel = float(motion @ u)
    if travel <= h.link_gap:
        raise ParameterError(
            f"human.link_gap [m] must be below the {travel:.4f} m the point of {h.link} "
            f"travels towards the region; got {h.link_gap:g}"
        )
    face = surface_W + (lead + h.link_gap) * u + np.asarray(h.contact_offset)
    side = 2.0 * (capsule.length + 2.0 * capsule.radius)  # [m] the face covers the link
    return LinkPlacement(h.link, u, face, travel, float(h.link_gap), (BOX_SIZE[0], side, side))
