"""``hrisafe iso`` through ``hrisafe.cli.main``: JSON against the analysis functions and
hand-computed values, the text table, and one-line errors with exit code 2."""

import json
import math

import pytest

from hrisafe.analysis import iso15066_limits
from hrisafe.cli import main
from hrisafe.models.body_regions import region_names


def _json(capsys, *argv):
    assert main(["iso", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_all_regions_match_analysis(capsys):
    rows = _json(capsys)
    assert [r["region"] for r in rows] == list(region_names("iso_ts_15066"))
    expected = {lim.region: lim.to_dict() for lim in iso15066_limits.all_region_limits()}
    for row in rows:
        for key in ("max_speed_m_s", "energy_limit_J", "quasi_static_force_N", "transient_force_N"):
            assert key in row
        exp = expected[row["region"]]
        assert set(row) == set(exp)
        for key, value in exp.items():
            if isinstance(value, float):
                assert row[key] == pytest.approx(value, rel=1e-12), key
            else:
                assert row[key] == value, key


def test_json_default_is_all_and_not_permitted_is_null(capsys):
    rows = _json(capsys, "--all")
    assert rows == _json(capsys)
    neck = next(r for r in rows if r["region"] == "neck")
    assert neck["transient_force_N"] is None
    assert neck["max_speed_m_s"] is None and neck["energy_limit_J"] is None
    assert "not permitted" in neck["note"]


def test_json_one_region_by_hand(capsys):
    (row,) = _json(capsys, "--region", "back_shoulders")
    # E = 420^2 / (2 * 35000) = 2.52 J; mu = 40 * 3.24575 / 43.24575; v = 420 / sqrt(mu * 35000)
    assert row["energy_limit_J"] == pytest.approx(2.52)
    mu = 40 * 3.24575 / 43.24575
    assert row["reduced_mass_kg"] == pytest.approx(mu, rel=1e-9)
    assert row["max_speed_m_s"] == pytest.approx(420 / math.sqrt(mu * 35000), rel=1e-9)
    assert row["direction"] == [0.0, 1.0, 0.0]


def test_payload_effective_mass_direction_and_table(capsys):
    (row,) = _json(capsys, "--region", "chest", "--payload", "0.5")
    assert row["robot_effective_mass_kg"] == pytest.approx(6.4915 / 2 + 0.5)
    assert row["operational_space_mass_kg"] == pytest.approx(
        iso15066_limits.operational_space_mass((0, 1, 0), payload=0.5), rel=1e-12
    )
    (row,) = _json(capsys, "--region", "chest", "--effective-mass", "10")
    # mu = 40 * 10 / 50 = 8 kg; v = 280 / sqrt(8 * 25000)
    assert row["robot_effective_mass_kg"] == 10.0
    assert row["max_speed_m_s"] == pytest.approx(280 / math.sqrt(8 * 25000))
    (row,) = _json(capsys, "--region", "chest", "--direction", "0,0,2")
    assert row["direction"] == [0.0, 0.0, 1.0]
    assert row["operational_space_mass_kg"] == pytest.approx(
        iso15066_limits.operational_space_mass((0, 0, 1)), rel=1e-12
    )
    (row,) = _json(capsys, "--table", "thesis_table_1", "--region", "neck_front_larynx")
    # IMF 35 N, CC 10 N/mm: E = 35^2 / (2 * 10000) = 0.06125 J
    assert row["table"] == "thesis_table_1"
    assert row["energy_limit_J"] == pytest.approx(0.06125)


def test_text_table(capsys):
    assert main(["iso", "--all"]) == 0
    out = capsys.readouterr().out
    assert "ISO/TS 15066:2016 Annex A" in out  # source above the table
    assert "m_R = M/2 + m_L = 6.4915/2 + 0 = 3.246 kg" in out
    header = next(line for line in out.splitlines() if line.startswith("region"))
    for col in ("F_qs [N]", "F_tr [N]", "k [N/mm]", "m_H [kg]", "mu [kg]", "v_max [m/s]"):
        assert col in header
    # Every numeric column carries its unit (v_max(m_u) and p_tool@F_qs had none).
    columns = header.split("  ")
    columns = [c.strip() for c in columns if c.strip()]
    assert columns[0] == "region" and all(c.endswith("]") for c in columns[1:]), columns
    assert "v_max(m_u) [m/s]" in columns and "p_tool@F_qs [N/cm^2]" in columns
    row = next(line for line in out.splitlines() if line.startswith("back_shoulders"))
    cells = row.split()
    assert cells[1:4] == ["210", "420", "35"]
    assert "1.296" in cells and "2.52" in cells
    neck = next(line for line in out.splitlines() if line.startswith("neck"))
    assert neck.split()[2] == "-"
    # Columns line up: in the header and every data row, the gaps of the rule under the header
    # are blank, so no cell spills into its neighbour's column.
    lines = out.splitlines()
    i = lines.index(header)
    rule = lines[i + 1]
    assert set(rule.replace(" ", "")) == {"-"}
    gaps = [j for j, c in enumerate(rule) if c == " "]
    rows = [line for line in lines if line.split() and line.split()[0] in region_names()]
    assert len(rows) == 12
    for line in (header, *rows):
        assert len(line) <= len(rule)
        assert all(line[j] == " " for j in gaps if j < len(line)), line
    assert main(["iso", "--effective-mass", "4"]) == 0
    assert "m_R = 4 kg (given with --effective-mass)" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--region", "nek"], "unknown body region 'nek' in table iso_ts_15066; known: "),
        (["--table", "iso"], "unknown body-region table 'iso'; known: iso_ts_15066"),
        (["--payload", "-1"], "--payload [kg] must be >= 0; got -1"),
        (["--effective-mass", "0"], "--effective-mass must be > 0; got 0"),
        (["--direction", "0,0"], "--direction must be three numbers"),
        (["--direction", "0,0,0"], "--direction must be a non-zero"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, message):
    assert main(["iso", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("hrisafe iso: error: ")
    assert message in captured.err
    assert captured.err.count("\n") == 1
