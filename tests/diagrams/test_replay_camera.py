"""The replay's camera (a closed-form 3/4 view of the tool's path and the person) and its
quiet Meshcat: a plain ``Meshcat()`` logs "listening" (the control), the recording one does not."""

import logging

import numpy as np
import pytest
from pydrake.geometry import Meshcat

from hrisafe.config import load_scenario
from hrisafe.diagrams import replay


def test_camera_is_a_three_quarter_view_of_the_path_and_the_person():
    # move_to_position into a body: the tool moves along -y from p_home; the person's face is on
    # the path. Box centre = target; the camera sits along +x (away from the base at the
    # origin), turned 35 deg back towards +y (the start) and 25 deg up, 2.5 extents away.
    cfg = load_scenario("clamping")
    path = np.array([[0.447, 0.003, 0.431], [0.447, -0.1, 0.431]])  # [m]
    pose = replay.replay_camera(cfg, path)
    face = np.array(cfg.human.position)
    points = np.vstack([path, face])
    low, high = points.min(axis=0), points.max(axis=0)
    assert np.allclose(pose.target, 0.5 * (low + high))
    extent = max(np.linalg.norm(high - low), replay.MIN_EXTENT)
    az, el = np.radians(35.0), np.radians(25.0)
    expected = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    offset = pose.position - pose.target
    assert np.linalg.norm(offset) == pytest.approx(2.5 * extent)
    assert np.allclose(offset / np.linalg.norm(offset), expected)


def test_recording_meshcat_does_not_announce_a_server(caplog):
    caplog.set_level(logging.INFO, logger="drake")
    Meshcat()
    assert "listening" in caplog.text  # the control: Drake announces every server
    caplog.clear()
    replay.recording_meshcat()
    assert "listening" not in caplog.text
    assert logging.getLogger("drake").level == logging.INFO  # the level is put back
