"""Reading run and design folders: every broken input is one ConfigError line naming the file."""

from __future__ import annotations

import csv
import json
import shutil

import numpy as np
import pytest

from hrisafe.errors import ConfigError
from hrisafe.optimization.design.design_io import load_design, sha256_text
from hrisafe.reports.inputs import load_run


@pytest.fixture
def copy(design_dir, tmp_path):
    return shutil.copytree(design_dir, tmp_path / "design")


def _raises(fn, *match):
    with pytest.raises(ConfigError) as info:
        fn()
    msg = str(info.value)
    assert "\n" not in msg
    for m in match:
        assert m in msg, msg
    return msg


def test_valid_folders_read_back_as_written(design_dir):
    d = load_design(design_dir)
    assert d.design == json.loads((design_dir / "design.json").read_text())
    assert [p.name for p in d.run_dirs] == list(d.design["confirmed"]["runs"])
    with open(design_dir / "pareto.csv", newline="") as f:
        table = list(csv.reader(f))
    assert d.pareto_header == table[0]
    written = [[float(c) if c else np.nan for c in r] for r in table[1:]]  # '': no design
    np.testing.assert_array_equal(np.array(d.pareto_rows), np.array(written))
    assert d.config_hash == sha256_text((design_dir / "design.yaml").read_text())
    run = load_run(design_dir / "runs" / "clamping")
    assert run.name == "clamping"
    with np.load(design_dir / "runs" / "clamping" / "log.npz") as log:
        np.testing.assert_array_equal(run.log["contact_force"], log["contact_force"])


def test_missing_and_corrupt_run_files(copy):
    run = copy / "runs" / "clamping"
    (run / "summary.json").rename(run / "summary.bak")
    _raises(lambda: load_run(run), "summary.json", "is missing")
    (run / "summary.json").write_text('{"scenario": "clamping",')
    _raises(lambda: load_run(run), "summary.json", "not valid JSON", "line 1")
    data = json.loads((run / "summary.bak").read_text())
    del data["peak_contact_force_N"]
    (run / "summary.json").write_text(json.dumps(data))
    _raises(lambda: load_run(run), "summary.json", "lacks key(s) peak_contact_force_N")
    (run / "summary.bak").rename(run / "summary.json")
    (run / "log.npz").write_bytes(b"PK\x03\x04 not a zip")
    _raises(lambda: load_run(run), "log.npz", "not a readable .npz log")
    np.savez(run / "log.npz", time=np.arange(3.0), estimated_force=np.zeros((3, 3)))
    _raises(lambda: load_run(run), "log.npz", "lacks signal(s) contact_force, joint_torque")
    np.savez(
        run / "log.npz",
        time=np.arange(3.0),
        contact_force=np.zeros((2, 3)),
        estimated_force=np.zeros((3, 3)),
        joint_torque=np.zeros((3, 7)),
    )
    _raises(lambda: load_run(run), "log.npz", "'contact_force' must have shape (3, k)")
    (run / "scenario.yaml").write_text("duration: 1.0\nadmitance: {}\n")
    _raises(lambda: load_run(run), "scenario.yaml", "admitance")
    _raises(lambda: load_run(copy / "nowhere"), "--run", "nowhere", "is not a folder")


def test_missing_and_corrupt_design_files(copy):
    good = (copy / "design.json").read_text()
    data = json.loads(good)
    data["gains"]["damping"] = data["gains"]["damping"][:2]
    (copy / "design.json").write_text(json.dumps(data))
    _raises(lambda: load_design(copy), "design.json", "gains.damping must be 3 numbers")
    data = json.loads(good)
    del data["confirmed"]["settling_time_s"]
    (copy / "design.json").write_text(json.dumps(data))
    _raises(lambda: load_design(copy), "(confirmed)", "lacks key(s) settling_time_s")
    (copy / "design.json").write_text("[1, 2]")
    _raises(lambda: load_design(copy), "design.json", "must hold a JSON object; got list")
    (copy / "design.json").write_text(good)
    (copy / "design.yaml").unlink()
    _raises(lambda: load_design(copy / "design.json"), "design.yaml", "is missing")
    (copy / "design.yaml").write_text("admittance: {}\n")
    lines = (copy / "pareto.csv").read_text().splitlines()
    lines[1] = "abc," + lines[1].split(",", 1)[1]
    (copy / "pareto.csv").write_text("\n".join(lines) + "\n")
    _raises(lambda: load_design(copy), "pareto.csv", "line 2: 'abc' is not a number")
    _raises(lambda: load_design(copy / "nope"), "--design", "design folder", "does not exist")
