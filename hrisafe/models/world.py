"""The simulated arm as it really is ("the world"), apart from the model the controllers use.

The controllers and the estimator know the nominal Gen3: the link inertias of the model file and
the scenario's :class:`~hrisafe.models.gen3.ActuatorModel`. The arm they drive in simulation may
differ from it, as a real arm does: :class:`WorldConfig` holds the differences (an unknown payload
at the flange, link-mass errors, joint friction and drive-train parameters the model gets wrong).
:func:`add_world_gen3` builds that arm into a plant. The defaults are the ideal world, in which the
simulated arm is exactly the nominal model.

Joint friction is what neither the model nor the torque signal contains: it acts on the joint after
the point where the torque is measured (see :mod:`hrisafe.diagrams.sensing`). The viscous part
joins Drake's joint damping (implicit in SAP); the Coulomb part is an applied generalized force,
``-f tanh(v / v_s)``, smoothed below the regularisation speed v_s because it is evaluated explicitly
at the start of each step (see :data:`FRICTION_VELOCITY`).
"""

import dataclasses as dc
import re

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia, UnitInertia

from hrisafe.errors import require_in_range, require_positive, require_vector
from hrisafe.models.gen3 import (
    LINK_NAMES,
    MAX_PAYLOAD,
    MODEL_PATH,
    NUM_JOINTS,
    ActuatorModel,
    Gen3,
    add_gen3,
)

#: Regularisation speed of the Coulomb friction [rad/s]. ASSUMPTION: the friction is evaluated at
#: the start of each 1 ms step, so its slope f / v_s acts as an explicit damping; with f = 0.5 N m
#: and the smallest joint inertia of the Gen3 about its axis (~0.02 kg m^2 with the reflected rotor
#: inertia) the step is stable and free of chatter for (f / v_s) dt / I < 1, i.e. v_s > 0.025.
#: 0.03 rad/s keeps |friction| within 0.3 % of f above 0.1 rad/s.
FRICTION_VELOCITY = 0.03
#: Radius of the payload's solid sphere [m] (its inertia about the CoM). ASSUMPTION: a compact
#: tool of a few centimetres; the inertia of 0.5 kg at 0.03 m is 1.8e-4 kg m^2.
PAYLOAD_RADIUS = 0.03
#: The moving links whose mass ``link_mass_scale`` scales (the base is welded and does not move).
MOVING_LINKS = LINK_NAMES[1:]


def _per_joint(value: float = 0.0):
    return dc.field(default_factory=lambda: [value] * NUM_JOINTS)


@dc.dataclass
class WorldConfig:
    """How the simulated arm differs from the nominal model the controllers and estimator use.

    All defaults give the ideal world (the simulated arm is the nominal model).
    """

    payload_mass: float = 0.0  # [kg] unknown payload rigidly held at the flange
    payload_com: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])  # [m] in E
    link_mass_scale: list[float] = _per_joint(1.0)  # [-] true / nominal mass of links 1..7
    coulomb_friction: list[float] = _per_joint(0.0)  # [N m] per joint, unmodelled
    viscous_friction: list[float] = _per_joint(0.0)  # [N m s/rad] per joint, unmodelled
    friction_velocity: float = FRICTION_VELOCITY  # [rad/s] Coulomb regularisation speed
    gear_ratio_scale: list[float] = _per_joint(1.0)  # [-] true / nominal gear ratio
    rotor_inertia_scale: list[float] = _per_joint(1.0)  # [-] true / nominal rotor inertia
    joint_damping_scale: list[float] = _per_joint(1.0)  # [-] true / nominal joint damping
    # Each control tick's torque command reaches the arm up to command_jitter late (uniformly
    # random per tick; the previous command acts until then); below controller.period.
    command_jitter: float = 0.0  # [s] 0: every command on time

    def validate(self, prefix: str = "world") -> "WorldConfig":
        """Check every bound; raise a ``ParameterError`` naming the key, bound and value."""
        require_in_range(f"{prefix}.payload_mass", self.payload_mass, lower=0.0, upper=MAX_PAYLOAD)
        require_vector(f"{prefix}.payload_com", self.payload_com, 3)
        require_in_range(f"{prefix}.payload_com", self.payload_com, lower=-0.5, upper=0.5)
        for key in ("link_mass_scale", "gear_ratio_scale", "rotor_inertia_scale"):
            require_vector(f"{prefix}.{key}", getattr(self, key), NUM_JOINTS)
            require_positive(f"{prefix}.{key}", getattr(self, key))
        for key in ("coulomb_friction", "viscous_friction", "joint_damping_scale"):
            require_vector(f"{prefix}.{key}", getattr(self, key), NUM_JOINTS)
            require_positive(f"{prefix}.{key}", getattr(self, key), allow_zero=True)
        require_positive(f"{prefix}.friction_velocity", self.friction_velocity)
        require_positive(f"{prefix}.command_jitter [s]", self.command_jitter, allow_zero=True)
        return self

    def has_coulomb_friction(self) -> bool:
        return bool(np.any(np.asarray(self.coulomb_friction) > 0.0))


def world_actuator(nominal: ActuatorModel, world: WorldConfig) -> ActuatorModel:
    """The true drive train: the nominal one scaled by ``world`` (and its viscous friction)."""
    damping = np.multiply(nominal.joint_damping, world.joint_damping_scale)
    return ActuatorModel(
        rotor_inertia=np.multiply(nominal.rotor_inertia, world.rotor_inertia_scale).tolist(),
        gear_ratio=np.multiply(nominal.gear_ratio, world.gear_ratio_scale).tolist(),
        joint_damping=(damping + np.asarray(world.viscous_friction)).tolist(),
    )


def scaled_model_text(link_mass_scale) -> str:
    """The Gen3 model file with each moving link's mass and inertia scaled (uniform density).

    Edits the text of this project's own model file (its ``drake:`` elements have no namespace
    declaration, so it is not parsed as XML here): in each moving link's ``<inertial>`` block the
    ``<mass value>`` and every ``<inertia>`` entry are multiplied by the link's scale.
    """
    scale = require_vector("world.link_mass_scale", link_mass_scale, NUM_JOINTS)
    text = MODEL_PATH.read_text()
    for name, s in zip(MOVING_LINKS, scale, strict=True):
        block = re.search(rf'<link name="{name}">.*?</inertial>', text, flags=re.S)
        scaled = _NUMBER_ATTRIBUTE.sub(
            lambda m, s=float(s): f'{m.group(1)}="{float(m.group(2)) * s!r}"',
            _inertial_tail(block.group(0)),
        )
        start = block.start() + block.group(0).index("<mass")
        text = text[:start] + scaled + text[block.end() :]
    return text


#: A numeric attribute of the ``<mass>`` or ``<inertia>`` element: value, ixx, ..., iyz.
_NUMBER_ATTRIBUTE = re.compile(r'\b(value|ixx|iyy|izz|ixy|ixz|iyz)="([-+0-9.eE]+)"')


def _inertial_tail(block: str) -> str:
    """The part of a link's text from its ``<mass`` element to ``</inertial>``."""
    return block[block.index("<mass") :]


def add_world_gen3(plant: MultibodyPlant, nominal: ActuatorModel, world: WorldConfig) -> Gen3:
    """Add the true arm of ``world`` (about the ``nominal`` drive train) to an unfinalized plant.

    Link-mass errors come from a scaled copy of the model file; the payload is a solid sphere of
    ``payload_mass`` welded to the flange E with its centre at ``payload_com`` (in E), with no
    collision geometry (it never touches the person: the tool tip does).
    """
    scale = np.asarray(world.link_mass_scale, dtype=float)
    text = None if np.all(scale == 1.0) else scaled_model_text(scale)
    gen3 = add_gen3(plant, world_actuator(nominal, world), model_text=text)
    if world.payload_mass > 0.0:
        G = UnitInertia.SolidSphere(PAYLOAD_RADIUS)
        body = plant.AddRigidBody(
            "payload",
            gen3.model_instance,
            SpatialInertia(world.payload_mass, np.zeros(3), G),
        )
        plant.WeldFrames(
            gen3.end_effector_frame, body.body_frame(), RigidTransform(list(world.payload_com))
        )
    return gen3
