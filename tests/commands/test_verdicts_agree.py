"""One verdict: for a set of requests, ``hrisafe optimize`` (its exit code and design.json's
assessment), the confirmation's runs and ``hrisafe report`` on the same folder agree, and no
request that should fail exits 0. The requests include the ones an audit found passing wrongly:
limits of 2.5-5 N with --no-confirm (a failing certificate, a 10 N stop above the limit, a worst
error larger than the 254 mm path), the face of ISO/TS 15066 (no transient contact permitted),
and the hand at 100 N and 0.1 m/s (tool pressure over the thesis table's 60 N/cm^2): all are
now refused (exit 2) with the binding reason and the nearest feasible request."""

from __future__ import annotations

import json

import pytest

from hrisafe.cli import main
from hrisafe.commands.demo import THESIS_QUESTION as THESIS
from hrisafe.optimization.design.design_io import load_design
from hrisafe.reports.inputs import load_run
from hrisafe.reports.report import assess_folders, build_report

#: The 4 N refusals design every nearer request first (~25 core-seconds each): make test-all.
_NEARER_SEARCH = pytest.mark.slow
#: (optimize arguments, phrases of the binding reason and of the nearest feasible request).
REFUSED = [
    pytest.param(
        [*THESIS, "--force-limit", "4", "--no-confirm"],
        ("alone reach 13.67 N", "no force cap holds the limit"),
        "a force limit of at least",
        marks=_NEARER_SEARCH,
    ),
    pytest.param(
        [*THESIS, "--force-limit", "4", "--no-confirm", "--single-layer"],
        ("must stay above", "no threshold lets free motion run"),
        "the lowest force limit with a design at 0.03 m/s is",
        marks=_NEARER_SEARCH,
    ),
    (
        [*THESIS, "--force-limit", "2.5", "--no-confirm"],
        ("collision limit 2.5 N cannot be met",),
        "raise force_limit to at least",
    ),
    (
        ["--table", "thesis_table_1", "--region", "hand_finger", "--force-limit", "100"]
        + ["--speed", "0.1"],
        ("tool pressure reaches 60 N/cm^2",),
        "a higher force limit would not lift the pressure limit",
    ),
]


def _report_verdict(folder, tmp_path) -> bool:
    design = load_design(folder)
    runs = [load_run(p) for p in design.run_dirs]
    result = build_report(tmp_path / "report.pdf", design, runs)
    assert result.passed == assess_folders(design, runs).passed
    return result.passed


@pytest.mark.parametrize(("argv", "reasons", "nearest"), REFUSED)
def test_infeasible_requests_are_refused_with_the_nearest_feasible_one(
    argv, reasons, nearest, tmp_path, capsys
):
    # The audit found these passing (exit 0) or failing late; the design cannot meet them, so
    # optimize refuses them before writing anything: exit 2, one line, the binding reason and
    # what would be feasible.
    out = tmp_path / "opt"
    assert main(["optimize", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert all(r in err for r in reasons) and nearest in err
    assert not out.exists()


@pytest.mark.slow  # the refusal designs every nearer request first (~2 core-minutes)
def test_a_push_stiffness_bound_that_rules_a_request_out_is_named(tmp_path, capsys):
    # 0.005 N/mm at the tool leaves no admittance stiffness that keeps the error in the path;
    # the same request without the bound designs, and the refusal says so.
    out = tmp_path / "opt"
    argv = ["optimize", "--max-push-stiffness", "0.005", "--no-confirm", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "without --max-push-stiffness 0.005 N/mm the request has a design" in err
    assert not out.exists()


def test_the_face_is_refused_and_a_face_design_fails(tmp_path, capsys):
    out = tmp_path / "opt"
    assert main(["optimize", "--region", "face", "--table", "iso_ts_15066", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "iso_ts_15066 permits no transient contact" in err
    assert not out.exists()  # nothing written
    # The same request through the Python API: refused with the command's message; designed
    # anyway (permitted_only=False), its assessment fails.
    from hrisafe.analysis.assessment import assess
    from hrisafe.errors import InfeasibleError
    from hrisafe.optimization.design.design_spec import DesignSpec
    from hrisafe.optimization.design.gain_design import design_gains
    from hrisafe.optimization.design.record import design_record

    spec = DesignSpec(region="face", table="iso_ts_15066", force_limit=65.0)
    with pytest.raises(InfeasibleError) as refused:
        design_gains(spec)
    assert err == f"hrisafe optimize: error: {refused.value}\n"
    design = design_gains(spec, permitted_only=False)
    record = design_record(design, {}, None, {"ipopt_total_s": 0.0, "design_s": 0.0})
    result = assess(record)
    assert not result.passed
    assert any("permits no transient contact with face" in c.what for c in result.failures)


def test_a_passing_design_passes_everywhere(optimize_folder, tmp_path):
    record = json.loads((optimize_folder / "design.json").read_text())
    # The confirmation's verdict (in memory, over the runs it made) is the report's (over the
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


def test_verify_agrees_with_optimize_and_report(demo_folder):
    """verify's verdict (the demo's campaign step, ``hrisafe verify DIR --out DIR/campaign``)
    is assess's over design.json, the design's runs and campaign.json: the report's over the
    same files, and never better than optimize's."""
    summary = json.loads((demo_folder / "campaign" / "campaign.json").read_text())
    assert summary["runs"] == 6 and summary["samples"] == 1
    record = json.loads((demo_folder / "design.json").read_text())
    campaign = summary["assessment"]
    assert campaign["verdict"] == summary["verdict"]
    # Every check of optimize's verdict is in the campaign's, with the same answer: so the
    # campaign cannot pass what optimize fails.
    theirs = {c["what"]: c["passed"] for c in campaign["checks"]}
    mine = {c["what"]: c["passed"] for c in record["assessment"]["checks"]}
    assert mine.items() <= theirs.items()
    own = [c for c in campaign["checks"] if c["what"].startswith("campaign:")]
    failed = [c for c in own if c["passed"] is False]
    short = [c for c in own if c.get("inconclusive")]
    passed = record["assessment"]["passed"] and not failed and not short
    assert campaign["passed"] == passed and (campaign["verdict"] == "INCONCLUSIVE") == (
        record["assessment"]["passed"] and not failed and bool(short)
    )
    # The report's verdict over the same folders and campaign.json: the same checks (the PDF
    # itself, found by `hrisafe report --design`, in tests/reports/test_campaign_page.py).
    design = load_design(demo_folder)
    runs = [load_run(p) for p in design.run_dirs]
    report = assess_folders(design, runs, campaign=summary)
    assert [c.to_dict() for c in report.checks] == campaign["checks"]
    # A design that fails its own checks fails with the same campaign.
    broken = dict(design.design)
    broken["certificates"] = {
        k: v | {"holds": False} for k, v in design.design["certificates"].items()
    }
    from dataclasses import replace

    assert not assess_folders(replace(design, design=broken), runs, campaign=summary).passed


IDENTITY = (
    "campaign: ran this design (the sha256 of the design.yaml or schedule.yaml it records is the "
    "folder's)"
)


def test_a_campaign_of_another_design_fails_it(demo_folder, tmp_path):
    """campaign.json records the design.yaml it ran; the report of another design with it
    (``report --design OTHER --campaign DIR``) took the campaign's clean result as the other
    design's. ``other`` is a consistent folder (design.json's config_hash is its design.yaml's),
    so its own checks pass and only the pairing fails."""
    import hashlib
    import shutil

    summary = json.loads((demo_folder / "campaign" / "campaign.json").read_text())
    text = (demo_folder / "design.yaml").read_text()
    assert summary["design_yaml_sha256"] == hashlib.sha256(text.encode()).hexdigest()
    other = shutil.copytree(
        demo_folder, tmp_path / "other", ignore=shutil.ignore_patterns("campaign")
    )
    text += "# another design\n"
    (other / "design.yaml").write_text(text)
    record = json.loads((other / "design.json").read_text())
    record["config_hash"] = hashlib.sha256(text.encode()).hexdigest()
    (other / "design.json").write_text(json.dumps(record))
    own = {c["what"]: c["passed"] for c in summary["assessment"]["checks"]}
    assert own[IDENTITY] is True  # the demo's own folder and campaign
    design = load_design(other)
    runs = [load_run(p) for p in design.run_dirs]
    assert assess_folders(design, runs).passed == record["assessment"]["passed"]
    paired = assess_folders(design, runs, campaign=summary)
    assert not paired.passed and IDENTITY in [c.what for c in paired.failures]
    del summary["design_yaml_sha256"]  # a campaign that does not say which design it ran
    design = load_design(demo_folder)
    unknown = assess_folders(design, [load_run(p) for p in design.run_dirs], campaign=summary)
    assert not unknown.passed
    assert any("records no design's sha256" in c.what for c in unknown.failures)
