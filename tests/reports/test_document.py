"""The paginated PDF document: page breaks, continuation titles, headers and footers.

The page geometry is written out here: A4 is 841.89 pt tall, the body runs from 66 pt below the
top to 58 pt above the bottom, 841.89 - 66 - 58 = 717.89 pt; an 8 pt monospace line (the
smallest text a page sets) takes 8 * 1.32 = 10.56 pt, so floor(717.89 / 10.56) = 67 lines fit
on a page. At 8 pt, floor(499.276 / (0.602 * 8)) = 103 monospace characters fit in a line.
"""

import pypdf
import pytest

from hrisafe.reports.document import Document


def _pages(path):
    return [p.extract_text() for p in pypdf.PdfReader(path).pages]


def test_lines_flow_onto_continuation_pages(tmp_path):
    doc = Document("Report title", footer="footer text")
    doc.new_page("Section A")
    # 150 lines asked at 7.5 pt are set at 8 pt: 67 + 67 + 16.
    doc.lines([f"line {i:03d}" for i in range(1, 151)], size=7.5)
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
    assert "line 067" in pages[0] and "line 068" not in pages[0]
    assert "line 068" in pages[1] and "line 134" in pages[1] and "line 135" not in pages[1]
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
    assert "row64" in pages[0] and "row65" in pages[1]  # 67 - 2 header lines = 65 rows


def test_wide_table_is_set_smaller_then_split_into_column_groups(tmp_path):
    doc = Document("T")
    doc.new_page("Wide")
    # 7 columns of 12 chars + 6 gaps of 2 = 96 chars: 499 pt / (0.602 * 96) = 8.6 pt, one table.
    cells = [f"c{i:02d}_" + "x" * 8 for i in range(7)]
    doc.table([f"h{i}" for i in range(7)], [cells])
    # 10 columns = 138 chars: 6.0 pt would fit, but 8 pt is the smallest: 103 characters take
    # 7 columns (96); the other 3 follow, led by the first column (12 + 3 x 14 = 54).
    wide = [f"d{i:02d}_" + "x" * 8 for i in range(10)]
    doc.table([f"g{i}" for i in range(10)], [wide])
    doc.save(tmp_path / "w.pdf")
    (text,) = _pages(tmp_path / "w.pdf")
    rows = [line.split() for line in text.splitlines()]
    assert cells in rows  # one line, every cell in order
    assert wide[:7] in rows and [wide[0], *wide[7:]] in rows
    assert [f"g{i}" for i in range(7)] in rows and ["g0", "g7", "g8", "g9"] in rows


def test_content_before_a_page_is_an_error():
    with pytest.raises(RuntimeError, match="new_page"):
        Document("T").paragraph("orphan")
