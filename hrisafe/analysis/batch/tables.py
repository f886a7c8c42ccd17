"""The result table of a set of runs: one row per job, written as CSV and Parquet.

A row holds the job's label values (a sweep's grid values), then the runner's summary keys, then
``error`` (empty when the run finished). Vector summary values are flattened into one column per
entry, ``name[i]`` (0-based); a vector label value is JSON-encoded in its one cell. In the CSV an
empty cell is null, booleans are ``true``/``false`` and floats are written with ``repr``
(round-trip exact), so the same rows give the same bytes.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hrisafe.io import atomic_open

#: How the table encodes what a CSV cell cannot hold (written into manifests).
ENCODING = {
    "vector_summary_values": "flattened, one column per entry: name[i], 0-based",
    "vector_grid_values": "JSON-encoded in one cell",
    "null": "empty cell",
}


def plain(value: Any) -> Any:
    """numpy scalars/arrays and tuples as plain JSON-able Python; non-finite floats as None."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        f = float(value)
        return f if math.isfinite(f) else None
    return value


def cell_text(value: Any) -> str:
    """One value as the text of its CSV cell (the encoding of the module docstring)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list | dict):
        return json.dumps(value)
    return str(value)


def is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, bool | int | float | str)


def record_row(record: Mapping, label_keys: Sequence[str]) -> dict[str, Any]:
    """The row of one journal record (``point``, ``summary``, ``error``): flattened summary."""
    row: dict[str, Any] = {k: record["point"].get(k) for k in label_keys}
    for key, value in (record.get("summary") or {}).items():
        if key in row:
            key = f"summary.{key}"
        if isinstance(value, list) and all(is_scalar(v) for v in value):
            for i, v in enumerate(value):
                row[f"{key}[{i}]"] = v
        elif is_scalar(value):
            row[key] = value
        else:
            row[key] = json.dumps(value)
    row["error"] = record.get("error") or ""
    return row


def build_table(
    records: Sequence[Mapping], label_keys: Sequence[str]
) -> tuple[list[dict[str, Any]], list[str]]:
    """Rows (one per record, same order) and the union of their columns, in order of appearance.

    Columns: ``label_keys``, the summary columns as they first appear, ``error`` last.
    """
    rows = [record_row(r, label_keys) for r in records]
    columns: list[str] = list(label_keys)
    seen = set(columns) | {"error"}
    for row in rows:
        for col in row:
            if col not in seen:
                seen.add(col)
                columns.append(col)
    columns.append("error")
    return [{c: row.get(c) for c in columns} for row in rows], columns


def write_csv(path: str | os.PathLike, rows: Sequence[Mapping], columns: Sequence[str]) -> Path:
    """Write the table as CSV atomically (encoding as in the module docstring)."""
    with atomic_open(path, "w", encoding="utf-8", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in rows:
            w.writerow([cell_text(row.get(c)) for c in columns])
    return Path(path)


def write_parquet(
    path: str | os.PathLike, rows: Sequence[Mapping], columns: Sequence[str]
) -> Path | None:
    """Write the table as Parquet atomically if ``pyarrow`` is importable; else return None.

    A column holding only numbers (and nulls) is float64, only booleans bool, otherwise string
    (vector values JSON-encoded as in the CSV). pyarrow is an optional extra, so it is imported
    here and not at the top of the module.
    """
    try:
        import pyarrow as pa  # an optional extra (the docstring)
        import pyarrow.parquet as pq  # the same extra
    except ImportError:
        return None
    arrays = {}
    for col in columns:
        values = [row.get(col) for row in rows]
        present = [v for v in values if v is not None]
        if present and all(isinstance(v, bool) for v in present):
            arrays[col] = pa.array(values, type=pa.bool_())
        elif present and all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in present
        ):
            arrays[col] = pa.array([None if v is None else float(v) for v in values], pa.float64())
        else:
            arrays[col] = pa.array(
                [None if v is None else cell_text(v) for v in values], type=pa.string()
            )
    with atomic_open(path, "wb") as f:
        pq.write_table(pa.table(arrays), f)
    return Path(path)
