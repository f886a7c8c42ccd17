"""The appendix: provenance (date, command, versions, config hashes) and every configuration.

Each ``scenario.yaml`` and ``design.yaml`` is printed in two columns with its decimal numbers
rounded by :func:`hrisafe.formatting.fmt`; the sha256 shown is that of the exact file.
"""

from __future__ import annotations

import platform
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass

from hrisafe.formatting import SIGNIFICANT, fmt
from hrisafe.optimization.design.design_io import DesignFolder
from hrisafe.provenance import versions
from hrisafe.reports.document import Document
from hrisafe.reports.inputs import RunFolder

#: Page title.
APPENDIX = "Appendix: configurations"
#: The appendix's configuration text: font size [pt] and characters per column (two columns
#: fill the body width at this size in DejaVu Sans Mono).
APPENDIX_SIZE = 8.0
APPENDIX_COLUMN = 50
#: Fewer rows than this left on a page: a configuration's columns start on the next one.
MIN_YAML_ROWS = 6


def package_versions() -> dict[str, str]:
    """Versions of the packages installed here (:func:`hrisafe.provenance.versions`) and of
    Python."""
    out = {name: version or "not installed" for name, version in versions().items()}
    out["python"] = platform.python_version()
    return out


@dataclass(frozen=True)
class ReportSources:
    """What a report was made from, as its appendix records it."""

    design: DesignFolder | None
    runs: Sequence[RunFolder]
    generated: str  # the report's date (UTC), as printed
    command: str | None  # the command line that asked for the report


def _provenance(doc: Document, sources: ReportSources) -> None:
    design, runs = sources.design, sources.runs
    doc.heading("Provenance")
    doc.key_values(
        [
            ("generated", sources.generated),
            ("command", sources.command or "-"),
            ("platform", platform.platform()),
        ]
    )
    mine = package_versions()
    theirs = (design.design.get("versions") or {}) if design is not None else {}
    header = ("package", "this report")
    rows = []
    names = list(mine) + [n for n in theirs if n not in mine]
    if theirs:
        header = ("package", "this report", "design (design.json versions)")
        rows = [(n, mine.get(n, "-"), str(theirs.get(n, "-"))) for n in names]
    else:
        rows = [(n, mine[n]) for n in names]
    doc.table(header, rows, align="l" * len(header))
    doc.heading("Resolved configurations (sha256 of the file text)")
    hashes = [(str(r.path / "scenario.yaml"), r.config_hash) for r in runs]
    if design is not None:
        hashes.append((str(design.path / "design.yaml"), design.config_hash))
    doc.table(("file", "sha256"), hashes, align="ll", size=8)


def add_appendix(doc: Document, sources: ReportSources) -> None:
    """Add the appendix: provenance, then every configuration."""
    design, runs = sources.design, sources.runs
    doc.new_page(APPENDIX)
    _provenance(doc, sources)
    doc.heading("Configurations")
    doc.paragraph(
        "The resolved configuration of every run (scenario.yaml as written by the run, "
        "loadable with hrisafe simulate) and the design (design.yaml, loadable with "
        "hrisafe simulate SCENARIO --config design.yaml). Numbers are shown with "
        f"{SIGNIFICANT} significant digits; the sha256 is that of the file as written, whose "
        "numbers are exact.",
        size=8,
    )
    files = []
    if design is not None:
        files.append((design.path / "design.yaml", design.design_yaml, design.config_hash))
    files += [(r.path / "scenario.yaml", r.scenario_text, r.config_hash) for r in runs]
    for path, text, digest in files:
        doc.heading(str(path), size=9.5)
        doc.paragraph(f"sha256 {digest}", size=8)
        lines = rounded_yaml(text).rstrip("\n").splitlines()
        cells, start = yaml_cells(lines, APPENDIX_COLUMN), 0
        while start < len(cells):  # page by page: each page's columns open with their sections
            rows = doc.line_rows(APPENDIX_SIZE, minimum=MIN_YAML_ROWS)
            page, start = two_column_page(lines, cells, start, rows, APPENDIX_COLUMN)
            doc.lines(page, size=APPENDIX_SIZE)
        doc.space(8)


def two_columns(lines: Sequence[str], width: int, gap: int = 3) -> list[str]:
    """YAML ``lines`` set in two balanced columns on one page (:func:`two_column_page` with no
    limit on its rows)."""
    page, _ = two_column_page(lines, yaml_cells(lines, width), 0, None, width, gap)
    return page


def yaml_cells(lines: Sequence[str], width: int) -> list[tuple[str, int]]:
    """``lines`` wrapped to ``width`` characters (with an indent): (text, index of its line)."""
    cells: list[tuple[str, int]] = []
    for i, line in enumerate(lines):
        indent = " " * (len(line) - len(line.lstrip()) + 4)
        wrapped = textwrap.wrap(line, width, subsequent_indent=indent, drop_whitespace=False)
        cells += [(c, i) for c in wrapped or [""]]
    return cells


def two_column_page(
    lines: Sequence[str],
    cells: Sequence[tuple[str, int]],
    start: int,
    rows: int | None,
    width: int,
    gap: int = 3,
) -> tuple[list[str], int]:
    """The page of YAML ``cells`` (:func:`yaml_cells` of ``lines``) from ``cells[start]``, in two
    columns ``width`` characters wide of at most ``rows`` lines (None: no limit), read down then
    across; and the index of the first cell left for the next page. A column breaks between two
    lines, never inside a wrapped one, and one that opens inside a section starts with its
    parent keys (:func:`yaml_parents`, marked ``# (continued)``), so that each of its keys reads
    with its section. What fits is split evenly between the two columns."""

    def head(i: int) -> list[str]:
        if i == 0 or i >= len(cells):
            return []
        return [f"{p}  # (continued)" for p in yaml_parents(lines, cells[i][1])]

    def column(i: int, end: int) -> list[str]:
        return head(i) + [c for c, _ in cells[i:end]]

    def fill(i: int) -> int:
        """The end of the longest column from ``i`` within ``rows`` (at least one line)."""
        if rows is None:
            return len(cells)
        end = min(len(cells), i + max(rows - len(head(i)), 1))
        while i + 1 < end < len(cells) and cells[end][1] == cells[end - 1][1]:
            end -= 1
        return end

    left_end = fill(start)
    stop = fill(left_end) if left_end < len(cells) else left_end
    # Balance the two columns over what fits: the split whose longer column is the shortest.
    best = None
    for half in range(start + 1, stop + 1):
        if half < stop and cells[half][1] == cells[half - 1][1]:
            continue  # not inside a wrapped line
        left, right = column(start, half), column(half, stop)
        if rows is not None and max(len(left), len(right)) > rows and half != left_end:
            continue
        if best is None or max(len(left), len(right)) < max(len(best[0]), len(best[1])):
            best = (left, right)
    left, right = best if best is not None else (column(start, stop), [])
    n = max(len(left), len(right))
    left += [""] * (n - len(left))
    right += [""] * (n - len(right))
    page = [
        f"{a.rstrip():<{width}}{' ' * gap}{b.rstrip()}".rstrip()
        for a, b in zip(left, right, strict=True)
    ]
    return page, stop


def yaml_parents(lines: Sequence[str], index: int) -> list[str]:
    """The block-style parent keys of ``lines[index]`` (outermost first): each nearest line
    above it that is less indented, up to the top level; blank and comment lines skipped."""
    out = []
    depth = len(lines[index]) - len(lines[index].lstrip())
    for line in reversed(lines[:index]):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        indent = len(line) - len(line.lstrip())
        if indent < depth:
            out.append(line.rstrip())
            depth = indent
            if depth == 0:
                break
    return out[::-1]


def rounded_yaml(text: str) -> str:
    """``text`` with every decimal number printed by :func:`fmt` (comments and keys kept)."""
    return _DECIMAL.sub(lambda m: fmt(float(m.group(0))), text)


#: A decimal number in YAML text (a digit and a point; not part of a word or a version).
_DECIMAL = re.compile(r"(?<![\w.])-?(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?(?![\w.])")
