"""What contact isolation makes of a run: the part, force and point at the peak body force.

The isolator (:mod:`hrisafe.systems.contact_isolation`) reads only what the controller has:
the logged estimate of the external joint torque (the momentum observer's residual) and the
measured joint positions, with the nominal model. Its result sits in the run's summary beside
the ground truth (``contact_part``, ``peak_body_force_N``) so a run shows whether the link was
found. The summary of a link-contact run carries them (an isolation takes ~0.3-0.7 s, too much
for every tool-contact run of a sweep).
"""

from __future__ import annotations

import numpy as np

from hrisafe.config import ScenarioConfig
from hrisafe.models.gen3 import NUM_JOINTS
from hrisafe.systems.contact_isolation import ContactIsolator


def isolation_summary(cfg: ScenarioConfig, log: dict) -> dict:
    """``isolated_*`` keys at the sample of the peak body-region force (empty without one)."""
    body = log.get("body_force")
    if body is None or "estimated_joint_torque" not in log or not len(log["time"]):
        return {}
    i = int(np.argmax(np.linalg.norm(body, axis=1)))
    found = ContactIsolator(cfg.actuator).isolate(
        log["robot_state"][i, :NUM_JOINTS], log["estimated_joint_torque"][i]
    )
    return {
        "isolated_time_s": float(log["time"][i]),
        "isolated_part": found.part,
        "isolated_last_joint": found.last_joint,
        "isolated_force_N": found.magnitude,
        "isolated_point_m": None if found.point is None else found.point.tolist(),
    }
