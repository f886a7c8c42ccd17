"""The design rule: each protective layer alone holds the limit (compliance with the stop failed,
the stop alone, the force cap with the estimate failed), checked against hand computations."""

import math

import pytest

from hrisafe.errors import InfeasibleError, ParameterError
from hrisafe.optimization import protective_layers as pl
from hrisafe.optimization.design import design_problem as dp
from hrisafe.optimization.design import gain_design as gd
from hrisafe.optimization.design.design_spec import DesignSpec
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.optimization.model.robust_bounds import GRAVITY


def test_the_thesis_stiffness_is_the_compliance_bound_by_hand():
    # Thesis neck: k_H 10 N/mm, Kp 1800 N/m, the whole path 0.254 m past the contact, 35 N:
    # 1/K >= 0.254/35 - 1/1800 - 1/10000 (F_d = 0), so K <= 151.5 N/m: the thesis's K 150.
    hand = 1.0 / (0.254 / 35.0 - 1.0 / 1800.0 - 1.0 / 10000.0)
    assert hand == pytest.approx(151.48, abs=0.01)
    assert cf.compliance_stiffness(35.0, 0.254, 1e4, 1800.0) == pytest.approx(hand, rel=1e-12)
    # The force at that K is the limit (three springs in series), and the estimate reading low
    # adds e / (K c_total).
    assert cf.compliance_force(0.254, hand, 1e4, 1800.0) == pytest.approx(35.0, rel=1e-12)
    c_total = 0.254 / 35.0
    assert cf.compliance_force(0.254, hand, 1e4, 1800.0, 0.0, 2.0) == pytest.approx(
        35.0 + 2.0 / (hand * c_total), rel=1e-12
    )
    assert cf.compliance_stiffness(1.0, 0.254, 1e4, 1800.0, disturbance=2.0) == 0.0


@pytest.fixture(scope="module")
def thesis_design():
    return gd.design_gains()


def test_the_thesis_question_holds_with_each_layer_alone(thesis_design):
    d = thesis_design
    problem = dp.make_problem(d.spec)
    layers = {x["name"]: x for x in d.layers}
    assert set(layers) == set(pl.LAYERS)
    assert all(x["holds"] and x["required"] for x in layers.values())
    assert layers["force_cap"]["relies_on"] == "nothing"
    K = d.stiffness
    # Compliance: the closed form in the worst world (k_H x 1.25, F_d, the bias) at the design's
    # K is within the limit up to the discrete model's offset, and K is below the bound without
    # the bias (hand formula above with F_d 2 N and k_H 12.5 N/mm).
    k_h = 1.25 * 1e4
    bias = problem.robust.bias_axis
    closed = cf.compliance_force(0.254, K, k_h, 1800.0, 2.0, bias)
    assert closed == pytest.approx(layers["compliance"]["peak_N"], abs=0.5)
    assert K < cf.compliance_stiffness(35.0, 0.254, k_h, 1800.0, 2.0)
    assert 100.0 < K < 150.0  # soft: the admittance yields, not a position controller
    # The stop alone: threshold + F_d + the worst world's overshoot, within the limit.
    assert layers["stop"]["peak_N"] <= 35.0
    assert layers["stop"]["peak_N"] >= d.stop_threshold + 2.0
    # The cap: the limit less F_d, 0.5 kg of payload weight and the friction's bound.
    parts = problem.robust.floor_parts
    world = 2.0 + 0.5 * GRAVITY + parts["friction"]
    assert d.force_cap == pytest.approx(35.0 - world, rel=1e-9)
    assert layers["force_cap"]["peak_N"] == pytest.approx(35.0, rel=1e-9)
    # ... which leaves free motion its margin.
    loop = dp.loop_for(problem, K, d.damping, d.mass, d.speed, None)
    assert pl.free_motion_force(loop, problem.robust) * (1 + pl.CAP_MARGIN) <= d.force_cap
    # The threshold is reachable: a press reads at most the capped PD force less the error.
    err = problem.robust.bias_axis + 3.0 * problem.robust.noise_axis
    assert d.stop_threshold <= 0.98 * (d.force_cap - err) * (1 + 1e-9)
    assert d.stop_threshold >= d.robustness["floor_N"]


def test_a_reduced_model_check_of_the_compliance_layer(thesis_design):
    # Independent of the design loop: the reduced model with the stop off, in the worst world,
    # stays under the limit less what the bias adds; 5 % stiffer breaks the layer.
    d = thesis_design
    problem = dp.make_problem(d.spec)
    K, B, M, v = d.stiffness, d.damping, d.mass, d.speed
    assert dp.compliance_peak(problem, K, B, M, v) <= 35.0
    K2 = 1.05 * K
    B2 = d.damping_ratio * 2.0 * math.sqrt(K2 * M)
    assert dp.compliance_peak(problem, K2, B2, M, v) > 35.0
    assert not dp.evaluate(problem, K2, B2, threshold=d.stop_threshold).feasible


def test_an_unreachable_threshold_is_never_returned():
    # The wrist at 160 N (issue 18): the arm presses at most ~65.6 N along the motion, so the
    # threshold stays under what that press makes the estimate read.
    spec = DesignSpec(region="lower_arm_wrist", table="iso_ts_15066", force_limit=160.0, speed=0.2)
    d = gd.design_gains(spec)
    problem = dp.make_problem(spec)
    capacity = problem.loop.force_capacity[0]
    assert 60.0 < capacity < 70.0
    err = problem.robust.bias_axis + 3.0 * problem.robust.noise_axis
    reach = (1 - pl.CAPACITY_MARGIN) * capacity - err
    assert d.stop_threshold <= (1 - pl.REACH_MARGIN) * reach * (1 + 1e-9)
    # A fixed threshold above the reach is refused with the reach.
    with pytest.raises(InfeasibleError, match="cannot be reached"):
        gd.design_gains(DesignSpec(**{**spec.__dict__, "stop_threshold": 100.0}))


def test_single_layer_records_the_choice_and_needs_the_stop():
    with pytest.raises(ParameterError, match="single_layer"):
        DesignSpec(single_layer=True, rely_on_stop=False)


def test_the_apparent_stiffness_at_the_tool_and_its_bound(thesis_design):
    # Series springs under a push: 1/k = 1/K + 1/Kp; the admittance's share of the compliance.
    d = thesis_design
    K = d.stiffness
    assert d.push_stiffness == pytest.approx(1.0 / (1.0 / K + 1.0 / 1800.0), rel=1e-12)
    assert d.admittance_share == pytest.approx(1800.0 / (1800.0 + K), rel=1e-12)
    assert d.admittance_share > 0.9  # the admittance, not the PD, yields
    # A bound below it: K drops to 1 / (1 / 50 - 1 / 1800) and the error grows.
    soft = gd.design_gains(DesignSpec(max_push_stiffness=0.05))
    assert soft.push_stiffness <= 50.0 * (1 + 1e-6)
    assert soft.stiffness == pytest.approx(1.0 / (1.0 / 50.0 - 1.0 / 1800.0), rel=1e-4)
    assert soft.steady_error > d.steady_error
    # A bound above it changes nothing (the compliance layer binds).
    same = gd.design_gains(DesignSpec(max_push_stiffness=0.5))
    assert same.stiffness == pytest.approx(K, rel=1e-9)
    with pytest.raises(ParameterError, match="max_push_stiffness"):
        DesignSpec(max_push_stiffness=-1.0)
