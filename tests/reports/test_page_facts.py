"""What the report's pages state, from hand-made inputs: the campaign's worlds counted one way
and why the scenarios' run counts differ, the design's detection delay beside the campaign's
stop latency, the Pareto rows a body-region table does not permit, YAML columns that keep
their parent keys, wide tables split into column groups, and the pressure model's numbers.

Truths: counts of hand-made campaign.csv rows; ISO/TS 15066's neck (front, larynx) limits of
the thesis's table (35 N quasi-static and transient); the cap-area pressure written out here,
p = F / (pi d (2R - d)) with d = F/k.
"""

from __future__ import annotations

import math

from hrisafe.analysis.worst_search import SEARCH_WORLD
from hrisafe.formatting import fmt
from hrisafe.reports.appendix import two_column_page, two_columns, yaml_cells, yaml_parents
from hrisafe.reports.campaign_page import (
    CampaignFolder,
    latency_longer,
    latency_text,
    runs_per_scenario_text,
    scenario_worlds,
    worlds_text,
)
from hrisafe.reports.design_pages import pareto_cells
from hrisafe.reports.document import column_groups
from hrisafe.reports.iso_pages import pressure_model_text


def _rows():
    row = {"scenario": "move", "world": "nominal", "sample": "", "fault": ""}
    fixed = ["nominal", "all_at_worst", "human.mass_scale=1.25", "sensing.latency_steps=2"]
    out = [row | {"scenario": "clamp", "world": w} for w in fixed]
    out += [row | {"scenario": "move", "world": w} for w in fixed if not w.startswith("human")]
    for sc in ("clamp", "move"):
        out += [row | {"scenario": sc, "world": f"sample_{i}", "sample": str(i)} for i in (0, 1)]
    out.append(row | {"scenario": "clamp", "world": "fault x", "fault": "x"})  # not a world
    out.append(row | {"scenario": "clamp", "world": SEARCH_WORLD})  # found, not a fixed world
    return out


def test_worlds_are_counted_one_way_and_the_run_counts_explained():
    s = {"corners": 4, "samples": 2, "uncertainty_set": "u"}
    # 4 fixed worlds are the nominal one and 3 corners; with 2 sampled: 6 worlds.
    assert (
        worlds_text(s)
        == "6 worlds: 4 fixed (the nominal world and 3 corners of u) and 2 sampled from it"
    )
    worlds = scenario_worlds(CampaignFolder(None, s, _rows(), None))
    clamp = worlds["clamp"]
    assert (clamp.fixed, clamp.searched, clamp.sampled, clamp.runs) == (4, 1, 2, 7)
    assert (worlds["move"].fixed, worlds["move"].sampled) == (3, 2)
    assert worlds["move"].left_out == ("human.mass_scale=1.25",) and not worlds["clamp"].left_out
    text = runs_per_scenario_text(worlds, 4)
    assert "clamp 7 = 4 fixed + 1 found by the search + 2 sampled;" in text
    assert "move 5 = 3 fixed + 2 sampled (left out: human.mass_scale=1.25)" in text


def test_the_stop_latency_is_flagged_only_when_longer_than_the_design_assumed():
    s = {"scenarios": {"a": {"stop_latency_s": {"max": 0.291}}, "b": {"stop_latency_s": None}}}
    assert latency_longer(s, 0.008) and not latency_longer(s, 0.3)
    assert not latency_longer(s, None)
    text = latency_text(s, 0.008)
    assert "the design assumed 8 ms" in text and "291 ms (a)" in text and "LONGER" in text
    assert "LONGER" not in latency_text(s, 0.3)
    assert "none (no run stopped)" in latency_text({"scenarios": {"b": {}}}, 0.008)


def test_pareto_rows_above_what_the_table_permits_are_marked():
    header = ["force_limit_N", "steady_error_m", "stop_threshold_N"]
    rows = [[30.0, math.nan, math.nan], [35.0, 0.02, 18.1], [40.0, 0.019, 20.0]]
    design = {"region": "neck_front_larynx", "table": "thesis_table_1"}
    cells, permitted = pareto_cells(header, rows, design)
    assert permitted == 35.0  # min(35 N quasi-static, 35 N transient)
    assert [c[-1] for c in cells] == ["yes", "yes", "NO"]
    assert cells[0][1] == "-" and cells[1][2] == fmt(18.1)
    assert pareto_cells(header, rows, {})[1] is None  # no region: nothing to permit against


def test_yaml_columns_keep_their_parent_keys():
    lines = ["a: 1", "b:", "  c: 2", "  d:", "    e: 3", "    f: 4", "    g: 5", "  h: 6", "i: 7"]
    assert yaml_parents(lines, 5) == ["b:", "  d:"] and yaml_parents(lines, 8) == []
    out = two_columns(lines, 12)
    # 9 lines: 5 on the left; the right column opens inside b.d, so it says so first.
    assert [line[:12].rstrip() for line in out][:5] == ["a: 1", "b:", "  c: 2", "  d:", "    e: 3"]
    right = [line[15:] for line in out]
    assert right[:4] == ["b:  # (continued)", "  d:  # (continued)", "    f: 4", "    g: 5"]
    # A wrapped line is never split between the columns.
    long = ["x: " + "w " * 20, "y: 1"]
    cells = two_columns(long, 12)
    assert all("y: 1" not in c[:12] for c in cells) and sum("y: 1" in c for c in cells) == 1


def test_yaml_paged_over_short_pages_opens_every_column_with_its_section():
    # Pages of 3 rows: every line appears once, in order, and each column that opens inside a
    # section (on a new page too, not only at the column break) starts with its parent keys.
    lines = ["a: 1", "b:", "  c: 2", "  d:", "    e: 3", "    f: 4", "    g: 5", "  h: 6", "i: 7"]
    cells, start, columns = yaml_cells(lines, 24), 0, []
    while start < len(cells):
        page, start = two_column_page(lines, cells, start, 3, 24)
        assert len(page) <= 3
        columns += [[r[:24].rstrip() for r in page], [r[27:] for r in page]]
    body = [c for col in columns for c in col if c and "(continued)" not in c]
    assert body == lines
    for col in columns:
        col = [c for c in col if c]
        if col and col[0] not in ("a: 1",) and col[0].startswith(" "):
            raise AssertionError(f"a column opens inside a section without its parents: {col}")
    assert ["b:  # (continued)", "  d:  # (continued)", "    f: 4"] in columns


def test_wide_tables_split_into_column_groups_led_by_the_row_name():
    assert column_groups([5, 10, 10], 40) == [[0, 1, 2]]
    # 5 + 2 + 10 + 2 + 10 = 29 > 25: the third column goes to a second group after column 0.
    assert column_groups([5, 10, 10], 25) == [[0, 1], [0, 2]]
    assert column_groups([5, 30, 3], 20) == [[0, 1], [0, 2]]


def test_the_pressure_model_is_stated_with_its_own_numbers():
    k, r, f = 10000.0, 0.02, 32.0  # [N/m], [m], [N]
    d = f / k
    p = f / (math.pi * d * (2 * r - d)) / 1e4  # [N/cm^2]
    text = pressure_model_text(k, f)
    assert f"{fmt(p, 'N/cm^2')} at {fmt(f, 'N')}" in text
    assert f"{fmt(k / (2 * math.pi * r) / 1e4, 'N/cm^2')} for a light touch" in text
    assert "ASSUMPTION" in text and "Hertz" in text
