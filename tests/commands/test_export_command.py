"""``hrisafe export``: the ros2_controllers admittance_controller parameter file of a real optimize
run parses as YAML with six entries per key; the damping ratio is the design's
zeta = D / (2 sqrt(K M)), computed here by hand from design.json (and, for the thesis's request,
the design's lower bound 0.7 along the motion); the comment block names the design, its verdict,
the stop threshold and the law; --format yaml|json give the plain design; bad input exits 2."""

from __future__ import annotations

import json
import math

import pytest
from pydrake.common.yaml import yaml_load

from hrisafe.cli import main
from hrisafe.formatting import fmt


def _export(capsys, *argv) -> str:
    assert main(["export", *argv, "--out", "-"]) == 0
    return capsys.readouterr().out


def test_ros2_admittance_file(optimize_folder, capsys):
    text = _export(capsys, str(optimize_folder))
    record = json.loads((optimize_folder / "design.json").read_text())
    g = record["gains"]
    params = yaml_load(data=text)["admittance_controller"]["ros__parameters"]["admittance"]
    assert set(params) == {"selected_axes", "mass", "damping_ratio", "stiffness", "joint_damping"}
    assert all(len(v) == 6 for k, v in params.items() if k != "joint_damping")
    assert params["selected_axes"] == [True, True, True, False, False, False]
    assert params["mass"][:3] == g["mass"] and params["stiffness"][:3] == g["stiffness"]
    for axis in range(3):
        m, d, k = g["mass"][axis], g["damping"][axis], g["stiffness"][axis]
        zeta = params["damping_ratio"][axis]
        assert zeta == pytest.approx(d / (2.0 * math.sqrt(k * m)), rel=1e-12)
        assert 2.0 * zeta * math.sqrt(k * m) == pytest.approx(d, rel=1e-12)  # D back
    # Along the motion (y) the design's lowest damping ratio; across it the larger damping that
    # holds the stability margins there (design.json transverse_axes).
    assert params["damping_ratio"][1] == pytest.approx(0.7, rel=1e-6)
    assert g["damping"][0] == g["damping"][2] == record["transverse_axes"]["damping_N_s_per_m"]
    comments = [ln for ln in text.splitlines() if ln.startswith("#")]
    head = "\n".join(comments)
    assert f"design '{optimize_folder.name}': verdict {record['assessment']['verdict']}" in head
    assert fmt(record["stop_threshold_N"], "N") in head and "no force stop" in head
    assert f"law '{record['law']}'" in " ".join(ln[2:] for ln in comments) or (
        record["law"] == "tracking" and "the same law" in head
    )


def test_plain_design_as_yaml_and_json(optimize_folder, capsys, tmp_path):
    as_json = json.loads(_export(capsys, str(optimize_folder), "--format", "json"))
    as_yaml = yaml_load(data=_export(capsys, str(optimize_folder), "--format", "yaml"))
    assert as_yaml.keys() == as_json.keys()
    record = json.loads((optimize_folder / "design.json").read_text())
    assert as_json["stiffness_N_per_m"] == record["gains"]["stiffness"]
    assert as_yaml["damping_N_s_per_m"] == pytest.approx(record["gains"]["damping"])
    assert as_json["verdict"] == record["assessment"]["verdict"]
    out = tmp_path / "design.json"
    assert main(["export", str(optimize_folder), "--format", "json", "--out", str(out)]) == 0
    assert json.loads(out.read_text()) == as_json


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--format", "urdf"], "--format"),
        (["--out", "{existing}"], "exists"),
    ],
)
def test_bad_input_exits_2(optimize_folder, tmp_path, capsys, argv, message):
    existing = tmp_path / "taken.yaml"
    existing.write_text("mine\n")
    argv = [a.replace("{existing}", str(existing)) for a in argv]
    assert main(["export", str(optimize_folder), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert existing.read_text() == "mine\n"  # nothing replaced
    assert main(["export", str(tmp_path)]) == 2  # not a design folder
    assert "design.json" in capsys.readouterr().err


def test_the_verdict_is_the_folders_and_a_fail_exits_1(optimize_folder, tmp_path, capsys):
    # design.json recorded PASS when optimize wrote it; a design.yaml edited since is not the
    # file it was made from, so the folder's verdict (hrisafe report's) is FAIL. The export
    # said "verdict PASS" and exited 0: gains that fail their checks, ready for the robot.
    import shutil

    edited = shutil.copytree(optimize_folder, tmp_path / "edited")
    with (edited / "design.yaml").open("a") as f:
        f.write("# softened by hand\n")
    assert json.loads((edited / "design.json").read_text())["assessment"]["verdict"] == "PASS"
    for form, verdict in (("ros2-admittance", "# hrisafe design 'edited': verdict FAIL\n"),
                          ("json", '"verdict": "FAIL"')):  # fmt: skip
        assert main(["export", str(edited), "--format", form, "--out", "-"]) == 1
        out, err = capsys.readouterr()
        assert verdict in out
        assert err == f"hrisafe export: FAIL, not met: design.yaml is the file design.json was " \
            f"made from (sha256); see {edited}\n"  # fmt: skip


def test_without_out_it_writes_a_new_runs_folder_and_says_where(
    optimize_folder, tmp_path, monkeypatch, capsys
):
    # The README's policy: every command writes runs/<command>/<name>-<UTC time>; export
    # printed to stdout instead. stdout now needs an explicit --out -.
    monkeypatch.chdir(tmp_path)
    for form, name in (("ros2-admittance", "admittance_controller.yaml"),
                       ("json", "design_export.json")):  # fmt: skip
        assert main(["export", str(optimize_folder), "--format", form]) == 0
        out = capsys.readouterr().out
        assert out.startswith("wrote runs/export/design-") and out.endswith(f"/{name}\n")
        written = tmp_path / out.split()[1]
        assert written.is_file() and written.parent.parent == tmp_path / "runs" / "export"
        assert main(["export", str(optimize_folder), "--format", form, "--out", "-"]) == 0
        assert capsys.readouterr().out == written.read_text()
    assert main(["export", str(optimize_folder), "--out", "-", "--overwrite"]) == 2
    assert "--out -" in capsys.readouterr().err


def test_a_pass_without_a_campaign_says_so_in_the_header(optimize_folder, demo_folder, capsys):
    """A design optimize confirmed but verify never ran on: its PASS is the design's alone, and
    the file a robot loads says so; with the folder's campaign the header does not."""
    alone = "no campaign in DESIGN_DIR/campaign (hrisafe verify not run)"
    heads = {}
    for name, folder in (("alone", optimize_folder), ("verified", demo_folder)):
        main(["export", str(folder), "--out", "-"])
        header = capsys.readouterr().out.split("# request:")[0]
        heads[name] = " ".join(line.removeprefix("# ") for line in header.splitlines())
    record = json.loads((optimize_folder / "design.json").read_text())
    assert (alone in heads["alone"]) == (record["assessment"]["verdict"] == "PASS")
    assert alone not in heads["verified"] and "campaign" not in heads["verified"]
