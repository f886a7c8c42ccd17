"""The paginated PDF document: page breaks, continuation titles, headers and footers.

The page geometry is written out here: A4 is 841.89 pt tall, the body runs from 66 pt below the
top to 58 pt above the bottom, 841.89 - 66 - 58 = 717.89 pt; a 7.5 pt monospace line takes
7.5 * 1.32 = 9.9 pt, so floor(717.89 / 9.9) = 72 lines fit on a page.
"""

import pypdf
import pytest

from hrisafe.reports.document import Document


def _pages(path):
    return [p.extract_text() for p in pypdf.PdfReader(path).pages]


def test_lines_flow_onto_continuation_pages(tmp_path):
    doc = Document("Report title", footer="footer text")
    doc.new_page("Section A")
    doc.lines([f"line {i:03d}" for i in range(1, 151)], size=7.5)  # 150 lines: 72 + 72 + 6
    doc.new_page("Section B")
    doc.paragraph("last page")
    n = doc.save(tmp_path / "doc.pdf")
    assert n == 4
    assert doc.page_titles() == [
        "Section A",
        "Section A (continued)",
        "Section A (continued)",
        "Section B",
    ]
    pages = _pages(tmp_path / "doc.pdf")
    assert len(pages) == 4
    for i, text in enumerate(pages, start=1):
        assert f"page {i} of 4" in text
        assert "Report title" in text and "footer text" in text
    assert "line 072" in pages[0] and "line 073" not in pages[0]
    assert "line 073" in pages[1] and "line 144" in pages[1] and "line 145" not in pages[1]
    assert "line 150" in pages[2]
    assert "Section A (continued)" in pages[1]
    assert "last page" in pages[3]


def test_table_repeats_its_header_on_a_continuation_page(tmp_path):
    doc = Document("T")
    doc.new_page("Table")
    # Header + rule take 2 lines; 80 rows need a second page, which repeats both.
    doc.table(("name", "value"), [(f"row{i}", f"{i}") for i in range(80)])
    doc.save(tmp_path / "t.pdf")
    pages = _pages(tmp_path / "t.pdf")
    assert len(pages) == 2
    assert pages[0].count("name") == 1 and pages[1].count("name") == 1
    assert "row69" in pages[0] and "row70" in pages[1]  # 72 - 2 header lines = 70 rows


def test_wide_table_is_set_smaller_not_wrapped(tmp_path):
    doc = Document("T")
    doc.new_page("Wide")
    # 10 columns of 12 chars + 9 gaps of 2 = 138 chars: 499 pt / (0.602 * 138) = 6.0 pt type.
    cells = [f"c{i:02d}_" + "x" * 8 for i in range(10)]
    doc.table([f"h{i}" for i in range(10)], [cells])
    doc.save(tmp_path / "w.pdf")
    (text,) = _pages(tmp_path / "w.pdf")
    row = next(line for line in text.splitlines() if line.startswith("c00_"))
    assert row.split() == cells  # one line, every cell in order


def test_content_before_a_page_is_an_error():
    with pytest.raises(RuntimeError, match="new_page"):
        Document("T").paragraph("orphan")
