"""``human.approach_angle``: the face meets the tool tilted by the angle about z, so the force on
the tool is along the tilted face normal. Truth from the other side of the contact: the arm's own
generalized contact force (``contact_joint_torque``) mapped back to a force through the tool
tip's Jacobian (frictionless contact: the force's line passes through the sphere's centre) must
be the region's force (Newton's third law), at the angle from the approach direction."""

import numpy as np
import pytest

from hrisafe.config import load_scenario
from hrisafe.diagrams.human import tool_tip_jacobian
from hrisafe.diagrams.placement import approach_direction
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.models.gen3 import make_gen3_plant

ANGLE = 0.3  # [rad]


def _arm_side_force(log) -> np.ndarray:
    """The force on the tool tip [N], (N, 3), from the arm's generalized contact force."""
    plant, arm = make_gen3_plant()
    ctx = plant.CreateDefaultContext()
    out = []
    for q, tau in zip(log["robot_state"][:, :7], log["contact_joint_torque"], strict=True):
        plant.SetPositions(ctx, q)
        j_v = tool_tip_jacobian(plant, ctx, arm)
        out.append(np.linalg.lstsq(j_v.T, tau, rcond=None)[0])  # tau = J_v^T F
    return np.array(out)


def test_the_force_on_the_tool_is_along_the_tilted_face_normal():
    cfg = load_scenario(
        "clamping",
        overrides=[
            f"human.approach_angle={ANGLE}",
            "human.contact_offset=[0, 0.08, 0]",
            "admittance.stiffness=1e5",  # near-rigid: the tool presses on (the region yields)
            "admittance.damping=2000",
            "trajectory.start_time=0.1",
            "duration=1.0",
        ],
    )
    run = run_scenario(cfg)
    log = run.log
    body = log["body_force"]
    pressed = np.linalg.norm(body, axis=1) > 5.0  # [N]
    assert pressed.sum() > 50, "the tool must press into the face for this test"
    arm = _arm_side_force({k: log[k][pressed] for k in ("robot_state", "contact_joint_torque")})
    np.testing.assert_allclose(arm, body[pressed], rtol=0, atol=1e-3 * np.abs(body).max())
    u = approach_direction(cfg)
    c, s = np.cos(ANGLE), np.sin(ANGLE)
    normal = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ u  # the tilted approach
    magnitude = np.linalg.norm(arm, axis=1)
    np.testing.assert_allclose(arm @ -normal, magnitude, rtol=1e-3)  # along -n, all of it
    # Its component along the motion is |F| cos(angle): the angle from -u is the tilt.
    angle = np.arccos(np.clip((arm @ -u) / magnitude, -1.0, 1.0))
    np.testing.assert_allclose(angle, ANGLE, atol=2e-3)
    assert run.summary["peak_body_force_N"] == pytest.approx(magnitude.max(), rel=0.05)


#: The face 3 mm ahead of the tool tip's start (the built-in clamping's face moved 0.1 m nearer).
NEAR_FACE = "human.contact_offset=[0, 0.1, 0]"


def _near(angle: float):
    return load_scenario("clamping", overrides=[NEAR_FACE, f"human.approach_angle={angle}"])


def _start_clearance(angle: float) -> float:
    """Drake's signed distance [m] between the tool tip and the region's box at the start, the
    face tilted by ``angle`` [rad] (the station's own geometry, independent of the check)."""
    from hrisafe.diagrams.station import build_station

    station = build_station(_near(angle))
    context = station.diagram.CreateDefaultContext()
    sg_context = station.scene_graph.GetMyContextFromRoot(context)
    query = station.scene_graph.get_query_output_port().Eval(sg_context)
    h = station.human
    return query.ComputeSignedDistancePairClosestPoints(
        h.geometry_id, h.tool_tip_geometry_id
    ).distance


def test_an_approach_angle_that_tilts_the_box_onto_the_tool_is_refused_at_its_bound():
    """Tilted far enough, the region's box reaches back over the tool tip's start (a face 3 mm
    ahead): refused with the widest angle that is clear, and that bound agrees with Drake's
    geometry (clear just below it, within 0.1 mm of touching)."""
    from hrisafe.diagrams.station import build_station
    from hrisafe.errors import ParameterError

    with pytest.raises(ParameterError, match=r"human\.approach_angle") as err:
        build_station(_near(0.5))
    widest = float(str(err.value).rsplit("below ", 1)[1].split(" rad")[0])
    assert 0.0 < widest < 0.5
    assert 0.0 < _start_clearance(widest - 1e-3) < 1e-4
    with pytest.raises(ParameterError, match=r"human\.approach_angle"):
        build_station(_near(widest + 1e-3))
