"""The Gen3's link collision capsules, read from the model file, and points on their surfaces.

Every moving link of ``gen3_7dof.urdf`` carries one collision capsule (the project's own
geometry: the link's cylinder, whose segment of ``length`` gets hemispherical ends of its
``radius``). A person can meet any of them, not only the tool tip: the
link-contact scenarios place a body region against one, and contact isolation searches the
candidate points of their surfaces. Both read the capsules from here, so the geometry
Drake collides and the geometry the estimator searches are the same file's.

Frames: L is the link's body frame; G the capsule's frame, axis along G's z, centred on G's
origin (URDF convention); ``X_LG`` its pose in L.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from hrisafe.errors import UnknownNameError, require_positive, require_vector
from hrisafe.models.gen3 import LINK_NAMES, MODEL_PATH, TOOL_TIP_RADIUS

#: The part of the arm that meets the body region by default: the spherical tool tip.
TOOL = "tool"
#: Links a person can meet (the base does not move); joint i (1-based) moves links i.. 7.
MOVING_LINKS = LINK_NAMES[1:]
#: Every contact part's name: the tool, then the moving links in kinematic order.
CONTACT_PARTS = (TOOL, *MOVING_LINKS)


@dataclass(frozen=True)
class LinkCapsule:
    """One link's collision capsule.

    Attributes:
        link: the link (body) name.
        radius: [m].
        length: [m] of the axis segment (G z) between the hemispheres' centres.
        X_LG: pose of the capsule frame G in the link frame L.
    """

    link: str
    radius: float  # [m]
    length: float  # [m]
    X_LG: RigidTransform

    @property
    def axis_L(self) -> np.ndarray:
        """Unit axis of the capsule in L [-]."""
        return self.X_LG.rotation().col(2).copy()

    @property
    def centre_L(self) -> np.ndarray:
        """Centre of the capsule in L [m]."""
        return self.X_LG.translation().copy()

    def axis_point(self, p_L) -> np.ndarray:
        """The point of the axis segment nearest ``p_L`` (a point in L) [m]."""
        p = require_vector("link point", p_L, 3)
        s = float(np.clip((p - self.centre_L) @ self.axis_L, -self.length / 2, self.length / 2))
        return self.centre_L + s * self.axis_L

    def surface_point(self, p_L, direction_L) -> np.ndarray:
        """The lateral-surface point at the axial position of ``p_L`` furthest along
        ``direction_L`` (a direction in L) [m]: where a face moving towards it is met first."""
        a = self.axis_L
        d = require_vector("direction", direction_L, 3)
        radial = d - (d @ a) * a
        norm = float(np.linalg.norm(radial))
        if norm < 1e-9:  # along the axis: no lateral point leads
            return self.axis_point(p_L)
        return self.axis_point(p_L) + self.radius * radial / norm

    @property
    def ends_L(self) -> np.ndarray:
        """The hemispheres' centres, the axis segment's ends, (2, 3) in L [m]."""
        half = 0.5 * self.length * self.axis_L
        return np.stack([self.centre_L - half, self.centre_L + half])

    def surface_samples(self, spacing: float) -> np.ndarray:
        """Points of the whole surface (lateral and both hemispheres) about ``spacing`` [m]
        apart: (N, 3) in L."""
        z, phi = self.surface_grid(spacing)
        n = max(8, int(np.ceil(np.pi * self.radius / spacing)))
        theta, psi = np.meshgrid(np.linspace(0, np.pi / 2, n), np.linspace(0, 2 * np.pi, 4 * n))
        dome = np.stack(
            [np.sin(theta) * np.cos(psi), np.sin(theta) * np.sin(psi), np.cos(theta)], axis=-1
        ).reshape(-1, 3)
        R = self.X_LG.rotation().matrix()
        caps = [
            end + self.radius * (sign * dome) @ R.T
            for sign, end in zip((-1, 1), self.ends_L, strict=True)
        ]
        return np.concatenate([self.surface_at(z, phi)[0], *caps])

    def surface_at(self, z, phi) -> tuple[np.ndarray, np.ndarray]:
        """Lateral-surface points at axial positions ``z`` [m] (from the centre, along the axis)
        and angles ``phi`` [rad] about it (arrays of one shape), with their outward unit
        normals: two (N, 3) arrays in L."""
        z, phi = np.broadcast_arrays(np.ravel(z), np.ravel(phi))
        normals_G = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=-1)
        points_G = self.radius * normals_G
        points_G[:, 2] = z
        R = self.X_LG.rotation().matrix()
        return points_G @ R.T + self.centre_L, normals_G @ R.T

    def surface_grid(self, spacing: float) -> tuple[np.ndarray, np.ndarray]:
        """The lateral surface sampled about ``spacing`` [m] apart: axial positions z [m] and
        angles phi [rad] of the samples, each (N,) (the hemispheres: :attr:`ends_L`)."""
        h = float(require_positive("spacing [m]", spacing))
        n_axial = max(2, int(np.ceil(self.length / h)) + 1)
        n_around = max(8, int(np.ceil(2 * np.pi * self.radius / h)))
        z = np.linspace(-self.length / 2, self.length / 2, n_axial)
        phi = np.arange(n_around) * (2 * np.pi / n_around)
        zz, pp = np.meshgrid(z, phi, indexing="ij")
        return zz.ravel(), pp.ravel()


@lru_cache(maxsize=1)
def _capsules() -> dict[str, LinkCapsule]:
    """Each moving link's collision capsule, as Drake parses the model file."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    (instance,) = Parser(plant).AddModels(str(MODEL_PATH))
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    out = {}
    for name in MOVING_LINKS:
        (gid,) = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name, instance))
        shape = inspector.GetShape(gid)
        out[name] = LinkCapsule(name, shape.radius(), shape.length(), inspector.GetPoseInFrame(gid))
    return out


def link_capsule(link: str) -> LinkCapsule:
    """The collision capsule of a moving link (``MOVING_LINKS``)."""
    if link not in MOVING_LINKS:
        raise UnknownNameError("human.link", link, CONTACT_PARTS)
    return _capsules()[link]


def contact_radius(part: str) -> float:
    """Radius [m] of the geometry of ``part`` that meets a person: the tool-tip sphere's, or the
    link capsule's (the curvature the ISO/TS 15066 pressure model presses into the tissue)."""
    return TOOL_TIP_RADIUS if part == TOOL else link_capsule(part).radius


def link_index(part: str) -> int:
    """1-based index of the last joint that moves ``part`` (joint i moves link i; the tool sits
    on the bracelet, beyond joint 7)."""
    if part == TOOL:
        return len(MOVING_LINKS)
    if part not in MOVING_LINKS:
        raise UnknownNameError("link", part, CONTACT_PARTS)
    return MOVING_LINKS.index(part) + 1
