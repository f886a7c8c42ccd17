"""The clamping gap: how far a body region can move before something behind it stops it.

ISO/TS 15066 calls a contact quasi-static when the body region is clamped between the robot and a
fixed object (a table, a wall, another machine). The person is not always resting on that object:
a hand lies near the table, a chest stands a little in front of the wall. The region then first
gives way freely and is pinned only after it has travelled the gap: an impact first, a clamp
after. ``wall_gap`` is that travel along the approach direction, in metres; 0 pins the region
from the start (the worst case for the clamp itself, and the thesis's setting).
"""

from hrisafe.errors import ParameterError, require_in_range

#: Largest clamping gap [m]: the body-region model's free travel (the collision mode's, in
#: :mod:`hrisafe.diagrams.human`). ASSUMPTION: a region half a metre from its support is not
#: clamped in any task this project models.
MAX_WALL_GAP = 0.5


def require_wall_gap(wall_gap: float, mode: str, key: str = "human.wall_gap") -> float:
    """``wall_gap`` [m] checked: within [0, :data:`MAX_WALL_GAP`], and 0 unless ``mode`` is
    ``clamping`` (a collision's region is free anyway: nothing backs it)."""
    require_in_range(f"{key} [m]", wall_gap, lower=0.0, upper=MAX_WALL_GAP)
    if wall_gap > 0.0 and mode != "clamping":
        raise ParameterError(
            f"{key} [m] is the clamping gap, the free travel before the wall: it needs "
            f"human.mode 'clamping'; got {wall_gap:g} m with human.mode {mode!r}",
            key=key,
        )
    return float(wall_gap)
