"""The arm's reactions to a contact away from the tool: a residual stop and a null-space yield.

* :func:`residual_latch`, a C++ ``SymbolicVectorSystem``: s_{k+1} = max(s_k, [any
  |r_i| > threshold_i]) on the estimator's external joint torque r [N m], the per-joint
  threshold beside the tool-force stop (``stop_latch``, which acts on the tool force).
* :class:`NullSpaceYield`: null-space compliance on the residual,
  ``tau_y = sat(g N(q) dead(r))``, with ``N = I - J^T (J J^T + lambda^2 I)^-1 J`` the
  Cartesian PD's own projector (J the flange's 6x7 Jacobian, lambda its DLS damping), so the
  yield makes (to first order in lambda^2) no flange wrench: the tool keeps its task while the
  redundant degree of freedom gives way to the push. ``dead`` removes ``deadband`` from each
  joint's |r_i| (the residual's ripple is not pushed on); ``sat`` scales the torque (keeping
  its direction) to at most ``YIELD_LIMIT`` of each actuator's peak torque. It is positive
  feedback on the part of the external torque the task does not use: the link moves with the
  person's push, whose residual then falls (a spring contact unloads).
  The torque is discrete state (one sample of delay, as the PD's). It is added to the PD's
  command before the plant and before the torque sensors, so the estimator sees it as applied
  torque, not as contact.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.symbolic import MakeVectorVariable, if_then_else
from pydrake.symbolic import max as symbolic_max
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import SymbolicVectorSystem

from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.errors import require_positive, require_vector
from hrisafe.models.gen3 import EFFORT_LIMITS, NUM_JOINTS, ActuatorModel, make_gen3_plant
from hrisafe.systems.cartesian_pd_controller import DLS_DAMPING

#: Largest yield torque, as a fraction of each actuator's peak torque [-]. ASSUMPTION: a
#: quarter, so the yield never takes the torque the task and gravity need.
YIELD_LIMIT = 0.25


def residual_latch(threshold, time_step: float = CONTROL_PERIOD) -> SymbolicVectorSystem:
    """The per-joint residual stop as a C++ system (module docstring). Input: r (7) [N m];
    output: stop (1), 0/1, from discrete state."""
    limits = require_positive(
        "reaction.joint_threshold [N m]", require_vector("threshold", threshold, NUM_JOINTS)
    )
    stop = MakeVectorVariable(1, "stop")
    r = MakeVectorVariable(NUM_JOINTS, "r")
    latch = stop[0]
    for i in range(NUM_JOINTS):
        latch = symbolic_max(latch, if_then_else(r[i] * r[i] > float(limits[i]) ** 2, 1.0, 0.0))
    return SymbolicVectorSystem(
        state=stop, input=r, dynamics=[latch], output=stop, time_period=time_step
    )


def any_stop(count: int) -> SymbolicVectorSystem:
    """max of ``count`` 0/1 stop signals (C++, no state): the arm stops when any one does."""
    s = MakeVectorVariable(count, "s")
    out = s[0]
    for i in range(1, count):
        out = symbolic_max(out, s[i])
    return SymbolicVectorSystem(input=s, output=[out])


def nullspace_projector(J: np.ndarray, damping: float = DLS_DAMPING) -> np.ndarray:
    """N = I - J^T (J J^T + damping^2 I)^-1 J (7x7) for the 6x7 Jacobian ``J``."""
    JJt = J @ J.T + damping**2 * np.eye(J.shape[0])
    return np.eye(J.shape[1]) - J.T @ np.linalg.solve(JJt, J)


def yield_torque(N: np.ndarray, residual, gain: float, deadband: float) -> np.ndarray:
    """sat(g N dead(r)) [N m] (module docstring)."""
    r = np.asarray(residual, dtype=float)
    dead = np.sign(r) * np.maximum(np.abs(r) - deadband, 0.0)
    tau = gain * (N @ dead)
    limit = YIELD_LIMIT * EFFORT_LIMITS
    peak = float(np.max(np.abs(tau) / limit))
    return tau / peak if peak > 1.0 else tau


class NullSpaceYield(LeafSystem):
    """The null-space yield (module docstring).

    Ports: ``robot_state`` (14) [rad, rad/s] measured, ``external_joint_torque`` (7) [N m]
    the residual; ``yield_torque`` (7) [N m], held from the last update.

    Args:
        gain: g [-]; deadband [N m]; actuator: the model's drive train (the Jacobian does not
        depend on it); time_step: the loop's period [s].
    """

    def __init__(
        self,
        gain: float,
        deadband: float,
        actuator: ActuatorModel | None = None,
        time_step: float = CONTROL_PERIOD,
    ):
        super().__init__()
        self.gain = float(require_positive("reaction.yield_gain", gain, allow_zero=True))
        self.deadband = float(
            require_positive("reaction.yield_deadband [N m]", deadband, allow_zero=True)
        )
        self._plant, self._gen3 = make_gen3_plant(actuator)
        self._context = self._plant.CreateDefaultContext()
        self._state = self.DeclareVectorInputPort("robot_state", 2 * NUM_JOINTS)
        self._residual = self.DeclareVectorInputPort("external_joint_torque", NUM_JOINTS)
        index = self.DeclareDiscreteState(NUM_JOINTS)
        self.DeclareStateOutputPort("yield_torque", index)
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._update)

    def projector(self, q) -> np.ndarray:
        """N(q) of the flange's Jacobian (7x7)."""
        plant, world = self._plant, self._plant.world_frame()
        plant.SetPositions(self._context, q)
        J = plant.CalcJacobianSpatialVelocity(
            self._context,
            JacobianWrtVariable.kV,
            self._gen3.end_effector_frame,
            np.zeros(3),
            world,
            world,
        )
        return nullspace_projector(J)

    def _update(self, context, discrete_state):
        q = self._state.Eval(context)[:NUM_JOINTS]
        r = self._residual.Eval(context)
        tau = yield_torque(self.projector(q), r, self.gain, self.deadband)
        discrete_state.get_mutable_vector().SetFromVector(tau)
