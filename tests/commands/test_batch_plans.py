"""Big jobs say their plan and stop at a stated size: ``verify --samples 100000`` printed
nothing and wrote nothing for 10 minutes. The plan's run count is checked against the
campaign's own planner; the estimate against a hand computation."""

from __future__ import annotations

import pytest

from hrisafe.analysis.batch.plan import RUN_OVERHEAD_S, Plan, duration_text
from hrisafe.cli import main
from hrisafe.defaults import MAX_RUNS


def _search_runs(scenarios) -> int:
    """The search's runs: its default budget and the campaign's run of the world found, per
    scenario with a margin (a force limit, or a stop that is on)."""
    from hrisafe.analysis.worst_search import searchable
    from hrisafe.commands.verify import DEFAULT_SEARCH_BUDGET

    searched = [sc for sc in scenarios if searchable(sc.config, sc.limit)]
    return len(searched) * (DEFAULT_SEARCH_BUDGET + 1)


def test_verify_past_the_size_is_refused_at_once_with_its_plan(optimize_folder, tmp_path, capsys):
    from hrisafe.analysis.campaign import plan_campaign, plan_fault_runs
    from hrisafe.analysis.uncertainty import load_uncertainty
    from hrisafe.commands.verify import _fault_list, design_scenarios
    from hrisafe.optimization.design.design_io import load_design

    out = tmp_path / "campaign"
    assert main(["verify", str(optimize_folder), "--samples", "100000", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "add --force" in err
    # The count the campaign would run: its own planners at 0 samples (the worlds, the single
    # faults), plus 100000 per scenario.
    scenarios = design_scenarios(load_design(optimize_folder))
    fixed = len(plan_campaign(scenarios, load_uncertainty("gen3_realistic"), 0, 0))
    faults = len(plan_fault_runs(scenarios, _fault_list(None, scenarios, False)))
    expected = fixed + faults + 100000 * len(scenarios) + _search_runs(scenarios)
    assert err.startswith(f"hrisafe verify: error: {expected} runs (") and f" {MAX_RUNS} " in err
    assert not out.exists()


def test_a_small_verify_says_its_plan_before_it_runs(
    optimize_folder, tmp_path, capsys, monkeypatch
):
    from hrisafe.analysis.campaign import plan_campaign, plan_fault_runs
    from hrisafe.analysis.uncertainty import load_uncertainty
    from hrisafe.commands.verify import _fault_list, design_scenarios
    from hrisafe.optimization.design.design_io import load_design

    # Stopped before a single run (the search's first, or the campaign's): the plan is the
    # first line, with the measured cost.
    def stop(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch = pytest.MonkeyPatch()
    monkeypatch.setattr("hrisafe.analysis.campaign.run_campaign", stop)
    monkeypatch.setattr("hrisafe.analysis.worst_search.search_worlds", stop)
    try:
        code = main(
            ["verify", str(optimize_folder), "--samples", "3", "--out", str(tmp_path / "c")]
        )
    finally:
        monkeypatch.undo()
    assert code == 130
    lines = capsys.readouterr().err.splitlines()
    first = lines[0]
    # The folder it writes into is there, and named, before the first run (search or campaign).
    assert (tmp_path / "c").is_dir() and lines[1] == f"hrisafe verify: writing {tmp_path / 'c'}"
    scenarios = design_scenarios(load_design(optimize_folder))
    runs = len(plan_campaign(scenarios, load_uncertainty("gen3_realistic"), 3, 0))
    runs += len(plan_fault_runs(scenarios, _fault_list(None, scenarios, False)))
    runs += _search_runs(scenarios)
    assert first.startswith(
        f"hrisafe verify: plan: {runs} run(s) (3 scenario(s), each in the nominal world, "
    )
    assert "measured on this design's runs" in first and "on 2 worker(s): about " in first


def test_the_estimate_is_runs_overhead_and_simulated_time_over_the_workers():
    plan = Plan("sweep", 40, "a grid", simulated_s=300.0, workers=4, wall_per_simulated_s=0.5)
    assert plan.estimate_s() == pytest.approx((40 * RUN_OVERHEAD_S + 300.0 * 0.5) / 4)
    assert Plan("sweep", 1, "one", 10.0, workers=8).estimate_s() == pytest.approx(
        Plan("sweep", 1, "one", 10.0, workers=1).estimate_s()
    )  # one run uses one worker
    assert Plan("sweep", 5, "unknown", None, workers=2).estimate_s() is None
    assert "Dask" in Plan("sweep", 5, "cluster", 10.0, workers=None).text()
    assert [duration_text(s) for s in (42.0, 720.0, 12600.0)] == ["42 s", "12 min", "3.5 h"]
    Plan("sweep", MAX_RUNS, "at the bound", 1.0, 1).check_size(force=False)  # not refused
    with pytest.raises(ValueError, match=rf"{MAX_RUNS + 1} runs .* add --force"):
        Plan("sweep", MAX_RUNS + 1, "past it", 1.0, 1).check_size(force=False)
    Plan("sweep", MAX_RUNS + 1, "forced", 1.0, 1).check_size(force=True)
