"""Scenario config: strict loading, overrides, scalar broadcast, bounds, dump/load round trip."""

import numpy as np
import pytest

from hrisafe.config import (
    SHOULDER_POINT,
    ScenarioConfig,
    builtin_scenarios,
    config_from_dict,
    dump_scenario,
    load_scenario,
)
from hrisafe.errors import ConfigError, HrisafeError, ParameterError, UnknownNameError


def test_defaults_are_the_thesis_setup():
    cfg = ScenarioConfig().validate()
    # Thesis section 6: kp_pos 1800, kp_ori 200; Table 7: M = 2; section 6.2.3: B 25, K 150;
    # section 6.2.2: 35 N stop; section 6.2: 3 cm/s from p_home to p_desired.
    assert (cfg.cartesian_pd.kp_position, cfg.cartesian_pd.kp_orientation) == (1800.0, 200.0)
    assert cfg.admittance.mass == [2.0] * 3
    assert (cfg.admittance.damping, cfg.admittance.stiffness) == ([25.0] * 3, [150.0] * 3)
    assert (cfg.safety.stop_threshold, cfg.safety.force_limit) == (35.0, None)
    assert cfg.trajectory.speed == 0.03
    assert cfg.trajectory.start == [0.447, 0.003, 0.431]
    assert cfg.trajectory.goal == [0.447, -0.251, 0.431]


def test_every_builtin_scenario_loads():
    names = builtin_scenarios()
    assert {"move_to_position", "clamping", "collision", "static_push"} <= set(names)
    for name in names:
        assert load_scenario(name).name == name


def test_overrides_broadcast_scalars_and_parse_yaml_values():
    cfg = load_scenario(
        "move_to_position",
        overrides=[
            "admittance.damping=1e3",  # YAML 1.1 reads 1e3 as a string: must become 1000.0
            "admittance.stiffness=[10, 20, 30]",
            "push.profile=impulse",
            "duration=2",
        ],
    )
    assert cfg.admittance.damping == [1000.0] * 3
    assert cfg.admittance.stiffness == [10.0, 20.0, 30.0]
    assert cfg.push.profile == "impulse"
    assert cfg.duration == 2.0


def test_unknown_keys_list_the_valid_ones():
    with pytest.raises(UnknownNameError, match="known: damping, law, mass, stiffness"):
        load_scenario("move_to_position", overrides=["admittance.dampng=3"])
    with pytest.raises(UnknownNameError, match="unknown config key"):
        config_from_dict({"nonsense": 1})
    with pytest.raises(UnknownNameError, match="unknown scenario 'nope'"):
        load_scenario("nope")


@pytest.mark.parametrize(
    "override, error, match",
    [
        ("admittance.damping=[1, 2]", ParameterError, "admittance.damping must have 3 values"),
        ("admittance.mass=0", ParameterError, "admittance.mass must be > 0"),
        ("admittance.stiffness=-1", ParameterError, "admittance.stiffness must be >= 0"),
        ("duration=.nan", ParameterError, "duration must be a finite number"),
        ("trajectory.speed=0.6", ParameterError, "trajectory.speed must be <= 0.5"),
        ("admittance.law=fast", UnknownNameError, "unknown admittance.law 'fast'"),
        ("human.region=nek", UnknownNameError, "unknown body region 'nek'"),
        ("admittance=3", ConfigError, "admittance must be a mapping"),
        ("duration", ConfigError, "--set takes dotted.key=value"),
        ("duration=abc", ConfigError, "bad scenario config: duration: could not convert"),
    ],
)
def test_bad_values_name_the_key_and_bound(override, error, match):
    with pytest.raises(error, match=match):
        load_scenario("move_to_position", overrides=[override])


def test_goal_beyond_reach_is_rejected_with_the_distance():
    goal = np.array(SHOULDER_POINT) + [0.95, 0.0, 0.0]  # 0.95 m from the shoulder > 0.902 m
    with pytest.raises(ParameterError, match=r"0\.950 m from the shoulder; the Gen3 reaches"):
        load_scenario("move_to_position", overrides=[f"trajectory.goal={goal.tolist()}"])


def test_dump_then_load_round_trips(tmp_path):
    cfg = load_scenario("clamping", overrides=["admittance.stiffness=[1, 2, 3]", "seed=7"])
    path = tmp_path / "resolved.yaml"
    path.write_text(dump_scenario(cfg))
    again = load_scenario(path)
    assert again == cfg


def test_config_file_merges_on_top(tmp_path):
    design = tmp_path / "design.yaml"
    design.write_text("admittance:\n  damping: 40\n  stiffness: [500, 600, 700]\n")
    cfg = load_scenario("move_to_position", config_file=design, overrides=["admittance.mass=3"])
    assert cfg.admittance.damping == [40.0] * 3
    assert cfg.admittance.stiffness == [500.0, 600.0, 700.0]
    assert cfg.admittance.mass == [3.0] * 3
    # the section's other keys come from the scenario, not reset to defaults
    assert cfg.admittance.law == load_scenario("move_to_position").admittance.law
    with pytest.raises(ConfigError, match="does not exist"):
        load_scenario("move_to_position", config_file=tmp_path / "missing.yaml")


def test_errors_are_value_errors():
    # Callers that only know the standard library can still catch bad input.
    assert issubclass(HrisafeError, ValueError)


def test_stop_threshold_and_the_limit_it_protects_are_separate_keys(tmp_path):
    cfg = load_scenario("clamping", overrides=["safety.stop_threshold=30", "safety.force_limit=35"])
    assert (cfg.safety.stop_threshold, cfg.safety.force_limit) == (30.0, 35.0)
    # A file from before the split (safety.force_limit meant the threshold) is ambiguous:
    # refused with the new key named, not silently read one way or the other.
    old = tmp_path / "old_design.yaml"
    old.write_text("safety:\n  force_limit: 32.7008\n  stop: true\n")
    with pytest.raises(ConfigError, match="safety.stop_threshold") as err:
        load_scenario("clamping", config_file=old)
    assert "32.7008" in str(err.value) and "rename it" in str(err.value)
    with pytest.raises(ConfigError, match="safety.stop_threshold"):
        load_scenario("clamping", overrides=["safety.force_limit=50"])
    with pytest.raises(ParameterError, match="safety.force_limit must be > 0; got -1"):
        load_scenario("clamping", overrides=["safety.stop_threshold=30", "safety.force_limit=-1"])


def test_region_aliases_select_the_row_in_either_table():
    # simulate clamping --set human.table=iso_ts_15066: neck_front_larynx (the scenario's
    # region, thesis Table 1 row 1.4) is within ISO/TS 15066's one neck row.
    cfg = load_scenario("clamping", overrides=["human.table=iso_ts_15066"])
    assert cfg.human.region == "neck_front_larynx"
    with pytest.raises(UnknownNameError, match="hand_finger -> hand_fingers"):
        load_scenario("clamping", overrides=["human.region=hand"])
