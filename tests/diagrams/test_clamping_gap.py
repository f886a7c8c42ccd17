"""``human.wall_gap``: a clamping region that rests in front of its wall, not on it.

Truth: the quasi-static force at the end of a press. The tool's desired line ends ``depth`` [m]
past the face; the admittance's stiffness K, the Cartesian PD's Kp and the tissue's k are springs
in series between the line's end and the wall, so at rest F = k_s (depth - wall_gap) with
1/k_s = 1/K + 1/Kp + 1/k (no gravity error in the ideal world, the stop above that force). The
region is free for ``wall_gap``: the first contact is an impact, the clamp comes after.
"""

import pytest

from hrisafe.config import ScenarioConfig, load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.models.body_regions import load_region
from hrisafe.models.gen3 import TOOL_TIP_RADIUS

FACE_Y = -0.03  # [m] the region's face, on the thesis's line along -y
GOAL_Y = -0.08  # [m] the flange's goal: the tool tip's centre ends 0.05 m past the face


def _press(wall_gap: float) -> tuple[ScenarioConfig, dict]:
    """(the scenario, its run's summary) of the thesis's clamping press with ``wall_gap`` [m]."""
    cfg = load_scenario(
        "clamping",
        overrides=[
            f"human.position=[0.447, {FACE_Y}, 0.431]",
            f"trajectory.goal=[0.447, {GOAL_Y}, 0.431]",
            f"human.wall_gap={wall_gap}",
            "duration=4.5",  # the line ends at 3.27 s; the admittance settles in ~1 s
        ],
    )
    return cfg, run_scenario(cfg).summary


@pytest.mark.parametrize("wall_gap", [0.0, 0.01])
def test_final_press_force_is_the_series_springs_times_the_depth_past_the_wall(wall_gap):
    cfg, summary = _press(wall_gap)
    k_tissue = load_region(cfg.human.region, cfg.human.table).spring_constant  # [N/m]
    k_series = 1.0 / (
        1.0 / cfg.admittance.stiffness[1] + 1.0 / cfg.cartesian_pd.kp_position + 1.0 / k_tissue
    )  # [N/m]
    depth = (FACE_Y - GOAL_Y) + TOOL_TIP_RADIUS  # [m] the tip's leading point past the face
    assert summary["stopped"] is False
    assert summary["final_body_force_N"] == pytest.approx(k_series * (depth - wall_gap), rel=2e-3)
    if wall_gap > 0.0:
        # Free first: the first contact is a transient impact well below the final clamp.
        assert summary["after_impact_peak_body_force_N"] is not None
        assert summary["impact_peak_body_force_N"] < 0.5 * summary["final_body_force_N"]
