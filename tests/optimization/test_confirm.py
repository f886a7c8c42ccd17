"""Confirmation of gain designs in Drake against closed forms: the 2 % settling time of an
exponential, the face placement by Drake's own signed distance, the stopped clamping peak
T + F_d + r (1/g + 3 dt), the one-sample stop latch, the two-body transient peak v sqrt(mu k_H),
the series-spring goal offset F_d (1/K + 1/Kp), and the re-design loop against a disturbance the
design did not expect."""

import math

import numpy as np
import pytest

from hrisafe.analysis.assessment import assess
from hrisafe.config import load_scenario
from hrisafe.errors import ParameterError, UnknownNameError
from hrisafe.optimization.confirmation import confirm as cf
from hrisafe.optimization.confirmation import runs as vr
from hrisafe.optimization.design import gain_design as gd
from hrisafe.optimization.design import prediction as vp
from hrisafe.optimization.design.design_spec import DesignSpec
from hrisafe.optimization.model import reduced_model as rm

KP = 1800.0  # [N/m] thesis section 6, the scenarios' cartesian_pd.kp_position
DT = 1e-3  # [s]
GAIN = 200.0  # [1/s] estimator bandwidth (EstimatorConfig.gain)
K_H = 10000.0  # [N/m] thesis Table 1, neck front: CC 10 N/mm
M_H = 1.2  # [kg] ISO/TS 15066 Table A.3, neck


@pytest.fixture(scope="module")
def design():
    return gd.design_gains()


def test_settling_after_is_the_two_percent_time_of_an_exponential():
    # x(t) = x_f + A exp(-(t - t_end) / tau) after t_end: inside 2 % of A from tau ln 50.
    tau, t_end, dt = 0.08, 1.0, 1e-3
    t = np.arange(0.0, 3.0, dt)
    x = np.where(t < t_end, 0.01 * t, 0.01 + 0.002 * np.exp(-(t - t_end) / tau))
    ts = vp.settling_after(t, x, t_end)
    assert ts == pytest.approx(tau * math.log(50.0), abs=2 * dt)
    # Not settled (still decaying at the end): None.
    assert vp.settling_after(t[t < 1.2], x[t < 1.2], t_end) is None


def test_prediction_measures_the_reduced_model_like_the_drake_run(design):
    p = vp.prediction(design)
    K = design.stiffness
    # At the goal the series springs (filter, PD) carry F_d: e = F_d (1/K + 1/Kp).
    assert p["reduced_model"]["goal_error_m"] == pytest.approx(2.0 * (1 / K + 1 / KP), rel=1e-3)
    # During the ramp the lag B v / K + b v / Kp adds to it (thesis law; start overshoot aside).
    lag = design.damping * 0.03 / K + rm.LoopParams().arm_damping * 0.03 / KP
    assert p["reduced_model"]["steady_error_m"] >= 2.0 * (1 / K + 1 / KP) + lag - 1e-6
    assert p["steady_error_m"] == pytest.approx(design.steady_error)
    assert p["peak_contact_force_N"] == max(design.peak_force_clamping, design.peak_force_collision)


def test_face_sits_the_requested_gap_ahead_of_the_tool_tip(design):
    # Drake's own geometry query (SceneGraph signed distance at the start configuration) against
    # the gap asked for.
    from hrisafe.diagrams.station import build_station

    base = design.apply_to(load_scenario("clamping"))
    gap = 0.0314  # [m]
    cfg = vr.place_face(base, gap)
    station = build_station(cfg)
    context = station.diagram.CreateDefaultContext()
    sg_context = station.scene_graph.GetMyContextFromRoot(context)
    query = station.scene_graph.get_query_output_port().Eval(sg_context)
    h = station.human
    d = query.ComputeSignedDistancePairClosestPoints(h.geometry_id, h.tool_tip_geometry_id)
    assert d.distance == pytest.approx(gap, abs=2e-5)  # IK tolerance on the start position


def test_stopped_clamping_peak_is_the_closed_form_and_under_35_N(design, tmp_path):
    v = cf.confirm_design(design, scenarios=("clamping",), out_dir=tmp_path)
    run = v.confirmed["runs"]["clamping"]
    T, K = design.stop_threshold, design.stiffness
    # The force rises quasi-statically at r = v / (1/K + 1/Kp + 1/k_H) through the threshold
    # plus F_d (the estimator sees F_d - f) and for the detection delay 1/g + 3 dt after it.
    r = 0.03 / (1 / K + 1 / KP + 1 / K_H)  # [N/s]
    closed = T + 2.0 + r * (1 / GAIN + 3 * DT)
    assert run["peak_body_force_N"] == pytest.approx(closed, abs=0.1)
    assert run["peak_body_force_N"] < 35.0 and v.within_limit and v.redesigns == 0
    assert run["stopped"] and run["shortened"] and run["rerun"] is None
    # The stop latches one sample after the estimate crosses the threshold (the design's
    # assumption), and the estimate trails the true external force by about 1/g.
    assert run["latch_delay_s"] == pytest.approx(DT, abs=1e-9)
    assert 1 / GAIN - DT <= run["estimator_lag_s"] <= 1 / GAIN + 2 * DT
    # The run folder reproduces the run: the design's gains and threshold, the 2 N push.
    cfg = load_scenario(tmp_path / "runs" / "clamping" / "scenario.yaml")
    assert cfg.admittance.stiffness == pytest.approx([design.stiffness] * 3)
    assert cfg.safety.stop_threshold == pytest.approx(T)
    assert np.linalg.norm(cfg.push.force) == pytest.approx(2.0)
    assert cfg.push.force[1] < 0  # into the body: the motion is along -y
    assert (tmp_path / "runs" / "clamping" / "summary.json").is_file()
    # The front door judges the confirmation as optimize does: its record with its own runs.
    assert assess(v).to_dict() == assess(v.record(), v.runs).to_dict()
    assert v.record()["confirmed"] == v.confirmed


def test_redesign_tightens_the_margin_when_a_peak_breaks_the_limit():
    # Confirmed against a 3 N disturbance the 2 N design did not expect: the stopped peak is
    # ~1 N above the closed form's 35 N, so the loop must lower the threshold by about that.
    # (A nominal design: one robust over gen3_realistic keeps ~2.9 N for the worst world.)
    design = gd.design_gains(DesignSpec(uncertainty=None))
    v = cf.confirm_design(design, scenarios=("clamping",), disturbance=3.0)
    first, last = v.history[0], v.history[-1]
    assert first["peaks_N"]["clamping"] > 35.0 and not first["within_limit"]
    assert v.redesigns >= 1 and v.margin > 0.0 and v.within_limit
    assert last["peaks_N"]["clamping"] <= 35.0
    excess = first["peaks_N"]["clamping"] - 35.0
    assert v.design.stop_threshold <= design.stop_threshold - excess
    assert any("re-designed" in n for n in v.notes)


@pytest.mark.slow
def test_default_design_holds_35_N_in_the_full_drake_scenarios(design):
    v = cf.confirm_design(design, workers=2)
    runs = v.confirmed["runs"]
    assert set(runs) == set(vr.SCENARIOS) and not v.diverged
    assert v.confirmed["peak_contact_force_N"] < 35.0 and v.within_limit
    K = design.stiffness
    # Goal offset: series springs (filter + PD) carrying F_d = 2 N.
    assert v.confirmed["goal_error_m"] == pytest.approx(2.0 * (1 / K + 1 / KP), rel=0.06)
    # Collision: the ISO/TS 15066 Annex A two-body peak v sqrt(mu k_H).
    lam = design.arm_mass
    mu = 1.0 / (1.0 / M_H + 1.0 / lam)
    assert runs["collision"]["transient_peak_N"] == pytest.approx(
        0.03 * math.sqrt(mu * K_H), rel=0.1
    )
    assert v.confirmed["settling_time_s"] is not None


@pytest.mark.slow
def test_shortened_runs_give_the_full_runs_answer(design):
    short = cf.confirm_design(design, scenarios=("clamping", "collision"), workers=2)
    full = cf.confirm_design(design, scenarios=("clamping", "collision"), workers=2, shorten=False)
    for name in ("clamping", "collision"):
        a, b = short.confirmed["runs"][name], full.confirmed["runs"][name]
        assert a["shortened"] and not b["shortened"]
        assert a["peak_body_force_N"] == pytest.approx(b["peak_body_force_N"], rel=1e-9)


def test_bad_arguments_name_the_parameter(design):
    with pytest.raises(UnknownNameError, match="move_to_position"):
        cf.confirm_design(design, scenarios=("static_push",))
    with pytest.raises(ParameterError, match="max_redesigns"):
        cf.confirm_design(design, scenarios=("clamping",), max_redesigns=-1)
    with pytest.raises(ParameterError, match="collision_position"):
        cf.confirm_design(design, scenarios=("collision",), collision_position=1.0)


@pytest.mark.slow
def test_a_shortened_run_that_has_not_settled_is_rerun_at_full_length(design):
    # The thesis's K = 36 N/m, B = 25 N s/m settles too slowly for the 1.5 s tail.
    import dataclasses as dc

    slow = dc.replace(design, damping=25.0, stiffness=36.0, stop_threshold=35.0)
    v = cf.confirm_design(slow, scenarios=("move_to_position",), max_redesigns=0)
    run = v.confirmed["runs"]["move_to_position"]
    assert run["rerun"] is not None and not run["shortened"] and run["duration_s"] == 12.0
    # Closed form of the filter after the ramp stops: M y'' + B y' + K y = 0 with the ramp lag
    # y(0) = -B v / K and y'(0) = v; the slow mode falls to 2 % of |y(0)| at t_2.
    M, B, K, v_ref = 2.0, 25.0, 36.0, 0.03
    roots = np.roots([M, B, K]).real  # overdamped: two real poles [1/s]
    s1, s2 = roots.max(), roots.min()  # slow, fast
    y0, dy0 = -B * v_ref / K, v_ref
    c1 = (dy0 - s2 * y0) / (s1 - s2)  # amplitude of the slow mode [m]
    t_2 = math.log(abs(c1) / (0.02 * abs(y0))) / -s1
    assert run["settling_time_2pct_s"] == pytest.approx(t_2, rel=0.15)


@pytest.mark.parametrize("speed", [0.01, 0.02, 0.25])
def test_runs_follow_the_task_at_any_speed(speed):
    """Every confirmation run lasts past the end of its motion (start time + path / speed) by
    its tail: the settling of move_to_position, the collision's aftermath, and a full length
    with FULL_TAIL after the motion; at 0.02 m/s the thesis's 0.254 m takes to 13.2 s, past the
    scenarios' 12 s."""
    # At 0.25 m/s the free motion's acceleration lifts the false-stop floor past what the force
    # cap lets a press reach: the stop alone (single layer) is designed there.
    design = gd.design_gains(DesignSpec(speed=speed, single_layer=speed > 0.2))
    spec = design.spec
    jobs = vr.make_jobs(
        design, vr.SCENARIOS, None, design.disturbance, spec.clamp_position,
        spec.collision_position, {}, shorten=True,
    )  # fmt: skip
    end = 0.5 + 0.254 / speed  # [s] the scenarios' start time + the thesis's path / speed
    tails = {"move_to_position": vp.MOVE_TAIL, "collision": vr.COLLISION_TAIL}
    for job in jobs:
        assert job.full_duration == pytest.approx(max(12.0, end + vr.FULL_TAIL), abs=1e-3)
        if job.scenario in tails:
            assert job.duration == pytest.approx(end + tails[job.scenario], abs=1e-3)
        assert job.duration <= job.full_duration <= 120.0  # --force is never needed


@pytest.mark.slow
def test_at_2_cm_s_the_goal_error_is_taken_after_the_line_ends():
    """0.02 m/s: the line ends at 13.2 s; the run lasts past it and its goal error is the settled
    one, without the ramp lag it would read mid-motion; the one verdict agrees."""
    from hrisafe.analysis.run_checks import RunEvidence, run_checks

    design = gd.design_gains(DesignSpec(speed=0.02))
    v = cf.confirm_design(design, scenarios=("move_to_position",), max_redesigns=0, workers=0)
    run = v.confirmed["runs"]["move_to_position"]
    end = 0.5 + 0.254 / 0.02
    assert run["sim_time_s"] >= end + vp.MOVE_TAIL - 1e-9
    # Settled at the goal: the series-spring offset of the 2 N disturbance push, F_d (1/K + 1/Kp)
    # (as at 3 cm/s); mid-motion the thesis law's ramp lag B v / K would come on top of it.
    K = design.stiffness
    offset, lag = 2.0 * (1 / K + 1 / KP), design.damping * 0.02 / K  # [m]
    assert run["goal_error_m"] == pytest.approx(offset, rel=0.06)
    assert run["steady_error_m"] >= offset + 0.9 * lag
    cfg = load_scenario("move_to_position", overrides=["trajectory.speed=0.02"])
    summary = {"sim_time_s": run["sim_time_s"], "scenario": "move_to_position"}
    lasted = [
        c for c in run_checks(RunEvidence("move_to_position", summary, cfg, in_design=True))
        if "past the end of the motion" in c.what
    ]  # fmt: skip
    assert len(lasted) == 1 and lasted[0].passed
