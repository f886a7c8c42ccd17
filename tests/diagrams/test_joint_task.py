"""Joint task (thesis 5.1): the estimator, paired with the torque actually applied (held one
sample, as on the arm), reads the person's torque on joint 6 without the overshoot that a
torque computed from a later state than the one it is paired with gives."""

import numpy as np

from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import run_scenario


def test_joint6_estimate_equals_the_applied_push_while_the_joint_moves():
    cfg = load_scenario("joint6_admittance", overrides=["duration=1.5", "log_period=0.001"])
    result = run_scenario(cfg)
    log = result.log
    t = log["time"]
    push = log["push_torque"][:, 5]  # [N m] the person's torque on joint 6 (truth)
    estimate = log["estimated_joint_torque"][:, 5]  # [N m]
    q6 = log["robot_state"][:, 5]
    # The push steps to 1.5 N m at 0.5 s; the joint then swings to its new equilibrium.
    moving = (t > 0.55) & (t < 1.5)
    assert np.ptp(q6[moving]) > 0.02  # [rad]: the joint does move under the push
    # First-order observer of bandwidth 200 1/s: after 25 ms (5 time constants) the estimate
    # must equal the push to 1% while the joint moves (a torque paired with the wrong state
    # read up to 11% high here).
    settled = (t > 0.525) & (t < 1.5)
    np.testing.assert_allclose(estimate[settled], push[settled], rtol=0.01, atol=1e-3)
