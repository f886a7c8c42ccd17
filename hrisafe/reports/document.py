"""A small flow-layout PDF document on matplotlib's ``PdfPages``: A4 pages, headers, footers.

Content is added top to bottom (headings, wrapped paragraphs, monospace tables and text,
vector figures drawn into a sub-figure of the page, raster images); what does not fit on a
page flows onto a new page with the same title and ``(continued)``. Nothing is drawn until
:meth:`Document.save`, which knows the page count and writes every page's header (report
title, page title) and footer (``page n of N``) before writing the file atomically
(``hrisafe.io.atomic_open``).

Lengths are in PDF points (1/72 in) unless said otherwise. Text is drawn with DejaVu Sans
(matplotlib's bundled font) and DejaVu Sans Mono for tables, embedded as TrueType
(``pdf.fonttype = 42``) so that a PDF reader can extract and search it.
"""

from __future__ import annotations

import io
import os
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import matplotlib
import matplotlib.image
import matplotlib.lines
import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure, FigureBase

from hrisafe.io import atomic_open

#: A4 portrait [pt].
PAGE_WIDTH = 595.276
PAGE_HEIGHT = 841.89
MARGIN_LEFT = 48.0
MARGIN_RIGHT = 48.0
#: Body area between header and footer [pt from the top of the page].
BODY_TOP = 66.0
BODY_BOTTOM = PAGE_HEIGHT - 58.0
BODY_WIDTH = PAGE_WIDTH - MARGIN_LEFT - MARGIN_RIGHT
#: Advance width of DejaVu Sans Mono [em]; of DejaVu Sans, a generous average for wrapping [em].
MONO_ADVANCE = 0.602
SANS_ADVANCE = 0.56
LINE_SPACING = 1.32  # [-] baseline distance / font size
#: Smallest text on a page [pt]: every size asked for below it is set at it (legibility; a
#: table too wide at this size is split into column groups, :meth:`Document.table`).
MIN_TEXT_SIZE = 8.0
MIN_TABLE_SIZE = MIN_TEXT_SIZE  # [pt] smallest font a wide table is shrunk to
FONT = "DejaVu Sans"
MONO = "DejaVu Sans Mono"
CONTINUED = " (continued)"
#: A page that packs a second section (:meth:`Document.new_page`): its header joins the titles.
SECTION_SEPARATOR = "; "
#: A page less full than this share of its body, with this share left, may take the next section.
PACK_FILL = 0.5
PACK_ROOM = 0.4


@dataclass
class _Placed:
    y: float  # [pt from the top] top of the item
    height: float  # [pt]
    draw: Callable[[Figure, float], None]  # draw(fig, y_top)


@dataclass
class _Page:
    title: str
    items: list[_Placed] = field(default_factory=list)


def _fy(y: float) -> float:
    """Figure fraction of a distance ``y`` [pt] from the top of the page."""
    return 1.0 - y / PAGE_HEIGHT


def _fx(x: float) -> float:
    return x / PAGE_WIDTH


class Document:
    """A paginated report (module docstring).

    Args:
        title: shown at the left of every header and in the PDF metadata.
        footer: text at the left of every footer (e.g. the date and a config hash).
    """

    def __init__(self, title: str, footer: str = ""):
        self.title = title
        self.footer = footer
        self.pages: list[_Page] = []
        self._sections: list[str] = []
        self._y = BODY_TOP

    # ------------------------------------------------------------------------------------------
    # Pages and space

    def new_page(self, title: str, pack: bool = False, pack_fill: float = PACK_FILL) -> None:
        """Start a section titled ``title`` on a new page (the title shown in its header).

        With ``pack``, a current page less than ``pack_fill`` full (a fraction of the body;
        default :data:`PACK_FILL`), with at least :data:`PACK_ROOM` left, takes the section
        instead: under a heading, the page's header naming both sections (``A; B``), its
        continuation pages ``B (continued)``.
        """
        self._sections.append(title)
        if pack and self.pages and self.pages[-1].items:
            body = BODY_BOTTOM - BODY_TOP
            if (self._y - BODY_TOP) / body < pack_fill and self._room() >= PACK_ROOM * body:
                page = self.pages[-1]
                page.title = f"{page.title.removesuffix(CONTINUED)}{SECTION_SEPARATOR}{title}"
                self._y += 12.0
                self.heading(title, size=13.0)
                return
        self.pages.append(_Page(title))
        self._y = BODY_TOP

    def sections(self) -> list[str]:
        """The sections' titles, in order (:meth:`new_page`)."""
        return list(self._sections)

    def _continue(self) -> None:
        base = self.pages[-1].title.split(SECTION_SEPARATOR)[-1].removesuffix(CONTINUED)
        self.pages.append(_Page(base + CONTINUED))
        self._y = BODY_TOP

    def _room(self) -> float:
        return BODY_BOTTOM - self._y

    def _ensure(self, height: float) -> None:
        """Start a continuation page unless ``height`` fits (or the page is still empty)."""
        if not self.pages:
            raise RuntimeError("call new_page() before adding content")
        if height > self._room() and self.pages[-1].items:
            self._continue()

    def _place(self, height: float, draw) -> None:
        self.pages[-1].items.append(_Placed(self._y, height, draw))
        self._y += height

    def space(self, height: float = 6.0) -> None:
        """Vertical space [pt] (dropped at the top of a page)."""
        if self.pages and self.pages[-1].items and self._room() > height:
            self._y += height

    # ------------------------------------------------------------------------------------------
    # Text

    def heading(self, text: str, size: float = 11.5) -> None:
        """A bold heading, kept on the same page as at least four lines after it."""
        h = size * LINE_SPACING + 3.0
        self._ensure(h + 4 * 9.0 * LINE_SPACING)
        self._place(h, _text_drawer(text, size, FONT, weight="bold"))

    def paragraph(
        self, text: str, size: float = 8.5, weight: str = "normal", color: str = "black"
    ) -> None:
        """Text wrapped to the body width (sans serif); may continue on the next page."""
        size = legible(size)
        width = max(int(BODY_WIDTH / (SANS_ADVANCE * size)), 20)
        for para in str(text).split("\n"):
            lines = textwrap.wrap(para, width, break_long_words=True) or [""]
            for line in lines:
                self._line(line, size, FONT, weight, color)
        self.space(3.0)

    def line_rows(self, size: float = 8.0, minimum: int = 1) -> int:
        """How many monospace lines of ``size`` [pt] fit in what is left of this page; when fewer
        than ``minimum``, a continuation page starts and its count is returned."""
        h = legible(size) * LINE_SPACING
        if int(self._room() // h) < minimum and self.pages[-1].items:
            self._continue()
        return int(self._room() // h)

    def lines(self, lines: Sequence[str], size: float = 8.0, indent: int = 0) -> None:
        """Pre-formatted monospace lines; lines wider than the body wrap with an indent."""
        size = legible(size)
        width = max(int(BODY_WIDTH / (MONO_ADVANCE * size) + 1e-6), 20)
        for raw in lines:
            raw = str(raw).expandtabs(4)
            first, *rest = textwrap.wrap(
                raw,
                width,
                subsequent_indent=" " * (indent + 4),
                drop_whitespace=False,
                replace_whitespace=False,
                break_on_hyphens=False,
            ) or [""]
            for line in (first, *rest):
                self._line(line.rstrip(), size, MONO)

    def _line(self, text: str, size: float, family: str, weight="normal", color="black"):
        size = legible(size)
        h = size * LINE_SPACING
        self._ensure(h)
        self._place(h, _text_drawer(text, size, family, weight=weight, color=color))

    def table(
        self,
        header: Sequence[str],
        rows: Sequence[Sequence[str]],
        *,
        align: str | None = None,
        size: float = 8.0,
    ) -> None:
        """An aligned monospace table; the header repeats on a continuation page.

        Args:
            header: column titles.
            rows: cells as text (format numbers with :func:`hrisafe.formatting.fmt`).
            align: one character per column, ``l`` or ``r`` (default: first column left, the
                others right).
            size: font size [pt]; a table wider than the body is set smaller (down to
                :data:`MIN_TABLE_SIZE`); one still too wide is set as several tables of
                consecutive columns, each led by the first column (:func:`column_groups`).
        """
        ncol = len(header)
        align = align or ("l" + "r" * (ncol - 1))
        cells = [[str(c) for c in header]] + [[str(c) for c in r] for r in rows]
        for r in cells:
            if len(r) != ncol:
                raise ValueError(f"table row has {len(r)} cells; header has {ncol}: {r!r}")
        widths = [max(len(r[i]) for r in cells) for i in range(ncol)]
        total = sum(widths) + 2 * (ncol - 1)
        size = max(min(size, BODY_WIDTH / (MONO_ADVANCE * max(total, 1))), MIN_TABLE_SIZE)
        fits = int(BODY_WIDTH / (MONO_ADVANCE * size) + 1e-6)
        for group in column_groups(widths, fits):
            self._table([[r[i] for i in group] for r in cells], [align[i] for i in group], size)

    def _table(self, cells: list[list[str]], align: Sequence[str], size: float) -> None:
        widths = [max(len(r[i]) for r in cells) for i in range(len(align))]

        def fmt_row(r):
            out = []
            for c, w, a in zip(r, widths, align, strict=True):
                out.append(c.ljust(w) if a == "l" else c.rjust(w))
            return "  ".join(out).rstrip()

        head = [fmt_row(cells[0]), "  ".join("-" * w for w in widths)]
        h = size * LINE_SPACING
        self._ensure(3 * h)
        self.lines(head, size)
        for r in cells[1:]:
            if h > self._room():
                self._continue()
                self.lines(head, size)
            self.lines([fmt_row(r)], size)
        self.space(4.0)

    def key_values(
        self, pairs: Sequence[tuple[str, str]], size: float = 8.0, columns: int = 1
    ) -> None:
        """``key  value`` lines, keys padded to one width (monospace); with ``columns`` 2, set
        in two columns read down then across (a pair never split between them), each pair
        wrapping within its column."""
        if not pairs:
            return
        w = max(len(k) for k, _ in pairs)
        if columns == 1:
            self.lines([f"{k.ljust(w)}  {v}" for k, v in pairs], size, indent=w + 2)
            self.space(4.0)
            return
        if columns != 2:
            raise ValueError(f"key_values: columns must be 1 or 2, got {columns!r}")
        size = legible(size)
        gap = 3
        width = (int(BODY_WIDTH / (MONO_ADVANCE * size) + 1e-6) - gap) // 2
        entries = [
            textwrap.wrap(
                f"{k.ljust(w)}  {v}",
                width,
                subsequent_indent=" " * min(w + 2, width // 2),
                break_on_hyphens=False,
            )
            or [k]
            for k, v in pairs
        ]
        total, split, count = sum(len(e) for e in entries), len(entries), 0
        for i, e in enumerate(entries):  # the first pair that starts past half the lines
            if count >= total / 2:
                split = i
                break
            count += len(e)
        left = [line for e in entries[:split] for line in e]
        right = [line for e in entries[split:] for line in e]
        rows = max(len(left), len(right))
        left += [""] * (rows - len(left))
        right += [""] * (rows - len(right))
        self.lines(
            [f"{a:<{width}}{' ' * gap}{b}".rstrip() for a, b in zip(left, right, strict=True)],
            size,
        )
        self.space(4.0)

    # ------------------------------------------------------------------------------------------
    # Figures

    def image_of(
        self, fig: Figure, width: float = BODY_WIDTH, dpi: int = 160, min_scale: float = 0.75
    ) -> None:
        """A matplotlib figure as a raster image ``width`` [pt] wide (aspect kept).

        Used for figures made elsewhere (``hrisafe.diagrams.plots``), which cannot be moved onto
        a page's figure. An image that does not fit in the rest of the page is shrunk to fit
        if that keeps at least ``min_scale`` of its size, else it goes on a new page (shrunk
        to the body if taller than a whole page).
        """
        image = _render_png(fig, dpi)
        h_px, w_px = image.shape[:2]
        height = width * h_px / w_px
        body = BODY_BOTTOM - BODY_TOP
        if height > body:
            width, height = width * body / height, body
        room = self._room()
        if height > room >= min_scale * height:
            width, height = width * room / height, room
        self._ensure(height)
        left = MARGIN_LEFT + 0.5 * (BODY_WIDTH - width)

        def draw(page_fig: Figure, y: float) -> None:
            ax = page_fig.add_axes(
                (_fx(left), _fy(y + height), width / PAGE_WIDTH, height / PAGE_HEIGHT)
            )
            ax.imshow(image, interpolation="antialiased")
            ax.set_axis_off()

        self._place(height, draw)
        self.space(4.0)

    def figure(self, height: float, draw: Callable[[FigureBase], object]) -> None:
        """A vector figure ``height`` [pt] tall over the body width.

        ``draw(subfigure)`` draws into a matplotlib ``SubFigure`` that covers the area (e.g. a
        ``hrisafe.diagrams.plots`` function given ``fig=``); its lines and text stay vector
        graphics in the PDF, and its text stays searchable.
        """
        self._ensure(height)

        def placed(page_fig: Figure, y: float) -> None:
            # A sub-figure fills its grid cell (grid margins do not apply to it): carve the
            # area out of a 3 x 3 grid whose middle cell it is.
            grid = page_fig.add_gridspec(
                3,
                3,
                width_ratios=(MARGIN_LEFT, BODY_WIDTH, MARGIN_RIGHT),
                height_ratios=(y, height, max(PAGE_HEIGHT - y - height, 1e-6)),
                left=0.0,
                right=1.0,
                bottom=0.0,
                top=1.0,
                wspace=0.0,
                hspace=0.0,
            )
            draw(page_fig.add_subfigure(grid[1, 1]))

        self._place(height, placed)
        self.space(4.0)

    def plot(self, height: float, draw: Callable[[Figure, tuple], None]) -> None:
        """A vector plot ``height`` [pt] tall over the body width.

        ``draw(fig, rect)`` adds its axes inside ``rect = (left, bottom, width, height)``
        (figure fractions of the page).
        """
        self._ensure(height)

        def placed(page_fig: Figure, y: float) -> None:
            rect = (
                _fx(MARGIN_LEFT),
                _fy(y + height),
                BODY_WIDTH / PAGE_WIDTH,
                height / PAGE_HEIGHT,
            )
            draw(page_fig, rect)

        self._place(height, placed)
        self.space(4.0)

    # ------------------------------------------------------------------------------------------
    # Output

    def page_fill(self) -> list[float]:
        """How much of each page's body its content covers, in [0, 1]."""
        body = BODY_BOTTOM - BODY_TOP
        out = []
        for page in self.pages:
            bottom = max((item.y + item.height for item in page.items), default=BODY_TOP)
            out.append(min((bottom - BODY_TOP) / body, 1.0))
        return out

    def page_titles(self) -> list[str]:
        """The title of every page, in order."""
        return [p.title for p in self.pages]

    def save(self, path: str | os.PathLike, metadata: dict | None = None) -> int:
        """Render every page and write the PDF atomically; returns the page count."""
        if not self.pages:
            raise RuntimeError("the document has no pages")
        n = len(self.pages)
        meta = {"Title": self.title, "Creator": "hrisafe"}
        meta.update(metadata or {})
        rc = {"pdf.fonttype": 42, "font.family": FONT, "axes.unicode_minus": False}
        with matplotlib.rc_context(rc), atomic_open(path, "wb") as f:
            with PdfPages(f, metadata=meta) as pdf:
                for i, page in enumerate(self.pages, start=1):
                    fig = Figure(figsize=(PAGE_WIDTH / 72.0, PAGE_HEIGHT / 72.0))
                    self._frame(fig, page.title, i, n)
                    for item in page.items:
                        item.draw(fig, item.y)
                    pdf.savefig(fig)
        return n

    def _frame(self, fig: Figure, title: str, number: int, count: int) -> None:
        top = 40.0
        fig.text(_fx(MARGIN_LEFT), _fy(top), self.title, size=8, color="0.35", parse_math=False)
        # The page's title at 10 pt, smaller (down to MIN_TEXT_SIZE) if it would meet the
        # report's title at the left (bold DejaVu Sans: ~0.62 em a character).
        room = BODY_WIDTH - SANS_ADVANCE * 8 * len(self.title) - 12.0  # [pt]
        size = min(10.0, max(MIN_TEXT_SIZE, room / (0.62 * max(len(title), 1))))
        fig.text(
            _fx(PAGE_WIDTH - MARGIN_RIGHT),
            _fy(top),
            title,
            size=size,
            weight="bold",
            ha="right",
            parse_math=False,
        )
        rule_y = _fy(top + 6.0)
        fig.add_artist(
            matplotlib.lines.Line2D(
                [_fx(MARGIN_LEFT), _fx(PAGE_WIDTH - MARGIN_RIGHT)],
                [rule_y, rule_y],
                lw=0.6,
                color="0.5",
                transform=fig.transFigure,
            )
        )
        bottom = PAGE_HEIGHT - 34.0
        fig.text(
            _fx(MARGIN_LEFT),
            _fy(bottom),
            self.footer,
            size=MIN_TEXT_SIZE,
            color="0.35",
            parse_math=False,
        )
        fig.text(
            _fx(PAGE_WIDTH - MARGIN_RIGHT),
            _fy(bottom),
            f"page {number} of {count}",
            size=MIN_TEXT_SIZE,
            ha="right",
        )


def legible(size: float) -> float:
    """``size`` [pt], or :data:`MIN_TEXT_SIZE` if smaller."""
    return max(float(size), MIN_TEXT_SIZE)


def column_groups(widths: Sequence[int], fits: int, gap: int = 2) -> list[list[int]]:
    """Columns of a table (their ``widths`` [characters]) in groups that each fit ``fits``
    characters: consecutive columns, every group after the first led by column 0 (the row's
    name); one group when the whole table fits. A column wider than the rest of a line gets a
    group of its own (its cells then wrap)."""
    groups: list[list[int]] = [[0]]
    used = widths[0] if widths else 0
    for i in range(1, len(widths)):
        if used + gap + widths[i] > fits and len(groups[-1]) > 1:
            groups.append([0])
            used = widths[0]
        groups[-1].append(i)
        used += gap + widths[i]
    return groups


def _text_drawer(text: str, size: float, family: str, weight="normal", color="black"):
    def draw(fig: Figure, y: float) -> None:
        fig.text(
            _fx(MARGIN_LEFT),
            _fy(y + size),
            text,
            size=size,
            family=family,
            weight=weight,
            color=color,
            va="baseline",
            parse_math=False,
        )

    return draw


def _render_png(fig: Figure, dpi: int):
    """The figure rendered to PNG at ``dpi`` and read back as an RGBA array."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    buf.seek(0)
    rgba = matplotlib.image.imread(buf, format="png")  # float32 in [0, 1]
    return (np.clip(rgba, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)  # a quarter of the memory
