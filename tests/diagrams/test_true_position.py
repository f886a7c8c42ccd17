"""The logged tool position is the truth; what the controllers measured is logged beside it.

Truths: the plant's own logged state [q; v] through Drake's forward kinematics gives
``actual_position`` exactly, with exact sensing (where it is the bus's, the state the loop
sampled) and with latency; with n samples of latency the controllers' ``measured_position`` is
that truth n samples later."""

import numpy as np

from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.models.gen3 import make_gen3_plant

MOVE = ["duration=0.6", "trajectory.start_time=0.1", "trajectory.speed=0.1", "log_period=0.001"]


def _flange_positions(states: np.ndarray) -> np.ndarray:
    plant, arm = make_gen3_plant()
    ctx = plant.CreateDefaultContext()
    out = []
    for x in states:
        plant.SetPositions(ctx, x[:7])
        out.append(plant.CalcRelativeTransform(ctx, plant.world_frame(), arm.end_effector_frame)
                   .translation())  # fmt: skip
    return np.array(out)


def test_actual_position_is_the_plants_flange_with_exact_and_delayed_sensing():
    n = 3
    exact = run_scenario(load_scenario("move_to_position", overrides=MOVE)).log
    late = run_scenario(
        load_scenario("move_to_position", overrides=[*MOVE, f"sensing.latency_steps={n}"])
    ).log
    assert "measured_position" not in exact  # nothing differs to log
    for log in (exact, late):
        truth = _flange_positions(log["robot_state"])  # [m]
        np.testing.assert_allclose(log["actual_position"], truth, rtol=0, atol=1e-12)
    np.testing.assert_allclose(late["measured_position"][n:], late["actual_position"][:-n],
                               rtol=0, atol=1e-12)  # fmt: skip
    # The tool moved at 0.1 m/s: 3 ms of latency is 0.3 mm between the two.
    assert np.abs(late["measured_position"] - late["actual_position"]).max() > 2e-4
