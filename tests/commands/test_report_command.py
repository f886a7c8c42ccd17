"""``hrisafe report``: exit codes, the one-line errors, no PDF on bad input, --scenario runs.

The design folder is the one of the shared real ``hrisafe optimize`` run (``tests/conftest.py``).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pypdf
import pytest

from hrisafe.cli import main


@pytest.fixture(scope="module")
def design(optimize_folder):
    return optimize_folder


def _texts(pdf: Path) -> list[str]:
    return [page.extract_text() for page in pypdf.PdfReader(pdf).pages]


def test_report_of_a_design_folder(design, tmp_path, capsys):
    pdf = tmp_path / "out" / "report.pdf"
    # The design's own run given again with --run is included once.
    rc = main(["report", "--design", str(design), "--run", str(design / "runs" / "clamping"),
               "--out", str(pdf)])  # fmt: skip
    out, err = capsys.readouterr()
    assert rc == 0, err
    pages = _texts(pdf)
    assert out == f"wrote {pdf} ({len(pages)} pages); verdict PASS\n"
    assert sum("Run: clamping" in p and "(continued)" not in p for p in pages) == 1
    summary = "\n".join(p for p in pages if p.splitlines()[0].endswith(("Summary", "(continued)")))
    assert "hrisafe report --design" in summary  # the command line on the summary page
    confirmed = json.loads((design / "design.json").read_text())["confirmed"]
    from hrisafe.formatting import fmt

    assert fmt(confirmed["peak_contact_force_N"]) in "\n".join(pages)


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (
            lambda d: (d / "runs" / "clamping" / "summary.json").write_text("{"),
            "--design run 'clamping': ",
        ),
        (lambda d: (d / "runs" / "clamping" / "log.npz").unlink(), "log.npz' is missing"),
        (lambda d: (d / "design.json").unlink(), "design.json' is missing"),
        (lambda d: (d / "design.json").write_text('{"gains": 1}'), "lacks key(s) predicted"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_pdf(design, tmp_path, capsys, damage, message):
    broken = shutil.copytree(design, tmp_path / "design")
    damage(broken)
    pdf = tmp_path / "report.pdf"
    pdf.write_bytes(b"an older report")
    rc = main(["report", "--design", str(broken), "--out", str(pdf)])
    out, err = capsys.readouterr()
    assert rc == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("hrisafe report: error: ")
    assert message in err
    assert pdf.read_bytes() == b"an older report"  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design", "report.pdf"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--out", "r.pdf"], "nothing to report"),
        (["--run", "nowhere", "--out", "r.pdf"], "--run 'nowhere' is not a folder"),
        (["--scenario", "nope", "--out", "r.pdf"], "--scenario 'nope': unknown scenario 'nope'"),
        (["--scenario", "clamping", "--out", "r.txt"], "--out must name a .pdf file"),
    ],
)
def test_bad_arguments(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    rc = main(["report", *argv])
    _, err = capsys.readouterr()
    assert rc == 2
    assert err.count("\n") == 1 and message in err
    assert list(tmp_path.iterdir()) == []  # no PDF, no run folder


def test_scenario_is_simulated_with_the_design_config_beside_the_pdf(design, tmp_path, capsys):
    from hrisafe.reports.inputs import load_run

    bare = shutil.copytree(design, tmp_path / "design", ignore=shutil.ignore_patterns("runs"))
    scenario = tmp_path / "short_move.yaml"
    scenario.write_text("task: cartesian\nduration: 0.4\n")
    pdf = tmp_path / "r.pdf"
    rc = main(["report", "--design", str(bare), "--scenario", str(scenario), "--out", str(pdf)])
    _, err = capsys.readouterr()
    assert rc == 0, err
    run = load_run(tmp_path / "r-runs" / "short_move")
    gains = json.loads((design / "design.json").read_text())["gains"]
    assert run.config.admittance.damping == gains["damping"]  # design.yaml merged over it
    assert run.config.duration == 0.4
    pages = _texts(pdf)
    assert sum("Run: short_move" in p and "(continued)" not in p for p in pages) == 1
    assert not any("Run: clamping" in p for p in pages)  # the copy has no runs/
    assert "simulating short_move" in err


def test_a_fail_verdict_exits_1_as_optimize_and_verify_do(design, tmp_path, capsys):
    # A design.yaml edited after optimize wrote it is not the file design.json was made from:
    # the one assessment fails that folder. The PDF is still written and says FAIL, and the
    # exit code is optimize's and verify's for a FAIL (it was 0: a FAIL report looked like a
    # success to a script).
    edited = shutil.copytree(design, tmp_path / "design")
    with (edited / "design.yaml").open("a") as f:
        f.write("# softened by hand\n")
    pdf = tmp_path / "report.pdf"
    rc = main(["report", "--design", str(edited), "--out", str(pdf)])
    out, err = capsys.readouterr()
    assert rc == 1
    assert out == f"wrote {pdf} ({len(_texts(pdf))} pages); verdict FAIL\n"
    assert err == f"hrisafe report: FAIL, not met: design.yaml is the file design.json was made " \
        f"from (sha256); see {pdf}\n"  # fmt: skip
    assert "Overall verdict: FAIL" in _texts(pdf)[0]
