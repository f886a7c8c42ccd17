"""Never lose a result: a user's file in any kind of output folder survives every command.

Default folders are new on every call; an explicit ``--out`` that holds anything is refused
(tests/commands/test_bad_input.py hashes the tree around each refusal) or, with
``--overwrite``, moved aside whole to ``<out>.old-<time>``, so the new folder holds this call's
files only and the old one keeps everything it held.
"""

import json
from pathlib import Path
from types import SimpleNamespace

import pytest
from _tree import tree_digest

from hrisafe.analysis import sweep
from hrisafe.cli import main
from hrisafe.commands.demo import THESIS_QUESTION
from hrisafe.io import write_text

NOTES = "the user's notes\n"


def _user_folder(path: Path, earlier: str) -> dict[str, str]:
    """A folder holding a user's notes beside an earlier output file; its digest."""
    path.mkdir(parents=True)
    (path / "notes.txt").write_text(NOTES)
    (path / earlier).write_text("an earlier result\n")
    return tree_digest(path)


def _aside(path: Path) -> Path:
    (aside,) = [p for p in path.parent.iterdir() if p.name.startswith(f"{path.name}.old-")]
    return aside


def test_simulate_default_folders_are_new_and_overwrite_moves_aside(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["simulate", "static_push", "--set", "duration=0.05"]
    assert main(argv) == 0 and main(argv) == 0
    runs = sorted((tmp_path / "runs" / "simulate").iterdir())
    assert len(runs) == 2 and all(r.name.startswith("static_push-") for r in runs)
    printed = [line for line in capsys.readouterr().out.splitlines() if line.startswith("wrote")]
    assert printed == [f"wrote {Path('runs') / 'simulate' / r.name}" for r in runs]
    out = tmp_path / "mine"
    before = _user_folder(out, "summary.json")
    assert main([*argv, "--out", str(out), "--overwrite"]) == 0
    assert tree_digest(_aside(out)) == before
    assert "notes.txt" not in {p.name for p in out.iterdir()}
    assert (out / "summary.json").read_text() != "an earlier result\n"


def test_a_full_disk_is_one_line_and_leaves_the_folder_as_it_was(tmp_path, monkeypatch, capsys):
    # The system refuses the last rename of the run folder (as a full disk or a read-only
    # mount would): exit 2, one line naming the file and the reason; the user's folder is back
    # where it was, as it was (--overwrite moves it aside only for a finished output), and no
    # temporary folder is left.
    import errno
    import os

    out = tmp_path / "mine"
    before = _user_folder(out, "summary.json")
    real_replace = os.replace

    def full_disk(src, dst, *args, **kwargs):
        if Path(dst) == out and str(src).endswith(".tmp"):  # the output, not a move back
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(dst))
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", full_disk)
    argv = ["simulate", "static_push", "--set", "duration=0.05", "--out", str(out), "--overwrite"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "No space left on device" in err and str(out) in err
    assert tree_digest(out) == before
    assert [p.name for p in tmp_path.iterdir()] == ["mine"]


def _sweep_runner(cfg) -> dict:
    return {"scenario": cfg.name, "stiffness_N_m": cfg.admittance.stiffness[1]}


def test_sweep_overwrite_and_resume_keep_user_files(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sweep, "run_scenario_summary", _sweep_runner)
    out = tmp_path / "sw"
    before = _user_folder(out, "rows.jsonl")
    argv = ["sweep", "static_push", "--grid", "admittance.stiffness=100,200", "--workers", "1"]
    assert main([*argv, "--out", str(out), "--overwrite", "--json"]) == 0
    assert tree_digest(_aside(out)) == before
    assert json.loads(capsys.readouterr().out)["ran"] == 2
    (out / "notes.txt").write_text(NOTES)  # a note put into the sweep folder afterwards
    assert main([*argv, "--resume", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert (doc["ran"], doc["reused"]) == (0, 2)
    assert (out / "notes.txt").read_text() == NOTES


@pytest.mark.slow
def test_optimize_overwrite_moves_the_earlier_design_aside(tmp_path):
    out = tmp_path / "opt"
    before = _user_folder(out, "design.json")
    argv = [
        "optimize",
        "--no-confirm",
        *THESIS_QUESTION,
        "--out",
        str(out),
        "--overwrite",
        "--json",
    ]
    assert main(argv) == 0
    assert tree_digest(_aside(out)) == before
    assert json.loads((out / "design.json").read_text())["gains"]


def test_report_keeps_files_beside_the_pdf_and_moves_an_old_pdf_aside(
    tmp_path, monkeypatch, capsys
):
    # The folder policy, not the pages (tests/commands/test_report_command.py builds real PDFs).
    def fake_build_report(out, design, runs, command, campaign=None):
        write_text(out, f"%PDF {len(runs)} run(s)")
        return SimpleNamespace(path=out, pages=1, passed=True, checks=[], verdict="PASS")

    monkeypatch.setattr("hrisafe.reports.report.build_report", fake_build_report)
    run = tmp_path / "run"
    assert main(["simulate", "static_push", "--set", "duration=0.05", "--out", str(run)]) == 0
    folder = tmp_path / "rep"
    before = _user_folder(folder, "report.pdf")
    pdf = folder / "report.pdf"
    assert main(["report", "--run", str(run), "--out", str(pdf)]) == 2  # refused, untouched
    assert tree_digest(folder) == before
    assert main(["report", "--run", str(run), "--out", str(pdf), "--overwrite"]) == 0
    assert (folder / "notes.txt").read_text() == NOTES
    assert _aside(pdf).read_text() == "an earlier result\n"
    assert pdf.read_text() == "%PDF 1 run(s)"
    assert f"wrote {pdf}" in capsys.readouterr().out


def test_reproduce_writes_one_coherent_folder(tmp_path, monkeypatch):
    # The folder policy, not the experiments: a stand-in writes what reproduce writes.
    def fake_reproduce(out, only, **kwargs):
        out = Path(out)
        assert list(out.iterdir()) == []  # this call's own, empty folder
        (out / "reproduce.md").write_text(f"# {only}\n")
        (out / "reproduce.json").write_text("{}")
        paths = {"markdown": out / "reproduce.md", "json": out / "reproduce.json"}
        return SimpleNamespace(reports=[], runs=0, failed_runs=0, wall_time_s=0.0, paths=paths)

    monkeypatch.setattr("hrisafe.thesis.runner.reproduce", fake_reproduce)
    out = tmp_path / "rep"
    before = _user_folder(out, "table7.csv")
    assert main(["reproduce", "--only", "k0", "--out", str(out), "--overwrite"]) == 0
    assert tree_digest(_aside(out)) == before
    assert sorted(p.name for p in out.iterdir()) == ["reproduce.json", "reproduce.md"]


def test_demo_hands_its_folder_and_overwrite_to_optimize(tmp_path, monkeypatch):
    from hrisafe.commands import demo

    seen = []

    def fake_optimize(out, overwrite):
        seen.append((out, overwrite))
        return 2

    monkeypatch.setattr(demo, "_optimize", fake_optimize)
    out = tmp_path / "demo"
    _user_folder(out, "report.pdf")
    assert main(["demo", "--out", str(out), "--overwrite"]) == 2
    assert seen == [(out, True)]
    monkeypatch.chdir(tmp_path)
    assert main(["demo"]) == 2
    (default, overwrite) = seen[1]
    assert default.parent == Path("runs") / "demo" and not overwrite and not default.exists()


@pytest.mark.slow
def test_reproduce_overwrite_for_real(tmp_path):
    out = tmp_path / "rep"
    before = _user_folder(out, "table7.csv")
    argv = ["reproduce", "--quick", "--only", "k0", "--workers", "2", "--out", str(out)]
    assert main([*argv, "--overwrite"]) == 0
    assert tree_digest(_aside(out)) == before
    assert not (out / "table7.csv").exists() and (out / "reproduce.md").is_file()
