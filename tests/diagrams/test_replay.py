"""replay.html shows the motion: rendered in headless Chromium at two animation times, the
pictures differ where the tool is (projected with the camera the replay sets and three.js's
default 75 degree vertical field of view) and nowhere else; the replay keeps Meshcat's
animation (what its controls play); the recording prints no "Meshcat listening" line."""

from __future__ import annotations

import logging
import shutil
import subprocess

import numpy as np
import pytest
from matplotlib.image import imread

from hrisafe.config import load_scenario
from hrisafe.diagrams.replay import replay_camera
from hrisafe.diagrams.simulate import run_scenario

BROWSER = next(
    (shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)),
    None,
)
WIDTH, HEIGHT = 800, 600  # [px]
FOV_DEG = 75.0  # three.js PerspectiveCamera of Meshcat's default camera (vertical)
#: The tool at these times [s]: at rest before the motion, and 0.2 m along the path.
T_START, T_MOVED = 0.2, 2.4

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(BROWSER is None, reason="no Chromium installed to render replay.html"),
]

SEEK = """<script>
function hrisafeSeek() {
  if (!viewer.animator.actions.length) { return setTimeout(hrisafeSeek, 100); }
  viewer.animator.pause();
  viewer.animator.seek(%(time)r);
  document.body.dataset.animationActions = viewer.animator.actions.length;
}
setTimeout(hrisafeSeek, 100);
</script>
</body>"""


def _at_time(html: str, time: float) -> str:
    """replay.html with a script that pauses the animation at ``time`` once it is loaded."""
    i = html.rfind("</body>")
    return html[:i] + SEEK % {"time": time} + html[i + len("</body>") :]


def _chromium(page, tmp_path, *flags) -> subprocess.CompletedProcess:
    profile = tmp_path / f"profile-{page.stem}-{len(flags)}"
    return subprocess.run(
        [
            BROWSER,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--no-first-run",
            f"--user-data-dir={profile}",
            f"--window-size={WIDTH},{HEIGHT}",
            "--virtual-time-budget=15000",
            *flags,
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=180,
        check=True,
    )


def _project(pose, p) -> np.ndarray:
    """Pixel (column, row) of the world point ``p`` [m] seen from ``pose`` (z up)."""
    forward = (pose.target - pose.position) / np.linalg.norm(pose.target - pose.position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    q = np.asarray(p) - pose.position
    scale = 0.5 * HEIGHT / np.tan(np.radians(FOV_DEG / 2))
    return np.array(
        [
            WIDTH / 2 + scale * (q @ right) / (q @ forward),
            HEIGHT / 2 - scale * (q @ up) / (q @ forward),
        ]
    )


def _box(image, centre, half=14) -> np.ndarray:
    c, r = (int(round(v)) for v in centre)
    return image[max(r - half, 0) : r + half, max(c - half, 0) : c + half]


def test_replay_frames_the_tool_and_shows_it_move(tmp_path, caplog):
    cfg = load_scenario(
        "clamping",
        overrides=["duration=3", "trajectory.speed=0.1", "human.position=[0.447, -0.2, 0.431]"],
    )
    caplog.set_level(logging.INFO, logger="drake")
    result = run_scenario(cfg, out_dir=tmp_path / "run", replay=True)
    assert "listening" not in caplog.text  # the server is gone when the run ends
    html = (tmp_path / "run" / "replay.html").read_text()
    log = result.log
    pose = replay_camera(cfg, log["actual_position"])
    shots = {}
    for time in (T_START, T_MOVED):
        page = tmp_path / f"replay_at_{time:g}.html"
        page.write_text(_at_time(html, time))
        png = tmp_path / f"replay_at_{time:g}.png"
        _chromium(page, tmp_path, f"--screenshot={png}")
        shots[time] = imread(png)[..., :3]
    dom = _chromium(tmp_path / f"replay_at_{T_MOVED:g}.html", tmp_path, "--dump-dom").stdout
    assert 'data-animation-actions="' in dom  # the recording's animation, which Meshcat plays
    assert shots[T_START].shape == (HEIGHT, WIDTH, 3)
    diff = np.abs(shots[T_MOVED] - shots[T_START]).mean(axis=2)
    where = {}
    for time in (T_START, T_MOVED):
        i = int(np.argmin(np.abs(log["time"] - time)))
        where[time] = _project(pose, log["actual_position"][i])
        # Framed: the tool is in the middle of the view, not in a corner.
        assert 0.2 * WIDTH < where[time][0] < 0.8 * WIDTH
        assert 0.2 * HEIGHT < where[time][1] < 0.8 * HEIGHT
    assert np.linalg.norm(where[T_MOVED] - where[T_START]) > 40.0  # [px] not along the sight line
    for time in (T_START, T_MOVED):  # the picture changed where the tool was and where it went
        assert _box(diff, where[time]).mean() > 0.03, time
    for corner in ((20, 20), (WIDTH - 20, HEIGHT - 20), (20, HEIGHT - 20)):
        assert _box(diff, corner, half=10).max() < 0.02, corner  # the background did not
