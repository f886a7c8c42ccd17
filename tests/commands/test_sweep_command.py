"""Tests of ``hrisafe sweep``: exit codes, one-line errors, --json, --resume, the table on disk.

The default runner is swapped for :func:`static_deflection_runner` (a top-level function of this
module, which the sweep's workers import by name): the admittance filter's static deflection
under a constant push, F / K, so every number checked is a hand computation.
"""

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from hrisafe.analysis import sweep
from hrisafe.cli import main

PUSH_N = 12.0  # [N] push force along +y
SCENARIO_YAML = f"""\
name: cli_push
duration: 0.2
push:
  profile: constant
  force: [0.0, {PUSH_N}, 0.0]
"""


def static_deflection_runner(cfg) -> dict:
    """x = F / K on the y axis [m]; fails (ValueError) when the damping is exactly 99 N s/m."""
    k = cfg.admittance.stiffness[1]  # [N/m]
    b = cfg.admittance.damping[1]  # [N s/m]
    if b == 99.0:
        raise ValueError("made-up failure at B=99")
    return {
        "scenario": cfg.name,
        "final_position_error_m": cfg.push.force[1] / k,
        "peak_contact_force_N": cfg.push.force[1],
        "settling_time_s": None,
        "pid": os.getpid(),
    }


@pytest.fixture
def scenario(tmp_path) -> str:
    path = tmp_path / "cli_push.yaml"
    path.write_text(SCENARIO_YAML)
    return str(path)


@pytest.fixture
def cheap_runner(monkeypatch):
    monkeypatch.setattr(sweep, "run_scenario_summary", static_deflection_runner)


def test_json_output_is_the_table(scenario, tmp_path, cheap_runner, capsys):
    out = tmp_path / "out"
    code = main(
        [
            "sweep",
            scenario,
            "--grid",
            "admittance.stiffness=50,150,300,750,3000",
            "--grid",
            "admittance.damping=25,250",
            "--workers",
            "2",
            "--out",
            str(out),
            "--json",
        ]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    # No progress bar with --json: only the plan, before it runs.
    assert captured.err == f"{captured.err.splitlines()[0]}\n"
    assert captured.err.startswith("hrisafe sweep: plan: 10 run(s) (5 x 2 grid point(s) of ")
    assert ", 2 s simulated, on 2 worker(s): about " in captured.err  # 10 points x 0.2 s
    doc = json.loads(captured.out)
    assert (doc["points"], doc["ran"], doc["reused"], doc["failed"]) == (10, 10, 0, 0)
    assert doc["columns"][:2] == ["admittance.stiffness", "admittance.damping"]
    ks = [50, 150, 300, 750, 3000]
    assert [r["admittance.stiffness"] for r in doc["rows"]] == [k for k in ks for _ in range(2)]
    # 12 N / K, by hand: 0.24, 0.08, 0.04, 0.016, 0.004 m.
    expected = [0.24, 0.08, 0.04, 0.016, 0.004]
    assert [r["final_position_error_m"] for r in doc["rows"][::2]] == pytest.approx(expected)
    assert all(r["settling_time_s"] is None for r in doc["rows"])
    assert os.getpid() not in {r["pid"] for r in doc["rows"]}  # ran in worker processes
    with open(doc["paths"]["csv"], newline="") as f:
        cells = list(csv.DictReader(f))
    assert [float(c["final_position_error_m"]) for c in cells] == [
        r["final_position_error_m"] for r in doc["rows"]
    ]
    assert all(c["settling_time_s"] == "" for c in cells)


def test_progress_summary_line_and_resume(scenario, tmp_path, cheap_runner, capsys):
    out = tmp_path / "out"
    args = [
        "sweep",
        scenario,
        "--grid",
        "admittance.stiffness=[100,200,300];[400,400,400]",
        "--set",
        "push.force=[0,8,0]",
        "--workers",
        "2",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "2/2 points" in captured.err and "ETA" in captured.err
    assert captured.out.strip() == (
        f"sweep {scenario}: 2 points (2 run, 0 from the journal, 0 failed) -> {out / 'results.csv'}"
    )
    with open(out / "results.csv", newline="") as f:
        cells = list(csv.DictReader(f))
    # Vector grid value JSON-encoded; y stiffness 200 and 400 N/m under the --set 8 N push.
    assert [json.loads(c["admittance.stiffness"]) for c in cells] == [
        [100, 200, 300],
        [400, 400, 400],
    ]
    assert [float(c["final_position_error_m"]) for c in cells] == pytest.approx([0.04, 0.02])
    assert main([*args[:-2], "--resume", str(out)]) == 0
    captured = capsys.readouterr()
    assert "(0 run, 2 from the journal, 0 failed)" in captured.out
    assert len((out / "rows.jsonl").read_text().splitlines()) == 2
    # Resuming it with another grid would replace its table and scenario.yaml with another
    # sweep's: refused, one line, the folder untouched.
    from _tree import tree_digest

    before = tree_digest(out)
    other = [*args[:2], "--grid", "admittance.stiffness=500", *args[4:-2], "--resume", str(out)]
    assert main(other) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--resume: " in err and "not among this call's 1" in err
    assert tree_digest(out) == before


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ("admittance.stifness=50,150", "unknown config key in admittance 'stifness'"),
        ("admittance.damping=25,-1", "grid point 2 (admittance.damping=-1)"),
        ("admittance.damping=[1,2]", "admittance.damping must have length 3"),
        ("admittance.stiffness=[1,2", "unclosed bracket"),
    ],
)
def test_bad_grid_is_one_line_exit_2_and_nothing_runs(
    scenario, tmp_path, cheap_runner, capsys, grid, message
):
    out = tmp_path / "out"
    code = main(["sweep", scenario, "--grid", grid, "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hrisafe sweep: error: ")
    assert message in lines[0]
    assert not out.exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ([], "at least one --grid"),
        (["--grid", "admittance.damping=25", "--workers", "0"], "workers must be an integer >= 1"),
        (
            ["--grid", "admittance.damping=25", "--set", "admittance.damping=30"],
            "also given by --set",
        ),
    ],
)
def test_bad_options_exit_2(scenario, tmp_path, cheap_runner, capsys, extra, message):
    code = main(["sweep", scenario, *extra, "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 2 and message in captured.err
    assert len(captured.err.strip().splitlines()) == 1


def test_scheduler_without_dask_installed(scenario, tmp_path, cheap_runner, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    code = main(
        [
            "sweep",
            scenario,
            "--grid",
            "admittance.damping=25",
            "--scheduler",
            "tcp://127.0.0.1:8786",
            "--out",
            str(tmp_path / "out"),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert "needs Dask distributed" in err and "pip install 'hrisafe[dask]'" in err


def test_failed_point_exits_1_with_an_error_cell(scenario, tmp_path, cheap_runner, capsys):
    out = tmp_path / "out"
    code = main(
        ["sweep", scenario, "--grid", "admittance.damping=25,99", "--out", str(out), "--json"]
    )
    captured = capsys.readouterr()
    assert code == 1
    doc = json.loads(captured.out)
    assert [r["error"] for r in doc["rows"]] == ["", "ValueError: made-up failure at B=99"]
    assert doc["rows"][0]["final_position_error_m"] == pytest.approx(PUSH_N / 150.0)
    assert "1 point(s) failed" in captured.err


def test_real_cli_sweep_of_a_built_in_scenario(tmp_path):
    """The installed command with the real run_scenario (tiny durations), once it exists."""
    pytest.importorskip("hrisafe.diagrams.simulate")
    from hrisafe.config import builtin_scenarios

    if "static_push" not in builtin_scenarios():
        pytest.skip("built-in scenario static_push not there yet")
    out = tmp_path / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "hrisafe",
            "sweep",
            "static_push",
            "--grid",
            "admittance.stiffness=150,750",
            "--set",
            "duration=0.2",
            "--workers",
            "2",
            "--out",
            str(out),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["failed"] == 0
    assert [r["sim_time_s"] for r in doc["rows"]] == pytest.approx([0.2, 0.2], abs=1e-9)
    assert Path(doc["paths"]["csv"]).is_file()


def test_resume_takes_the_grid_from_the_folder(
    scenario, tmp_path, cheap_runner, capsys, monkeypatch
):
    # After Ctrl-C, `sweep --resume DIR` alone said "a sweep needs at least one --grid": the
    # grid had to be retyped though the folder holds it.
    out = tmp_path / "out"
    grid = ["--grid", "admittance.stiffness=100,200,400", "--set", "push.force=[0,8,0]"]
    assert main(["sweep", scenario, *grid, "--workers", "1", "--out", str(out)]) == 0
    journal = out / "rows.jsonl"
    first = journal.read_text().splitlines()[0]
    journal.write_text(first + "\n")  # as if interrupted after the first point
    capsys.readouterr()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the scenario file is found from any working folder
    assert main(["sweep", "--resume", str(out), "--workers", "1", "--json"]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert (doc["points"], doc["ran"], doc["reused"]) == (3, 2, 1)
    # The plan states what is left to run, not the whole grid.
    plan = next(ln for ln in captured.err.splitlines() if ": plan: " in ln)
    assert "plan: 2 run(s) (3 grid point(s) of " in plan and "1 finished in the journal" in plan
    errors = [row["final_position_error_m"] for row in doc["rows"]]
    assert errors == pytest.approx([8 / 100, 8 / 200, 8 / 400])  # F / K, the --set push kept
    # Another grid or --set with --resume and no --grid is refused, naming what differs.
    assert main(["sweep", "--resume", str(out), "--set", "push.force=[0,9,0]"]) == 2
    assert "drop --set" in capsys.readouterr().err
    assert main(["sweep", "--resume", str(tmp_path)]) == 2  # not a sweep folder
    assert "no rows.jsonl" in capsys.readouterr().err


def test_a_grid_past_the_size_is_refused_before_anything(scenario, tmp_path, capsys):
    # A 10 x 10 x 10 x 10 grid printed nothing for 180 s: refused at once with its size.
    values = ",".join(str(v) for v in range(1, 11))
    keys = ("admittance.stiffness", "admittance.damping", "admittance.mass", "push.force")
    argv = ["sweep", scenario, *[a for k in keys for a in ("--grid", f"{k}={values}")]]
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "10000 runs (10 x 10 x 10 x 10 grid point(s)" in err and "add --force" in err
    assert "about " in err  # 10000 x 0.2 s simulated: the estimate is known
    assert not out.exists()


def test_sigterm_stops_the_workers_and_leaves_nothing_behind(tmp_path):
    # SIGTERM ends a sweep as Ctrl-C does: finished points kept, the fork server's /tmp/pymp-*
    # folder and semaphores released, no worker left behind.
    # A short TMPDIR of its own: the fork server's socket path must fit AF_UNIX's 108 bytes,
    # which a pytest-xdist worker's tmp_path does not.
    scratch = Path(tempfile.mkdtemp(prefix="hrisafe-sigterm-", dir="/tmp"))
    try:
        _sigterm_sweep(tmp_path, scratch)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _sigterm_sweep(tmp_path: Path, scratch: Path) -> None:
    import signal
    import time

    out = tmp_path / "out"
    env = {**os.environ, "TMPDIR": str(scratch), "PYTHONPATH": str(Path(sweep.__file__).parents[2])}
    argv = [sys.executable, "-m", "hrisafe", "sweep", "static_push", "--set", "duration=1",
            "--grid", "admittance.stiffness=" + ",".join(str(50 + k) for k in range(30)),
            "--workers", "1", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120.0
    journal = out / "rows.jsonl"
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.is_file() and journal.read_text().strip():
            break
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    assert any(p.name.startswith("pymp-") for p in scratch.iterdir())  # the pool's folder
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    err = err.decode()
    assert proc.returncode == 143, err
    assert err.rstrip().endswith("hrisafe sweep: terminated (SIGTERM)")
    assert "finished and kept in" in err  # the finished points are kept
    # The fork server and the resource tracker end after the parent: wait for them (a loaded
    # machine takes seconds), then nothing of the sweep may remain.
    settle = time.monotonic() + 30.0
    while time.monotonic() < settle and (
        any(scratch.iterdir()) or _processes_with(f"TMPDIR={scratch}")
    ):
        time.sleep(0.2)
    assert [p.name for p in scratch.iterdir()] == []
    assert "leaked" not in err
    assert not _processes_with(f"TMPDIR={scratch}")


def _processes_with(entry: str) -> list[int]:
    """Processes whose environment holds ``entry`` (Linux /proc)."""
    found = []
    for environ in Path("/proc").glob("[0-9]*/environ"):
        try:
            if entry.encode() in environ.read_bytes().split(b"\0"):
                found.append(int(environ.parent.name))
        except OSError:
            continue
    return found


def test_a_large_grid_says_its_plan_before_checking_its_points(
    scenario, tmp_path, capsys, monkeypatch
):
    # A 1000-point grid printed nothing for 43 s (checking every point) before its first line.
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # the user gives up while the points are checked

    monkeypatch.setattr(sweep, "resolve_points", interrupted)
    grid = "admittance.stiffness=" + ",".join(str(50 + k) for k in range(101))
    assert main(["sweep", scenario, "--grid", grid, "--out", str(tmp_path / "out")]) == 130
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("hrisafe sweep: plan: 101 run(s) (101 grid point(s) of ")
    assert lines[1].startswith("hrisafe sweep: checking the 101 points' configs")
    assert not (tmp_path / "out").exists()
