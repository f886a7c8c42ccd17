"""The uncertainty set's bounds on the stop, against a Monte Carlo filter, the L1 norm of the map,
a Drake run with biased and noisy torque sensors, and the nominal design's threshold."""

import math
import re

import numpy as np
import pytest

from hrisafe.analysis.uncertainty import parse_uncertainty, with_values
from hrisafe.config import ScenarioConfig, load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.models.gen3 import HOME_Q
from hrisafe.optimization.design import design_problem as dp
from hrisafe.optimization.design import gain_design as gd
from hrisafe.optimization.design.design_spec import DesignSpec
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.optimization.model import robust_bounds as rb


def test_observer_noise_factor_matches_a_monte_carlo_filter():
    alpha = 1.0 - math.exp(-200.0 * 1e-3)
    rng = np.random.default_rng(3)
    n = rng.standard_normal(200_000)
    r, out = 0.0, np.empty_like(n)
    for i, x in enumerate(n):  # r <- (1 - alpha) r + alpha n, the observer's residual
        r += alpha * (x - r)
        out[i] = r
    assert np.std(out[1000:]) == pytest.approx(rb.observer_noise_factor(200.0, 1e-3), rel=0.01)


def test_worst_bias_is_the_l1_norm_of_the_map_row():
    # max over the box |b_i| <= 1 of |a . b| is sum |a_i|, reached at a vertex.
    bound = rb.torque_to_force()
    l1 = max(float(np.abs(rb.force_map(q)[1]).sum()) for q in rb.path_poses())
    assert bound.vertex_axis == pytest.approx(l1, rel=1e-12)
    rng = np.random.default_rng(0)
    A = rb.force_map(HOME_Q)
    inside = rng.uniform(-1.0, 1.0, (2000, 7))
    assert np.max(np.linalg.norm(inside @ A.T, axis=1)) <= bound.vertex_norm


def _one_parameter_set(key: str, low: float, high: float, per_joint: bool = False) -> dict:
    spec = {"distribution": "uniform", "low": low, "high": high, "per_joint": per_joint}
    return {"name": "one", "parameters": {key: spec}}


def test_floor_and_overshoot_read_the_set_file():
    base = ScenarioConfig()
    payload = parse_uncertainty(_one_parameter_set("world.payload_mass", 0.0, 0.3), base)
    b = rb.robust_bounds(payload, disturbance=2.0, estimator_gain=200.0, dt=1e-3)
    assert b.floor == pytest.approx(2.0 + 0.3 * rb.GRAVITY)
    assert b.floor_at(1.0) == pytest.approx(b.floor + 0.3)
    assert b.overshoot(50.0) == 0.0 and b.latency_steps == 0
    latency = parse_uncertainty(
        {
            "name": "late",
            "parameters": {
                "sensing.latency_steps": {"distribution": "integer", "low": 0, "high": 3},
                "sensing.drop_rate": {"distribution": "uniform", "low": 0.0, "high": 0.1},
            },
        },
        base,
    )
    b = rb.robust_bounds(latency, disturbance=2.0, estimator_gain=200.0, dt=1e-3)
    assert b.overshoot(50.0) == pytest.approx(50.0 * 3e-3)  # [N/s] x 3 samples
    assert b.unmodelled == ("sensing.drop_rate",)  # named, left to the campaign


def test_biased_noisy_torque_sensors_read_as_the_bounds_say():
    # The arm holds home (the motion starts after the run) with every joint's torque sensor
    # biased by -0.2 N m and noisy (0.1 N m std): the estimate's mean is the map of the bias,
    # its std the filtered noise through the map (full Drake, the real estimator).
    cfg = with_values(
        load_scenario("move_to_position"),
        {
            "trajectory.start_time": 5.0,
            "duration": 1.5,
            "admittance.stiffness": 3955.0,
            "admittance.damping": 124.5,
            "sensing.torque_bias": -0.2,
            "sensing.torque_noise_std": 0.1,
            "safety.stop": False,
            "log_period": 1e-3,
        },
    )
    force = np.asarray(run_scenario(cfg).log["estimated_force"])[500:]  # after 0.5 s
    A = rb.force_map(HOME_Q)
    # The sensor reads tau + b, so the residual (external torque) reads -b.
    assert force.mean(axis=0) == pytest.approx(-A @ np.full(7, -0.2), rel=0.08, abs=0.02)
    sigma = 0.1 * rb.observer_noise_factor(200.0, 1e-3) * np.linalg.norm(A, axis=1)
    assert force.std(axis=0) == pytest.approx(sigma, rel=0.1)
    # The design's bounds cover both along the task axis (-y).
    b = dp.make_problem().robust
    assert abs(force.mean(axis=0)[1]) <= b.bias_axis
    assert force.std(axis=0)[1] <= 1.1 * b.noise_axis


def test_robust_threshold_gives_up_the_worst_overshoot():
    # Same request, nominal world against gen3_realistic: with the same gains (the bandwidth
    # bound sets them either way), the threshold drops by the worst world's overshoot, whose
    # closed form is latency x rate + bias + 3 sigma, and stays above the false-stop floor.
    # The stop alone (single layer): the compliance would hold K soft, where the threshold
    # stays under the force cap's reach instead.
    spec = DesignSpec(single_layer=True)
    robust = gd.design_gains(spec)
    nominal = gd.design_gains(DesignSpec(uncertainty=None, single_layer=True))
    assert robust.stiffness == pytest.approx(nominal.stiffness, rel=1e-6)
    problem = dp.make_problem(spec)
    K, v = robust.stiffness, robust.speed
    rate = v / (1 / K + 1 / rm.KP_POSITION + 1 / (1e4 * problem.robust.stiffness_scale))
    b = problem.robust
    expected = 2 * 1e-3 * rate + b.bias_axis + rb.OVERSHOOT_SIGMAS * b.noise_axis
    # The worst k_H also steepens the rise during the nominal delay (1/g + 3 dt).
    rate_nominal = v / (1 / K + 1 / rm.KP_POSITION + 1e-4)
    expected += (rate - rate_nominal) * cf.detection_delay()
    drop = nominal.stop_threshold - robust.stop_threshold
    assert drop == pytest.approx(expected, abs=0.05)
    assert robust.stop_threshold >= robust.robustness["floor_N"]
    assert robust.peak_force_clamping <= 35.0
    # The note's window starts at the floor the threshold was held above: at rest plus the
    # unmodelled mass in motion (the recorded floor_N), not the floor at rest alone.
    (note,) = [n for n in robust.notes if "window" in n]
    found = re.search(r"window ([\d.]+) N .*?: ([\d.]+) N .*?([\d.]+) N", note)
    window, static, moving = (float(x) for x in found.groups())
    assert window == pytest.approx(robust.robustness["floor_N"], abs=5e-3)
    assert static == pytest.approx(robust.robustness["floor"], abs=5e-3)
    assert window == pytest.approx(static + moving, abs=1.5e-2)
