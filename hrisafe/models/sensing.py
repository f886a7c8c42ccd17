"""How the Gen3 measures: the configuration of its joint encoders and joint torque sensors.

Pure data (the ``sensing`` section of a scenario); the systems that apply it are
:mod:`hrisafe.systems.joint_sensors` and :mod:`hrisafe.diagrams.sensing`.
"""

import dataclasses as dc

from hrisafe.errors import require_in_range, require_integer, require_positive, require_vector
from hrisafe.models.gen3 import NUM_JOINTS

#: Largest latency a scenario may ask for [samples] (a latency of 50 ms is a broken arm).
MAX_LATENCY_STEPS = 50
#: Bounds of a joint torque sensor's gain (reading / true torque) [-]: a gain off by more than
#: half is a broken or miswired sensor, not a calibration error.
TORQUE_SCALE_BOUNDS = (0.5, 1.5)


@dc.dataclass
class SensingConfig:
    """What the arm measures and how badly. Defaults: perfect sensors, no extra latency.

    The loop's own one sample of delay (the torque held for a tick, see the Cartesian PD) is
    always there; ``latency_steps`` is latency beyond it.
    """

    # The std of the white noise on each joint's torque samples (one number: every joint's).
    torque_noise_std: list[float] = dc.field(default_factory=lambda: [0.0] * NUM_JOINTS)  # [N m]
    torque_bias: list[float] = dc.field(default_factory=lambda: [0.0] * NUM_JOINTS)  # [N m]
    torque_scale: list[float] = dc.field(default_factory=lambda: [1.0] * NUM_JOINTS)  # [-] gain
    torque_resolution: float = 0.0  # [N m] quantum of the torque reading; 0: exact
    encoder_resolution: float = 0.0  # [rad] quantum of the joint position reading; 0: exact
    latency_steps: int = 0  # [samples] delay of every measurement beyond the loop's own
    drop_rate: float = 0.0  # [-] probability that a sample is lost (the last one is held)

    def validate(self, prefix: str = "sensing") -> "SensingConfig":
        """Check every bound; raise a ``ParameterError`` naming the key, bound and value."""
        for key in ("torque_resolution", "encoder_resolution"):
            require_positive(f"{prefix}.{key}", getattr(self, key), allow_zero=True)
        require_vector(f"{prefix}.torque_noise_std", self.torque_noise_std, NUM_JOINTS)
        require_in_range(f"{prefix}.torque_noise_std", self.torque_noise_std, lower=0.0)
        require_vector(f"{prefix}.torque_bias", self.torque_bias, NUM_JOINTS)
        require_vector(f"{prefix}.torque_scale", self.torque_scale, NUM_JOINTS)
        low, high = TORQUE_SCALE_BOUNDS
        require_in_range(f"{prefix}.torque_scale", self.torque_scale, lower=low, upper=high)
        require_integer(
            f"{prefix}.latency_steps", self.latency_steps, lower=0, upper=MAX_LATENCY_STEPS
        )
        require_in_range(f"{prefix}.drop_rate", self.drop_rate, lower=0.0, upper=0.5)
        return self
