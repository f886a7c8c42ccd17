"""world.command_jitter: each tick's torque command reaches the arm late; a plant stepped once
per tick gets the step's mean torque. Checked against the impulse a discrete integrator sums
(an independent truth: h sum of (1 - a_k) u_k + a_k u_(k-1)), the draws' bounds and
reproducibility, and the key's bounds."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.config import load_scenario
from hrisafe.diagrams.faults import late_commands, late_fractions
from hrisafe.errors import ParameterError

H = 1e-3  # [s] the control period


def test_a_stepped_plant_gets_each_steps_mean_torque():
    rng = np.random.default_rng(7)
    n, ticks = 2, 40
    u = rng.normal(size=(ticks, n))  # [N m] the command of each tick
    a = late_fractions(0.6 * H, H, (ticks - 1) * H, seed=11)
    initial = np.array([0.3, -0.2])
    builder = DiagramBuilder()
    breaks = (np.arange(ticks + 1) - 0.5) * H
    command = builder.AddSystem(
        TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, np.vstack([u, u[-1]]).T))
    )
    applied = late_commands(builder, command.get_output_port(), a, H, initial)
    # A discrete integrator stands in for the plant: z_(k+1) = z_k + h y_k.
    plant = builder.AddSystem(LinearSystem(np.eye(n), H * np.eye(n), np.eye(n), 0 * np.eye(n), H))
    builder.Connect(applied, plant.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo((ticks - 0.5) * H)  # the updates of ticks 0 .. ticks - 1
    z = plant.GetMyContextFromRoot(simulator.get_context()).get_discrete_state_vector()
    previous = np.vstack([initial, u[:-1]])
    expected = H * np.sum((1.0 - a[:ticks, None]) * u + a[:ticks, None] * previous, axis=0)
    assert z.CopyToVector() == pytest.approx(expected, rel=1e-12, abs=1e-15)
    # Every command arriving on time would have summed to h sum u_k: the lateness shows.
    assert not np.allclose(expected, H * u.sum(axis=0))


def test_the_draws_lie_within_the_jitter_and_follow_the_seed():
    a = late_fractions(0.4 * H, H, 10.0, seed=3)
    assert a.size == 10001 and a.min() >= 0.0 and a.max() <= 0.4
    assert abs(a.mean() - 0.2) < 3 * 0.4 / np.sqrt(12 * a.size)  # uniform: mean 0.2, 3 sigma
    assert np.array_equal(a, late_fractions(0.4 * H, H, 10.0, seed=3))
    assert not np.array_equal(a, late_fractions(0.4 * H, H, 10.0, seed=4))


def test_a_jitter_of_a_whole_period_or_below_zero_is_refused():
    with pytest.raises(ParameterError, match=r"world.command_jitter must be below .* 0.001 s"):
        load_scenario("clamping", overrides=["world.command_jitter=0.001"]).validate()
    with pytest.raises(ParameterError, match="world.command_jitter"):
        load_scenario("clamping", overrides=["world.command_jitter=-1e-4"]).validate()
    load_scenario("clamping", overrides=["world.command_jitter=0.0009"]).validate()
