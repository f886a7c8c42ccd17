"""``hrisafe demo`` end to end: hrisafe optimize's layout under --out, then report.pdf from it."""

from __future__ import annotations

import json
import re

import pypdf
import pytest

from hrisafe.cli import main
from hrisafe.formatting import fmt

SCENARIOS = ("move_to_position", "clamping", "collision")


@pytest.mark.slow
def test_demo_writes_the_design_layout_and_its_report(tmp_path, capsys):
    out = tmp_path / "demo"
    rc = main(["demo", "--out", str(out)])
    stdout, stderr = capsys.readouterr()
    assert rc == 0, stderr
    for name in ("design.json", "design.yaml", "pareto.csv", "pareto.png", "report.pdf"):
        assert (out / name).is_file(), name
    for name in SCENARIOS:
        assert (out / "runs" / name / "summary.json").is_file()
    lines = stdout.splitlines()
    assert len(lines) == 3
    design = json.loads((out / "design.json").read_text())
    g = design["gains"]
    assert lines[0].startswith(f"designed: M {fmt(g['mass'][1], 'kg')}, B ")
    assert fmt(design["confirmed"]["peak_contact_force_N"], "N") in lines[1]
    pages = [p.extract_text() for p in pypdf.PdfReader(out / "report.pdf").pages]
    word = re.fullmatch(rf"wrote {re.escape(str(out / 'report.pdf'))} \((\d+) pages\); "
                        r"verdict (PASS|FAIL)", lines[2])  # fmt: skip
    assert word is not None and int(word.group(1)) == len(pages)
    assert f"Overall verdict: {word.group(2)}" in pages[0]
    if word.group(2) == "PASS":  # necessary conditions, read from design.json itself
        assert design["within_limit"] is True
        assert all(c["holds"] for c in design["certificates"].values())
    text = "\n".join(pages)
    for key in ("mass", "damping", "stiffness"):
        assert re.search(r"\s+".join(re.escape(fmt(v)) for v in g[key]), text)
    for name in SCENARIOS:
        assert f"Run: {name}" in text
    assert "progress" not in stdout and "report: building the PDF" in stderr
