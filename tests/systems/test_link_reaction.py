"""The link reactions' parts: the residual latch, the null-space projector, the yield torque."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.models.gen3 import EFFORT_LIMITS, HOME_Q, make_gen3_plant
from hrisafe.systems.cartesian_pd_controller import DLS_DAMPING
from hrisafe.systems.link_reaction import (
    YIELD_LIMIT,
    NullSpaceYield,
    any_stop,
    nullspace_projector,
    residual_latch,
    yield_torque,
)

THRESHOLD = np.array([3.9, 3.9, 3.9, 3.9, 0.9, 0.9, 0.9])  # [N m]


def _latched(r) -> float:
    latch = residual_latch(THRESHOLD)
    context = latch.CreateDefaultContext()
    latch.get_input_port().FixValue(context, np.asarray(r, dtype=float))
    state = context.get_mutable_discrete_state()
    latch.CalcForcedDiscreteVariableUpdate(context, state)
    first = float(state.get_vector().value()[0])
    latch.get_input_port().FixValue(context, np.zeros(7))  # the push goes away: still latched
    latch.CalcForcedDiscreteVariableUpdate(context, state)
    assert float(state.get_vector().value()[0]) == first
    return first


@pytest.mark.parametrize("joint", range(7))
def test_the_residual_latch_trips_on_any_joint_past_its_own_threshold(joint):
    below = np.zeros(7)
    below[joint] = -0.99 * THRESHOLD[joint]
    assert _latched(below) == 0.0
    above = np.zeros(7)
    above[joint] = -1.01 * THRESHOLD[joint]
    assert _latched(above) == 1.0


def test_any_stop_is_the_largest():
    system = any_stop(2)
    context = system.CreateDefaultContext()
    for a, b in ((0, 0), (0, 1), (1, 0), (1, 1)):
        system.get_input_port().FixValue(context, np.array([a, b], dtype=float))
        assert system.get_output_port().Eval(context)[0] == max(a, b)


def test_the_projector_makes_no_flange_wrench():
    plant, gen3 = make_gen3_plant()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, HOME_Q)
    world = plant.world_frame()
    J = plant.CalcJacobianSpatialVelocity(
        context, JacobianWrtVariable.kV, gen3.end_effector_frame, np.zeros(3), world, world
    )
    N = nullspace_projector(J)
    # A torque N t balances the flange wrench w = (J J^T)^-1 J N t
    # = (J J^T)^-1 lambda^2 (J J^T + lambda^2)^-1 J t, at most lambda^2 / sigma_min^3 |t|.
    t = np.linspace(-1.0, 1.0, 7)
    wrench = np.linalg.solve(J @ J.T, J @ (N @ t))
    sigma = np.linalg.svd(J, compute_uv=False).min()
    bound = DLS_DAMPING**2 / sigma**3 * np.linalg.norm(t)
    assert np.linalg.norm(wrench) <= bound
    assert np.linalg.norm(np.linalg.solve(J @ J.T, J @ t)) > 20 * np.linalg.norm(wrench)
    # The null-space direction passes through almost whole.
    _, _, Vt = np.linalg.svd(J)
    z = Vt[-1]
    assert z @ N @ z == pytest.approx(1.0, abs=1e-3)
    assert np.allclose(NullSpaceYield(1.0, 0.0).projector(HOME_Q), N)


def test_yield_torque_deadband_and_saturation_keep_the_direction():
    N = np.eye(7)
    r = np.array([2.0, -0.3, 0.0, 1.0, 0.0, 0.0, 0.0])
    assert np.allclose(yield_torque(N, r, 2.0, 0.5), 2.0 * np.array([1.5, 0, 0, 0.5, 0, 0, 0]))
    big = yield_torque(N, 100.0 * r, 3.0, 0.0)
    assert np.max(np.abs(big) / (YIELD_LIMIT * EFFORT_LIMITS)) == pytest.approx(1.0)
    assert np.allclose(big / np.linalg.norm(big), r / np.linalg.norm(r))
