"""Fault lists: the built-in single_faults and the loader's errors.

Truths: a scale factor multiplies the config's own value; a fault begins when the run starts
or when the planned path meets the face, which a simulated run's first touch confirms; every bad
entry is refused with its file, entry and key named.
"""

import tomllib
from fnmatch import fnmatch
from pathlib import Path

import numpy as np
import pytest
import yaml

from hrisafe.analysis.single_faults import (
    DEFAULT_FAULT_LIST,
    LAYERS,
    builtin_fault_lists,
    fault_list_dir,
    load_fault_list,
    parse_fault_list,
    path_arrival,
)
from hrisafe.analysis.uncertainty import builtin_uncertainty_sets, load_uncertainty
from hrisafe.config import ScenarioConfig, load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.errors import ConfigError, HrisafeError, ParameterError, UnknownNameError

ROOT = Path(__file__).resolve().parents[2]


def test_the_builtin_list_loads_and_is_package_data():
    faults = load_fault_list(DEFAULT_FAULT_LIST)
    names = faults.names()
    assert len(names) == len(set(names)) >= 8
    assert {"stop_disabled", "estimate_zero", "estimate_frozen", "missed_cycles_20"} <= set(names)
    assert "force_cap_disabled" in names
    for fault in faults.faults:
        assert set(fault.disables) <= set(LAYERS) and fault.description
    assert DEFAULT_FAULT_LIST in builtin_fault_lists()
    assert DEFAULT_FAULT_LIST not in builtin_uncertainty_sets()  # not an uncertainty set
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["hrisafe"]
    rel = (fault_list_dir() / f"{DEFAULT_FAULT_LIST}.yaml").relative_to(ROOT / "hrisafe")
    assert any(fnmatch(str(rel), g) for g in globs)


def test_an_uncertainty_set_is_not_a_fault_list():
    with pytest.raises(UnknownNameError) as err:
        load_fault_list("gen3_realistic")
    assert err.value.known == builtin_fault_lists()
    with pytest.raises(UnknownNameError) as err:
        load_uncertainty(DEFAULT_FAULT_LIST)
    assert err.value.known == builtin_uncertainty_sets()


def test_values_scales_and_start_times_apply_to_the_given_config():
    cfg = load_scenario("clamping", overrides=["admittance.stiffness=[100, 200, 300]"])
    faults = {f.name: f for f in load_fault_list(DEFAULT_FAULT_LIST).faults}
    off = faults["stop_disabled"].apply(cfg)
    assert off.safety.stop is False and cfg.safety.stop is True
    assert off.faults == cfg.faults  # no injected fault: nothing else changes
    frozen = faults["estimate_frozen"].apply(cfg)
    assert frozen.faults.start_time == 0.0  # run: before any contact
    stiff = faults["stiffness_x2"].apply(cfg)
    np.testing.assert_array_equal(stiff.admittance.stiffness, [200.0, 400.0, 600.0])
    soft = faults["mass_half"].apply(cfg)
    np.testing.assert_array_equal(soft.admittance.mass, np.multiply(cfg.admittance.mass, 0.5))
    burst = faults["missed_cycles_20"].apply(cfg)
    assert burst.faults.missed_cycles == 20
    assert burst.faults.start_time == pytest.approx(
        cfg.trajectory.start_time + path_arrival(cfg), abs=1e-12
    )


def test_the_planned_arrival_is_when_the_tool_touches():
    """The path's arrival at the face against Drake's contact: with the tracking law (the
    reference is the line in free motion) the tool touches just after the planned arrival, by
    the PD's own tracking lag (under 1 mm at 3 cm/s: 30 ms); the thesis law's lag (B v / K =
    5 mm with the thesis's gains) makes the touch later still, so a fault begun then is begun
    before the contact."""
    overrides = [
        "duration=1.3",
        "human.position=[0.447, -0.05, 0.431]",
        "trajectory.start_time=0.1",
        "log_period=0.001",
        "admittance.law=tracking",
    ]
    cfg = load_scenario("clamping", overrides=overrides)
    run = run_scenario(cfg)
    touched = np.linalg.norm(run.log["body_force"], axis=1) > 1e-3
    assert touched.any()
    first = run.log["time"][np.argmax(touched)]
    arrival = cfg.trajectory.start_time + path_arrival(cfg)
    assert arrival < first < arrival + 0.03


def _entry(**changes):
    entry = {"name": "x", "description": "a fault", "set": {"safety.stop": False}}
    entry.update(changes)
    return {k: v for k, v in entry.items() if v is not None}


@pytest.mark.parametrize(
    ("data", "error", "match"),
    [
        ({"faults": [_entry()], "extra": 1}, UnknownNameError, "extra"),
        ({"faults": []}, ConfigError, "list of entries"),
        ({"faults": [_entry(disables=["stop"], colour="red")]}, UnknownNameError, "colour"),
        ({"faults": [_entry(disables=["brakes"])]}, UnknownNameError, "brakes.*force_cap"),
        ({"faults": [_entry(disables="stop")]}, ConfigError, "disables must be a list"),
        ({"faults": [_entry(disables=[], set=None)]}, ConfigError, "'set' or 'scale'"),
        ({"faults": [_entry(disables=[]), _entry(disables=[])]}, ConfigError, "used twice"),
        ({"faults": [_entry(disables=[], start="later")]}, UnknownNameError, "contact"),
        ({"faults": [_entry(disables=[], name="a b")]}, ConfigError, "must be a word"),
        ({"faults": [_entry(disables=[], description="")]}, ConfigError, "description"),
        (
            {"faults": [_entry(disables=[], set={"faults.start_time": 1.0})]},
            ConfigError,
            "set by the campaign",
        ),
        (
            {"faults": [_entry(disables=[], set=None, scale={"admittance.mass": -1})]},
            ParameterError,
            r"scale\.admittance\.mass must be > 0",
        ),
        (
            {"faults": [_entry(disables=[], set=None, scale={"admittance.law": 2})]},
            ConfigError,
            "not a number a fault can scale",
        ),
        (
            {"faults": [_entry(disables=[], set={"faults.lost_joint": 9})]},
            ParameterError,
            r"fault 'x'.*faults\.lost_joint must be an integer in 1\.\.7; got 9",
        ),
        (
            {"faults": [_entry(disables=[], set={"safety.stopp": False})]},
            UnknownNameError,
            r"fault 'x'.*stopp",
        ),
    ],
)
def test_bad_entries_are_refused_naming_what_is_wrong(data, error, match):
    with pytest.raises(error, match=match):
        parse_fault_list(data, ScenarioConfig())


def test_a_file_error_names_the_file(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump({"faults": [_entry(disables=["nothing"])]}))
    with pytest.raises(HrisafeError, match=f"{path}.*nothing"):
        load_fault_list(path)
    path.write_text(yaml.safe_dump({"faults": [_entry(disables=["stop"])]}))
    assert load_fault_list(path).names() == ["x"]
