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
        doc.lines(two_columns(lines, APPENDIX_COLUMN), size=APPENDIX_SIZE)
        doc.space(8)


def two_columns(lines: Sequence[str], width: int, gap: int = 3) -> list[str]:
    """YAML ``lines`` set in two columns ``width`` characters wide (longer lines wrap with an
    indent), the first half on the left, read down then across. The columns break between two
    lines, never inside a wrapped one, and the right column opens with the parent keys of its
    first line (:func:`yaml_parents`, marked ``# (continued)``), so that each of its keys reads
    with its section."""
    cells: list[tuple[str, int]] = []  # (text, index of its line in ``lines``)
    for i, line in enumerate(lines):
        indent = " " * (len(line) - len(line.lstrip()) + 4)
        wrapped = textwrap.wrap(line, width, subsequent_indent=indent, drop_whitespace=False)
        cells += [(c, i) for c in wrapped or [""]]
    half = (len(cells) + 1) // 2
    while 0 < half < len(cells) and cells[half][1] == cells[half - 1][1]:
        half += 1
    left = [c for c, _ in cells[:half]]
    right = [c for c, _ in cells[half:]]
    if half < len(cells):
        right = [f"{p}  # (continued)" for p in yaml_parents(lines, cells[half][1])] + right
    rows = max(len(left), len(right))
    left += [""] * (rows - len(left))
    right += [""] * (rows - len(right))
    return [
        f"{a.rstrip():<{width}}{' ' * gap}{b.rstrip()}".rstrip()
        for a, b in zip(left, right, strict=True)
    ]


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
