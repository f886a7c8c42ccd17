"""The robot sample bus: the Gen3's state and flange kinematics at one tick, as one plain vector.

Every 1 kHz tick the plant's kinematics are computed once (in the Cartesian PD controller's
discrete update, or in :class:`RobotSampler` when a diagram has no Cartesian controller) and
written into discrete state, served by a ``DeclareStateOutputPort`` (no Python call to read).

Layout (:data:`SAMPLE`, slices into the vector; matrices row-major):

==========  =====  =====================================================================
field       size   meaning [unit]
==========  =====  =====================================================================
``q``       7      joint positions [rad]
``v``       7      joint velocities [rad/s]
``p_WE``    3      position of the flange frame E (``end_effector``) in W [m]
``R_WE``    9      orientation of E in W, rotation matrix row-major [-]
``V_WE``    6      spatial velocity of E in W, ``[w_WE; v_WE]`` [rad/s; m/s] (= J_WE v)
``J_WE``    42     6x7 spatial-velocity Jacobian of E's origin, in W, row-major [m or -]
==========  =====  =====================================================================

The bus carries what its readers need: the PD controller (pose, twist, J), the wrench
estimator (the state for its C++ inverse dynamics, J for the wrench map) and the loggers.
With ``with_gravity`` :func:`fill_robot_sample` also writes Drake's generalized gravity force
``tau_g`` [N m] right after the bus, in the caller's buffer, not on the bus. The bus is written
at each tick from the state the plant has just reached; during the next tick readers see this
sample x_k with the torque computed from it, which the plant applies over x_k -> x_{k+1}.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.errors import ParameterError, UnknownNameError, require_positive, require_vector
from hrisafe.models.gen3 import HOME_Q, NUM_JOINTS, TOOL_TIP_OFFSET, ActuatorModel, make_gen3_plant


class RobotSampleLayout:
    """Named slices of the robot sample bus (see the module docstring for units)."""

    q = slice(0, 7)
    v = slice(7, 14)
    p_WE = slice(14, 17)
    R_WE = slice(17, 26)
    V_WE = slice(26, 32)
    J_WE = slice(32, 74)
    #: Total length of the bus.
    size = 74
    #: Field names in bus order.
    fields = ("q", "v", "p_WE", "R_WE", "V_WE", "J_WE")

    #: ``R_WE`` and ``V_WE`` together (contiguous): what :func:`tool_tip_velocity` reads.
    tip_kinematics = slice(17, 32)

    def view(self, sample: np.ndarray, name: str) -> np.ndarray:
        """A view of one field of ``sample``, shaped (3, 3), (6, 7) or flat."""
        if name not in self.fields:
            raise UnknownNameError("robot sample field", name, self.fields)
        part = sample[getattr(self, name)]
        shape = {"R_WE": (3, 3), "J_WE": (6, 7)}.get(name)
        return part if shape is None else part.reshape(shape)


#: The bus layout every reader and writer uses.
SAMPLE = RobotSampleLayout()

_KV = JacobianWrtVariable.kV
_ZERO3 = np.zeros(3)


def fill_robot_sample(
    plant: MultibodyPlant,
    plant_context: Context,
    frame_W: Frame,
    frame_E: Frame,
    robot_state: np.ndarray,
    out: np.ndarray,
    *,
    with_gravity: bool = False,
) -> None:
    """Set ``plant_context`` to ``robot_state`` and fill the bus ``out`` from it, in place.

    One call per tick: two Drake queries on the one context (pose, Jacobian; three with
    ``with_gravity``) and one ``np.concatenate`` into ``out``; nothing is looked up by name.

    Args:
        plant: a finalized robot-only plant with 7 generalized positions and velocities.
        plant_context: the caller's own context of ``plant``; its state is overwritten.
        frame_W: ``plant.world_frame()`` (passed in to skip the lookup on the 1 kHz path).
        frame_E: the frame E (the flange ``end_effector``) the bus describes.
        robot_state: [q; v] (14) [rad, rad/s].
        out: the preallocated bus, length :data:`SAMPLE`.size, written in place; with
            ``with_gravity`` length :data:`SAMPLE`.size + 7, the last 7 entries receiving
            Drake's generalized gravity force tau_g [N m].
        with_gravity: also compute tau_g (``CalcGravityGeneralizedForces``).
    """
    plant.SetPositionsAndVelocities(plant_context, robot_state)
    X_WE = plant.CalcRelativeTransform(plant_context, frame_W, frame_E).GetAsMatrix34()
    J_WE = plant.CalcJacobianSpatialVelocity(plant_context, _KV, frame_E, _ZERO3, frame_W, frame_W)
    parts = (
        robot_state,
        X_WE[:, 3],
        X_WE[:, :3].reshape(-1),
        J_WE @ robot_state[NUM_JOINTS:],
        J_WE.reshape(-1),
    )
    if with_gravity:
        parts += (plant.CalcGravityGeneralizedForces(plant_context),)
    np.concatenate(parts, out=out)


def robot_only_plant(actuator) -> tuple[MultibodyPlant, Frame]:
    """The controller's own plant and flange frame from an ``ActuatorModel`` or a plant.

    Args:
        actuator: ``None`` (default :class:`ActuatorModel`), an ``ActuatorModel``, or a
            finalized robot-only ``MultibodyPlant`` with an ``end_effector`` frame and 7 DoF.
    """
    if actuator is None or isinstance(actuator, ActuatorModel):
        plant, gen3 = make_gen3_plant(actuator)
        return plant, gen3.end_effector_frame
    if isinstance(actuator, MultibodyPlant):
        if not actuator.is_finalized():
            raise ParameterError("actuator plant must be finalized; got an un-finalized plant")
        if actuator.num_positions() != NUM_JOINTS or actuator.num_velocities() != NUM_JOINTS:
            raise ParameterError(
                f"actuator plant must have {NUM_JOINTS} positions and velocities (robot only); "
                f"got {actuator.num_positions()} and {actuator.num_velocities()}"
            )
        if not actuator.HasFrameNamed("end_effector"):
            raise ParameterError("actuator plant must have a frame named 'end_effector'")
        return actuator, actuator.GetFrameByName("end_effector")
    raise ParameterError(
        f"actuator must be an ActuatorModel, a MultibodyPlant or None; got {type(actuator)!r}"
    )


def initial_robot_state(initial_state) -> np.ndarray:
    """``initial_state`` (14) [rad, rad/s] checked, or HOME_Q at rest when ``None``."""
    if initial_state is None:
        return np.concatenate([HOME_Q, np.zeros(NUM_JOINTS)])
    return require_vector("initial_state", initial_state, 2 * NUM_JOINTS)


def initial_robot_sample(
    plant: MultibodyPlant,
    plant_context: Context,
    frame_E: Frame,
    initial_state=None,
    *,
    with_gravity: bool = False,
) -> np.ndarray:
    """The bus at ``initial_state`` (default HOME_Q at rest), and with ``with_gravity`` the
    gravity torques after it [N m], as :func:`fill_robot_sample` fills them."""
    out = np.zeros(SAMPLE.size + (NUM_JOINTS if with_gravity else 0))
    state = initial_robot_state(initial_state)
    W = plant.world_frame()
    fill_robot_sample(plant, plant_context, W, frame_E, state, out, with_gravity=with_gravity)
    return out


class RobotSampler(LeafSystem):
    """Samples the Gen3's kinematics and dynamics into the robot sample bus every tick.

    For diagrams without a Cartesian PD controller (which computes the same bus itself, with the
    same :func:`fill_robot_sample`). The bus is discrete state, updated at every multiple of
    ``time_step`` and once at initialization, and served by a state output port.

    .. pydrake_system::

        name: RobotSampler
        input_ports:
        - robot_state
        output_ports:
        - robot_sample

    Ports:
        robot_state (14): [q; v] [rad, rad/s].
        robot_sample (:data:`SAMPLE`.size): the bus (module docstring), sampled at the last
            update.

    Args:
        actuator: ``ActuatorModel`` of the simulated arm (or a robot-only plant); default
            ``ActuatorModel()`` (kinematics only: the bus does not depend on the drives).
        time_step: update period [s], > 0.
        initial_state: robot state (14) the bus starts from before the first update; default
            HOME_Q at rest.
    """

    def __init__(self, actuator=None, *, time_step: float = CONTROL_PERIOD, initial_state=None):
        super().__init__()
        require_positive("time_step", time_step)
        self._plant, self._frame_E = robot_only_plant(actuator)
        # The sampler's own plant context, written only from its update callback (the single
        # writer): cheaper than a cache entry's bookkeeping on this 1 kHz path.
        self._plant_context = self._plant.CreateDefaultContext()
        self._frame_W = self._plant.world_frame()
        bus0 = initial_robot_sample(self._plant, self._plant_context, self._frame_E, initial_state)
        self._state_in = self.DeclareVectorInputPort("robot_state", 2 * NUM_JOINTS)
        self._bus_index = self.DeclareDiscreteState(BasicVector(bus0))
        self._sample_out = self.DeclareStateOutputPort("robot_sample", self._bus_index)
        self.DeclarePeriodicDiscreteUpdateEvent(float(time_step), 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)

    def get_robot_state_input_port(self):
        return self._state_in

    def get_robot_sample_output_port(self):
        return self._sample_out

    def _update(self, context: Context, discrete_state: DiscreteValues):
        fill_robot_sample(
            self._plant,
            self._plant_context,
            self._frame_W,
            self._frame_E,
            self._state_in.Eval(context),
            discrete_state.get_mutable_value(self._bus_index),
        )


def tool_tip_velocity(kinematics) -> list:
    """Translational velocity of the tool tip's centre in W [m/s]: ``v_WE + w_WE x (R_WE p_ET)``,
    with p_ET = [0, 0, TOOL_TIP_OFFSET] in E (rigid-body kinematics).

    Args:
        kinematics: the bus's :attr:`RobotSampleLayout.tip_kinematics` entries, ``[R_WE
            row-major (9); w_WE (3); v_WE (3)]``, as numbers or symbolic scalars (Drake's
            ``Expression``, CasADi's ``SX``: only + and * are used, so both loop paths share it).

    Returns:
        The three components [m/s].
    """
    k = list(kinematics[i] for i in range(15))
    r = [TOOL_TIP_OFFSET * k[2], TOOL_TIP_OFFSET * k[5], TOOL_TIP_OFFSET * k[8]]  # R e_z d
    w, v = k[9:12], k[12:15]
    return [
        v[0] + w[1] * r[2] - w[2] * r[1],
        v[1] + w[2] * r[0] - w[0] * r[2],
        v[2] + w[0] * r[1] - w[1] * r[0],
    ]
