"""Uncertainty sets: strict parsing, deterministic sampling, the single-fault corners, and the
scenario approach's arithmetic by hand."""

import math

import numpy as np
import pytest

from hrisafe.analysis.uncertainty import (
    load_uncertainty,
    parse_uncertainty,
    samples_needed,
    violation_bound,
)
from hrisafe.config import load_scenario
from hrisafe.errors import HrisafeError, UnknownNameError

BASE = load_scenario("clamping")


def test_scenario_approach_by_hand():
    # ln(1e-3) / ln(0.99) = -6.9078 / -0.0100503 = 687.3 -> 688 worlds.
    assert samples_needed(0.01, 1e-3) == 688
    assert samples_needed(0.05, 0.01) == math.ceil(math.log(0.01) / math.log(0.95)) == 90
    # No violation: the bound is 1 - beta^(1/N); at N = 688 it is just under epsilon = 0.01.
    assert violation_bound(688, 0, 1e-3) == pytest.approx(1 - 1e-3 ** (1 / 688), rel=1e-9)
    assert violation_bound(688, 0, 1e-3) < 0.01 < violation_bound(687, 0, 1e-3) * 1.002
    # k violations: the epsilon at which P(Binomial(N, eps) <= k) = beta (exact binomial).
    n, k, beta = 100, 2, 1e-3
    eps = violation_bound(n, k, beta)
    tail = sum(math.comb(n, i) * eps**i * (1 - eps) ** (n - i) for i in range(k + 1))
    assert tail == pytest.approx(beta, rel=1e-6)
    assert violation_bound(10, 10, 0.01) == 1.0


def test_builtin_set_covers_the_required_faults_with_sources():
    u = load_uncertainty("gen3_realistic", BASE)
    by_key = {p.key: p for p in u.parameters}
    required = {
        "sensing.latency_steps": (0, 2),
        "sensing.torque_noise_std": (0.0, 0.1),
        "sensing.torque_bias": (-0.2, 0.2),
        "world.payload_mass": (0.0, 0.5),
        "world.coulomb_friction": (0.0, 0.5),
        "human.stiffness_scale": (0.75, 1.25),
        "human.mass_scale": (0.75, 1.25),
    }
    for key, (low, high) in required.items():
        assert by_key[key].bounds()[0] <= low and by_key[key].bounds()[1] >= high, key
    assert all(p.source.strip() for p in u.parameters)
    names = {w.name for w in u.corners(BASE)}
    # Each fault alone at each bound unlike its nominal value (nominal bias 0: both signs).
    for corner in (
        "sensing.latency_steps=2",
        "sensing.torque_noise_std=0.1",
        "sensing.torque_bias=-0.2",
        "sensing.torque_bias=0.2",
        "world.payload_mass=0.5",
        "world.coulomb_friction=0.5",
        "human.stiffness_scale=0.75",
        "human.stiffness_scale=1.25",
        "human.mass_scale=0.75",
        "human.mass_scale=1.25",
        "human.wall_gap=0.02",
        "human.approach_angle=-0.26",
        "human.approach_angle=0.26",
    ):
        assert corner in names
    assert "sensing.latency_steps=0" not in names  # the nominal value is no fault


def test_the_clamping_gap_applies_to_clamped_people_only():
    """``human.wall_gap`` is drawn for every world but set only where a region is clamped: a
    collision's region is free anyway (the config refuses a gap there), and nobody is there in
    free motion."""
    u = load_uncertainty("gen3_realistic", BASE)
    for name, expect_gap in (("clamping", True), ("collision", False), ("move_to_position", False)):
        base = load_scenario(name)
        world = u.sample(base, seed=3, index=0)
        assert 0.0 <= world.values["human.wall_gap"] <= 0.02
        applied = u.apply(base, world)
        assert applied.human.wall_gap == (world.values["human.wall_gap"] if expect_gap else 0.0)
        if name != "move_to_position":  # the other person keys still apply
            assert applied.human.mass_scale == world.values["human.mass_scale"]
    with pytest.raises(HrisafeError, match="needs human.mode 'clamping'"):
        load_scenario("collision", overrides=["human.wall_gap=0.01"])


def test_sampling_is_deterministic_per_index_and_within_bounds():
    u = load_uncertainty("gen3_realistic", BASE)
    a = [u.sample(BASE, 5, i).values for i in range(30)]
    b = [u.sample(BASE, 5, i).values for i in reversed(range(30))][::-1]
    assert a == b  # world i does not depend on the order it is drawn in
    assert a[0] != u.sample(BASE, 6, 0).values
    for key, p in {p.key: p for p in u.parameters}.items():
        values = np.array([np.ravel(w[key]) for w in a])
        low, high = p.bounds()
        assert values.min() >= low and values.max() <= high, key
    latencies = {w["sensing.latency_steps"] for w in a}
    assert latencies == {0, 1, 2}
    cfg = u.apply(BASE, u.sample(BASE, 5, 3))
    assert cfg.sensing.torque_bias == a[3]["sensing.torque_bias"]


def test_truncated_normal_matches_its_moments():
    u = parse_uncertainty(
        {
            "parameters": {
                "human.mass_scale": {
                    "distribution": "normal",
                    "mean": 1.0,
                    "std": 0.1,
                    "low": 0.9,
                    "high": 1.3,
                }
            }
        },
        BASE,
    )
    x = np.array([u.sample(BASE, 0, i).values["human.mass_scale"] for i in range(4000)])
    assert x.min() >= 0.9 and x.max() <= 1.3
    # Truncated at a = -1, b = 3 (in std): mean = mu + s (phi(a) - phi(b)) / (Phi(b) - Phi(a)).
    phi = lambda z: math.exp(-z * z / 2) / math.sqrt(2 * math.pi)  # noqa: E731
    Phi = lambda z: 0.5 * (1 + math.erf(z / math.sqrt(2)))  # noqa: E731
    mean = 1.0 + 0.1 * (phi(-1) - phi(3)) / (Phi(3) - Phi(-1))
    assert abs(x.mean() - mean) < 4 * 0.1 / math.sqrt(len(x))


@pytest.mark.parametrize(
    "data, match",
    [
        ({"parameters": {"world.payload": {"distribution": "fixed", "value": 1}}}, "payload"),
        ({"parameters": {"world.payload_mass": {"distribution": "beta"}}}, "distribution"),
        ({"parameters": {"world.payload_mass": {"distribution": "uniform", "low": 1}}}, "high"),
        (
            {
                "parameters": {
                    "world.payload_mass": {"distribution": "uniform", "low": 1, "high": 0}
                }
            },
            "high",
        ),
        ({"parameters": {"world.payload_mass": {"distribution": "fixed", "value": -1}}}, "payload"),
        ({"parametres": {}}, "parametres"),
        (
            {
                "parameters": {"world.payload_mass": {"distribution": "fixed", "value": 0}},
                "corners": {"x": {"sensing.latency_steps": -3}},
            },
            "latency_steps",
        ),
        # The torque samples are corrupted in one place, the sensors: the old keys say so.
        (
            {"parameters": {"estimator.noise_std": {"distribution": "fixed", "value": 0.1}}},
            "is now sensing.torque_noise_std",
        ),
        (
            {
                "parameters": {"world.payload_mass": {"distribution": "fixed", "value": 0}},
                "corners": {"biased": {"estimator.bias": 0.2}},
            },
            "is now sensing.torque_bias",
        ),
    ],
)
def test_bad_sets_name_the_key(data, match):
    with pytest.raises(HrisafeError, match=match):
        parse_uncertainty(data, BASE)


def test_unknown_builtin_lists_the_known_ones():
    with pytest.raises(UnknownNameError, match="gen3_realistic"):
        load_uncertainty("gen3_ideal")
