"""Bad input on every command: exit code 2, one line on stderr naming the key or flag, no
traceback, nothing changed on disk, and nothing built or simulated.

The CLI runs in this process (``hrisafe.cli.main``), in a working folder holding the kinds of
thing a user gets wrong: a file where a folder is expected, a folder that is not empty, YAML
that does not parse or is not a mapping. Its tree is hashed before and after every call.
"""

import pytest
from _tree import tree_digest

from hrisafe.cli import COMMANDS, main

FAST = ["--set", "duration=0.2"]
GRID = ["--grid", "admittance.stiffness=100,200"]

# (argv, a word the one stderr line must contain: the key or flag at fault)
CASES = [
    # simulate: scenario, --set, --config, --out
    (["simulate", "nope"], "scenario 'nope'"),
    (["simulate"], "scenario"),
    (["simulate", "static_push", "--bogus"], "--bogus"),
    (["simulate", "static_push", "--set", "duration=fast"], "duration"),
    (["simulate", "static_push", "--set", "duration=.nan"], "duration"),
    (["simulate", "static_push", "--set", "duration=.inf"], "duration"),
    (["simulate", "static_push", "--set", "duration=-1"], "duration"),
    (["simulate", "clamping", "--set", "faults.missed_cycles=1000000000"], "in 0..1000"),
    (["simulate", "static_push", "--set", "duration=0"], "duration"),
    (["simulate", "static_push", "--set", "duration=1e9"], "--force"),
    (["simulate", "static_push", "--set", "duration="], "duration"),
    (["simulate", "static_push", "--set", "seed=1.5"], "seed"),
    (["simulate", "static_push", "--set", "seed=-1"], "seed"),
    (["simulate", "static_push", "--set", "safety.stop=maybe"], "safety.stop"),
    (["simulate", "static_push", "--set", "admittance.damping=nan,1,2"], "admittance.damping"),
    (["simulate", "static_push", "--set", "admittance.damping=[1, 2]"], "admittance.damping"),
    (["simulate", "static_push", "--set", "admittance.damping=[1, 2"], "admittance.damping"),
    (["simulate", "static_push", "--set", "admittance.mass=0"], "admittance.mass"),
    (["simulate", "static_push", "--set", "admittance.law=fast"], "admittance.law"),
    (["simulate", "static_push", "--set", "admittance.dampng=3"], "dampng"),
    (["simulate", "static_push", "--set", "actuator.joint_damping=-1"], "actuator.joint_damping"),
    (["simulate", "static_push", "--set", "human.region=nek"], "human.region"),
    (["simulate", "static_push", "--set", "human.table=nope"], "human.table"),
    (["simulate", "static_push", "--set", "nonsense=1"], "nonsense"),
    (["simulate", "static_push", "--set", "duration"], "--set"),
    (["simulate", "static_push", "--set", "plant.time_step=0"], "plant.time_step"),
    (["simulate", "static_push", "--set", "plant.contact_model=magic"], "plant.contact_model"),
    (["simulate", "static_push", "--set", "trajectory.goal=[2, 0, 0.4]"], "trajectory.goal"),
    (["simulate", "static_push", "--set", "trajectory.speed=0.6"], "trajectory.speed"),
    (["simulate", "static_push", "--set", "joint_admittance.joint=9"], "joint_admittance.joint"),
    (["simulate", "static_push", "--set", "sensing.torque_bias=[0, 0, 0]"], "sensing.torque_bias"),
    # The torque signal's noise and bias moved to the sensing section: the message names it.
    (["simulate", "static_push", "--set", "estimator.bias=0.1"], "is now sensing.torque_bias"),
    (
        ["simulate", "static_push", "--set", "estimator.noise_std=0.1"],
        "is now sensing.torque_noise_std",
    ),
    (["simulate", "static_push", "--set", "push.profile=punch"], "push.profile"),
    (["simulate", "static_push", "--set", "name=../elsewhere"], "name"),
    (["simulate", "static_push", "--set", "log_period=0"], "log_period"),
    (["simulate", "static_push", "--config", "syntax.yaml"], "syntax.yaml:4:1: YAML syntax error"),
    (["simulate", "static_push", "--config", "list.yaml"], "list.yaml"),
    (["simulate", "static_push", "--config", "typed.yaml"], "typed.yaml:2:12: admittance.damping"),
    (["simulate", "static_push", "--config", "missing.yaml"], "missing.yaml"),
    (["simulate", "static_push", "--config", "binary.yaml"], "binary.yaml"),
    (["simulate", "static_push", "--config", "full"], "full"),
    (["simulate", "syntax.yaml"], "syntax.yaml:4:1: YAML syntax error"),
    (["simulate", "afile"], "scenario 'afile' is a file, not a built-in scenario name or a .yaml"),
    (["simulate", "full"], "scenario 'full' is a folder"),
    (["simulate", ""], "the scenario name is empty"),  # said "scenario '' is a folder"
    (["simulate", "static_push", *FAST, "--out", "afile"], "--out"),
    (["simulate", "static_push", *FAST, "--out", "afile/sub"], "--out"),
    (["simulate", "static_push", *FAST, "--out", "full"], "--overwrite"),
    (["simulate", "static_push", *FAST, "--out", "/sys/hrisafe-run"], "--out"),
    # /proc refuses a new folder with ENOENT, which read as if /proc were missing.
    (["simulate", "static_push", *FAST, "--out", "/proc/x"], "the kernel's 'proc' file system"),
    # optimize
    # --table alone takes its neck: ISO/TS 15066 permits no transient contact with it.
    (
        ["optimize", "--table", "iso_ts_15066"],
        "no --region given, and --table iso_ts_15066's neck cannot be designed for",
    ),
    (["optimize", "--speed", "fast"], "--speed"),
    (["optimize", "--speed", "nan"], "--speed"),
    (["optimize", "--speed", "-0.1"], "--speed"),
    # 1e-5 m/s: the reduced model's horizon filled the memory until the process was killed.
    (["optimize", "--speed", "1e-5"], "--speed [m/s] must be >= 0.005; got 1e-05"),
    (["optimize", "--force-limit", "inf"], "--force-limit"),
    (["optimize", "--force-limit", "0"], "--force-limit"),
    (["optimize", "--region", "nek"], "--region"),
    (["optimize", "--table", "nope"], "--table"),
    (["optimize", "--law", "fast"], "--law"),
    (["optimize", "--out", "afile"], "--out"),
    (["optimize", "--out", "full"], "--out"),
    (["optimize", "--schedule", "--fronts"], "--fronts"),  # was silently ignored
    (["optimize", "--schedule", "--neighbours"], "--neighbours"),
    # iso
    (["iso", "--region", "nek"], "nek"),
    (["iso", "--payload", "heavy"], "--payload"),
    (["iso", "--payload", "nan"], "--payload"),
    (["iso", "--payload", "1e308"], "--payload [kg] must be <= 4; got 1e+308"),  # a traceback
    (["simulate", "static_push", "--set", "world.payload_mass=5"], "world.payload_mass"),
    (["iso", "--direction", "up"], "--direction"),
    (["scenarios", "--bogus"], "--bogus"),
    # sweep
    (["sweep", "static_push"], "--grid"),
    (["sweep"], "SCENARIO"),
    (["sweep", "--resume", "full"], "--resume"),
    (["sweep", "static_push", "--grid", "admittance.stifness=1,2"], "stifness"),
    (["sweep", "static_push", "--grid", "admittance.damping=25,-1"], "admittance.damping"),
    (["sweep", "static_push", *GRID, "--set", "duration=fast"], "duration"),
    (["sweep", "static_push", *GRID, "--set", "duration=1e9"], "--force"),
    (["sweep", "static_push", *GRID, "--workers", "0"], "--workers"),
    (["sweep", "static_push", *GRID, "--workers", "two"], "--workers"),
    (["sweep", "static_push", *GRID, "--out", "afile"], "--out"),
    (["sweep", "static_push", *GRID, "--out", "full"], "--out"),
    (["sweep", "static_push", *GRID, "--resume", "full"], "--resume"),
    (["sweep", "static_push", *GRID, "--resume", "full", "--out", "new"], "--resume"),
    # reproduce
    (["reproduce", "--only", "nope"], "nope"),
    (["reproduce", "--workers", "0"], "--workers"),
    (["reproduce", "--out", "full"], "--out"),
    (["reproduce", "--out", "afile"], "--out"),
    # report
    (["report"], "--design"),
    (["report", "--design", "missing"], "missing"),
    (["report", "--run", "full"], "full"),
    (["report", "--scenario", "nope"], "--scenario"),
    (["report", "--scenario", "static_push", "--out", "afile/x.pdf"], "--out"),
    (["report", "--scenario", "static_push", "--out", "x.txt"], "--out"),
    (["report", "--scenario", "static_push", "--out", "old.pdf"], "--overwrite"),
    (["report", "--scenario", "static_push", "--out", "full.pdf"], "--out"),
    # verify
    (["verify", "missing"], "missing"),
    (["verify", "full"], "design.json"),
    (["verify", "afile"], "DESIGN_DIR"),
    (["verify", "full", "--samples", "-1"], "--samples"),
    (["verify", "full", "--workers", "0"], "--workers"),
    (["verify", "full", "--samples", "many"], "--samples"),
    # export: the design folder, the format
    (["export"], "DESIGN_DIR"),
    (["export", "nowhere"], "DESIGN_DIR"),
    (["export", "nowhere", "--format", "urdf"], "--format"),
    (["export", "nowhere", "--out", "afile/gains.yaml"], "--out"),
    (["export", "nowhere", "--out", "old.pdf"], "--overwrite"),
    # demo
    (["demo", "--out", "full"], "--out"),
    (["demo", "--out", "afile"], "--out"),
    # no such command
    (["simulat"], "simulat"),
]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A working folder with the usual mistakes in it; nothing may build or simulate."""
    (tmp_path / "afile").write_text("a file, not a folder\n")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("the user's notes\n")
    (tmp_path / "full.pdf").mkdir()
    (tmp_path / "old.pdf").write_bytes(b"%PDF an earlier report")
    (tmp_path / "syntax.yaml").write_text("duration: 3\nadmittance:\n  damping: [1, 2\n")
    (tmp_path / "list.yaml").write_text("- duration\n- 3\n")
    (tmp_path / "typed.yaml").write_text("admittance:\n  damping: fast\n")
    (tmp_path / "binary.yaml").write_bytes(b"\xff\xfe\x00\x01")
    monkeypatch.chdir(tmp_path)

    def refuse(*args, **kwargs):
        raise AssertionError("bad input reached the simulation or the optimiser")

    monkeypatch.setattr("hrisafe.diagrams.station.build_station", refuse)
    # Also where a module holds the function by name: patching those imports the module with
    # the real one first, so a module first imported under the patch cannot keep ``refuse``.
    for where in (
        "schedule.schedule",
        "confirmation.fronts",
        "design.gain_design",
    ):  # holders first
        monkeypatch.setattr(f"hrisafe.optimization.{where}.design_gains", refuse)
    monkeypatch.setattr("hrisafe.optimization.confirmation.runs.confirmation_workers", refuse)
    return tmp_path


def test_the_table_covers_every_command():
    assert len(CASES) >= 40
    commands = {argv[0] for argv, _ in CASES}
    assert set(COMMANDS) <= commands


@pytest.mark.parametrize(("argv", "word"), CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_input_exits_2_with_one_line_and_touches_nothing(workdir, capsys, argv, word):
    before = tree_digest(workdir)
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and err.endswith("\n"), err
    assert lines[0].startswith("hrisafe"), lines[0]
    assert "error:" in lines[0] and "Traceback" not in err
    assert word in lines[0]
    assert tree_digest(workdir) == before
