"""The Gen3's kinematics and rigid-body dynamics as CasADi expressions, read from its Drake plant.

One source of truth: :func:`symbolic_arm` reads the kinematic tree (joint frames, revolute
axes, welds), every body's spatial inertia and the gravity vector from the finalized
robot-only ``MultibodyPlant`` that :func:`~hrisafe.models.gen3.make_gen3_plant` builds from the
project's model file, and the drive train (reflected rotor inertia, viscous joint damping) from
the :class:`~hrisafe.models.gen3.ActuatorModel`. The expressions are CasADi ``SX``, so they can
be differentiated, handed to the optimiser, or generated as C code for the 1 kHz loop.

Conventions are Drake's: spatial vectors angular first, ``J_WE`` the spatial-velocity Jacobian
of the flange origin Eo in W with respect to v, ``gravity`` the generalized gravity force
(``CalcGravityGeneralizedForces``: compensation subtracts it), and ``inverse_dynamics`` the
torque of Drake's ``InverseDynamics`` system, ``M(q) a + C(q, v) v - tau_g(q) + D v`` with the
reflected inertia inside M (recursive Newton-Euler, Luh, Walker and Paul 1980, in W).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex, RevoluteJoint, WeldJoint

from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import NUM_JOINTS, ActuatorModel, make_gen3_plant


@dataclass(frozen=True)
class Link:
    """One body of the tree and the joint that carries it (all numbers in the parent's frames).

    Attributes:
        name: the body's name.
        parent: index of the parent link in :attr:`SymbolicArm.links`, -1 for the world.
        X_PF: pose of the joint's frame F in the parent body P (4x4).
        X_MC: pose of the child body C in the joint's frame M (4x4).
        axis_F: revolute axis in F (unit 3-vector), ``None`` for a weld (then ``X_FM`` fixed).
        X_FM: the weld's fixed pose of M in F (4x4); identity for a revolute joint.
        velocity: index of the joint's velocity in v, -1 for a weld.
        mass: the body's mass [kg].
        com_C: its centre of mass in C [m].
        I_C_cm: its rotational inertia about the centre of mass, in C [kg m^2] (3x3).
    """

    name: str
    parent: int
    X_PF: np.ndarray
    X_MC: np.ndarray
    axis_F: np.ndarray | None
    X_FM: np.ndarray
    velocity: int
    mass: float
    com_C: np.ndarray
    I_C_cm: np.ndarray


@dataclass(frozen=True)
class Pose:
    """A pose as CasADi expressions: ``p`` (3x1) [m] and ``R`` (3x3) [-]."""

    p: ca.SX
    R: ca.SX


@dataclass(frozen=True)
class BodyKinematics:
    """Every link's pose in W (the world first, then :attr:`SymbolicArm.links` order)."""

    poses: list[Pose]
    axes_W: list[ca.SX | None]  # each link's joint axis in W (None for a weld)
    joint_origins_W: list[ca.SX]  # each link's joint origin Mo in W [m]


class SymbolicArm:
    """The arm's kinematic tree and dynamics as CasADi ``SX`` functions of (q, v, a).

    Build it with :func:`symbolic_arm`. Every method takes CasADi (or numeric) column vectors
    of length 7 and returns ``SX`` expressions.

    Args:
        links: the tree's bodies in an order where parents precede children.
        gravity_W: gravity acceleration in W [m/s^2].
        end_effector: (index of the flange's body in ``links``, pose of E in that body (4x4)).
        reflected_inertia: gear_ratio^2 rotor_inertia per joint [kg m^2].
        joint_damping: viscous damping per joint [N m s/rad].
    """

    def __init__(
        self,
        links: list[Link],
        gravity_W: np.ndarray,
        end_effector: tuple[int, np.ndarray],
        reflected_inertia: np.ndarray,
        joint_damping: np.ndarray,
    ):
        self.links = links
        self.gravity_W = np.asarray(gravity_W, dtype=float)
        self.end_effector = end_effector
        self.reflected_inertia = np.asarray(reflected_inertia, dtype=float)
        self.joint_damping = np.asarray(joint_damping, dtype=float)
        self.num_velocities = sum(1 for link in links if link.axis_F is not None)

    # -- kinematics ----------------------------------------------------------------------------

    def body_kinematics(self, q) -> BodyKinematics:
        """Each link's pose, joint axis and joint origin in W at q."""
        q = _sx(q)
        poses = [Pose(ca.SX.zeros(3, 1), ca.SX.eye(3))]
        axes, origins = [], []
        for link in self.links:
            parent = poses[link.parent + 1]
            p_WF, R_WF = _compose(parent, link.X_PF)
            if link.axis_F is None:
                R_WM = R_WF @ ca.SX(link.X_FM[:3, :3])
                p_WM = p_WF + R_WF @ ca.SX(link.X_FM[:3, 3])
                axes.append(None)
            else:
                R_WM = R_WF @ _axis_rotation(link.axis_F, q[link.velocity])
                p_WM = p_WF
                axes.append(R_WF @ ca.SX(link.axis_F))
            origins.append(p_WM)
            poses.append(Pose(*_compose(Pose(p_WM, R_WM), link.X_MC)))
        return BodyKinematics(poses, axes, origins)

    def pose(self, q, kin: BodyKinematics | None = None) -> Pose:
        """Pose X_WE of the flange frame E at q: p_WE [m], R_WE (``kin``: q's, if computed)."""
        body, X_BE = self.end_effector
        kin = self.body_kinematics(q) if kin is None else kin
        return Pose(*_compose(kin.poses[body + 1], X_BE))

    def jacobian(self, q, kin: BodyKinematics | None = None) -> ca.SX:
        """6x7 spatial-velocity Jacobian J_WE of E's origin, in W, [w; v] rows."""
        body, X_BE = self.end_effector
        kin = self.body_kinematics(q) if kin is None else kin
        p_WE = _compose(kin.poses[body + 1], X_BE)[0]
        J = ca.SX.zeros(6, self.num_velocities)
        for i in self._ancestors(body):
            a_W = kin.axes_W[i]
            if a_W is None:
                continue
            col = self.links[i].velocity
            J[0:3, col] = a_W
            J[3:6, col] = ca.cross(a_W, p_WE - kin.joint_origins_W[i])
        return J

    # -- dynamics ------------------------------------------------------------------------------

    def inverse_dynamics(self, q, v, a) -> ca.SX:
        """Joint torque [N m] for the acceleration a: M(q) a + C(q, v) v - tau_g(q) + D v.

        The rigid links' recursive Newton-Euler plus the drive train: the reflected inertia
        adds I_r a and the joint damping D v (what Drake's ``InverseDynamics`` includes).
        """
        a = _sx(a)
        drives = ca.SX(self.reflected_inertia) * a + ca.SX(self.joint_damping) * _sx(v)
        return self.rigid_inverse_dynamics(q, v, a) + drives

    def rigid_inverse_dynamics(
        self, q, v, a, gravity: bool = True, kin: BodyKinematics | None = None
    ) -> ca.SX:
        """The links alone (no drive train): recursive Newton-Euler in W (Luh, Walker and Paul
        1980), gravity entering as an upward acceleration of the base (none with
        ``gravity=False``)."""
        q, v, a = _sx(q), _sx(v), _sx(a)
        kin = self.body_kinematics(q) if kin is None else kin
        n = len(self.links)
        # Angular velocity and acceleration of each link, and the acceleration of its joint
        # origin Mo, all in W; index 0 is the world.
        w = [ca.SX.zeros(3, 1)]
        dw = [ca.SX.zeros(3, 1)]
        g = ca.SX(self.gravity_W) if gravity else ca.SX.zeros(3, 1)
        origin_acc = []  # acceleration of each link's Mo [m/s^2]
        parent_origin = [ca.SX.zeros(3, 1)]  # a point of each frame: the body's Mo (world: 0)
        frame_acc = [-g]
        for k, link in enumerate(self.links):
            P = link.parent + 1
            r = kin.joint_origins_W[k] - parent_origin[P]
            acc_Mo = frame_acc[P] + ca.cross(dw[P], r) + ca.cross(w[P], ca.cross(w[P], r))
            a_W = kin.axes_W[k]
            if a_W is None:
                w_k, dw_k = w[P], dw[P]
            else:
                j = link.velocity
                w_k = w[P] + a_W * v[j]
                dw_k = dw[P] + a_W * a[j] + ca.cross(w[P], a_W) * v[j]
            w.append(w_k)
            dw.append(dw_k)
            origin_acc.append(acc_Mo)
            parent_origin.append(kin.joint_origins_W[k])
            frame_acc.append(acc_Mo)
        # Backward pass: force f and moment m about Mo that each link's joint transmits.
        forces = [ca.SX.zeros(3, 1) for _ in range(n)]
        moments = [ca.SX.zeros(3, 1) for _ in range(n)]
        tau = ca.SX.zeros(self.num_velocities, 1)
        for k in reversed(range(n)):
            link = self.links[k]
            pose = kin.poses[k + 1]
            r_com = pose.p + pose.R @ ca.SX(link.com_C) - kin.joint_origins_W[k]  # Mo -> cm
            w_k, dw_k = w[k + 1], dw[k + 1]
            a_cm = origin_acc[k] + ca.cross(dw_k, r_com) + ca.cross(w_k, ca.cross(w_k, r_com))
            I_W = pose.R @ ca.SX(link.I_C_cm) @ pose.R.T
            f = link.mass * a_cm
            m = I_W @ dw_k + ca.cross(w_k, I_W @ w_k) + ca.cross(r_com, f)
            forces[k] += f
            moments[k] += m
            if link.parent >= 0:
                arm = kin.joint_origins_W[k] - kin.joint_origins_W[link.parent]
                forces[link.parent] += forces[k]
                moments[link.parent] += moments[k] + ca.cross(arm, forces[k])
            if kin.axes_W[k] is not None:
                tau[link.velocity] = ca.dot(kin.axes_W[k], moments[k])
        return tau

    def gravity(self, q, kin: BodyKinematics | None = None) -> ca.SX:
        """Drake's generalized gravity force tau_g(q) [N m] (the torque gravity exerts)."""
        zero = ca.SX.zeros(self.num_velocities, 1)
        return -self.rigid_inverse_dynamics(q, zero, zero, kin=kin)

    def mass_matrix(self, q) -> ca.SX:
        """M(q) [kg m^2], the reflected inertia on its diagonal (the Jacobian of ID in a)."""
        zero = ca.SX.zeros(self.num_velocities, 1)
        a = ca.SX.sym("a", self.num_velocities)
        M = ca.jacobian(self.rigid_inverse_dynamics(q, zero, a, gravity=False), a)
        return ca.substitute(M, a, zero) + ca.diag(ca.SX(self.reflected_inertia))

    def _ancestors(self, body: int) -> list[int]:
        chain = []
        while body >= 0:
            chain.append(body)
            body = self.links[body].parent
        return chain


def symbolic_arm(actuator: ActuatorModel | None = None) -> SymbolicArm:
    """The arm of the project's model file and ``actuator`` (default ``ActuatorModel()``)."""
    actuator = ActuatorModel() if actuator is None else actuator
    plant, gen3 = make_gen3_plant(actuator)
    return arm_from_plant(
        plant,
        gen3.end_effector_frame.name(),
        actuator.reflected_inertia(),
        np.asarray(actuator.joint_damping),
    )


def arm_from_plant(
    plant: MultibodyPlant,
    end_effector: str,
    reflected_inertia: np.ndarray,
    joint_damping: np.ndarray,
) -> SymbolicArm:
    """Read the tree, axes, origins and inertias of a finalized plant's serial arm.

    Args:
        plant: a finalized robot-only plant whose joints are revolute or welds.
        end_effector: name of the frame E the pose and Jacobian describe.
        reflected_inertia, joint_damping: the drive train per velocity [kg m^2], [N m s/rad].
    """
    if not plant.is_finalized():
        raise ParameterError("plant must be finalized; got an un-finalized plant")
    joints_by_parent: dict[int, list] = {}
    for index in range(plant.num_joints()):
        joint = plant.get_joint(_joint_index(index))
        joints_by_parent.setdefault(int(joint.parent_body().index()), []).append(joint)
    links: list[Link] = []
    link_of_body = {int(plant.world_body().index()): -1}
    queue = [int(plant.world_body().index())]
    while queue:
        body = queue.pop(0)
        for joint in joints_by_parent.get(body, []):
            links.append(_link(joint, link_of_body[body]))
            child = int(joint.child_body().index())
            link_of_body[child] = len(links) - 1
            queue.append(child)
    if sum(1 for link in links if link.axis_F is not None) != NUM_JOINTS:
        raise ParameterError(f"plant must have {NUM_JOINTS} revolute joints")
    frame = plant.GetFrameByName(end_effector)
    ee = (link_of_body[int(frame.body().index())], frame.GetFixedPoseInBodyFrame().GetAsMatrix4())
    gravity = plant.gravity_field().gravity_vector()
    return SymbolicArm(links, gravity, ee, reflected_inertia, joint_damping)


def _joint_index(index: int):
    return JointIndex(index)


def _link(joint, parent: int) -> Link:
    child = joint.child_body()
    inertia = child.default_spatial_inertia()
    mass = float(inertia.get_mass())
    com = np.asarray(inertia.get_com(), dtype=float)
    # Drake's rotational inertia is about the body origin; shift it to the centre of mass.
    I_Bo = inertia.CalcRotationalInertia().CopyToFullMatrix3()
    I_cm = I_Bo - mass * (float(com @ com) * np.eye(3) - np.outer(com, com))
    X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame().GetAsMatrix4()
    X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
    X_MC = X_CM.inverse().GetAsMatrix4()
    if isinstance(joint, RevoluteJoint):
        axis, X_FM, velocity = (
            np.asarray(joint.revolute_axis(), float),
            np.eye(4),
            joint.velocity_start(),
        )
    elif isinstance(joint, WeldJoint):
        axis, X_FM, velocity = None, joint.X_FM().GetAsMatrix4(), -1
    else:
        raise ParameterError(
            f"joint {joint.name()!r} must be revolute or a weld; got {joint.type_name()}"
        )
    return Link(child.name(), parent, X_PF, X_MC, axis, X_FM, int(velocity), mass, com, I_cm)


def _sx(x) -> ca.SX:
    return x if isinstance(x, ca.SX) else ca.SX(np.asarray(x, dtype=float).reshape(-1, 1))


def _compose(pose: Pose, X: np.ndarray) -> tuple[ca.SX, ca.SX]:
    """(p, R) of pose * X for a numeric 4x4 X."""
    return pose.p + pose.R @ ca.SX(X[:3, 3]), pose.R @ ca.SX(X[:3, :3])


def _axis_rotation(axis: np.ndarray, angle) -> ca.SX:
    """Rotation by ``angle`` [rad] about the unit ``axis`` (Rodrigues)."""
    K = ca.SX(
        np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    )
    return ca.SX.eye(3) + ca.sin(angle) * K + (1.0 - ca.cos(angle)) * (K @ K)
