"""The reproduction's documents: ``reproduce.md`` (per experiment its set-up, table, comparisons
with the thesis and closed-form checks) and each experiment's CSV table."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence

from hrisafe.thesis.prose import templates
from hrisafe.thesis.results import (
    AGREE_RELATIVE,
    BAND_TOLERANCE,
    CHECK_RELATIVE,
    ExperimentReport,
)

COMPARISON_HEADER = [
    "quantity",
    "thesis",
    "simulated",
    "agree",
    "likely cause / mechanism",
]
CHECK_HEADER = ["closed-form check", "closed form", "simulated", "tolerance", "passed"]
AGREE_MARKS = {True: "agree", False: "DISAGREE", None: "-"}
_T = templates("document")


def csv_text(columns: Sequence[str], rows: Sequence[dict]) -> str:
    """An experiment's rows as CSV (empty cells for missing or non-finite numbers)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        cells = []
        for c in columns:
            v = row.get(c)
            if v is None:
                cells.append("")
            elif isinstance(v, bool):
                cells.append("true" if v else "false")
            elif isinstance(v, float):
                cells.append(repr(v) if math.isfinite(v) else "")
            else:
                cells.append(str(v))
        w.writerow(cells)
    return buf.getvalue()


def _md_cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _md_table(rows: Sequence[Sequence[str]]) -> str:
    head, *body = rows
    lines = ["| " + " | ".join(_md_cell(c) for c in head) + " |"]
    lines.append("|" + "|".join(" --- " for _ in head) + "|")
    lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in body]
    return "\n".join(lines)


def _opening(reports: Sequence[ExperimentReport], document: dict) -> list[str]:
    summary = _T(
        "summary",
        runs=document["runs"],
        failed=document["failed_runs"],
        wall=document["wall_time_s"],
        agree=sum(r.agree for r in reports),
        disagree=sum(r.disagree for r in reports),
        other=sum(1 for r in reports for c in r.comparisons if c.agree is None),
    )
    if document["quick"]:
        summary = _T("quick") + " " + summary
    rules = _T(
        "rules",
        relative_percent=100 * AGREE_RELATIVE,
        band_percent=100 * BAND_TOLERANCE,
        check_percent=100 * CHECK_RELATIVE,
    )
    return ["# " + _T("title"), "", _T("intro"), "", summary, "", rules, ""]


def _experiment(r: ExperimentReport) -> list[str]:
    lines = [f"## {r.title}", ""]
    if r.setup:
        lines += [r.setup, ""]
    if r.display:
        lines += [_md_table(r.display), ""]
    if r.comparisons:
        table = [COMPARISON_HEADER]
        for c in r.comparisons:
            table.append([c.quantity, c.thesis, c.simulated, AGREE_MARKS[c.agree], c.cause])
        lines += [_md_table(table), ""]
    if r.checks:
        table = [CHECK_HEADER]
        for c in r.checks:
            table.append(
                [
                    c.quantity,
                    f"{c.closed_form:.4g} {c.unit}".strip(),
                    f"{c.simulated:.4g} {c.unit}".strip(),
                    f"{100 * c.tolerance:g}%",
                    "yes" if c.passed else "NO",
                ]
            )
        lines += [_md_table(table), ""]
    files = ([r.csv] if r.csv else []) + r.figures
    if files:
        lines += ["Files: " + ", ".join(f"[{f}]({r.name}/{f})" for f in files), ""]
    for note in r.notes:
        lines += [f"Note: {note}", ""]
    return lines


def render_markdown(reports: Sequence[ExperimentReport], document: dict) -> str:
    """The ``reproduce.md`` text of ``reports`` (``document``: runs, failures, wall time)."""
    lines = _opening(reports, document)
    for r in reports:
        lines += _experiment(r)
    return "\n".join(lines).rstrip() + "\n"
