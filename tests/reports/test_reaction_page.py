"""The report's link-reaction page: runs of one link contact under different reactions."""

import pytest

from hrisafe.analysis.link_reactions import COLUMNS, ReactionRow, reaction_row, row_cells
from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.formatting import fmt
from hrisafe.reports.inputs import load_run
from hrisafe.reports.reaction_page import LINK_REACTIONS, reaction_runs
from hrisafe.reports.report import build_report

STIFF = ["admittance.stiffness=3955.4", "admittance.damping=124.52", "safety.stop=false"]


@pytest.fixture(scope="module")
def reaction_folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("reactions")
    folders = []
    for mode in ("none", "stop"):
        cfg = load_scenario(
            "link_clamping", overrides=[*STIFF, "duration=2.4", f"reaction.mode={mode}"]
        )
        run_scenario(cfg, out_dir=root / mode)
        folders.append(load_run(root / mode))
    return folders


@pytest.mark.slow  # two link runs and two PDFs: ~13 s of CPU
def test_the_report_compares_the_reactions_from_the_run_folders(reaction_folders, tmp_path):
    none, stop = reaction_folders
    assert reaction_runs([none]) == []  # one reaction: nothing to compare
    rows = {r.config.reaction.mode: reaction_row(r.config, r.summary, r.log) for r in (none, stop)}
    assert rows["none"].stop_time_s is None  # nothing stops it (the tool stop is off)
    assert rows["stop"].stop_time_s == pytest.approx(rows["stop"].link_stop_time_s)
    assert rows["stop"].peak_force_N < rows["none"].peak_force_N
    assert rows["none"].peak_force_N == pytest.approx(none.summary["peak_body_force_N"])
    assert rows["stop"].force_limit_N == 140.0  # ISO/TS 15066 hand_fingers, quasi-static
    result = build_report(tmp_path / "report.pdf", runs=[none, stop])
    assert LINK_REACTIONS in result.page_titles
    assert build_report(tmp_path / "one.pdf", runs=[none]).page_titles.count(LINK_REACTIONS) == 0


def test_the_comparison_gives_units_in_its_titles_and_numbers_in_its_cells():
    # A hand-made row (the stop run of a forearm contact): each number is the row's own,
    # converted to the unit its column title names (tool errors m -> mm).
    row = ReactionRow(
        reaction="stop",
        tool_stop=True,
        peak_force_N=23.447,
        force_limit_N=140.0,
        max_tool_error_m=0.21305,
        final_tool_error_m=0.2,
        stop_time_s=6.084,
        link_stop_time_s=6.084,
        isolated_part="forearm_link",
        verdict="PASS",
    )
    cells = dict(zip(COLUMNS, row_cells(row), strict=True))
    assert cells["peak link force [N]"] == "23.447" and cells["limit [N]"] == "140"
    assert cells["force / limit [-]"] == fmt(23.447 / 140.0)
    assert cells["max tool error [mm]"] == "213.05" and cells["final tool error [mm]"] == "200"
    assert cells["stop at [s]"] == "6.084"
