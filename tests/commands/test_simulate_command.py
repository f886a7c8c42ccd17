"""`hrisafe simulate` and `hrisafe scenarios`: outputs, JSON, progress, and bad input (exit 2)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from hrisafe.cli import main
from hrisafe.config import builtin_scenarios, dump_scenario, load_scenario
from hrisafe.diagrams.simulate import SUMMARY_KEYS
from hrisafe.models.gen3 import VELOCITY_LIMITS


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


def test_scenarios_lists_every_builtin(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == builtin_scenarios()
    assert all(len(line.split(maxsplit=1)) == 2 for line in out)  # each has a description


def test_simulate_json_writes_the_run_folder(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["simulate", "static_push", "--set", "duration=0.8", "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert rc == 0
    assert captured.err == f"wrote {out}\n"  # no progress bar with --json, only where it wrote
    summary = json.loads(captured.out)  # exactly one JSON object on stdout
    assert summary.pop("out_dir") == str(out)  # where it wrote, in the JSON too
    assert list(summary)[: len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)
    assert summary["scenario"] == "static_push" and summary["sim_time_s"] == pytest.approx(0.8)
    assert len(summary["max_joint_torque_Nm"]) == 7
    assert summary["contact_type"] in ("none", "transient", "quasi_static")
    files = _files(out)
    for name in (
        "scenario.yaml",
        "log.npz",
        "log.csv",
        "summary.json",
        "positions.png",
        "forces.png",
    ):
        assert name in files
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp left
    umask = os.umask(0)
    os.umask(umask)
    assert (out / "summary.json").stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600
    assert out.stat().st_mode & 0o777 == 0o777 & ~umask
    # The resolved scenario reloads to the same config.
    again = load_scenario(out / "scenario.yaml")
    again.name = "static_push"
    assert dump_scenario(again) == dump_scenario(
        load_scenario("static_push", None, ["duration=0.8"])
    )
    # log.npz and log.csv hold the same signals and samples.
    log = np.load(out / "log.npz")
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time"
    columns = ["time"] + [
        f"{k}[{i}]" for k in log.files if k != "time" for i in range(log[k].shape[1])
    ]
    assert header == columns
    csv = np.loadtxt(out / "log.csv", delimiter=",", skiprows=1)
    assert csv.shape[0] == log["time"].size
    assert np.allclose(csv[:, 0], log["time"])
    assert json.loads((out / "summary.json").read_text()) == summary
    # Joint speeds in the summary are the logged ones, checked against the Gen3's limits.
    v = np.abs(log["robot_state"][:, 7:])
    assert summary["max_joint_speed_rad_s"] == pytest.approx(v.max(axis=0).tolist())
    assert summary["joint_speed_limit_exceeded"] is bool(np.any(v.max(axis=0) > VELOCITY_LIMITS))


def test_the_program_ends_at_once_with_all_its_output_written(tmp_path):
    # `python -m hrisafe simulate` skips the interpreter's teardown: what it printed into a pipe
    # (block-buffered) and every file of the run folder, plots included, must still be there.
    out = tmp_path / "run"
    argv = [sys.executable, "-m", "hrisafe", "simulate", "static_push", "--set", "duration=0.3",
            "--out", str(out), "--json"]  # fmt: skip
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stderr == f"wrote {out}\n"
    summary = json.loads(done.stdout)
    assert summary.pop("out_dir") == str(out)
    assert json.loads((out / "summary.json").read_text()) == summary
    assert {"log.npz", "log.csv", "positions.png", "forces.png"} <= set(_files(out))
    bad = subprocess.run(argv[:3] + ["simulate", "nosuch", "--out", str(tmp_path / "bad")],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert bad.returncode == 2 and bad.stderr.startswith("hrisafe simulate: error:")


def test_progress_bar_on_stderr_for_longer_runs(tmp_path, capsys):
    rc = main(["simulate", "static_push", "--set", "duration=3.0", "--out", str(tmp_path / "r")])
    captured = capsys.readouterr()
    assert rc == 0
    assert "3.00/3.00 s simulated" in captured.err
    assert "realtime factor" in captured.out and "wrote" in captured.out


def test_replay_writes_a_self_contained_html(tmp_path, capsys):
    out = tmp_path / "replay"
    rc = main(
        [
            "simulate",
            "static_push",
            "--set",
            "duration=0.3",
            "--out",
            str(out),
            "--json",
            "--replay",
        ]
    )
    assert rc == 0
    html = (out / "replay.html").read_text()
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:200].lower()
    assert "meshcat" in html.lower() and len(html) > 100_000  # the viewer is inlined


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["nope"], "unknown scenario 'nope'"),
        (["static_push", "--set", "admittance.dampin=3"], "dampin"),
        (["collision", "--set", "human.region=nek"], "nek"),
        (["move_to_position", "--set", "trajectory.goal=[0.4, 0.1]"], "trajectory.goal"),
        (["move_to_position", "--set", "admittance.damping=.nan"], "admittance.damping"),
        (["move_to_position", "--set", "trajectory.goal=[1.5, 0.0, 0.3]"], "0.902"),
        (["move_to_position", "--set", "trajectory.start=[0.0, 0.0, 1.15]"], "not reachable"),
        (["move_to_position", "--set", "duration=abc"], "duration"),
    ],
)
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, args, needle):
    out = tmp_path / "run"
    rc = main(["simulate", *args, "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hrisafe simulate: error:")
    assert needle in lines[0]
    assert captured.out == ""
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_a_folder_that_is_not_a_run_is_refused(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    rc = main(["simulate", "static_push", "--set", "duration=0.2", "--out", str(out)])
    assert rc == 2
    assert _files(out) == ["notes.txt"] and (out / "notes.txt").read_text() == "keep me"


def test_a_diverged_run_exits_1_and_keeps_its_log(tmp_path, capsys):
    # Pressed into the neck along x at K = 13.1 kN/m, B = 25 N s/m: half the coupled loop's
    # lower stable edge (loop_check.predicted_limit); the filter alone is stable (K h^2 << 4 M).
    out = tmp_path / "div"
    sets = [
        "trajectory.goal=[0.555, 0.003, 0.431]",
        "human.position=[0.55, 0.003, 0.431]",
        "admittance.stiffness=13090",
        "admittance.damping=25",
        "safety.stop=false",
        "duration=6",
    ]
    argv = ["simulate", "clamping", *[a for s in sets for a in ("--set", s)]]
    rc = main([*argv, "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert rc == 1
    last = captured.err.strip().splitlines()[-1]
    summary = json.loads(captured.out)
    assert summary["diverged"] and summary["sim_time_s"] < 6.0 and not summary["completed"]
    assert "diverged" in last and summary["divergence"]["signal"] in last  # named
    assert summary["within_force_limit"] is None  # a diverged run is not "within"
    log = np.load(out / "log.npz")
    assert log["time"][-1] <= summary["divergence"]["time_s"] + 1e-9
    assert np.all(np.isfinite(log["admittance_position"]))
    verdict = json.loads((out / "assessment.json").read_text())
    assert verdict["verdict"] == "FAIL" and "diverged" in verdict["reason"]


def test_config_file_and_default_out_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    design = tmp_path / "design.yaml"
    design.write_text("admittance:\n  stiffness: 300.0\n  damping: [30.0, 40.0, 50.0]\n")
    rc = main(
        [
            "simulate",
            "static_push",
            "--config",
            str(design),
            "--set",
            "duration=0.2",
            "--set",
            "admittance.damping=[31.0, 41.0, 51.0]",
            "--json",
        ]
    )
    assert rc == 0
    (run,) = list((tmp_path / "runs" / "simulate").iterdir())  # default: a new folder
    assert run.name.startswith("static_push-") and run.name.endswith("Z")
    cfg = load_scenario(run / "scenario.yaml")
    assert cfg.admittance.stiffness == [300.0, 300.0, 300.0]  # scalar broadcast from the file
    assert cfg.admittance.damping == [31.0, 41.0, 51.0]  # --set wins over --config


def test_clamping_runs_against_the_iso_table_by_the_same_region_name(tmp_path, capsys):
    # The scenario names Table 1's neck_front_larynx; in ISO/TS 15066 that is the one neck row:
    # Table A.2 150 N quasi-static, Table A.3 50 N/mm.
    out = tmp_path / "run"
    argv = ["simulate", "clamping", "--set", "human.table=iso_ts_15066", "--set", "duration=0.6"]
    # ISO/TS 15066 permits no transient contact with the neck: no task speed is permissible.
    assert main([*argv, "--out", str(out), "--json"]) == 1
    captured = capsys.readouterr()
    assert "Annex A speed limit" in captured.err.strip().splitlines()[-1]
    summary = json.loads(captured.out)
    assert (summary["body_region"], summary["body_region_table"]) == ("neck", "iso_ts_15066")
    assert summary["force_limit_N"] == 150.0 and summary["stop_threshold_N"] == 35.0
    assert summary["force_limit_source"] == "quasi-static limit of neck (iso_ts_15066)"
    assert load_scenario(out / "scenario.yaml").human.region == "neck_front_larynx"


def test_a_scheduled_run_names_every_region_it_switched_between():
    from hrisafe.commands.simulate import _region_text

    scheduled = {
        "body_region": "chest",
        "body_region_table": "iso_ts_15066",
        "schedule_regions": ["chest", "hand_fingers", "lower_arm_wrist"],
    }
    assert _region_text(scheduled) == (
        "chest (iso_ts_15066); gains scheduled over chest, hand_fingers, lower_arm_wrist"
    )
    assert _region_text({"body_region": "neck", "body_region_table": "t"}) == "neck (t)"
