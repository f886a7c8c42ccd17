"""Where the person meets the tool: the approach direction, the body region and its placement.

The station builds the body region of ``cfg.human`` (ISO/TS 15066 Table A.3 values in SI) on the
tool's line of motion; these helpers turn the scenario into that region's spec and refuse a
placement the tool would never reach, before any Drake system is built.
"""

from __future__ import annotations

import numpy as np

from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.human import BOX_SIZE, HumanRegionSpec, frame_with_x_along
from hrisafe.errors import ParameterError
from hrisafe.models.body_regions import load_region
from hrisafe.models.gen3 import TOOL_TIP_OFFSET, TOOL_TIP_RADIUS

#: Approach direction used when the task does not move the tool (thesis: the person and the
#: motion are along Y; the tool moves along -y in section 6.2).
DEFAULT_APPROACH = (0.0, -1.0, 0.0)


def approach_direction(cfg: ScenarioConfig) -> np.ndarray:
    """Unit direction of the tool's motion: goal - start, or -y when the tool does not move."""
    d = np.asarray(cfg.trajectory.goal, dtype=float) - np.asarray(cfg.trajectory.start)
    n = float(np.linalg.norm(d))
    if cfg.task != "cartesian" or n < 1e-9:
        return np.array(DEFAULT_APPROACH)
    return d / n


def region_spec(
    cfg: ScenarioConfig, approach: np.ndarray, surface_point=None, box_size=BOX_SIZE
) -> HumanRegionSpec:
    """The body region of ``cfg.human`` as a :class:`HumanRegionSpec` (table values in SI);
    its face through ``surface_point`` [m] (default :func:`face_point`, the tool's), its box
    ``box_size`` [m]."""
    h = cfg.human
    region = load_region(h.region, h.table)
    if region.effective_mass is None:
        raise ParameterError(
            f"human.region {h.region!r} ({h.table}) has no effective mass; choose a region "
            "with one (ISO/TS 15066 Table A.3)"
        )
    return HumanRegionSpec(
        name=region.name,
        table=region.table,
        stiffness=region.spring_constant * h.stiffness_scale,
        mass=region.effective_mass * h.mass_scale,
        mode=h.mode,
        surface_point=tuple(face_point(cfg) if surface_point is None else surface_point),
        approach=tuple(_tilted(approach, h.approach_angle)),
        contact_part=h.link,
        box_size=tuple(box_size),
        wall_gap=h.wall_gap,
    )


def face_point(cfg: ScenarioConfig) -> np.ndarray:
    """The point of the face the tool meets: ``human.position`` + ``contact_offset`` [m]."""
    return np.add(cfg.human.position, cfg.human.contact_offset)


def _tilted(u: np.ndarray, angle: float) -> np.ndarray:
    """``u`` turned by ``angle`` [rad] about the world z axis (the face's approach angle)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.asarray(u, dtype=float)


def check_region_on_path(cfg: ScenarioConfig, R_WE: np.ndarray, u: np.ndarray) -> None:
    """The tool tip must start clear of the region's face and meet it on its way (or at rest)."""
    if cfg.task != "cartesian":
        raise ParameterError(
            f"human.mode {cfg.human.mode!r} needs task 'cartesian' (the tool must move to meet "
            f"the region); got task {cfg.task!r}"
        )
    tip = R_WE @ np.array([0.0, 0.0, TOOL_TIP_OFFSET])  # [m] flange -> tool-tip centre, in W
    start = np.asarray(cfg.trajectory.start) + tip
    goal = np.asarray(cfg.trajectory.goal) + tip
    face = face_point(cfg)
    gap = float((face - start) @ u) - TOOL_TIP_RADIUS  # [m] along u, before contact
    if gap <= 0.0:
        raise ParameterError(
            f"human.position {face.tolist()} must lie ahead of the tool tip along the approach "
            f"direction {np.round(u, 3).tolist()}; the tool tip starts {-gap:.4f} m inside it"
        )
    clearance = _tip_clearance(start, face, _tilted(u, cfg.human.approach_angle))
    if clearance <= 0.0:
        widest = _widest_clear_angle(start, face, u, cfg.human.approach_angle)
        raise ParameterError(
            f"human.approach_angle [rad] {cfg.human.approach_angle:g} tilts the region's box onto "
            f"the tool tip's start ({-clearance:.4f} m inside it); at this placement "
            f"|human.approach_angle| must stay below {widest:.3f} rad"
        )
    travel = float((goal - start) @ u)  # [m]
    lateral = (start + gap * u) - face
    lateral -= (lateral @ u) * u
    half = 0.5 * min(BOX_SIZE[1], BOX_SIZE[2])
    if travel < gap or float(np.linalg.norm(lateral)) > half:
        raise ParameterError(
            f"human.position {face.tolist()} is not on the tool's path: the tool tip travels "
            f"{travel:.4f} m along {np.round(u, 3).tolist()} and would need {gap:.4f} m, "
            f"{float(np.linalg.norm(lateral)):.4f} m beside the face centre (face half-width "
            f"{half:g} m)"
        )


def _tip_clearance(tip: np.ndarray, face: np.ndarray, normal: np.ndarray) -> float:
    """Distance [m] from the tool-tip sphere at ``tip`` to the region's box (negative: they
    overlap), the box's face through ``face`` with inward normal ``normal`` (unit), its depth
    along it and its width and height across (:data:`BOX_SIZE`, as the station places it)."""
    R = frame_with_x_along(np.asarray(normal, dtype=float)).matrix()
    p = R.T @ (np.asarray(tip) - face)  # [m] in the box's frame, the face at x = 0
    centre = np.array([0.5 * BOX_SIZE[0], 0.0, 0.0])
    half = 0.5 * np.asarray(BOX_SIZE)
    outside = np.abs(p - centre) - half
    distance = float(np.linalg.norm(np.maximum(outside, 0.0))) + min(float(outside.max()), 0.0)
    return distance - TOOL_TIP_RADIUS


def _widest_clear_angle(tip: np.ndarray, face: np.ndarray, u: np.ndarray, angle: float) -> float:
    """The largest |approach angle| [rad] below ``|angle|``, on the side of ``angle``, at which
    the tool tip starts clear of the box (bisection to 1e-4 rad; 0 if square is not clear)."""
    sign = 1.0 if angle >= 0.0 else -1.0
    low, high = 0.0, abs(angle)
    if _tip_clearance(tip, face, u) <= 0.0:
        return 0.0
    while high - low > 1e-4:
        mid = 0.5 * (low + high)
        if _tip_clearance(tip, face, _tilted(u, sign * mid)) > 0.0:
            low = mid
        else:
            high = mid
    return low
