"""The worst-world search: its variables, its budget, that it finds a planted worst world, that
the printed command replays the world's config exactly, and that a violating world found fails
the campaign's verdict."""

import shlex

import numpy as np
import pytest

from hrisafe.analysis.assessment import assess
from hrisafe.analysis.campaign import CampaignScenario, summarize_campaign
from hrisafe.analysis.campaign_checks import search_check
from hrisafe.analysis.uncertainty import World, load_uncertainty, parse_uncertainty
from hrisafe.analysis.worst_search import (
    FAILED_MARGIN,
    SEARCH_WORLD,
    margin_of,
    replay_command,
    screening_design,
    screening_effects,
    screening_vertex,
    search_scenario,
    search_space,
    world_values,
)
from hrisafe.config import ScenarioConfig, dump_scenario, load_scenario

SET = {
    "parameters": {
        "sensing.torque_bias": {
            "distribution": "uniform", "low": -0.2, "high": 0.2, "per_joint": True
        },
        "sensing.latency_steps": {"distribution": "integer", "low": 0, "high": 2},
        "human.stiffness_scale": {"distribution": "uniform", "low": 0.75, "high": 1.25},
        "world.payload_mass": {"distribution": "fixed", "value": 0.1},
    }
}  # fmt: skip
#: The planted worst sign pattern of the per-joint bias.
SIGNS = np.array([-1, 1, -1, 1, -1, 1, 1])


class _Result:
    def __init__(self, summary, error=None):
        self.summary, self.error = summary, error


def _planted(jobs, runner):
    """A stand-in for the simulator: the peak grows with the bias along SIGNS and with the
    latency, and is largest at a stiffness scale inside the band (1.1); its largest value over
    the box is known in closed form."""
    out = []
    for job in jobs:
        cfg = job.config
        peak = (
            20.0
            + 10.0 * float(np.dot(SIGNS, cfg.sensing.torque_bias))
            + 1.5 * cfg.sensing.latency_steps
            + 8.0 * (1.0 - ((cfg.human.stiffness_scale - 1.1) / 0.35) ** 2)
        )
        out.append(_Result({"peak_body_force_N": peak}))
    return out


#: limit - the planted peak at its worst: bias 0.2 along SIGNS, latency 2, stiffness x1.1.
PLANTED_WORST = 35.0 - (20.0 + 10.0 * 0.2 * 7 + 1.5 * 2 + 8.0)


def _clamping():
    cfg = load_scenario("clamping", overrides=["duration=0.6"])
    return CampaignScenario("clamping", cfg, 35.0, None)


def test_every_joint_of_a_per_joint_key_is_a_variable_and_fixed_or_absent_keys_are_not():
    sc = _clamping()
    u = parse_uncertainty(SET, sc.config)
    dims = search_space(u, sc.config)
    assert [(d.key, d.joint) for d in dims] == [
        ("human.stiffness_scale", None),
        ("sensing.latency_steps", None),
        *[("sensing.torque_bias", j) for j in range(7)],
    ]
    free = ScenarioConfig()  # nobody there: the person's band changes nothing
    assert [d.key for d in search_space(u, free)].count("human.stiffness_scale") == 0
    values = world_values(dims, [0.0, 0.74, *[1.0] * 7])
    assert values == {
        "human.stiffness_scale": 0.75,
        "sensing.latency_steps": 1,  # 1.48 rounds to the nearest whole sample
        "sensing.torque_bias": [0.2] * 7,
    }


def test_the_search_finds_the_planted_worst_world_within_its_budget():
    sc = _clamping()
    u = parse_uncertainty(SET, sc.config)
    found = search_scenario(sc, u, None, budget=150, seed=3, run_batch=_planted)
    assert found.evaluations <= 150 and len(found.history) == found.evaluations
    assert all(b <= a for a, b in zip(found.history, found.history[1:], strict=False))
    # Its margin is its world's (re-evaluated), and near the closed-form worst.
    cfg = u.apply(sc.config, found.world)
    assert _planted([type("J", (), {"config": cfg})], None)[0].summary["peak_body_force_N"] == (
        pytest.approx(35.0 - found.margin)
    )
    assert found.margin == pytest.approx(PLANTED_WORST, abs=0.05 * abs(PLANTED_WORST))
    assert np.array_equal(np.sign(found.world.values["sensing.torque_bias"]), SIGNS)
    # Better than the Latin hypercube it starts from (its first generation).
    assert found.margin < found.history[19]
    # The same seed, the same world.
    again = search_scenario(sc, u, None, budget=150, seed=3, run_batch=_planted)
    assert again.world.values == found.world.values


def test_a_failed_run_is_the_worst_margin_and_free_motion_uses_the_stop():
    cfg = ScenarioConfig()
    assert margin_of(None, "RuntimeError: x", 35.0, cfg) == FAILED_MARGIN
    assert margin_of({"diverged": True, "peak_body_force_N": 1.0}, None, 35.0, cfg) == (
        FAILED_MARGIN
    )
    assert margin_of({"peak_body_force_N": 30.0}, None, 35.0, cfg) == pytest.approx(5.0)
    estimate = {"peak_estimated_force_N": 4.0}
    assert margin_of(estimate, None, None, cfg) == pytest.approx(cfg.safety.stop_threshold - 4.0)


def test_the_replay_command_gives_the_campaigns_config_of_the_world(tmp_path):
    sc = _clamping()
    file = tmp_path / "scenario.yaml"
    file.write_text(dump_scenario(sc.config))
    u = parse_uncertainty(SET, sc.config)
    found = search_scenario(sc, u, None, budget=10, seed=1, run_batch=_planted)
    words = shlex.split(replay_command(found, str(file)))
    assert words[:3] == ["hrisafe", "simulate", str(file)]
    overrides = [w for i, w in enumerate(words) if i > 0 and words[i - 1] == "--set"]
    replayed = load_scenario(file, overrides=overrides)
    assert dump_scenario(replayed) == dump_scenario(u.apply(sc.config, found.world))


def _row(world, sample, peak, limit=35.0):
    return {"run": 0, "scenario": "clamping", "world": world, "fault": "", "sample": sample,
            "peak_body_force_N": peak, "limit_N": limit, "margin_N": limit - peak,
            "violation": peak > limit, "error": "", "diverged": False, "false_stop": False,
            "missed_stop": False, "stop_latency_s": None, "failed_checks": ""}  # fmt: skip


def test_a_violating_world_found_fails_the_verdict_by_its_own_check():
    u = parse_uncertainty(SET, ScenarioConfig())
    n = 459  # clean sampled worlds enough for the default target (0.01 at 0.99)
    samples = [_row(f"sample_{i}", i, 21.0) for i in range(n)]
    rows = [_row("nominal", None, 20.0), _row(SEARCH_WORLD, None, 36.0), *samples]
    kw = dict(samples=n, confidence=0.99, uncertainty=u, seed=0)
    s = summarize_campaign(rows, **kw)
    assert s["corners"] == 1 and s["corner_violations"] == []  # the search's world is not one
    check = search_check(s)
    assert check.passed is False and SEARCH_WORLD in check.what
    assert s["verdict"] == "FAIL" == assess(None, (), campaign=s).verdict
    rows[1] = _row(SEARCH_WORLD, None, 34.0)
    s = summarize_campaign(rows, **kw)
    assert search_check(s).passed is True and s["verdict"] == "PASS"
    s = summarize_campaign([rows[0], *samples], **kw)
    assert search_check(s) is None


def test_the_world_found_is_run_by_the_campaign_after_the_corners():
    from hrisafe.analysis.campaign import plan_campaign

    sc = _clamping()
    u = parse_uncertainty(SET, sc.config)
    world = World(SEARCH_WORLD, None, {"sensing.torque_bias": [0.1] * 7})
    runs = plan_campaign([sc], u, 2, 0, {"clamping": world})
    names = [r.world.name for r in runs]
    assert names.index(SEARCH_WORLD) == len(names) - 3  # then the two sampled worlds
    assert runs[names.index(SEARCH_WORLD)].config.sensing.torque_bias == [0.1] * 7


def test_the_screening_design_is_balanced_and_orthogonal_and_gives_exact_linear_effects():
    rng = np.random.default_rng(4)
    design = screening_design(61, rng)
    assert design.shape == (64, 61) and set(np.unique(design)) == {0.0, 1.0}
    levels = 2.0 * design - 1.0
    # Every column half at each face, every pair of columns balanced (Hadamard): X^T X = n I.
    assert np.array_equal(levels.T @ levels, 64.0 * np.eye(61))
    assert np.array_equal(screening_design(61, np.random.default_rng(4)), design)
    # A margin linear in the unit point: each effect is its coefficient, to rounding.
    coef = np.random.default_rng(5).normal(size=61)
    margins = 3.0 + design @ coef
    assert screening_effects(design, margins) == pytest.approx(coef, abs=1e-12)
    assert np.array_equal(screening_vertex(design, margins), (coef < 0).astype(float))


def _interacting(jobs, runner):
    """Two variables whose main effects both point to their low face, yet whose worst is one of
    them high (margin 10 - 3 a - 3 b + 8 a b over a, b in [0, 1]); the bias of joints 2-6 adds a
    small linear term."""
    out = []
    for job in jobs:
        cfg = job.config
        a = (cfg.human.stiffness_scale - 0.75) / 0.5
        b = (cfg.human.mass_scale - 0.75) / 0.5
        rest = float(np.dot(SIGNS[2:], cfg.sensing.torque_bias[2:]))
        margin = 10.0 - 3.0 * a - 3.0 * b + 8.0 * a * b - rest
        out.append(_Result({"peak_body_force_N": 35.0 - margin}))
    return out


def test_flips_find_the_worst_world_that_the_main_effects_miss():
    sc = _clamping()
    body = {"distribution": "uniform", "low": 0.75, "high": 1.25}
    u = parse_uncertainty(
        {
            "parameters": {
                "human.stiffness_scale": body,
                "human.mass_scale": body,
                "sensing.torque_bias": SET["parameters"]["sensing.torque_bias"],
            }
        },
        sc.config,
    )
    margins = []

    def run_batch(jobs, runner):
        results = _interacting(jobs, runner)
        margins.extend(35.0 - r.summary["peak_body_force_N"] for r in results)
        return results

    found = search_scenario(sc, u, None, budget=40, seed=2, run_batch=run_batch)
    # 16 screening worlds; their vertex has a = b = 0 and the bias at its worst (margin
    # 10 - 1.0 = 9.0 N); the worst is a = 1, b = 0 or a = 0, b = 1 with that bias, 7 - 1.0 =
    # 6.0 N, one flip away from the vertex, and below every screening world.
    assert margins[16] == pytest.approx(9.0)
    assert min(margins[:16]) > 6.0 + 0.1
    assert found.margin == pytest.approx(6.0, abs=1e-9)
    assert found.evaluations <= 40


def test_a_nan_or_infinite_peak_is_a_failed_run():
    cfg = ScenarioConfig()
    for peak in (float("nan"), float("inf"), -float("inf")):
        assert margin_of({"peak_body_force_N": peak}, None, 35.0, cfg) == FAILED_MARGIN
        assert margin_of({"peak_estimated_force_N": peak}, None, None, cfg) == FAILED_MARGIN


def _interior(jobs, runner):
    """Worst (margin 0) inside the band: stiffness scale 1.1 of [0.75, 1.25]."""
    return [
        _Result({"peak_body_force_N": 35.0 - 100.0 * (j.config.human.stiffness_scale - 1.1) ** 2})
        for j in jobs
    ]


def test_the_budget_left_goes_to_uniform_worlds_that_reach_a_worst_inside_the_box():
    # The design, the flips and the model only visit the faces (margin 2.25 at 1.25); the
    # Latin hypercube that spends the rest of the budget comes within a stratum of 1.1.
    sc = _clamping()
    u = load_uncertainty("gen3_realistic", sc.config)
    found = search_scenario(sc, u, None, budget=120, seed=0, run_batch=_interior)
    assert found.evaluations == 120
    assert found.margin < 0.05


def test_a_box_of_one_or_two_variables_is_searched_without_the_optimiser():
    sc = _clamping()
    for keys in (("human.stiffness_scale",), ("human.stiffness_scale", "human.mass_scale")):
        band = {"distribution": "uniform", "low": 0.75, "high": 1.25}
        u = parse_uncertainty({"parameters": {k: band for k in keys}}, sc.config)
        found = search_scenario(sc, u, None, budget=120, seed=0, run_batch=_interior)
        assert found.margin < 0.05 and found.evaluations <= 120
