"""HumanPush: force profiles against their closed forms, and the momentum a push gives a body."""

import math

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from hrisafe.errors import ParameterError, UnknownNameError
from hrisafe.systems.human_push import HumanPush, push_force

DT = 1e-3  # [s]
F = np.array([0.0, 10.0, -4.0])  # [N]


def test_profiles_match_closed_form():
    # impulse: F sin(pi (t - t0) / T); t0 = 0.1, T = 0.3: sin(pi/6) = 1/2 at t0 + T/6 = 0.15,
    # 1 at t0 + T/2 = 0.25; held over the step: 0.1504 reads the sample at 0.150.
    assert np.allclose(push_force("impulse", F, 0.1, 0.3, 0.15), F / 2, atol=1e-12)
    assert np.allclose(push_force("impulse", F, 0.1, 0.3, 0.1504), F / 2, atol=1e-12)
    assert np.allclose(push_force("impulse", F, 0.1, 0.3, 0.25), F, atol=1e-12)
    assert np.allclose(push_force("impulse", F, 0.1, 0.2, 0.0995), 0.0)
    assert np.allclose(push_force("impulse", F, 0.1, 0.2, 0.3), 0.0)
    # constant: held from t0 on, the duration does not end it.
    assert np.allclose(push_force("constant", F, 0.5, 0.1, 0.4999), 0.0)
    assert np.allclose(push_force("constant", F, 0.5, 0.1, 9.0), F)
    # hold_release: F on [t0, t0 + T), zero after.
    assert np.allclose(push_force("hold_release", F, 0.5, 1.0, 1.4995), F)
    assert np.allclose(push_force("hold_release", F, 0.5, 1.0, 1.5), 0.0)
    assert np.allclose(push_force("none", F, 0.0, 1.0, 0.5), 0.0)


def _push_free_body(profile, start, duration, t_end, mass=2.0):
    """A free body (no gravity) pushed at its centre; returns final velocity and the force log."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=DT), builder)
    body = plant.AddRigidBody("ball", SpatialInertia(mass, [0, 0, 0], UnitInertia.SolidSphere(0.1)))
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    push = builder.AddSystem(HumanPush(profile, F, start, duration, body.index()))
    builder.Connect(push.spatial_forces_output, plant.get_applied_spatial_force_input_port())
    logger = builder.AddSystem(VectorLogSink(3, DT))
    builder.Connect(push.force_output, logger.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(t_end)
    context = sim.get_context()
    v = plant.GetVelocities(plant.GetMyContextFromRoot(context))[3:]  # translational [m/s]
    log = logger.FindLog(context)
    return v, log.sample_times(), log.data()


@pytest.mark.parametrize(
    ("profile", "impulse_s"),
    [
        # integral of F sin(pi t / T) over T is 2 F T / pi; the held samples add O(dt^2).
        ("impulse", 2 * 0.2 / math.pi),
        ("hold_release", 0.3),  # F T
        ("constant", 0.5 - 0.1),  # F (t_end - t0)
    ],
)
def test_momentum_equals_impulse(profile, impulse_s):
    mass = 2.0  # [kg]
    v, times, forces = _push_free_body(profile, 0.1, 0.2 if profile == "impulse" else 0.3, 0.5)
    # Conservation of momentum: m dv = integral of F dt.
    assert np.allclose(mass * v, F * impulse_s, rtol=2e-4, atol=1e-9)
    # The output at t holds the value the plant applies over the step starting at t.
    width = 0.2 if profile == "impulse" else 0.3
    expected = np.array([push_force(profile, F, 0.1, width, t) for t in times]).T
    assert np.allclose(forces, expected, atol=1e-12)


def test_bad_input_names_the_parameter():
    with pytest.raises(UnknownNameError, match="push.profile"):
        HumanPush("tap", F, 0.0, 1.0, body_index=None)
    with pytest.raises(ParameterError, match="push.duration"):
        HumanPush("impulse", F, 0.0, -1.0, body_index=None)
    with pytest.raises(ParameterError, match="push.force"):
        HumanPush("impulse", [1.0, 2.0], 0.0, 1.0, body_index=None)
    with pytest.raises(ParameterError, match="push.force"):
        HumanPush("impulse", [1.0, float("nan"), 0.0], 0.0, 1.0, body_index=None)
