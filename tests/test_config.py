"""Scenario config: strict loading, overrides, scalar broadcast, bounds, dump/load round trip."""

import typing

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
        ("admittance.damping=[1, 2]", ParameterError, "admittance.damping must have length 3"),
        ("admittance.mass=0", ParameterError, "admittance.mass must be > 0"),
        ("admittance.stiffness=-1", ParameterError, "admittance.stiffness must be >= 0"),
        ("duration=.nan", ParameterError, r"duration \[s\] must be finite"),
        ("trajectory.speed=0.6", ParameterError, r"trajectory.speed \[m/s\].* must be <= 0.5"),
        ("admittance.law=fast", UnknownNameError, "unknown admittance.law 'fast'"),
        ("human.region=nek", UnknownNameError, "unknown body region 'nek'"),
        ("admittance=3", ConfigError, "admittance must be a mapping"),
        ("duration", ConfigError, "--set takes dotted.key=value"),
        ("duration=abc", ConfigError, "^--set duration=abc: duration must be a number; got 'abc'"),
        ("seed=1.5", ConfigError, "seed must be an integer; got 1.5"),
        ("safety.stop=maybe", ConfigError, "safety.stop must be true or false; got 'maybe'"),
        ("admittance.damping=nan,1,2", ConfigError, "admittance.damping must be a list of 3"),
        ("actuator.joint_damping=-1", ParameterError, "actuator.joint_damping must be >= 0"),
        ("plant.time_step=0", ParameterError, r"plant.time_step \[s\] must be > 0"),
        ("controller.period=0", ParameterError, r"controller.period \[s\] must be > 0; got 0"),
        (
            "controller.period=0.02",
            ParameterError,
            r"controller.period \[s\] must be <= 0.01; got 0.02",
        ),
        ("plant.discrete_contact_approximation=tamsi", UnknownNameError, "known: lagged, sap"),
        (
            "joint_admittance.joint=9",
            ParameterError,
            "joint_admittance.joint must be an integer in 1..7",
        ),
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


def test_layers_stack_like_drake_defaults(tmp_path):
    # Each layer is read with yaml_load_typed(defaults=<stack so far>): a section a layer names
    # keeps the keys it does not name, and a list is replaced whole.
    from hrisafe.config import apply_layer, override_layer, text_layer

    base = load_scenario("clamping")
    layer = text_layer("admittance:\n  damping: 40\nplant:\n  time_step: 0.0005\n")
    cfg = apply_layer(base, layer)
    assert cfg.admittance.damping == [40.0] * 3
    assert cfg.admittance.stiffness == base.admittance.stiffness
    assert cfg.plant.time_step == 0.0005
    assert cfg.plant.contact_model == base.plant.contact_model
    assert base.admittance.damping != [40.0] * 3  # the defaults object is not mutated
    # --set is the same kind of layer: the nested one-key mapping.
    assert override_layer("human.region=neck").data == {"human": {"region": "neck"}}
    assert apply_layer(cfg, override_layer("seed=4")).seed == 4


def test_yaml_errors_name_the_line_and_column(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("duration: 3\nadmittance:\n  damping: [1, 2\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml:4:1: YAML syntax error"):
        load_scenario(bad)
    typed = tmp_path / "typed.yaml"
    typed.write_text("duration: 3\nadmittance:\n  law: thesis\n  damping: fast\n")
    with pytest.raises(ConfigError, match=r"typed\.yaml:4:12: admittance\.damping must be a list"):
        load_scenario(typed)
    bound = tmp_path / "bound.yaml"  # a bound broken after merging names the line that set it
    bound.write_text("safety:\n  stop_threshold: -3\n")
    with pytest.raises(
        ParameterError, match=r"bound\.yaml:2:19: safety\.stop_threshold must be > 0"
    ):
        load_scenario("clamping", config_file=bound)
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="must hold a mapping of config keys; got a list"):
        load_scenario(listed)


def test_plant_section_reaches_drake():
    # The plant config is part of the scenario: the station's MultibodyPlant gets its time step.
    from pydrake.multibody.plant import MultibodyPlant

    from hrisafe.diagrams.station import build_station

    cfg = load_scenario("static_push", overrides=["plant.time_step=0.0005", "duration=0.01"])
    station = build_station(cfg)
    plants = [s for s in station.diagram.GetSystems() if isinstance(s, MultibodyPlant)]
    assert [p.time_step() for p in plants] == [0.0005]
    # The controllers keep their own period (controller.period, default 1 ms).
    controller = station.systems["controller"]
    assert controller.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 1e-3
    mbp = cfg.plant.multibody_plant_config()
    assert (mbp.contact_model, mbp.discrete_contact_approximation) == ("point", "lagged")


def _leaf_fields(schema, prefix=""):
    import dataclasses as dc
    import typing

    for key, hint in typing.get_type_hints(schema).items():
        if dc.is_dataclass(hint):
            yield from _leaf_fields(hint, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", hint


LEAVES = list(_leaf_fields(ScenarioConfig))
NUMERIC = [k for k, h in LEAVES if h in (float, float | None, list[float])]


def test_the_schema_has_the_keys_the_scenarios_use():
    assert len(LEAVES) >= 50 and len(NUMERIC) >= 35
    assert {"plant.time_step", "admittance.damping", "actuator.joint_damping"} <= set(NUMERIC)


@pytest.mark.parametrize("key", [k for k, _ in LEAVES])
def test_every_key_rejects_a_mapping_naming_the_key(key):
    with pytest.raises(HrisafeError) as err:
        load_scenario("static_push", overrides=[f"{key}={{a: 1}}"])
    # A mapping is what a map key (schedule.regions) takes: its entry a is what is wrong.
    inner = f"{key}.a" if dict in (typing.get_origin(dict(LEAVES)[key]),) else key
    assert f": {inner} must be" in str(err.value)


@pytest.mark.parametrize("key", NUMERIC)
def test_every_numeric_key_rejects_nan_naming_the_key(key):
    with pytest.raises(ParameterError) as err:
        load_scenario("static_push", overrides=[f"{key}=.nan"])
    assert str(err.value).startswith(f"--set {key}=.nan: {key}")
    assert "finite" in str(err.value)


def test_stop_threshold_and_the_limit_it_protects_are_separate_keys(tmp_path):
    cfg = load_scenario("clamping", overrides=["safety.stop_threshold=30", "safety.force_limit=35"])
    assert (cfg.safety.stop_threshold, cfg.safety.force_limit) == (30.0, 35.0)
    # A file giving safety.force_limit alone may mean the threshold by it: ambiguous, so it is
    # refused with the threshold's key named, not silently read one way or the other.
    old = tmp_path / "old_design.yaml"
    old.write_text("safety:\n  force_limit: 32.7008\n  stop: true\n")
    with pytest.raises(ConfigError, match="safety.stop_threshold") as err:
        load_scenario("clamping", config_file=old)
    assert "32.7008" in str(err.value) and "rename it" in str(err.value)
    assert "old_design.yaml" in str(err.value)
    with pytest.raises(ConfigError, match="safety.stop_threshold"):
        load_scenario("clamping", overrides=["safety.force_limit=50"])
    with pytest.raises(ParameterError, match="safety.force_limit must be > 0"):
        load_scenario("clamping", overrides=["safety.stop_threshold=30", "safety.force_limit=-1"])


def test_region_aliases_select_the_row_in_either_table():
    # simulate clamping --set human.table=iso_ts_15066: neck_front_larynx (the scenario's
    # region, thesis Table 1 row 1.4) is within ISO/TS 15066's one neck row.
    cfg = load_scenario("clamping", overrides=["human.table=iso_ts_15066"])
    assert cfg.human.region == "neck_front_larynx"
    with pytest.raises(UnknownNameError, match="hand_finger -> hand_fingers"):
        load_scenario("clamping", overrides=["human.region=hand"])


def test_schema_check_handles_sections_a_new_engineer_may_add():
    # Lists of any length, lists of sections and optional sections are checked by the same walk.
    import dataclasses as dc

    from hrisafe.config.schema import checked_mapping

    @dc.dataclass
    class Person:
        mass: float = 70.0  # [kg]

    @dc.dataclass
    class World:
        people: list[Person] = dc.field(default_factory=list)
        offsets: list[float] = dc.field(default_factory=list)  # [m], any length
        seed: int | None = None

    ok = checked_mapping(World, {"people": [{"mass": "8e1"}], "offsets": [1, 2]}, "world.")
    assert ok == {"people": [{"mass": 80.0}], "offsets": [1.0, 2.0]}
    with pytest.raises(ConfigError, match=r"world\.people\[0\]\.mass must be a number"):
        checked_mapping(World, {"people": [{"mass": "heavy"}]}, "world.")
    with pytest.raises(ConfigError, match=r"world\.offsets must be a list; got 3"):
        checked_mapping(World, {"offsets": 3}, "world.")
    with pytest.raises(ConfigError, match=r"world\.seed must be an integer; got 'x'"):
        checked_mapping(World, {"seed": "x"}, "world.")


def test_schedule_regions_replace_whole_and_are_checked(tmp_path):
    """A --config schedule replaces the scenario's regions (two schedules never mix); the
    perception's regions must be scheduled; the fallback must have gains; one law for all."""
    from hrisafe.config import load_scenario

    gains = "{admittance: {mass: 2, damping: 100, stiffness: 1000}, stop_threshold: 100}"
    other = tmp_path / "s.yaml"
    other.write_text(
        "schedule:\n  fallback: chest\n  regions:\n"
        f"    chest: {gains}\n    hand_fingers: {gains}\n    lower_arm_wrist: {gains}\n"
        "    face: {action: protective_stop}\n"
    )
    cfg = load_scenario("region_switch", config_file=other)
    assert sorted(cfg.schedule.regions) == ["chest", "face", "hand_fingers", "lower_arm_wrist"]
    assert cfg.schedule.regions["chest"].stop_threshold == 100.0
    missing = tmp_path / "m.yaml"
    missing.write_text(f"schedule:\n  fallback: chest\n  regions:\n    chest: {gains}\n")
    with pytest.raises(HrisafeError, match="not in the schedule"):
        load_scenario("region_switch", config_file=missing)
    with pytest.raises(HrisafeError, match="fallback"):
        load_scenario("region_switch", overrides=["schedule.fallback=face"])
    mixed = tmp_path / "mixed.yaml"
    tracking = gains.replace("stiffness: 1000", "stiffness: 1000, law: tracking")
    mixed.write_text(
        "schedule:\n  fallback: chest\n  regions:\n"
        f"    chest: {gains}\n    hand_fingers: {tracking}\n    lower_arm_wrist: {gains}\n"
    )
    with pytest.raises(
        ConfigError,
        match=r"schedule\.regions: .*law must be the same.*"
        "hand_fingers: tracking",
    ):
        load_scenario("region_switch", config_file=mixed)


def test_the_torque_signals_noise_and_bias_have_one_place(tmp_path):
    """estimator.noise_std / estimator.bias duplicated sensing.*: the sensing section is the
    one place; an old file is refused with the new key named and where it was written."""
    cfg = load_scenario(
        "static_push", overrides=["sensing.torque_noise_std=0.05", "sensing.torque_bias=0.1"]
    )
    assert cfg.sensing.torque_noise_std == [0.05] * 7 and cfg.sensing.torque_bias == [0.1] * 7
    assert not hasattr(cfg.estimator, "noise_std") and not hasattr(cfg.estimator, "bias")
    old = tmp_path / "old.yaml"
    old.write_text("estimator:\n  gain: 200.0\n  noise_std: 0.05\n")
    with pytest.raises(ConfigError, match="estimator.noise_std is now sensing.torque_noise_std"):
        load_scenario("static_push", config_file=old)
    with pytest.raises(ConfigError, match="estimator.bias is now sensing.torque_bias"):
        load_scenario("static_push", overrides=["estimator.bias=[0.1, 0, 0, 0, 0, 0, 0]"])
