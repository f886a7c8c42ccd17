"""The Kinova Gen3 7-DoF arm as a Drake ``MultibodyPlant`` model.

The model file ``gen3_7dof.urdf`` beside this module was written by this project from Kinova's
published parameters (``shared/reference/kinova_gen3_7dof.yaml``: GEN3_URDF_V12 link inertias
and joint origins; ros2_kortex operational position and velocity limits). Its geometry is the
project's own: cylinders sized like the links and a spherical tool tip.

Actuator physics that a bare link model lacks is added at load time by :class:`ActuatorModel`:
reflected rotor inertia (gear_ratio^2 * rotor_inertia, handled by Drake's ``JointActuator``) and
viscous joint damping. Both matter: the wrist-roll link alone has 6.7e-4 kg m^2 about its axis,
too little for the thesis's orientation damping at a 1 ms explicit step.

Frames (monogram notation, W = world = base_link of a welded arm):
    base_link      the arm's base, welded to the world at the origin.
    end_effector   the tool flange (Kinova's ``end_effector`` frame).
    tool_tip       centre of the spherical tool tip, 0.02 m along +z of end_effector.
"""

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, Frame, ModelInstanceIndex

from hrisafe.errors import require_positive, require_vector

NUM_JOINTS = 7
JOINT_NAMES = tuple(f"joint_{i}" for i in range(1, NUM_JOINTS + 1))
LINK_NAMES = (
    "base_link",
    "shoulder_link",
    "half_arm_1_link",
    "half_arm_2_link",
    "forearm_link",
    "spherical_wrist_1_link",
    "spherical_wrist_2_link",
    "bracelet_link",
)

#: Kortex "Home" pose [deg], joint 4 written as -130 (= 230) for its +-2.57 rad limit.
HOME_DEG = (0.0, 15.0, 180.0, -130.0, 0.0, 55.0, 90.0)
HOME_Q = np.deg2rad(HOME_DEG)  # [rad]

#: Peak actuator torques [N m] (GEN3_URDF_V12: 39 for the large actuators 1-4, 9 for 5-7).
EFFORT_LIMITS = np.array([39.0, 39.0, 39.0, 39.0, 9.0, 9.0, 9.0])
#: Joint speed limits [rad/s] (ros2_kortex: 80 deg/s for joints 1-4, 70 deg/s for 5-7).
VELOCITY_LIMITS = np.array([1.3963, 1.3963, 1.3963, 1.3963, 1.2218, 1.2218, 1.2218])
#: Total mass of the moving links (shoulder .. bracelet) [kg], from GEN3_URDF_V12.
MOVING_MASS = 1.3773 + 1.1636 + 1.1636 + 0.9302 + 0.6781 + 0.6781 + 0.5006
#: Maximum reach [m] (thesis Table 2, Kinova specification).
MAX_REACH = 0.902
#: Maximum payload [kg]: mid-range continuous, no gripper (thesis Table 2, section 3.1, Kinova
#: specification; 2.0 kg at full reach). A larger payload is outside what the arm is rated for.
MAX_PAYLOAD = 4.0
#: Tool-tip sphere: radius [m] and centre offset along end_effector +z [m] (this project's tool).
TOOL_TIP_RADIUS = 0.02
TOOL_TIP_OFFSET = 0.02

MODEL_PATH = Path(str(resources.files("hrisafe.models.gen3").joinpath("gen3_7dof.urdf")))


@dataclass
class ActuatorModel:
    """Drive-train parameters per joint, added to the rigid-body model.

    Defaults and where they come from:

    * ``rotor_inertia`` [kg m^2], motor side: 1.5e-6 for the large actuators (joints 1-4),
      1.928e-6 for the small ones (5-7): the armature values of the public MuJoCo Menagerie model
      of the Gen3 (``kinova_gen3_7dof/gen3_7dof.xml``), used here as the rotor inertia.
    * ``gear_ratio`` [-]: 100 for every joint. ASSUMPTION: harmonic drives of ratio 100:1; Kinova
      does not publish the ratio in the sources this project holds. The reflected inertia is
      gear_ratio^2 * rotor_inertia: 0.015 kg m^2 (joints 1-4) and 0.0193 kg m^2 (5-7).
    * ``joint_damping`` [N m s/rad]: 1.0 for every joint, the viscous damping of the same
      Menagerie model. ASSUMPTION: not a Kinova figure.

    Set ``gear_ratio`` to zeros (or ``ActuatorModel.bare()``) for the bare link model.
    """

    rotor_inertia: list[float] = field(
        default_factory=lambda: [1.5e-6] * 4 + [1.928e-6] * 3
    )  # [kg m^2]
    gear_ratio: list[float] = field(default_factory=lambda: [100.0] * NUM_JOINTS)  # [-]
    joint_damping: list[float] = field(default_factory=lambda: [1.0] * NUM_JOINTS)  # [N m s/rad]

    def __post_init__(self):
        self.validate()

    def validate(self, key: str = "actuator") -> None:
        """Check each per-joint list (a scalar is repeated on every joint); all must be >= 0."""
        for name in ("rotor_inertia", "gear_ratio", "joint_damping"):
            value = require_vector(
                f"{key}.{name}", getattr(self, name), NUM_JOINTS, broadcast_scalar=True
            )
            require_positive(f"{key}.{name}", value, allow_zero=True)
            setattr(self, name, [float(v) for v in value])

    @classmethod
    def bare(cls) -> "ActuatorModel":
        """No rotor inertia and no joint damping: the link model alone."""
        zeros = [0.0] * NUM_JOINTS
        return cls(rotor_inertia=zeros, gear_ratio=zeros, joint_damping=zeros)

    def reflected_inertia(self) -> np.ndarray:
        """gear_ratio^2 * rotor_inertia per joint [kg m^2]."""
        return np.square(self.gear_ratio) * np.asarray(self.rotor_inertia)


@dataclass(frozen=True)
class Gen3:
    """Handles to a Gen3 model instance inside a plant."""

    plant: MultibodyPlant
    model_instance: ModelInstanceIndex
    base_frame: Frame
    end_effector_frame: Frame
    tool_tip_frame: Frame

    @property
    def num_positions(self) -> int:
        return NUM_JOINTS


def add_gen3(
    plant: MultibodyPlant,
    actuator: ActuatorModel | None = None,
    *,
    X_WB: RigidTransform | None = None,
    model_name: str = "gen3",
    model_text: str | None = None,
) -> Gen3:
    """Parse the Gen3 into ``plant`` (not yet finalized), weld its base and set the drives.

    Args:
        plant: an un-finalized plant; the arm's base is welded to its world frame at ``X_WB``
            (identity by default).
        actuator: drive-train parameters; ``ActuatorModel()`` by default.
        model_name: name of the model instance.
        model_text: URDF text to parse instead of the model file (a variant of it, such as the
            true arm of :func:`hrisafe.models.world.add_world_gen3`).

    Returns:
        :class:`Gen3` handles. Call ``plant.Finalize()`` afterwards.
    """
    actuator = ActuatorModel() if actuator is None else actuator
    parser = Parser(plant, model_name)
    if model_text is None:
        (instance,) = parser.AddModels(str(MODEL_PATH))
    else:
        (instance,) = parser.AddModelsFromString(model_text, "urdf")
    base = plant.GetFrameByName("base_link", instance)
    plant.WeldFrames(plant.world_frame(), base, RigidTransform() if X_WB is None else X_WB)
    for i, name in enumerate(JOINT_NAMES):
        joint = plant.GetJointByName(name, instance)
        joint.set_default_damping(actuator.joint_damping[i])
        act = plant.GetJointActuatorByName(f"actuator_{i + 1}", instance)
        act.set_default_rotor_inertia(actuator.rotor_inertia[i])
        act.set_default_gear_ratio(actuator.gear_ratio[i])
    ee = plant.GetFrameByName("end_effector", instance)
    tip = plant.AddFrame(
        _fixed_offset_frame("tool_tip", ee, RigidTransform([0.0, 0.0, TOOL_TIP_OFFSET]))
    )
    return Gen3(plant, instance, base, ee, tip)


def _fixed_offset_frame(name: str, parent: Frame, X_PF: RigidTransform):
    return FixedOffsetFrame(name, parent, X_PF)


def make_gen3_plant(
    actuator: ActuatorModel | None = None, time_step: float = 0.0
) -> tuple[MultibodyPlant, Gen3]:
    """A finalized plant holding only the Gen3: for kinematics, dynamics and controllers.

    ``time_step`` 0 gives a continuous plant (enough for kinematics and inverse dynamics).
    """
    plant = MultibodyPlant(time_step)
    gen3 = add_gen3(plant, actuator)
    plant.Finalize()
    return plant, gen3


@dataclass(frozen=True)
class KinematicChain:
    """The serial chain of a URDF, root to leaf, as a kinematics library names it.

    Attributes:
        base: the root link (no joint's child).
        tip: the link at the chain's end (no joint's parent).
        joints: the moving (non-fixed) joints from base to tip, in order.
    """

    base: str
    tip: str
    joints: tuple[str, ...]


#: The namespace of Drake's URDF extensions.
_DRAKE_XMLNS = "http://drake.mit.edu"


def kinematic_chain(path: str | Path = MODEL_PATH) -> KinematicChain:
    """The serial chain of the URDF at ``path`` (default the Gen3's :data:`MODEL_PATH`).

    Read from the file itself (plain XML, no Drake), so that what an export names (ros2's
    ``joints``, ``kinematics.base`` and ``tip``) is what the model Drake simulates holds.

    Raises:
        ValueError: the file's joints do not form one unbranched chain.
    """
    text = Path(path).read_text(encoding="utf-8")
    # Drake's extension elements (drake:capsule) use a prefix the file leaves undeclared.
    robot = ET.fromstring(text.replace("<robot ", f'<robot xmlns:drake="{_DRAKE_XMLNS}" ', 1))
    child_of = {}  # parent link -> (joint element, child link)
    children = set()
    for joint in robot.findall("joint"):
        parent = joint.find("parent").get("link")
        child = joint.find("child").get("link")
        if parent in child_of:
            raise ValueError(f"{path}: link {parent!r} has more than one child joint")
        child_of[parent] = (joint, child)
        children.add(child)
    roots = [link.get("name") for link in robot.findall("link") if link.get("name") not in children]
    if len(roots) != 1:
        raise ValueError(f"{path}: expected one root link; got {roots}")
    link, moving = roots[0], []
    while link in child_of:
        joint, link = child_of[link]
        if joint.get("type") != "fixed":
            moving.append(joint.get("name"))
    return KinematicChain(base=roots[0], tip=link, joints=tuple(moving))
