"""Behaviour must not change: every figure of ``hrisafe reproduce`` and the default design equal
the values recorded before the reproduction moved (``tests/thesis/data``; tolerances in
``_recorded``).

Three layers of the same check: the analysis of the recorded sweep rows (no simulation, exact,
every experiment of the full and the quick plan, including reproduce.md's text); fresh quick runs
of Tables 8 and 9 (the fast suite) and of every experiment and the full plan (slow), within the
simulated tolerance; and the default design of ``hrisafe optimize`` (exact).
"""

import json

import pytest
from _recorded import (
    EXACT,
    SIMULATED_ABS,
    SIMULATED_REL,
    THESIS_DESIGN,
    design_figures,
    document_figures,
    load,
    mask_wall_time,
    mismatches,
    report,
)

from hrisafe.cli import main
from hrisafe.thesis import runner
from hrisafe.thesis.markdown import render_markdown
from hrisafe.thesis.results import FamilyRuns
from hrisafe.thesis.setup import make_plan


def _plain(value):
    """As reproduce.json holds it (tuples as lists, NaN kept)."""
    return json.loads(json.dumps(value))


def _without_figure_files(experiment: dict) -> dict:
    """An experiment's figures without the PNG list (the recorded rows carry no traces)."""
    return {k: v for k, v in experiment.items() if k != "figures"}


def test_the_comparison_catches_a_changed_figure_and_allows_rounding():
    text = "peak 34.9 N, 2.8 mm"
    recorded = {"a": [1.0, text], "ok": True}
    assert mismatches(recorded, {"a": [1.0 + 1e-12, text], "ok": True}, EXACT) == []
    assert mismatches(recorded, {"a": [1.0 + 1e-6, text], "ok": True}, EXACT)
    assert mismatches(recorded, {"a": [1.0, text], "ok": False}, EXACT)
    assert mismatches(recorded, {"a": [1.0, text]}, EXACT)  # a figure gone
    assert mismatches(recorded, {"a": [1.0, text], "ok": True, "new": 2.0}, EXACT) == []
    # Simulated: a rounding flip of the last printed digit passes; a real change or a word fails.
    loose = {"rel": SIMULATED_REL, "abs_": SIMULATED_ABS, "exact_text": False}
    assert mismatches(recorded, {"a": [1.00001, "peak 35 N, 2.8 mm"], "ok": True}, **loose) == []
    assert mismatches(recorded, {"a": [1.001, "peak 34.9 N, 2.8 mm"], "ok": True}, **loose)
    assert mismatches(recorded, {"a": [1.0, "peak 34.7 N, 2.8 mm"], "ok": True}, **loose)
    assert mismatches(recorded, {"a": [1.0, "peak 34.9 N, 2.8 cm"], "ok": True}, **loose)


@pytest.mark.parametrize("plan", ["quick", "full"])
def test_the_analysis_of_the_recorded_runs_gives_every_recorded_figure(plan, tmp_path):
    recorded = load(f"reproduce_{plan}")
    doc = recorded["document"]
    plan_ = make_plan(doc["quick"])
    families = runner.families(plan_)
    runs = {
        fid: FamilyRuns(families[fid], rows, tmp_path / "no-traces")
        for fid, rows in recorded["family_rows"].items()
    }
    reports, _ = runner.analyse(runner.experiment_names(), plan_, runs, tmp_path)
    new = [_without_figure_files(_plain(r.as_dict())) for r in reports]
    old = [_without_figure_files(e) for e in doc["experiments"]]
    found = mismatches(old, new, EXACT)
    assert not found, report(found)
    # reproduce.md, with the recorded figure files (the runs' traces were not kept).
    for r, e in zip(reports, doc["experiments"], strict=True):
        r.figures = e["figures"]
    markdown = render_markdown(reports, {**doc, "wall_time_s": 0.0})
    assert mask_wall_time(markdown) == recorded["markdown"], report(["reproduce.md's text"])


@pytest.mark.parametrize("plan", ["quick", "full"])
def test_every_run_is_configured_as_recorded(plan):
    """The families' scenario, overrides and grid: what produced the recorded figures."""
    recorded = load(f"reproduce_{plan}")["families"]
    families = runner.families(make_plan(plan == "quick"))
    new = {
        fid: {"scenario": f.scenario, "overrides": list(f.overrides), "grid": f.grid}
        for fid, f in families.items()
    }
    found = mismatches(recorded, _plain(new), EXACT)
    assert not found and list(new) == list(recorded), report(found)


def _simulated(document: dict, recorded: dict, names) -> list[str]:
    old = {e["name"]: e for e in recorded["experiments"]}
    new = {e["name"]: e for e in _plain(document)["experiments"]}
    found = []
    for name in names:
        found += mismatches(
            old[name], new[name], SIMULATED_REL, SIMULATED_ABS, exact_text=False, at=name
        )
    return found


def test_quick_tables_8_and_9_give_the_recorded_figures(quick_tables_8_9):
    recorded = load("reproduce_quick")["document"]
    found = _simulated(quick_tables_8_9.document, recorded, ["table8", "table9"])
    assert not found, report(found)


@pytest.mark.slow
def test_the_quick_reproduction_gives_every_recorded_figure(quick_all):
    recorded = document_figures(load("reproduce_quick")["document"])
    assert quick_all.runs == recorded["runs"] and quick_all.failed_runs == recorded["failed_runs"]
    found = _simulated(quick_all.document, recorded, runner.experiment_names())
    assert not found, report(found)


@pytest.mark.slow
def test_the_full_reproduction_gives_every_recorded_figure(tmp_path):
    result = runner.reproduce(tmp_path / "full", workers=2)
    recorded = document_figures(load("reproduce_full")["document"])
    assert result.runs == recorded["runs"] and result.failed_runs == recorded["failed_runs"]
    found = _simulated(result.document, recorded, runner.experiment_names())
    assert not found, report(found)


def test_the_thesis_design_is_the_recorded_one(tmp_path, capsys):
    code = main([*THESIS_DESIGN, "--out", str(tmp_path / "design")])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    new = design_figures(json.loads(captured.out))
    old = load("design_default")["design"]
    found = mismatches(old, new, EXACT)
    assert not found, report(found)
