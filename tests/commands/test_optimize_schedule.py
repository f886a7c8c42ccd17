"""``hrisafe optimize --schedule``: schedule.json and schedule.yaml with per-region gains, a
design folder per designed region, the switching certificate and the verdict; export of the
schedule; flags that do not fit exit 2 with nothing written."""

import json
import re

import pypdf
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
    assert main(["export", str(schedule_folder), "--format", "json", "--out", "-"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert set(plain["regions"]) == {"hand_fingers", "chest", "neck"}
    assert main(["export", str(schedule_folder), "--out", "-"]) == 0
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


def test_report_of_a_schedule(schedule_folder, tmp_path, capsys):
    out = tmp_path / "schedule.pdf"
    assert main(["report", "--design", str(schedule_folder), "--out", str(out)]) == 0
    record = json.loads((schedule_folder / "schedule.json").read_text())
    printed = capsys.readouterr().out
    assert out.is_file() and out.read_bytes().startswith(b"%PDF")
    assert f"verdict {record['assessment']['verdict']}" in printed  # the one verdict
    # The page leads with that verdict and says what it rests on: the regions' designs on the
    # reduced model, no Drake run (optimize --schedule simulates nothing; verify does).
    first = " ".join(pypdf.PdfReader(out).pages[0].extract_text().split())
    assert re.findall(r"Overall verdict: (PASS|FAIL)", first) == [record["assessment"]["verdict"]]
    assert "nothing here was simulated in Drake" in first
    assert not any((schedule_folder / e["design_dir"] / "runs").exists()
                   for e in record["regions"] if e.get("design_dir"))  # fmt: skip


def test_a_campaign_of_something_else_fails_the_schedule(schedule_folder, demo_folder, tmp_path,
                                                         capsys):  # fmt: skip
    # The demo's campaign ran a design, not this schedule: campaign.json's design_yaml_sha256 is
    # that design.yaml's, not this schedule.yaml's, so the schedule's report cannot pass on it.
    out = tmp_path / "paired.pdf"
    campaign = demo_folder / "campaign"
    assert main(["report", "--design", str(schedule_folder), "--campaign", str(campaign),
                 "--out", str(out)]) == 1  # fmt: skip
    stdout, stderr = capsys.readouterr()
    assert stdout.endswith("verdict FAIL\n") and out.is_file()
    assert "campaign: ran this design (the sha256 of the design.yaml or schedule.yaml" in stderr


@pytest.mark.slow
def test_campaign_of_a_schedule_finds_the_misclassified_neck(tmp_path, capsys):
    """Thesis Table 1: the front of the neck (35 N) beside the forearm (160 N). A camera naming
    a wrong region on every frame (the uncertainty set's one corner) makes the neck's clamping
    run on the forearm's threshold: the campaign reports the violation and FAILs."""
    folder = tmp_path / "s"
    argv = ["optimize", "--schedule", "--table", "thesis_table_1"]
    assert (
        main([*argv, "--regions", "neck_front_larynx,lower_arm_wrist", "--out", str(folder)]) == 0
    )
    capsys.readouterr()  # optimize's table
    bad_camera = tmp_path / "camera.yaml"
    bad_camera.write_text(
        "name: bad_camera\nparameters:\n  perception.misclassification_rate:\n"
        "    distribution: uniform\n    low: 0.0\n    high: 1.0\n    source: test\n"
    )
    out = tmp_path / "c"
    code = main(
        [
            "verify",
            str(folder),
            "--uncertainty",
            str(bad_camera),
            "--samples",
            "0",
            "--workers",
            "1",
            "--out",
            str(out),
            "--json",
        ]
    )
    campaign = json.loads(capsys.readouterr().out)
    assert code == 1 and campaign["verdict"] == "FAIL"
    worst = campaign["corner_violations"]
    assert any(v["scenario"] == "neck_front_larynx-clamping" for v in worst)
    nominal = campaign["scenarios"]["neck_front_larynx-clamping"]
    assert nominal["runs"] == 2
