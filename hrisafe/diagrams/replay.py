"""The run's replay: a self-contained Meshcat recording (``replay.html``) framed on the contact.

Meshcat's default camera looks at the world origin from 3 m away, side-on to a move along y:
the arm fills a corner of the view and the motion runs along the line of sight. The replay is
framed instead on what matters, the tool's path and the person: a 3/4 view from the side of the
motion (looking back towards the arm's base), above the tool, at a distance that keeps both in
view. Meshcat's own animation controls (play, pause, the time scrubber) are kept.

The Meshcat server exists only to record the replay and ends with the command, so its
"listening at http://localhost:..." line is not printed.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat

from hrisafe.config import ScenarioConfig

#: The replay camera: azimuth from the motion's horizontal normal back towards its start [deg],
#: elevation above the horizontal [deg], and distance as a multiple of the framed extent [-].
#: Chosen by rendering replay.html in headless Chromium: the tool, its path and the person fill
#: the middle of an 800 x 600 view.
CAMERA_AZIMUTH_DEG = 35.0
CAMERA_ELEVATION_DEG = 25.0
CAMERA_DISTANCE = 2.5
#: Smallest extent framed [m] (a run that hardly moves still shows the tool and the arm's end).
MIN_EXTENT = 0.25
_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class CameraPose:
    """Where the replay's camera is and what it looks at, in the world frame W [m]."""

    position: np.ndarray  # p_WC
    target: np.ndarray  # p_WT


def recording_meshcat() -> Meshcat:
    """A Meshcat to record a replay with, created without its "listening at" log line."""
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        logger.setLevel(level)


def replay_camera(cfg: ScenarioConfig, tool_positions) -> CameraPose:
    """The 3/4 view of the tool's path (``tool_positions``, (N, 3) [m]) and the person.

    The target is the centre of the box around the path and the body region's face (when the
    scenario has one); the camera sits on the side of the motion's horizontal normal away from
    the arm's base, turned :data:`CAMERA_AZIMUTH_DEG` back towards the start and raised
    :data:`CAMERA_ELEVATION_DEG`, :data:`CAMERA_DISTANCE` extents away.
    """
    points = np.asarray(tool_positions, dtype=float).reshape(-1, 3)
    if cfg.human.mode != "none":
        points = np.vstack([points, np.asarray(cfg.human.position, dtype=float)])
    low, high = points.min(axis=0), points.max(axis=0)
    target = 0.5 * (low + high)
    extent = max(float(np.linalg.norm(high - low)), MIN_EXTENT)
    motion = np.asarray(cfg.trajectory.goal, dtype=float) - np.asarray(cfg.trajectory.start)
    motion[2] = 0.0
    if np.linalg.norm(motion) < 1e-9:  # no horizontal motion: the radial direction instead
        motion = np.array([-target[1], target[0], 0.0])
    if np.linalg.norm(motion) < 1e-9:
        motion = np.array([0.0, -1.0, 0.0])
    u = motion / np.linalg.norm(motion)
    side = np.cross(_UP, u)
    if np.dot(side, target) < 0.0:  # the side away from the base (world origin)
        side = -side
    az, el = np.radians(CAMERA_AZIMUTH_DEG), np.radians(CAMERA_ELEVATION_DEG)
    direction = np.cos(el) * (np.cos(az) * side - np.sin(az) * u) + np.sin(el) * _UP
    return CameraPose(position=target + CAMERA_DISTANCE * extent * direction, target=target)


def replay_html(meshcat: Meshcat, cfg: ScenarioConfig, log: dict) -> str:
    """The recorded replay as one HTML file, its camera set by :func:`replay_camera`."""
    tool = log.get("actual_position")
    if tool is None or not len(tool):
        tool = np.asarray(cfg.trajectory.start, dtype=float)[None]
    pose = replay_camera(cfg, tool)
    meshcat.SetCameraPose(pose.position, pose.target)
    return meshcat.StaticHtml()
