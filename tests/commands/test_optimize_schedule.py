"""``hrisafe optimize --schedule``: schedule.json and schedule.yaml with per-region gains, a
design folder per designed region, the switching certificate and the verdict; export of the
schedule; flags that do not fit exit 2 with nothing written."""

import json

import pytest
from pydrake.common.yaml import yaml_load

from hrisafe.cli import main


@pytest.fixture(scope="module")
def schedule_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("schedule") / "s"
    code = main(
        ["optimize", "--schedule", "--regions", "hand_fingers,chest,neck", "--out", str(out)]
    )
    assert code == 0
    return out


def test_schedule_folder(schedule_folder):
    record = json.loads((schedule_folder / "schedule.json").read_text())
    assert [e["region"] for e in record["regions"]] == ["hand_fingers", "chest", "neck"]
    neck = record["regions"][2]
    assert neck["action"] == "protective_stop" and "no transient contact" in neck["reason"]
    for e in record["regions"][:2]:
        design = json.loads((schedule_folder / e["design_dir"] / "design.json").read_text())
        assert design["gains"] == e["gains"]
        assert e["stop_threshold_N"] < e["force_limits_N"]["clamping"]
    assert record["switching"]["kind"] in ("arbitrary", "dwell_time")
    assert record["assessment"]["verdict"] == "PASS"
    runtime = yaml_load(filename=str(schedule_folder / "schedule.yaml"))["schedule"]
    assert runtime["fallback"] == record["conservative"]["region"]
    assert runtime["regions"]["neck"] == {"action": "protective_stop"}
    assert runtime["regions"]["chest"]["stop_threshold"] == record["regions"][1]["stop_threshold_N"]


def test_export_schedule(schedule_folder, capsys):
    assert main(["export", str(schedule_folder), "--format", "json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert set(plain["regions"]) == {"hand_fingers", "chest", "neck"}
    assert main(["export", str(schedule_folder)]) == 0
    text = capsys.readouterr().out
    fallback = plain["fallback"]
    params = yaml_load(data=text)["admittance_controller"]["ros__parameters"]["admittance"]
    k = plain["regions"][fallback]["stiffness_N_per_m"]
    assert params["stiffness"][:3] == k
    assert f"fallback region {fallback!r}" in text


@pytest.mark.parametrize(
    "argv",
    [
        ["optimize", "--regions", "chest"],
        ["optimize", "--all"],
        ["optimize", "--schedule", "--region", "chest"],
        ["optimize", "--schedule", "--regions", "chest", "--all"],
        ["optimize", "--schedule", "--regions", "nose"],
        ["optimize", "--schedule", "--regions", ","],
    ],
)
def test_bad_schedule_flags(argv, tmp_path, capsys):
    out = tmp_path / "never"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error" in err[0]
    assert not out.exists()
