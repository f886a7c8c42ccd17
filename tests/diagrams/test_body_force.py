"""The body region's own force is logged apart from the person's push, and the summary's body
peak and region verdict come from it."""

import numpy as np
import pytest

from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import run_scenario


def test_body_force_is_contact_force_minus_push_and_feeds_the_summary():
    cfg = load_scenario(
        "clamping",
        overrides=[
            # Region face 8 mm beyond the tool tip's -y extreme, so contact comes within ~0.3 s.
            "human.position=[0.447, -0.025, 0.431]",
            "trajectory.start_time=0.1",
            "push.profile=constant",
            "push.force=[0, -2, 0]",  # a 2 N push towards the region (a payload stand-in)
            "push.start=0",
            "push.duration=5",
            "duration=1.2",
        ],
    )
    result = run_scenario(cfg)
    log, s = result.log, result.summary
    np.testing.assert_allclose(
        log["body_force"], log["contact_force"] - log["push_force"], atol=1e-9
    )
    body_peak = np.linalg.norm(log["body_force"], axis=1).max()
    assert body_peak > 5.0  # the tool did press the region
    assert s["peak_body_force_N"] == pytest.approx(body_peak)
    # The push (-y) and the region's reaction (+y) oppose on the tool, so the total external
    # force is smaller than the region's own: the summary must not report it as the body's.
    assert s["peak_contact_force_N"] < s["peak_body_force_N"]
    assert s["within_body_region_limit"] is bool(body_peak <= s["body_region_limit_N"])
