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
    cfg: ScenarioConfig, approach: np.ndarray, surface_point, box_size=BOX_SIZE
) -> HumanRegionSpec:
    """The body region of ``cfg.human`` as a :class:`HumanRegionSpec` (table values in SI);
    its face through ``surface_point`` [m] (:func:`face_point` for the tool's), its box
    ``box_size`` [m]; ``approach`` is the tool's motion (the face's normal is it turned by
    ``human.approach_angle``)."""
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
        surface_point=tuple(float(v) for v in surface_point),
        approach=tuple(_tilted(approach, h.approach_angle)),
        contact_part=h.link,
        box_size=tuple(box_size),
        wall_gap=h.wall_gap,
    )


def tip_start(cfg: ScenarioConfig, R_WE: np.ndarray) -> np.ndarray:
    """The tool tip's centre at the start [m], the flange at ``trajectory.start`` held at the
    orientation ``R_WE``."""
    return np.asarray(cfg.trajectory.start) + R_WE @ np.array([0.0, 0.0, TOOL_TIP_OFFSET])


def face_point(cfg: ScenarioConfig, u: np.ndarray, tip: np.ndarray) -> np.ndarray:
    """The centre [m] of the face the tool tip meets, moving along ``u`` (unit) from ``tip``
    (its centre at the start): ``human.position`` + ``contact_offset`` for a square face. A face
    turned by ``human.approach_angle`` turns about the point the tip first touches, so the tip
    meets it after the same travel as the square face (turned about its centre, it would meet
    the tip's side sooner, by r (1 / cos(angle) - 1) plus the tip's lateral offset from the
    centre times tan(angle), and a face placed that near would start inside the tip): its
    centre moves along ``u`` by that much."""
    square = np.add(cfg.human.position, cfg.human.contact_offset)
    return _turned_face(square, np.asarray(u, dtype=float), tip, cfg.human.approach_angle)


def _turned_face(square: np.ndarray, u: np.ndarray, tip: np.ndarray, angle: float) -> np.ndarray:
    """:func:`face_point`'s centre of the face turned by ``angle`` [rad], from the square
    face's centre ``square`` [m]."""
    n = _tilted(u, angle)
    cos = float(n @ u)
    crossing = tip + float((square - tip) @ u) * u  # the tip's centre line on the square face
    shift = float((crossing - square) @ n) / cos + TOOL_TIP_RADIUS * (1.0 / cos - 1.0)  # [m]
    return square + shift * u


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
    start = tip_start(cfg, R_WE)
    goal = np.asarray(cfg.trajectory.goal) + (start - np.asarray(cfg.trajectory.start))
    face = np.add(cfg.human.position, cfg.human.contact_offset)  # [m] the square face's centre
    gap = float((face - start) @ u) - TOOL_TIP_RADIUS  # [m] along u, before contact
    if gap <= 0.0:
        raise ParameterError(
            f"human.position {face.tolist()} must lie ahead of the tool tip along the approach "
            f"direction {np.round(u, 3).tolist()}; the tool tip starts {-gap:.4f} m inside it"
        )
    angle = cfg.human.approach_angle
    # The turned face is placed (face_point) so that it is gap cos(angle) from the tip, the box
    # behind it: a tip clear of the square face is clear of the turned one.
    turned, n = _turned_face(face, u, start, angle), _tilted(u, angle)
    travel = float((goal - start) @ u)  # [m]
    # Where the tip's centre line crosses the (turned) face, from the face's centre, in the face.
    hit = start + float((turned - start) @ n) / float(u @ n) * u
    lateral = float(np.linalg.norm((frame_with_x_along(n).matrix().T @ (hit - turned))[1:]))
    half = 0.5 * min(BOX_SIZE[1], BOX_SIZE[2])
    if travel < gap or lateral > half:
        raise ParameterError(
            f"human.position {face.tolist()} is not on the tool's path: the tool tip travels "
            f"{travel:.4f} m along {np.round(u, 3).tolist()} and would need {gap:.4f} m, "
            f"{lateral:.4f} m beside the face centre (face half-width {half:g} m; "
            f"human.approach_angle {angle:g} rad)"
        )
