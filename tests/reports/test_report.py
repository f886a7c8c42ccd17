"""The PDF report built from a design folder and its runs, read back with pypdf.

Truths: the numbers are the JSON files' own, formatted by the shared formatter (the test reads
the JSON and formats it itself); the config hashes are sha256 of the files' bytes computed
here with hashlib; the ISO/TS 15066 episode peak is the largest norm of the logged contact
force, computed here with numpy; the expected page sequence is written out.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil

import numpy as np
import pypdf
import pytest
import yaml

from hrisafe.errors import ConfigError
from hrisafe.formatting import fmt
from hrisafe.optimization.design.design_io import load_design
from hrisafe.reports.appendix import APPENDIX_COLUMN, rounded_yaml
from hrisafe.reports.inputs import load_run
from hrisafe.reports.report import build_report
from hrisafe.reports.run_pages import run_remarks

EXPECTED_SECTIONS = [
    "Summary",
    "Checks behind the verdict",
    "Gain design",
    "Pareto front",
    "Certificates",
    "Run: move_to_position",
    "Run: clamping",
    "Run: collision",
    "ISO/TS 15066 assessment",
    "Annex A limits: thesis_table_1",
    "Appendix: configurations",
]


@pytest.fixture(scope="module")
def report(design_dir, tmp_path_factory):
    design = load_design(design_dir)
    runs = [load_run(p) for p in design.run_dirs]
    out = tmp_path_factory.mktemp("pdf") / "report.pdf"
    result = build_report(out, design, runs)
    pages = [p.extract_text() for p in pypdf.PdfReader(out).pages]
    return result, pages


def test_pages_open_with_titles_in_order_and_numbered(report):
    result, pages = report
    assert len(pages) == result.pages
    n = len(pages)
    for i, text in enumerate(pages, start=1):
        assert f"page {i} of {n}" in text
    sections = [
        part.removesuffix(" (continued)") for t in result.page_titles for part in t.split("; ")
    ]
    assert list(dict.fromkeys(sections)) == EXPECTED_SECTIONS == result.sections
    for text, title in zip(pages, result.page_titles, strict=True):
        assert title in text  # the header carries the page's title
    # A run takes two or three pages (summary, positions, forces, torques, the torque table).
    assert 2 <= sections.count("Run: clamping") <= 3


def test_design_numbers_appear_exactly_as_in_design_json(report, design_dir):
    _, pages = report
    design = json.loads((design_dir / "design.json").read_text())
    text = "\n".join(pages)
    gains = design["gains"]
    first = next(i for i, p in enumerate(pages) if "Gains per Cartesian axis" in p)
    gain_page = "\n".join(pages[first : first + 2])  # the section may run onto the next page
    rows = {line.split()[0]: line.split() for line in gain_page.splitlines() if line}
    assert rows["mass"][2:5] == [fmt(v) for v in gains["mass"]]
    assert rows["damping"][2:5] == [fmt(v) for v in gains["damping"]]
    assert rows["stiffness"][2:5] == [fmt(v) for v in gains["stiffness"]]
    peak = design["confirmed"]["peak_contact_force_N"]
    line = next(ln for ln in gain_page.splitlines() if ln.startswith("peak_contact_force_N"))
    assert line.split()[1:] == [fmt(design["predicted"]["peak_contact_force_N"]), fmt(peak), "N"]
    for name, cert in design["certificates"].items():
        assert re.search(rf"{name}\s+PASS\s+{re.escape(fmt(cert['margin']))}", text)
    assert "Overall verdict: PASS" in pages[0]


def test_run_and_iso_numbers_come_from_each_run(report, design_dir):
    _, pages = report
    text = "\n".join(pages)
    for name in ("move_to_position", "clamping"):
        run = design_dir / "runs" / name
        summary = json.loads((run / "summary.json").read_text())
        run_text = "\n".join(p for p in pages if f"Run: {name}" in p)
        assert re.search(
            rf"peak_contact_force_N\s+{re.escape(fmt(summary['peak_contact_force_N'], 'N'))}",
            run_text,
        )
        for j, tau in enumerate(summary["max_joint_torque_Nm"], start=1):
            assert re.search(rf"joint_{j}\s+{re.escape(fmt(tau))}\s", run_text)
        digest = hashlib.sha256((run / "scenario.yaml").read_bytes()).hexdigest()
        assert digest in text
    digest = hashlib.sha256((design_dir / "design.yaml").read_bytes()).hexdigest()
    assert digest in text
    # The clamping run's one episode peaks at the largest norm of the body region's force,
    # the logged contact force less the 2 N push (which is not a contact with the body).
    with np.load(design_dir / "runs" / "clamping" / "log.npz") as log:
        body = log["contact_force"] - log["push_force"]
        peak = float(np.max(np.linalg.norm(body, axis=1)))
        with_push = float(np.max(np.linalg.norm(log["contact_force"], axis=1)))
    assert abs(with_push - peak) > 1.0  # the push matters: the test tells them apart
    titles = report[0].page_titles
    iso = "\n".join(p for p, t in zip(pages, titles, strict=True) if t.startswith("ISO/TS"))
    rows = [ln.split() for ln in iso.splitlines() if ln.startswith("clamping ")]
    assert all(r[1] in ("quasi-static", "transient") for r in rows)  # one row per episode
    forces = [r for r in rows if r[-1] in ("PASS", "FAIL")]  # the force table, with verdicts
    assert len(forces) == len(rows) / 2  # and as many rows of the pressure table
    assert fmt(peak) in [r[3] for r in forces]  # the largest episode's peak
    assert all(r[-1] == "PASS" for r in forces)
    assert re.search(r"move_to_position\s+no contact", iso)
    # The body-region peak against the design's clamping limit, from the log, as optimize's
    # confirmation measured it (design.json's copy of the run).
    record = json.loads((design_dir / "design.json").read_text())
    assert record["confirmed"]["runs"]["clamping"]["peak_body_force_N"] == pytest.approx(peak)
    assert (
        f"PASS  run clamping: peak body-region force {fmt(peak, 'N')} within the design's "
        f"clamping limit {fmt(record['force_limits_N']['clamping'], 'N')}"
    ) in text.replace("\n", " ")


def test_appendix_holds_every_config_with_its_numbers_rounded(report, design_dir):
    _, pages = report
    appendix = "\n".join(p for p in pages if "Appendix: configurations" in p)
    design_yaml = (design_dir / "design.yaml").read_text()
    scenario = (design_dir / "runs" / "clamping" / "scenario.yaml").read_text()
    assert re.search(r"\d\.\d{9,}", design_yaml)  # the files hold 17-digit floats...
    assert not re.search(r"\d\.\d{9,}", appendix)  # ...the appendix does not
    # Every line, numbers printed by fmt (5 significant digits): the damping 124.519... reads
    # 124.52 (set in two columns, so short lines are checked as they stand).
    damping = yaml.safe_load(design_yaml)["admittance"]["damping"]
    assert f"damping: [{', '.join(fmt(v) for v in damping)}]" in appendix
    for text in (design_yaml, scenario):
        for line in rounded_yaml(text).splitlines():
            if len(line) <= APPENDIX_COLUMN:
                assert line.strip() in appendix
    assert "Provenance" in appendix


def test_the_text_has_no_contradictory_verdicts(report):
    # Extracted text only: whatever the report says passed or failed must agree with its
    # overall verdict, and no within_* key is left without naming what it compares with.
    result, pages = report
    assert_consistent_verdicts(pages)
    runs = "\n".join(p for p, t in zip(pages, result.page_titles, strict=True) if "Run:" in t)
    assert not re.search(r"^within_limit\b", runs, flags=re.M)  # said nothing of what against
    # The summary's keys are set in two columns: a key opens a line or follows a gap.
    assert re.search(r"(?:^|\s)within_force_limit\s+(yes|no)(?:\s|$)", runs, flags=re.M)
    assert re.search(r"(?:^|\s)stop_threshold_N\s+\d", runs, flags=re.M)


def assert_consistent_verdicts(pages):
    text = "\n".join(pages)
    (overall,) = re.findall(r"Overall verdict: (PASS|FAIL)", pages[0])
    checks_text = "\n".join(p for p in pages if "Checks behind the verdict" in p)
    checks = re.findall(r"^(PASS|FAIL|-)\s{2}(?:design|certificate|run)", checks_text, flags=re.M)
    failed_checks = checks.count("FAIL")
    bad_keys = re.findall(
        r"(?:^|\s)(within_force_limit|within_body_region_limit)\s+no(?=\s|$)|"
        r"(?:^|\s)(sustained_oscillation|diverged)\s+yes(?=\s|$)",
        text,
        flags=re.M,
    )
    iso_fail = re.findall(r"^\S+\s+(?:transient|quasi-static|no contact).*\sFAIL$", text, re.M)
    if overall == "PASS":
        assert failed_checks == 0 and not bad_keys and not iso_fail, (bad_keys, iso_fail)
    else:
        assert failed_checks > 0
    return overall


def test_a_failing_run_key_fails_the_report_in_its_text(design_dir, tmp_path):
    # within_force_limit false in a run's summary.json: the report's verdict follows it.
    copy = shutil.copytree(design_dir, tmp_path / "design")
    path = copy / "runs" / "clamping" / "summary.json"
    summary = json.loads(path.read_text())
    summary.update(within_force_limit=False, sustained_oscillation=True)
    path.write_text(json.dumps(summary))
    run = load_run(copy / "runs" / "clamping")
    result = build_report(tmp_path / "r.pdf", None, [run])
    pages = [p.extract_text() for p in pypdf.PdfReader(tmp_path / "r.pdf").pages]
    assert not result.passed and assert_consistent_verdicts(pages) == "FAIL"
    assert "FAIL  run clamping: no sustained oscillation" in pages[1].replace("\n", " ")


def test_no_near_empty_pages_and_vector_run_plots(report):
    result, pages = report
    # Every page but the last covers at least a quarter of its body.
    fill = dict(zip(result.page_titles, result.page_fill, strict=True))
    assert min(result.page_fill[:-1]) >= 0.25, fill
    reader = pypdf.PdfReader(result.path)
    for page, title in zip(reader.pages, result.page_titles, strict=True):
        if title.startswith("Run:"):
            assert not page.images, title  # drawn as vector graphics, not embedded rasters
    run_text = "\n".join(p for p, t in zip(pages, result.page_titles, strict=True) if "Run:" in t)
    # The plots' own text is in the PDF: deviations in mm, each actuator size's limit, the
    # body force behind the verdict, the stop threshold and the limit it protects.
    for label in (
        "X - 447.0",
        "tracking",
        "limit +-39 N m (joints 1-4)",
        "limit +-9 N m (joints 5-7)",
        "body-region force (truth; the limit applies)",
        "contact force (truth: body-region force + push)",
        "stop threshold",
        "force limit 35 N",
        "peak body force",
    ):
        assert label in run_text, label
    pareto = "\n".join(p for p in pages if "Pareto front" in p)
    assert "force limit of the design [N]" in pareto and "worst steady position error [m]" in pareto


def test_shortened_runs_and_a_person_left_clamped_are_remarked(report, design_dir):
    # The confirmation shortens its clamping run to shortly after the stop (of the scenario's
    # 12 s); the run stops and the hold backs off (safety.retract_distance): the person is
    # freed and not called clamped. A run whose hold keeps pressing is.
    result, pages = report
    clamping = "\n".join(p for p in pages if "Run: clamping" in p).replace("\n", " ")
    summary = json.loads((design_dir / "runs" / "clamping" / "summary.json").read_text())
    simulated = summary["sim_time_s"]
    assert simulated < 12.0
    assert f"Shortened run: {fmt(simulated, 's')} simulated of the clamping scenario's 12 s" in (
        clamping
    )
    assert summary["stopped"] and summary["freed_time_s"] is not None
    assert summary["final_body_force_N"] < 0.5 and "stays clamped" not in clamping
    run = load_run(design_dir / "runs" / "clamping")
    run.summary = {**run.summary, "final_body_force_N": 4.48, "freed_time_s": None}
    assert any("stays clamped: 4.48 N" in r for r in run_remarks(run))
    annex = "\n".join(p for p in pages if "Annex A limits" in p).replace("\n", " ")
    assert "A. Abbate" in annex and "section 2.4, Table 1" in annex
    assert "7a30b0b5" not in "\n".join(pages)


def test_a_failed_check_turns_the_verdict(design_dir, tmp_path):
    copy = shutil.copytree(design_dir, tmp_path / "design")
    data = json.loads((copy / "design.json").read_text())
    data["certificates"]["passivity"]["holds"] = False
    (copy / "design.json").write_text(json.dumps(data))
    design = load_design(copy)
    result = build_report(tmp_path / "r.pdf", design, [])
    assert not result.passed
    failed = [c.what for c in result.checks if c.passed is False]
    assert len(failed) == 1 and failed[0].startswith("certificate passivity holds")
    first = pypdf.PdfReader(tmp_path / "r.pdf").pages[0].extract_text()
    assert "Overall verdict: FAIL" in first
    # Without runs: no run, ISO assessment pages; the design's table is still shown.
    assert result.sections == [
        "Summary",
        "Checks behind the verdict",
        "Gain design",
        "Pareto front",
        "Certificates",
        "Annex A limits: thesis_table_1",
        "Appendix: configurations",
    ]


def test_nothing_to_report_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="nothing to report"):
        build_report(tmp_path / "r.pdf")
    assert not (tmp_path / "r.pdf").exists()


def test_runs_only_report_has_no_design_pages(design_dir, tmp_path):
    run = load_run(design_dir / "runs" / "clamping")
    result = build_report(tmp_path / "r.pdf", None, [run])
    assert result.sections == [
        "Summary",
        "Checks behind the verdict",
        "Run: clamping",
        "ISO/TS 15066 assessment",
        "Annex A limits: thesis_table_1",
        "Appendix: configurations",
    ]
    checks = pypdf.PdfReader(tmp_path / "r.pdf").pages[1].extract_text()
    # Without a design, the run's body force against the limit its stop protects (summary.json
    # within_force_limit; the region's quasi-static limit, thesis Table 1 row 1.4: 35 N).
    s = run.summary
    assert s["force_limit_N"] == 35.0
    verdict = "PASS" if s["peak_body_force_N"] <= 35.0 else "FAIL"
    assert (
        f"{verdict}  run clamping: peak body-region force {fmt(s['peak_body_force_N'], 'N')} "
        f"within the force limit {fmt(35.0, 'N')}"
    ) in checks.replace("\n", " ")


def test_fronts_and_neighbours_get_their_page_with_the_json_figures(design_dir, tmp_path):
    # optimize --fronts / --neighbours add design.json entries; the report lays them out as
    # written (numbers through the shared formatter) and says who dominates.
    folder = tmp_path / "design"
    shutil.copytree(design_dir, folder)
    record = json.loads((folder / "design.json").read_text())
    point = {"axis": "latency_steps", "stiffness": 3955.4, "damping": 124.52}
    point |= {"stop_threshold": 29.8, "predicted_error_m": 3.1e-3, "confirmed_error_m": 3.3e-3}
    points = [{**point, "value": v, "infeasible": None} for v in (0.0, 2.0)]
    record["fronts"] = {
        "latency_steps": {"label": "latency", "points": points, "flat_reason": "flat: held"}
    }
    row = {"name": "design", "stiffness": 3955.4, "damping": 124.52, "world": "nominal"}
    row |= {"error_m": 3.2864e-3, "clamping_N": 32.04, "collision_N": 2.567}
    row |= {"false_stop": False, "diverged": False, "within": True}
    record["neighbours"] = {"rows": [row], "dominated_by": [], "worlds": ["nominal"]}
    (folder / "design.json").write_text(json.dumps(record))
    design = load_design(folder)
    out = tmp_path / "report.pdf"
    result = build_report(out, design, [load_run(p) for p in design.run_dirs])
    assert "Robustness: fronts and neighbours" in result.page_titles
    text = "\n".join(p.extract_text() for p in pypdf.PdfReader(out).pages)
    assert "flat: held" in text and "none dominates" in text
    assert fmt(1e3 * row["error_m"]) in text and fmt(row["clamping_N"]) in text
    assert f"false-stop floor {fmt(record['robustness']['floor_N'], 'N')}" in text
