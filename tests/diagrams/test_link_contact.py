"""A person met by a link of the arm, not the tool (the thesis, section 7.1)."""

import numpy as np
import pytest

from hrisafe.analysis.assessment import assess
from hrisafe.analysis.iso15066 import contact_pressure
from hrisafe.analysis.run_checks import RunEvidence, assess_region
from hrisafe.config import load_scenario
from hrisafe.diagrams.ik import flange_pose
from hrisafe.diagrams.link_placement import link_pose
from hrisafe.diagrams.link_summary import isolation_summary
from hrisafe.diagrams.simulate import simulate_station, summarize
from hrisafe.diagrams.station import build_station
from hrisafe.errors import ParameterError
from hrisafe.models.body_regions import load_region
from hrisafe.models.gen3 import NUM_JOINTS
from hrisafe.models.gen3.links import link_capsule


def _leading_depth(q, link, face_point, u) -> float:
    """How far the link's capsule reaches past the face plane along u [m], from 1 mm samples
    of its surface (lateral and hemispheres)."""
    X = link_pose(q, link)
    p_W = link_capsule(link).surface_samples(1e-3) @ X.rotation().matrix().T + X.translation()
    return float((p_W @ u).max() - np.asarray(face_point) @ u)


@pytest.fixture(scope="module")
def clamped():
    """link_clamping until the forearm has pressed the hand for a while (tool stop off)."""
    cfg = load_scenario("link_clamping", overrides=["duration=4.0", "safety.stop=false"])
    station = build_station(cfg)
    log, info = simulate_station(station)
    return cfg, station, log, summarize(station, log, info)


def test_region_is_placed_link_gap_ahead_of_the_link_surface():
    cfg = load_scenario("link_clamping")
    station = build_station(cfg)
    spec = station.human.spec
    u = np.asarray(spec.approach)
    assert abs(u[2]) < 1e-12 and np.isclose(np.linalg.norm(u), 1.0)
    assert spec.contact_part == "forearm_link"
    depth = _leading_depth(station.q0, "forearm_link", spec.surface_point, u)
    assert depth == pytest.approx(-cfg.human.link_gap, abs=1e-4)


def test_a_gap_the_link_never_closes_is_refused():
    cfg = load_scenario("link_clamping", overrides=["human.link_gap=0.5"])
    with pytest.raises(ParameterError, match="human.link_gap"):
        build_station(cfg)


def test_forearm_presses_the_region_like_a_spring_and_only_up_to_joint_4(clamped):
    cfg, station, log, summary = clamped
    spec = station.human.spec
    k = load_region(cfg.human.region, cfg.human.table).spring_constant  # [N/m]
    i = -1
    q = log["robot_state"][i, :NUM_JOINTS]
    s = log["human_state"][i, 0]  # [m] the wall holds the region (creep < 2 um)
    face = np.asarray(spec.surface_point) + s * np.asarray(spec.approach)
    depth = _leading_depth(q, "forearm_link", face, np.asarray(spec.approach))
    force = float(np.linalg.norm(log["body_force"][i]))
    assert force > 10.0
    assert force == pytest.approx(k * depth, rel=0.05)
    # A force on the forearm moves only joints 1-4: the wrist joints feel none of it.
    tau = log["contact_joint_torque"][i]
    assert np.max(np.abs(tau[4:])) < 1e-9 * np.max(np.abs(tau[:4]))
    assert summary["contact_part"] == "forearm_link"


def test_iso_assessment_judges_the_link_force_with_the_link_radius(clamped):
    cfg, station, log, summary = clamped
    run = RunEvidence("link_clamping", summary, cfg, log, in_design=False)
    ra = assess_region(run)
    (episode,) = [e for e in ra.assessment.episodes if e.kind == "quasi_static"]
    region = load_region(cfg.human.region, cfg.human.table)
    peak = float(np.linalg.norm(log["body_force"], axis=1).max())
    assert episode.peak_force_N == pytest.approx(peak)
    assert episode.force_limit_N == region.quasi_static_force  # 140 N, ISO/TS 15066 Table A.2
    radius = link_capsule("forearm_link").radius
    assert ra.assessment.tool_tip_radius_m == radius
    expected = contact_pressure(peak, region.spring_constant, radius)
    assert episode.peak_pressure_N_per_cm2 == pytest.approx(expected)
    verdict = assess(runs=[run])
    assert verdict.passed == (peak <= region.quasi_static_force and ra.assessment.passed)


def test_isolation_from_the_residual_finds_the_forearm_the_force_and_the_point(clamped):
    """From the estimator's joint torques alone, at the peak: the link, |f| within 5 %, the
    point within 2 cm of the cylinder's leading point (closed form, as above)."""
    cfg, station, log, summary = clamped
    i = int(np.argmax(np.linalg.norm(log["body_force"], axis=1)))
    assert summary["isolated_time_s"] == pytest.approx(log["time"][i])
    assert summary["isolated_part"] == "forearm_link"
    assert summary["isolated_force_N"] == pytest.approx(summary["peak_body_force_N"], rel=0.05)
    u = np.asarray(station.human.spec.approach)
    c = link_capsule("forearm_link")
    X = link_pose(log["robot_state"][i, :NUM_JOINTS], "forearm_link")
    a = X.rotation() @ c.axis_L
    radial = u - (u @ a) * a
    leading = X @ c.centre_L + np.sign(a @ u) * 0.5 * c.length * a
    leading = leading + c.radius * radial / np.linalg.norm(radial)
    assert np.linalg.norm(np.asarray(summary["isolated_point_m"]) - leading) < 0.02


def test_tool_contact_is_unchanged_by_the_link_keys():
    """The default part is the tool: the flange orientation and placement keep their meaning."""
    cfg = load_scenario("clamping")
    assert cfg.human.link == "tool"
    station = build_station(cfg)
    assert station.human.spec.contact_part == "tool"
    assert np.allclose(station.approach, [0.0, -1.0, 0.0])
    assert np.allclose(flange_pose(station.q0)[0], cfg.trajectory.start, atol=1e-6)


def test_a_tool_contact_is_isolated_as_the_tool():
    cfg = load_scenario("clamping", overrides=["duration=5.5"])
    station = build_station(cfg)
    log, info = simulate_station(station)
    s = summarize(station, log, info)
    assert s["peak_body_force_N"] > 5.0 and "isolated_part" not in s  # tool runs skip it
    found = isolation_summary(cfg, log)
    assert found["isolated_part"] == "tool"
    assert found["isolated_force_N"] == pytest.approx(s["peak_body_force_N"], rel=0.05)
