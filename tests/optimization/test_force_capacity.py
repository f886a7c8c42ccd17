"""The actuators' force capacity against a hand-built torque balance, and the reduced model's
PD force held at it."""

import numpy as np
import pytest

from hrisafe.optimization.model import force_capacity as fc
from hrisafe.optimization.model import reduced_model as rm


def test_largest_force_is_the_first_joint_to_reach_its_limit():
    # Hand example: joint 1 takes 2 N m per N against a 10 N m limit with 4 N m of gravity on
    # its side (10 + 4) / 2 = 7 N; joint 2 takes -1 N m per N, limit 5, gravity 1 pushing the
    # other way: (-5 + 1) / -1 = 4 N. The smaller, 4 N, is the capacity.
    t = np.array([2.0, -1.0, 0.0])
    g = np.array([4.0, 1.0, 100.0])
    L = np.array([10.0, 5.0, 1.0])
    assert fc.largest_force(t, g, L) == pytest.approx(4.0)
    # At that force every joint is within its limit and one is on it (tau = F t - g).
    tau = 4.0 * t - g
    assert np.all(np.abs(tau[:2]) <= L[:2] + 1e-12)
    assert np.isclose(np.abs(tau[:2]), L[:2]).any()


def test_gen3_capacity_along_the_task_is_a_few_tens_of_newtons():
    cap = fc.force_capacity((0.0, -1.0, 0.0))
    # Joint 5 (9 N m peak) binds at HOME_Q along -y; Drake's chest press saturates near 60 N.
    assert 50.0 < cap.forward < 80.0 and 50.0 < cap.backward < 80.0
    up = fc.force_capacity((0.0, 0.0, 1.0))
    assert up.forward != pytest.approx(up.backward, rel=0.05)  # gravity breaks the symmetry


def test_reduced_clamping_force_is_held_at_the_capacity_plus_the_disturbance():
    # Stop off, a stiff reference 50 mm into a wall-backed chest: without a limit the force
    # runs to the series-spring value; with one the PD force stays at it, the body then
    # carries the capacity plus F_d.
    base = rm.LoopParams(
        stiffness=5000.0,
        damping=200.0,
        human_stiffness=25000.0,
        stop_threshold=None,
        path_length=0.05,
        speed=0.05,
    )
    free = rm.simulate(base, "clamping", 0.0, num_steps=3000)
    held = rm.simulate(base.replace(force_capacity=(40.0, 40.0)), "clamping", 0.0, num_steps=3000)
    assert free.peak_force > 60.0
    assert held.force[-1] == pytest.approx(40.0 + base.disturbance, rel=1e-3)
    assert held.peak_force <= 40.0 + base.disturbance + 0.5
