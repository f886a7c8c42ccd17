"""How the arm reacts to a contact away from the tool (the thesis, section 7.1).

Pure data (the ``reaction`` section of a scenario); the systems that apply it are
:mod:`hrisafe.systems.link_reaction` and :mod:`hrisafe.diagrams.reaction`.

* ``none``: the tool-force stop alone (``safety``).
* ``stop``: also a stop latched the first tick any joint's residual (the estimator's external
  joint torque) passes ``joint_threshold``.
* ``yield_then_stop``: the touched link yields first (null-space compliance on the residual,
  ``yield_gain``) while the tool keeps its task; the same residual stop when the contact still
  reaches the threshold.
"""

import dataclasses as dc

from hrisafe.errors import require_choice, require_positive, require_vector
from hrisafe.models.gen3 import EFFORT_LIMITS, NUM_JOINTS

REACTIONS = ("none", "stop", "yield_then_stop")
#: Default per-joint residual threshold [N m]: ASSUMPTION, 10 % of each actuator's peak torque
#: (GEN3_URDF_V12: 39 N m joints 1-4, 9 N m joints 5-7).
JOINT_THRESHOLD = [round(0.1 * float(t), 3) for t in EFFORT_LIMITS]


@dc.dataclass
class ReactionConfig:
    """The link-contact reaction (module docstring)."""

    mode: str = "none"  # none | stop | yield_then_stop
    joint_threshold: list[float] = dc.field(default_factory=lambda: list(JOINT_THRESHOLD))  # [N m]
    yield_gain: float = 10.0  # [-] null-space torque per unit of residual (ASSUMPTION: where
    # link_clamping's yield reaches YIELD_LIMIT; 3 lowers its force at 3.5 s by 16 %, 10 by 36 %)
    yield_deadband: float = 0.5  # [N m] residual read as zero by the yield (per joint)

    def validate(self, prefix: str = "reaction") -> "ReactionConfig":
        """Check every bound; raise a ``ParameterError`` naming the key, bound and value."""
        require_choice(f"{prefix}.mode", self.mode, REACTIONS)
        threshold = require_vector(f"{prefix}.joint_threshold", self.joint_threshold, NUM_JOINTS)
        require_positive(f"{prefix}.joint_threshold [N m]", threshold)
        require_positive(f"{prefix}.yield_gain", self.yield_gain, allow_zero=True)
        require_positive(f"{prefix}.yield_deadband [N m]", self.yield_deadband, allow_zero=True)
        return self

    @property
    def stops(self) -> bool:
        """Whether the residual stop is armed."""
        return self.mode != "none"

    @property
    def yields(self) -> bool:
        """Whether the null-space yield is wired."""
        return self.mode == "yield_then_stop"
