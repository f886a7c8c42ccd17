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
            "human.contact_offset=[0, 0.1, 0]",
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


#: Square faces 3 mm ahead of the tool tip's start (the built-in clamping's face moved 0.1 m
#: nearer), on the tip's line and beside it (the built-in face's centre is 2 cm off that line).
NEAR_FACES = ("[0, 0.1, 0]", "[0.05, 0.1, 0]", "[-0.05, 0.1, 0]")


def _start_distance(angle: float, offset: str) -> float:
    """Drake's signed distance [m] between the tool tip and the region's box at the start, the
    face turned by ``angle`` [rad] (the station's own geometry, independent of the placement)."""
    from hrisafe.diagrams.station import build_station

    cfg = load_scenario(
        "clamping", overrides=[f"human.contact_offset={offset}", f"human.approach_angle={angle}"]
    )
    station = build_station(cfg)
    context = station.diagram.CreateDefaultContext()
    sg_context = station.scene_graph.GetMyContextFromRoot(context)
    query = station.scene_graph.get_query_output_port().Eval(sg_context)
    h = station.human
    return query.ComputeSignedDistancePairClosestPoints(
        h.geometry_id, h.tool_tip_geometry_id
    ).distance


@pytest.mark.parametrize("offset", NEAR_FACES)
def test_a_turned_face_starts_as_far_from_the_tool_as_the_square_one(offset):
    """A face turned about the point the tool tip first touches: Drake's distance from the tip to
    the box at the start is the square face's gap times cos(angle), on both sides and whether
    the tip's line passes through the face's centre or beside it (a face turned about its centre
    started inside the tip from 0.17 rad here)."""
    gap = _start_distance(0.0, offset)
    assert gap == pytest.approx(3e-3, abs=1e-6)
    for angle in (0.26, -0.26, 0.6, -0.6):
        assert _start_distance(angle, offset) == pytest.approx(gap * np.cos(angle), abs=1e-6)


def test_a_face_turned_so_far_that_the_tool_misses_it_is_refused():
    """Turned by 1.45 rad, the 0.2 m face spans 1.8 cm across the tool's line: a tip 2 cm beside
    the face's centre meets the face 16 cm from its centre, off it; refused, naming the angle."""
    from hrisafe.diagrams.station import build_station
    from hrisafe.errors import ParameterError

    near = "human.contact_offset=[0, 0.1, 0]"
    with pytest.raises(ParameterError, match=r"not on the tool's path.*approach_angle 1\.45 rad"):
        build_station(load_scenario("clamping", overrides=[near, "human.approach_angle=1.45"]))
