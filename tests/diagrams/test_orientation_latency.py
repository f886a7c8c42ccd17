"""The wrist's tolerance of measurement latency, in Drake: with the default orientation damping
(``hrisafe.defaults.KD_ORIENTATION_FACTOR``, half the thesis's eq. 5.10) free motion stays free
of sustained oscillation up to 6 samples of extra latency at 1 ms and with 2 samples at a 2 ms
period; with the thesis's 0.4, or from 7 samples on, joint 7 oscillates (the same detector, so
it can fail)."""

import math

import pytest

from hrisafe.config import load_scenario
from hrisafe.defaults import KP_ORIENTATION, THESIS_KD_ORIENTATION_FACTOR
from hrisafe.diagrams.simulate import run_scenario

THESIS_KD = THESIS_KD_ORIENTATION_FACTOR * math.sqrt(KP_ORIENTATION)  # [N m s/rad] 5.657


def _free_motion(*overrides: str) -> dict:
    cfg = load_scenario("move_to_position", overrides=["safety.stop=false", *overrides])
    return run_scenario(cfg).summary


@pytest.mark.parametrize(
    "overrides",
    [
        ("sensing.latency_steps=4",),  # the latency that made the wrist oscillate (issue 19)
        ("sensing.latency_steps=6",),
        ("controller.period=0.002", "sensing.latency_steps=2"),  # 4 ms of delay at 500 Hz
    ],
)
def test_the_wrist_holds_the_latency_with_the_default_damping(overrides):
    s = _free_motion(*overrides)
    assert not s["diverged"] and s["sustained_oscillation"] is False, s["oscillation_joint"]


@pytest.mark.parametrize(
    "overrides",
    [
        ("sensing.latency_steps=4", f"cartesian_pd.kd_orientation={THESIS_KD}"),
        ("sensing.latency_steps=7",),
    ],
)
def test_the_thesis_damping_or_more_latency_makes_joint_7_oscillate(overrides):
    s = _free_motion(*overrides)
    assert s["sustained_oscillation"] is True and s["oscillation_joint"] == 7
