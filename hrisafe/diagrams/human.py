"""The human body-region contact model: ISO/TS 15066 Annex A's two-body model in Drake.

Annex A models a contact as two bodies joined by a spring: the region's effective mass m_H [kg]
and its tissue's effective spring constant k [N/m] (Table A.3). A free collision at relative
speed v [m/s] peaks at F = v sqrt(mu k) [N] (mu the reduced mass); a quasi-static press at
F = k x. This module adds that model to a ``MultibodyPlant``:

* a box body ``human_region`` of mass m_H on a prismatic joint ``human_joint`` along the
  approach direction u; the joint coordinate s [m] is the region's displacement along u; its
  contact face (normal -u) passes through ``surface_point`` at s = 0;
* compliant point contact (SAP) between that face and the tool-tip sphere, the two point
  stiffnesses chosen so that their series combination is exactly k
  (``TOOL_TIP_STIFFNESS_RATIO``);
* modes: ``collision``, the region free along u with a weak return spring; ``clamping``, backed
  by a wall (a viscous joint of ``WALL_DAMPING``), optionally ``wall_gap`` [m] ahead of it (free
  until it has moved that far, then pinned by the joint's upper limit: an impact, then a clamp);
* collision filters so that only the tool tip, or a named link's capsule (``contact_part``), can
  touch the region.

The ground-truth force on the tool is the region's generalized contact force times -u, read
from C++ ports (:func:`add_contact_force_output`). ASSUMPTION: frictionless tissue (Annex A's
model is one-dimensional along the normal), so the joint's generalized force carries all of it.
How the model compares with v sqrt(mu k) and the series stiffness: docs/derivations.md,
section "Human contact model".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    Box,
    CollisionFilterDeclaration,
    GeometryId,
    GeometrySet,
    ProximityProperties,
    RoleAssign,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    JacobianWrtVariable,
    ModelInstanceIndex,
    PrismaticJoint,
    PrismaticSpring,
    RigidBody,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import MatrixGain

from hrisafe.errors import ParameterError, UnknownNameError, require_positive, require_vector
from hrisafe.models.clamping import MAX_WALL_GAP, require_wall_gap
from hrisafe.models.gen3 import TOOL_TIP_RADIUS, Gen3
from hrisafe.models.gen3.links import CONTACT_PARTS, TOOL

MODES = ("collision", "clamping")

#: Tool-tip point stiffness as a multiple of the region's k [-]; the region's own stiffness is
#: raised to compensate exactly (see the module docstring), so only conditioning depends on it.
TOOL_TIP_STIFFNESS_RATIO = 100.0
#: Hunt-Crossley dissipation of both contact geometries [s/m]. ASSUMPTION: a small value (the
#: force at 0.1 m/s indentation rate is 2% above k x), so impacts are nearly elastic as in
#: Annex A's energy balance while contact chatter still dies out.
CONTACT_DISSIPATION = 0.2
#: Size of the region's box [m]: depth along u, then the two face dimensions. ASSUMPTION: a
#: 0.2 m x 0.2 m face, 0.1 m deep; a point contact sees only the face.
BOX_SIZE = (0.1, 0.2, 0.2)
#: Collision mode: weak return spring and damping of the free region (ASSUMPTION: so that a
#: knocked region comes back within ~1 s; 20 N/m and 2 N s/m change a 3 N impact peak by < 1%).
RETURN_STIFFNESS = 20.0  # [N/m]
RETURN_DAMPING = 2.0  # [N s/m]
#: Collision mode: how far the region may be knocked away along u [m] (joint upper limit).
COLLISION_TRAVEL = MAX_WALL_GAP
#: Collision mode: how far the region may come back towards the tool (lower limit) [m].
BACK_TRAVEL = 0.05
#: Clamping mode: viscous "wall" on the region's joint [N s/m]. Drake's SAP treats joint damping
#: implicitly (unconditionally stable), so a huge value holds the region still: under 150 N it
#: creeps 0.15 um/s, i.e. < 2 um over a 10 s run. A joint-limit wall (the region resting on its
#: limit) does the same but keeps a limit constraint active in every SAP step, which measured
#: ~100 us/tick more here (``make bench``).
WALL_DAMPING = 1.0e9


@dataclass(frozen=True)
class HumanRegionSpec:
    """What :func:`add_human` needs to know about the body region.

    Attributes:
        name: region name, e.g. ``"neck_front_larynx"``.
        table: the table it came from (``iso_ts_15066`` or ``thesis_table_1``).
        stiffness: effective spring constant k [N/m] (ISO/TS 15066 Table A.3 or thesis Table 1 CC).
        mass: effective mass m_H [kg] (ISO/TS 15066 Table A.3).
        mode: ``"collision"`` or ``"clamping"``.
        surface_point: a point of the face that meets the tool, in W [m].
        approach: direction the tool moves in when it meets the face (normalised here), in W.
        contact_part: the part of the arm that meets the face: ``"tool"`` (the tool-tip
            sphere) or a moving link's name (its collision capsule).
        box_size: the region's box [m]: depth along u, then the face's two sides (a link
            contact takes a face larger than the link, so the link meets the face, not an
            edge of the box).
        wall_gap: clamping only: how far the region moves freely along u before its wall
            stops it [m]; 0 (default) pins it from the start.
    """

    name: str
    table: str
    stiffness: float  # [N/m]
    mass: float  # [kg]
    mode: str
    surface_point: tuple[float, float, float]  # [m]
    approach: tuple[float, float, float]  # [-] unit vector
    contact_part: str = TOOL
    box_size: tuple[float, float, float] = BOX_SIZE  # [m]
    wall_gap: float = 0.0  # [m]

    def __post_init__(self):
        if self.mode not in MODES:
            raise UnknownNameError("human.mode", self.mode, MODES)
        if self.contact_part not in CONTACT_PARTS:
            raise UnknownNameError("human.link", self.contact_part, CONTACT_PARTS)
        require_positive("human region stiffness [N/m]", self.stiffness)
        require_positive("human region mass [kg]", self.mass)
        require_wall_gap(self.wall_gap, self.mode)
        p = require_vector("human.position", self.surface_point, 3)
        u = require_vector("human approach direction", self.approach, 3)
        norm = float(np.linalg.norm(u))
        if norm < 1e-9:
            raise ParameterError(f"human approach direction must be non-zero; got {u.tolist()}")
        object.__setattr__(self, "surface_point", tuple(float(v) for v in p))
        object.__setattr__(self, "approach", tuple(float(v) for v in u / norm))


@dataclass(frozen=True)
class Human:
    """Handles to the body-region model inside a plant.

    Attributes:
        spec: the region it models.
        model_instance: the ``human`` model instance (one prismatic dof).
        body: the region's rigid body.
        joint: the prismatic joint; its translation s [m] is the displacement along ``approach``.
        geometry_id: the region's collision geometry (its contact face is the -x face of the box
            in the body frame).
        tool_tip_geometry_id: the collision geometry of the arm that meets the region: the
            tool-tip sphere, or the link's capsule (``spec.contact_part``).
        approach: unit approach direction u in W.
        region_stiffness: point stiffness given to the region geometry [N/m].
        tool_tip_stiffness: point stiffness given to the tool tip [N/m].
    """

    spec: HumanRegionSpec
    model_instance: ModelInstanceIndex
    body: RigidBody
    joint: PrismaticJoint
    geometry_id: GeometryId
    tool_tip_geometry_id: GeometryId
    approach: np.ndarray
    region_stiffness: float
    tool_tip_stiffness: float

    def surface_position(self, plant: MultibodyPlant, plant_context) -> np.ndarray:
        """Point of the contact face on the approach line through ``surface_point``, W [m]."""
        s = self.joint.get_translation(plant_context)
        return np.asarray(self.spec.surface_point) + s * self.approach

    def indentation(self, plant: MultibodyPlant, plant_context, tool_tip_frame) -> float:
        """Geometric indentation of the tool-tip sphere into the face along u [m] (< 0: apart).

        Computed from the poses alone (sphere centre, radius and the face plane), independently of
        the contact solver.
        """
        p_WT = plant.CalcRelativeTransform(
            plant_context, plant.world_frame(), tool_tip_frame
        ).translation()
        leading = float(p_WT @ self.approach) + TOOL_TIP_RADIUS
        face = float(self.surface_position(plant, plant_context) @ self.approach)
        return leading - face


def frame_with_x_along(u: np.ndarray) -> RotationMatrix:
    """A rotation whose x axis is ``u`` (unit), y and z completing a right-handed frame."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, u)
    y /= np.linalg.norm(y)
    z = np.cross(u, y)
    return RotationMatrix(np.column_stack([u, y, z]))


def _contact_geometry(
    plant: MultibodyPlant, scene_graph: SceneGraph, gen3: Gen3, part: str
) -> GeometryId:
    """The arm's collision geometry that meets the region: the tool tip, or a link's capsule."""
    if part != TOOL:
        body = plant.GetBodyByName(part, gen3.model_instance)
        (gid,) = plant.GetCollisionGeometriesForBody(body)
        return gid
    body = gen3.end_effector_frame.body()
    inspector = scene_graph.model_inspector()
    for gid in plant.GetCollisionGeometriesForBody(body):
        if inspector.GetName(gid).split("::")[-1] == "tool_tip":
            return gid
    raise RuntimeError("the Gen3 model has no collision geometry named 'tool_tip'")


def _contact_properties(stiffness: float, friction: float) -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(
        dissipation=CONTACT_DISSIPATION,
        point_stiffness=stiffness,
        friction=CoulombFriction(friction, friction),
        properties=props,
    )
    return props


def add_human(
    plant: MultibodyPlant, scene_graph: SceneGraph, gen3: Gen3, spec: HumanRegionSpec
) -> Human:
    """Add the body-region model to an un-finalized ``plant`` (see the module docstring).

    Also replaces the proximity properties of the geometry that meets the region (the tool
    tip, or the link of ``spec.contact_part``: stiffness ``TOOL_TIP_STIFFNESS_RATIO`` k, no
    friction) and filters every other arm geometry against the region.

    Args:
        plant: the station's plant, registered with ``scene_graph``, not yet finalized.
        scene_graph: its scene graph.
        gen3: the arm's handles (already added to ``plant``).
        spec: the region, its mode and placement.

    Returns:
        :class:`Human` handles.
    """
    k = float(spec.stiffness)  # [N/m]
    k_tip = TOOL_TIP_STIFFNESS_RATIO * k  # [N/m]
    k_region = k * k_tip / (k_tip - k)  # [N/m] so that k_region k_tip / (k_region + k_tip) = k
    u = np.asarray(spec.approach)

    instance = plant.AddModelInstance("human")
    depth, width, height = spec.box_size
    # Uniform box inertia about its centre; the centre is depth/2 behind the face along +x.
    G_Bcm = UnitInertia.SolidBox(depth, width, height)
    M_BBo = SpatialInertia(
        spec.mass, [depth / 2, 0.0, 0.0], G_Bcm.ShiftFromCenterOfMass([-depth / 2, 0.0, 0.0])
    )
    body = plant.AddRigidBody("human_region", instance, M_BBo)
    X_WF = RigidTransform(frame_with_x_along(u), np.asarray(spec.surface_point))
    rest = plant.AddFrame(FixedOffsetFrame("human_rest", plant.world_frame(), X_WF))
    free = spec.mode == "collision" or spec.wall_gap > 0.0
    if spec.mode == "collision":
        limits = (-BACK_TRAVEL, COLLISION_TRAVEL)  # [m]
    elif free:
        limits = (-BACK_TRAVEL, spec.wall_gap)  # [m] the upper limit is the wall
    else:
        limits = (-np.inf, np.inf)
    damping = RETURN_DAMPING if free else WALL_DAMPING  # [N s/m]
    joint = plant.AddJoint(
        PrismaticJoint("human_joint", rest, body.body_frame(), [1.0, 0.0, 0.0], *limits, damping)
    )
    if free:
        plant.AddForceElement(PrismaticSpring(joint, 0.0, RETURN_STIFFNESS))

    X_BG = RigidTransform([depth / 2, 0.0, 0.0])
    gid = plant.RegisterCollisionGeometry(
        body, X_BG, Box(depth, width, height), "human_tissue", _contact_properties(k_region, 0.0)
    )
    plant.RegisterVisualGeometry(
        body, X_BG, Box(depth, width, height), "human_tissue_visual", [0.9, 0.75, 0.65, 0.6]
    )

    tip_gid = _contact_geometry(plant, scene_graph, gen3, spec.contact_part)
    scene_graph.AssignRole(
        plant.get_source_id(), tip_gid, _contact_properties(k_tip, 0.0), RoleAssign.kReplace
    )
    others = []
    for index in plant.GetBodyIndices(gen3.model_instance):
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            if g != tip_gid:
                others.append(g)
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(GeometrySet([gid]), GeometrySet(others))
    )
    return Human(spec, instance, body, joint, gid, tip_gid, u, k_region, k_tip)


def add_contact_force_output(
    builder: DiagramBuilder, plant: MultibodyPlant, human: Human
) -> OutputPort:
    """Ground-truth force of the region on the tool, in W [N], from C++ systems only.

    The region's generalized contact force f (its one dof, along u) is the normal force the tool
    exerts on it; the tool feels -f u. Returns the output port of that ``MatrixGain``.
    """
    gain = builder.AddNamedSystem("contact_force_truth", MatrixGain(-human.approach.reshape(3, 1)))
    builder.Connect(
        plant.get_generalized_contact_forces_output_port(human.model_instance),
        gain.get_input_port(),
    )
    return gain.get_output_port()


def tool_tip_operational_mass(plant: MultibodyPlant, plant_context, gen3: Gen3, direction) -> float:
    """The arm's apparent mass at the tool-tip centre along ``direction`` [kg].

    m_R = 1 / (u^T J_v M^-1 J_v^T u) with J_v the translational Jacobian of the tool-tip centre
    (frame ``tool_tip``) and M Drake's mass matrix (reflected rotor inertia included). This is the
    robot mass of Annex A's two-body model for a contact at the tool tip: the normal velocity of
    the sphere's contact point is that of its centre, whatever the sphere's rotation.

    ``plant`` must hold only the Gen3 (e.g. from ``make_gen3_plant``), positioned in
    ``plant_context``. :func:`hrisafe.analysis.iso15066_limits.operational_space_mass` is the
    same at the flange origin, 0.04 m behind the tip's leading point.
    """
    u = require_vector("direction", direction, 3)
    u = u / np.linalg.norm(u)
    w = tool_tip_jacobian(plant, plant_context, gen3).T @ u
    return float(1.0 / (w @ np.linalg.solve(plant.CalcMassMatrix(plant_context), w)))


def tool_tip_jacobian(plant: MultibodyPlant, plant_context, gen3: Gen3) -> np.ndarray:
    """Translational Jacobian of the tool-tip sphere's centre in W [m/rad], 3 x 7 (w.r.t. the
    joint velocities); what presses on a region is this point's motion."""
    return plant.CalcJacobianTranslationalVelocity(
        plant_context,
        JacobianWrtVariable.kV,
        gen3.tool_tip_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
