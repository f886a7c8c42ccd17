"""One verdict: for a set of requests, ``hrisafe optimize`` (its exit code and design.json's
assessment), the verification's runs and ``hrisafe report`` on the same folder agree, and no
request that should fail exits 0. The requests include the ones an audit found passing wrongly:
limits of 2.5-5 N with --no-verify (a failing certificate, a 10 N stop above the limit, a worst
error larger than the 254 mm path), the face of ISO/TS 15066 (no transient contact permitted),
and the hand at 100 N and 0.1 m/s (tool pressure over the thesis table's 60 N/cm^2)."""

from __future__ import annotations

import json

import pytest

from hrisafe.cli import main
from hrisafe.commands.demo import THESIS_QUESTION as THESIS
from hrisafe.reports.inputs import load_design, load_run
from hrisafe.reports.report import assess_folders, build_report

#: (optimize arguments, expected exit code, a phrase of the binding reason).
REQUESTS = [
    (
        [*THESIS, "--force-limit", "4", "--no-verify"],
        1,
        "stop threshold 10 N below the force limit",
    ),
    ([*THESIS, "--force-limit", "2.5", "--no-verify"], 1, "smaller than the path 0.254 m"),
    (
        ["--table", "thesis_table_1", "--region", "hand_finger", "--force-limit", "100"]
        + ["--speed", "0.1"],
        1,
        "tool pressure",
    ),
]


def _report_verdict(folder, tmp_path) -> bool:
    design = load_design(folder)
    runs = [load_run(p) for p in design.run_dirs]
    result = build_report(tmp_path / "report.pdf", design, runs)
    assert result.passed == assess_folders(design, runs).passed
    return result.passed


@pytest.mark.parametrize(("argv", "code", "reason"), REQUESTS)
def test_failing_requests_fail_everywhere(argv, code, reason, tmp_path, capsys):
    out = tmp_path / "opt"
    assert main(["optimize", *argv, "--out", str(out)]) == code
    err = capsys.readouterr().err
    record = json.loads((out / "design.json").read_text())
    verdict = record["assessment"]
    assert verdict["passed"] is False and verdict["verdict"] == "FAIL"
    assert reason in verdict["reason"] and reason in err  # the binding reason is printed
    if record["verified"] is None:  # failing its own checks, it was not run in Drake
        assert not (out / "runs").exists()
    assert _report_verdict(out, tmp_path) is False


def test_the_face_is_refused_and_a_face_design_fails(tmp_path, capsys):
    out = tmp_path / "opt"
    assert main(["optimize", "--region", "face", "--table", "iso_ts_15066", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "iso_ts_15066 permits no transient contact" in err
    assert not out.exists()  # nothing written
    # The same request through the Python API: designed, but its assessment fails.
    from hrisafe.analysis.assessment import assess
    from hrisafe.optimization import design_io
    from hrisafe.optimization.gain_design import DesignSpec, design_gains

    design = design_gains(DesignSpec(region="face", table="iso_ts_15066", force_limit=65.0))
    record = design_io.design_record(design, {}, None, {"ipopt_total_s": 0.0, "design_s": 0.0})
    result = assess(record)
    assert not result.passed
    assert any("permits no transient contact with face" in c.what for c in result.failures)


def test_a_passing_design_passes_everywhere(optimize_folder, tmp_path):
    record = json.loads((optimize_folder / "design.json").read_text())
    # The verification's verdict (in memory, over the runs it made) is the report's (over the
    # folders written), check for check.
    design = load_design(optimize_folder)
    runs = [load_run(p) for p in design.run_dirs]
    folders = assess_folders(design, runs)
    assert record["assessment"]["passed"] is folders.passed
    mine = {c["what"]: c["passed"] for c in record["assessment"]["checks"]}
    theirs = {c.what: c.passed for c in folders.checks}
    assert {w: p for w, p in theirs.items() if w in mine} == {
        w: mine[w] for w in theirs if w in mine
    }
    assert record["assessment"]["passed"] and _report_verdict(optimize_folder, tmp_path)


#: An uncertainty set whose only key sits at its nominal value: no corners, so a campaign with
#: ``--samples 0`` is the design's own runs in the nominal world.
NOMINAL_ONLY = "parameters:\n  human.stiffness_scale: {distribution: fixed, value: 1.0}\n"


def test_verify_agrees_with_optimize_and_report(optimize_folder, tmp_path, capsys):
    """verify's verdict is assess's over design.json, the design's runs and campaign.json: the
    report's over the same files, and never better than optimize's."""
    spec = tmp_path / "nominal.yaml"
    spec.write_text(NOMINAL_ONLY)
    out = tmp_path / "campaign"
    argv = ["verify", str(optimize_folder), "--uncertainty", str(spec), "--samples", "0"]
    code = main([*argv, "--workers", "1", "--out", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert summary["runs"] == 3 and summary["samples"] == 0
    record = json.loads((optimize_folder / "design.json").read_text())
    campaign = summary["assessment"]
    assert code == (0 if campaign["passed"] else 1) and campaign["verdict"] == summary["verdict"]
    # Every check of optimize's verdict is in the campaign's, with the same answer: so the
    # campaign cannot pass what optimize fails.
    theirs = {c["what"]: c["passed"] for c in campaign["checks"]}
    mine = {c["what"]: c["passed"] for c in record["assessment"]["checks"]}
    assert mine.items() <= theirs.items()
    assert campaign["passed"] == (
        record["assessment"]["passed"]
        and all(
            c["passed"] is not False
            for c in campaign["checks"]
            if c["what"].startswith("campaign:")
        )
    )
    # The report over the same folders and campaign.json: the same checks, the same verdict.
    design = load_design(optimize_folder)
    runs = [load_run(p) for p in design.run_dirs]
    on_file = json.loads((out / "campaign.json").read_text())
    report = assess_folders(design, runs, campaign=on_file)
    assert [c.to_dict() for c in report.checks] == campaign["checks"]
    # A design that fails its own checks fails with the same campaign.
    broken = dict(design.design)
    broken["certificates"] = {
        k: v | {"holds": False} for k, v in design.design["certificates"].items()
    }
    from dataclasses import replace

    assert not assess_folders(replace(design, design=broken), runs, campaign=on_file).passed
