"""Tests of hrisafe.analysis.batch.tables: plain values, cells, rows, columns, CSV and Parquet."""

import csv
import sys

import numpy as np
import pytest

from hrisafe.analysis.batch.tables import build_table, cell_text, plain, write_csv, write_parquet


def test_plain_values_are_json_able_python():
    value = plain(
        {"a": np.float64(0.25), "v": np.arange(3), "t": (1, np.True_), "n": np.nan, 3: np.int8(-2)}
    )
    assert value == {"a": 0.25, "v": [0, 1, 2], "t": [1, True], "n": None, "3": -2}
    assert type(value["a"]) is float and type(value["v"][0]) is int and type(value["3"]) is int
    assert type(value["t"][1]) is bool


def test_rows_flatten_vectors_and_columns_keep_order_of_appearance(tmp_path):
    records = [
        {"point": {"k": [50, 60]}, "summary": {"f": 0.1, "tau": [1.0, 2.0]}, "error": None},
        {"point": {"k": 150}, "summary": None, "error": "ValueError: no"},
        {"point": {"k": 300}, "summary": {"k": 3, "extra": True, "d": {"x": 1}}, "error": None},
    ]
    rows, columns = build_table(records, ["k"])
    # Grid key first, summary columns as they first appear (a clash gets "summary."), error last.
    assert columns == ["k", "f", "tau[0]", "tau[1]", "summary.k", "extra", "d", "error"]
    assert rows[0] == {
        "k": [50, 60], "f": 0.1, "tau[0]": 1.0, "tau[1]": 2.0, "summary.k": None,
        "extra": None, "d": None, "error": "",
    }  # fmt: skip
    assert rows[1]["error"] == "ValueError: no" and rows[1]["f"] is None
    assert rows[2]["d"] == '{"x": 1}'
    # The CSV by hand: null is empty, booleans lowercase, floats with repr, vectors as JSON.
    path = write_csv(tmp_path / "t.csv", rows, columns)
    with open(path, newline="", encoding="utf-8") as f:
        lines = list(csv.reader(f))
    assert lines[0] == columns
    assert lines[1] == ["[50, 60]", "0.1", "1.0", "2.0", "", "", "", ""]
    assert lines[3] == ["300", "", "", "", "3", "true", '{"x": 1}', ""]
    assert cell_text(1 / 3) == "0.3333333333333333" and float(cell_text(1 / 3)) == 1 / 3


def test_parquet_only_when_pyarrow_importable(tmp_path, monkeypatch):
    rows = [
        {"k": 50, "v": [1.0, 2.0], "f": 0.2, "s": None, "b": True, "e": ""},
        {"k": 150, "v": [3.0, 4.0], "f": 1 / 15, "s": 0.64, "b": False, "e": ""},
    ]
    columns = ["k", "v", "f", "s", "b", "e"]
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    assert write_parquet(tmp_path / "none.parquet", rows, columns) is None
    assert not (tmp_path / "none.parquet").exists()
    monkeypatch.delitem(sys.modules, "pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    path = write_parquet(tmp_path / "t.parquet", rows, columns)
    table = pq.read_table(path).to_pylist()
    assert table == [
        {"k": 50.0, "v": "[1.0, 2.0]", "f": 0.2, "s": None, "b": True, "e": ""},
        {"k": 150.0, "v": "[3.0, 4.0]", "f": 1 / 15, "s": 0.64, "b": False, "e": ""},
    ]
