"""The report's campaign pages: the coverage sentence's arithmetic by hand, what made the worst
run worst from hand-made rows, and the pages of a real (nominal-only) campaign in the demo's
layout, found by ``hrisafe report`` in the design folder, its single faults on their own page."""

from __future__ import annotations

import json

import pypdf
import pytest

from hrisafe.cli import main
from hrisafe.formatting import fmt
from hrisafe.reports.campaign_page import (
    CAMPAIGN,
    CampaignFolder,
    coverage_text,
    find_campaign,
    load_campaign,
    with_unit,
    world_rows,
    worst_world,
)


def test_coverage_text_by_hand():
    s = {"runs": 60, "uncertainty_set": "u", "corners": 16, "samples": 10, "seed": 0}
    s |= {"violating_samples": 0, "violation_probability_bound": 0.36904, "confidence": 0.99}
    text = coverage_text(s)
    # ln(0.01) / ln(0.99) = 458.2: 459 clean worlds bound P(violation) <= 0.01 at 0.99.
    assert "takes 459 sampled worlds" in text
    assert "0 of 10 sampled worlds violating, P(violation) <= 0.36904 with confidence 0.99" in text
    assert "Without sampled worlds" in coverage_text(s | {"samples": 0})


def test_worst_world_names_the_values_unlike_nominal():
    base = {"run": "0", "scenario": "clamping", "world": "nominal", "sample": "", "seed": "0",
            "sensing.latency_steps": "0", "world.payload_mass": "0.0", "error": ""}  # fmt: skip
    rows = [
        base,
        base | {"run": "1", "world": "sensing.latency_steps=2", "sensing.latency_steps": "2"},
        base | {"run": "2", "scenario": "collision"},
    ]
    summary = {"worst_run": {"scenario": "clamping", "world": "sensing.latency_steps=2"}}
    assert worst_world(CampaignFolder(None, summary, rows, None)) == [
        ("sensing.latency_steps", "2")
    ]
    summary = {"worst_run": {"scenario": "clamping", "world": "nominal"}}
    assert worst_world(CampaignFolder(None, summary, rows, None)) == []
    # Printed with the key's unit (its field's comment: latency in whole samples), a ratio bare.
    assert with_unit("sensing.latency_steps", "2") == "2 samples"
    assert with_unit("human.mass_scale", "1.25") == "1.25"


def test_campaign_pages_of_the_demo_layout(demo_folder, tmp_path, capsys):
    assert find_campaign(demo_folder) == demo_folder / "campaign"
    campaign = load_campaign(demo_folder / "campaign")
    s = json.loads((demo_folder / "campaign" / "campaign.json").read_text())
    assert campaign.summary == s and len(world_rows(campaign)) == s["runs"] == 6
    assert len(campaign.rows) == 6 + s["single_faults"]["runs"] == 8  # 1 fault x 2 scenarios
    # `hrisafe report --design DIR` finds the campaign in DIR/campaign by itself.
    pdf = tmp_path / "r.pdf"
    code = main(["report", "--design", str(demo_folder), "--out", str(pdf)])
    assert code == {"PASS": 0, "FAIL": 1, "INCONCLUSIVE": 3}[s["verdict"]]
    assert capsys.readouterr().out.strip().endswith(f"verdict {s['verdict']}")
    pages = [" ".join(p.extract_text().split()) for p in pypdf.PdfReader(pdf).pages]
    text = " ".join(pages)
    assert f"{CAMPAIGN}: {s['uncertainty_set']}" in text
    assert f"{CAMPAIGN}: worst run, {s['worst_run']['scenario']}" in text
    assert f"The campaign ran {s['runs']} runs" in text
    clamping = s["scenarios"]["clamping"]
    assert fmt(clamping["worst_peak_body_force_N"], "N") in text
    assert "It is the nominal world" in text  # nothing but the nominal world ran
    # The single faults on a page of their own, one table row per fault run.
    faults = s["single_faults"]
    page = next(p for p in pages if f"{CAMPAIGN}: single faults (one_fault)" in p)
    for r in faults["rows"]:
        cells = (r["fault"], r["scenario"], "stop", fmt(r["peak_body_force_N"]), r["verdict"])
        assert " ".join(cells[:3]) in page and cells[3] in page and r["layer_held"] in page
    # The campaign's checks are on the summary page, the verdict theirs.
    assert f"Overall verdict: {s['verdict']}" in pages[0]
    assert all(c["what"] in text for c in s["assessment"]["checks"] if "campaign:" in c["what"])


@pytest.mark.parametrize(
    ("epsilon", "why"),
    [
        (0.995, "is weaker than the least a PASS needs (epsilon 0.01 at confidence 0.99)"),
        pytest.param(
            0.01,
            "short of the target epsilon 0.01",
            marks=pytest.mark.slow,  # a second report (~11 core-seconds): make test-all
        ),
    ],
)
def test_a_campaign_short_of_its_target_reports_inconclusive_on_page_1(
    demo_folder, tmp_path, epsilon, why
):
    """A clean campaign whose one sampled world meets its own target (epsilon 0.995) is
    INCONCLUSIVE, because that target is weaker than 0.01 at 0.99; against the default target
    (0.01 needs 459 worlds; it has 1) it is INCONCLUSIVE for being short. Either way page 1 and
    the exit code say so, never PASS."""
    import shutil

    campaign = shutil.copytree(demo_folder / "campaign", tmp_path / "campaign")
    summary = json.loads((campaign / "campaign.json").read_text())
    assert summary["epsilon"] == 0.995 and summary["violation_probability_bound"] <= 0.995
    summary["epsilon"] = epsilon
    (campaign / "campaign.json").write_text(json.dumps(summary))
    pdf = tmp_path / "report.pdf"
    args = ["report", "--design", str(demo_folder), "--campaign", str(campaign)]
    assert main([*args, "--out", str(pdf)]) == 3
    first = " ".join(pypdf.PdfReader(pdf).pages[0].extract_text().split())
    assert "Overall verdict: INCONCLUSIVE" in first and "Overall verdict: PASS" not in first
    assert why in first


@pytest.mark.slow  # a full design or a report per case: make test-all
def test_a_single_layer_design_says_so_on_page_1(demo_folder, tmp_path):
    """A design made with --single-layer: page 1 says in words that the limit rests on the stop
    alone (design.json single_layer); a design without it does not."""
    import shutil

    folder = shutil.copytree(demo_folder, tmp_path / "design")
    record = json.loads((folder / "design.json").read_text())
    assert not record.get("single_layer")
    first_pages = {}
    for flag in (False, True):
        record["single_layer"] = flag
        (folder / "design.json").write_text(json.dumps(record))
        pdf = tmp_path / f"r{flag}.pdf"
        main(["report", "--design", str(folder), "--out", str(pdf)])
        first_pages[flag] = " ".join(pypdf.PdfReader(pdf).pages[0].extract_text().split())
    assert "the force limit rests on the stop alone" in first_pages[True]
    assert "SINGLE LAYER" not in first_pages[False]


def test_a_campaign_json_edited_to_a_pass_is_not_believed(demo_folder, tmp_path, capsys):
    """The verdict rests on counts, not on the figures written beside them: a bound edited down
    to the target is recomputed from the 1 sampled world (INCONCLUSIVE, exit 3), and counts that
    campaign.csv does not hold are refused (exit 2, nothing written)."""
    import shutil

    for n, (edit, code) in enumerate(
        [
            ({"epsilon": 0.01, "confidence": 0.99, "violation_probability_bound": 0.01}, 3),
            ({"samples": 459, "planned_samples": 459, "violation_probability_bound": 0.01}, 2),
        ]
    ):
        campaign = shutil.copytree(demo_folder / "campaign", tmp_path / f"c{n}")
        summary = json.loads((campaign / "campaign.json").read_text())
        (campaign / "campaign.json").write_text(json.dumps(summary | edit))
        pdf = tmp_path / f"r{n}.pdf"
        argv = ["report", "--design", str(demo_folder), "--campaign", str(campaign)]
        assert main([*argv, "--out", str(pdf)]) == code
        err = capsys.readouterr().err
        if code == 3:
            assert "P(violation) <= 0.99 with confidence 0.99 is short of" in err
        else:
            assert "campaign.json samples is 459, but campaign.csv" in err and not pdf.exists()


def test_a_campaign_csv_edited_after_the_fact_is_refused(demo_folder, tmp_path, capsys):
    """campaign.json carries the SHA-256 of the campaign.csv its figures are from: a row edited
    afterwards (a peak of 80 N written in, its violation left false) is refused, not read."""
    import shutil

    campaign = shutil.copytree(demo_folder / "campaign", tmp_path / "c")
    path = campaign / "campaign.csv"
    lines = path.read_text().splitlines(keepends=True)
    header = lines[0].rstrip("\n").split(",")
    assert "peak_body_force_N" in header
    lines[-1] = lines[-1].replace(",false,", ",false ,", 1)  # any change of a byte
    path.write_text("".join(lines))
    argv = ["report", "--design", str(demo_folder), "--campaign", str(campaign)]
    assert main([*argv, "--out", str(tmp_path / "r.pdf")]) == 2
    err = capsys.readouterr().err
    assert "is not the campaign.csv campaign.json was made from" in err
    assert not (tmp_path / "r.pdf").exists()


def test_the_report_counts_a_campaigns_failing_worlds_as_the_campaign_did(tmp_path):
    """load_campaign's count of the sampled worlds that count against the design, read from
    campaign.csv's text, is the campaign's own (summarize_campaign), a NaN peak included: a
    genuine campaign is never refused as inconsistent."""
    import hashlib

    from hrisafe.analysis.batch import write_csv
    from hrisafe.analysis.campaign import CSV_DIGEST, summarize_campaign
    from hrisafe.analysis.uncertainty import parse_uncertainty
    from hrisafe.config import load_scenario
    from hrisafe.io import write_json

    base = {
        "fault": "", "limit_N": 35.0, "false_stop": False, "missed_stop": False,
        "stop_latency_s": 0.005, "diverged": False, "error": "", "failed_checks": "",
    }  # fmt: skip
    peaks = [30.0, 36.0, float("nan"), 30.0, 30.0]  # a violation and a NaN among 4 samples
    rows = [
        base
        | {
            "run": i,
            "scenario": "clamping",
            "world": "nominal" if i == 0 else f"sample_{i}",
            "sample": None if i == 0 else i - 1,
            "peak_body_force_N": p,
            "margin_N": 35.0 - p,
            "violation": p > 35.0,
        }  # fmt: skip
        for i, p in enumerate(peaks)
    ]
    spec = {"parameters": {"human.stiffness_scale": {"distribution": "uniform", "low": 0.9,
                                                      "high": 1.1}}}  # fmt: skip
    u = parse_uncertainty(spec, load_scenario("clamping"))
    s = summarize_campaign(rows, samples=4, confidence=0.99, uncertainty=u, seed=0)
    assert (s["samples"], s["violating_samples"]) == (4, 2)
    csv_path = write_csv(tmp_path / "campaign.csv", rows, list(rows[0]))
    s[CSV_DIGEST] = hashlib.sha256(csv_path.read_bytes()).hexdigest()
    write_json(tmp_path / "campaign.json", s)
    loaded = load_campaign(tmp_path)
    assert loaded.summary["violating_samples"] == 2 and len(loaded.rows) == 5
