"""The schedule's campaign runs: each designed region's clamping and collision with the whole
schedule behind a camera that sees that region; they round-trip through their YAML files, and a
camera that names the forearm while the front of the neck is clamped (the thesis's Table 1: 35 N
against the forearm's 160 N) lets the force pass the neck's limit: the loop runs the forearm's
stop threshold."""

import dataclasses as dc

import numpy as np
import pytest

from hrisafe.diagrams.simulate import run_scenario
from hrisafe.models.body_regions import load_region
from hrisafe.optimization.schedule import schedule as sc
from hrisafe.optimization.schedule import schedule_runs as sr
from hrisafe.optimization.schedule.schedule_io import schedule_record

TABLE = "thesis_table_1"


@pytest.fixture(scope="module")
def scheduled():
    schedule = sc.design_schedule(["neck_front_larynx", "lower_arm_wrist", "face"], TABLE)
    record = schedule_record(schedule)
    return schedule, record, sr.scheduled_configs(schedule, record)


def test_configs_see_their_region_through_the_schedule(scheduled, tmp_path):
    schedule, record, configs = scheduled
    # The face has no design (the tool sphere's pressure breaks Table 1's 20 N/cm^2 at once).
    assert schedule.entry("face").action == sc.PROTECTIVE_STOP
    assert set(configs) == {"neck_front_larynx", "lower_arm_wrist"}
    for region, by_name in configs.items():
        own = schedule.entry(region).design
        for cfg in by_name.values():
            assert cfg.human.region == region and cfg.perception.enabled
            assert [n.region for n in cfg.perception.nearest] == [region]
            assert set(cfg.schedule.regions) == {"neck_front_larynx", "lower_arm_wrist", "face"}
            assert cfg.schedule.regions["face"].action == "protective_stop"
            assert cfg.schedule.regions[region].stop_threshold == own.stop_threshold
            assert cfg.safety.stop_threshold == own.stop_threshold
    sr.write_scheduled_configs(tmp_path, configs)
    runs = sr.load_scheduled_runs(tmp_path, record)
    assert {(r.region, r.scenario) for r in runs} == {
        (r, s) for r in configs for s in ("clamping", "collision")
    }
    for r in runs:
        assert r.config == configs[r.region][r.scenario]
        limit = load_region(r.region, TABLE)
        assert r.limit == (
            limit.quasi_static_force if r.scenario == "clamping" else limit.transient_force
        )


def test_misclassified_neck_is_clamped_past_its_limit(scheduled):
    schedule, _, configs = scheduled
    cfg = configs["neck_front_larynx"]["clamping"]
    neck = load_region("neck_front_larynx", TABLE).quasi_static_force  # 35 N, Table 1 row 1.4
    forearm = schedule.entry("lower_arm_wrist").design.stop_threshold  # below its 160 N
    assert forearm > neck
    # Every frame names another region; with the face left out that is the forearm, so the
    # report is a certain forearm and the loop runs its threshold against the neck.
    others = {k: v for k, v in cfg.schedule.regions.items() if k != "face"}
    wrong = dc.replace(
        cfg,
        duration=5.0,
        perception=dc.replace(cfg.perception, misclassification_rate=1.0),
        schedule=dc.replace(cfg.schedule, regions=others),
    ).validate()
    # The neck's design caps the PD's force (its force_cap layer, kept in the config): the
    # misclassification's stiff forearm gains press at most the cap plus the 2 N push.
    cap = cfg.cartesian_pd.force_cap
    assert cap is not None and cap + 2.0 <= neck
    capped = run_scenario(wrong).summary["peak_body_force_N"]
    assert capped <= cap + 2.0 + 1.0 and capped <= neck
    # Without the cap, the neck is clamped past its limit.
    wrong = dc.replace(wrong, cartesian_pd=dc.replace(wrong.cartesian_pd, force_cap=None))
    run = run_scenario(wrong.validate())
    peak = run.summary["peak_body_force_N"]
    assert run.summary["gains_at_peak_body_force"]["gain_set_region"] == "lower_arm_wrist"
    assert peak > neck + 5.0  # well past the neck's limit
    t = run.log["time"]
    first = t[np.argmax(run.log["perceived_region"][:, 0] >= 0)]
    assert np.all(np.isclose(run.log["scheduled_gains"][t > first + 0.01, 2], forearm))


def test_no_scheduled_runs_is_an_error(tmp_path):
    from hrisafe.errors import ConfigError

    record = {"regions": [{"region": "face", "design_dir": None}]}
    with pytest.raises(ConfigError, match="no scheduled scenarios"):
        sr.load_scheduled_runs(tmp_path, record)
