"""Tests of ``hrisafe reproduce``: the quick plan writes its files, JSON on stdout matches them,
and bad input ends with exit code 2 before anything is written."""

import csv
import json

import pytest

from hrisafe.cli import main


def test_quick_k0_writes_tables_figures_and_summary(tmp_path, capsys):
    out = tmp_path / "rep"
    code = main(
        ["reproduce", "--quick", "--only", "k0", "--workers", "2", "--out", str(out), "--json"]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    doc = json.loads(captured.out)
    assert doc.pop("out_dir") == str(out)
    assert doc == json.loads((out / "reproduce.json").read_text())
    assert [e["name"] for e in doc["experiments"]] == ["k0"]
    for name in ("k0/k0.csv", "k0/k0_release.png", "reproduce.md", "runs/k0/results.csv"):
        assert (out / name).is_file(), name
    with open(out / "k0" / "k0.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    # K = 0: a 5 N push held 0.6 s leaves the tool J / B = 3 N s / B away (B = 25, 100 N s/m).
    assert [float(r["B_Ns_per_m"]) for r in rows] == [25.0, 100.0]
    for r in rows:
        expected = 5.0 * 0.6 / float(r["B_Ns_per_m"])
        assert float(r["real_final_displacement_m"]) == pytest.approx(expected, rel=0.02)
        assert r["derived_class"] == "non-controlled error in position"
    md = (out / "reproduce.md").read_text()
    assert "6.1.2" in md and "| quantity | thesis | simulated | agree |" in md


@pytest.mark.parametrize(
    "args, message",
    [
        (["--only", "tabel8"], "unknown experiment (--only) 'tabel8'; known: b0, figures25_27"),
        (["--workers", "0", "--only", "k0"], "--workers must be an integer >= 1; got 0"),
    ],
)
def test_bad_input_exits_2_with_a_named_message(tmp_path, capsys, args, message):
    out = tmp_path / "rep"
    code = main(["reproduce", "--quick", "--out", str(out), *args])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert not out.exists()


def test_out_holding_other_files_is_refused(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.pdf").write_text("not ours")
    code = main(["reproduce", "--quick", "--only", "k0", "--out", str(out)])
    assert code == 2
    assert "exists and is not empty" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["thesis.pdf"]
