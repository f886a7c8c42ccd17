"""The report as a reader sees it: the demo's report (a design, its runs and a campaign) is built
once, every page's figure and every table kept as drawn, and checked against what a reader
needs: axes named with their units, legends off the data, text inside its figure's area,
tables with units in their headers (and not in their cells).

Truths: the artists' own extents as matplotlib's renderer places them on the page (a legend's
box, a bar's rectangle, a line's points in display coordinates), and the tables' cells as the
pages pass them to ``Document.table``.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pypdf
import pytest
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from matplotlib.text import Text

from hrisafe.formatting import fmt
from hrisafe.models.body_regions import load_region
from hrisafe.optimization.confirmation import fronts
from hrisafe.optimization.design.design_io import load_design
from hrisafe.reports import document
from hrisafe.reports.campaign_page import load_campaign
from hrisafe.reports.design_pages import certificate_coverage
from hrisafe.reports.inputs import load_run
from hrisafe.reports.report import assess_folders, build_report
from hrisafe.reports.robust_pages import floor_text

#: A unit in brackets at the end of an axis label: ``time [s]``, ``torque [N m]``.
UNIT = re.compile(r"\[[^\]]+\]\s*$")
#: A number followed by a unit in a table cell: the unit belongs in the header.
NUMBER_WITH_UNIT = re.compile(r"^-?\d[\d.]*(e[+-]?\d+)?\s+[A-Za-z%/]")
#: Axis labels that count things (no unit to give).
COUNTS = ("runs (count)",)
#: Share of a straight reference line (a limit, a threshold) a legend may cover [-].
REFERENCE_COVER = 0.3


@dataclass
class Drawn:
    """The demo folder's report as built: its page figures and tables as drawn, its PDF."""

    figures: list
    tables: list
    pdf: Path
    result: object = None  # build_report's ReportResult


@pytest.fixture(scope="module")
def drawn(demo_folder, tmp_path_factory) -> Drawn:
    """The demo folder's report (its design, runs and campaign), kept as drawn."""
    figures, tables = [], []
    save, table = PdfPages.savefig, document.Document.table

    def keep_figure(pdf, fig, *args, **kwargs):
        save(pdf, fig, *args, **kwargs)
        if fig.axes or fig.subfigs:  # a page with plots (text-only pages are not redrawn)
            FigureCanvasAgg(fig).draw()  # a renderer that gives every artist its extent
            figures.append(fig)

    def keep_table(doc, header, rows, **kwargs):
        tables.append((doc.pages[-1].title, list(header), [list(r) for r in rows]))
        return table(doc, header, rows, **kwargs)

    root = tmp_path_factory.mktemp("legibility")
    design = load_design(_with_fronts(demo_folder, root / "design"))
    runs = [load_run(p) for p in design.run_dirs]
    campaign = load_campaign(demo_folder / "campaign")
    out = root / "report.pdf"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(PdfPages, "savefig", keep_figure)
        mp.setattr(document.Document, "table", keep_table)
        result = build_report(out, design, runs, campaign=campaign)
    return Drawn(figures, tables, out, result)


def _with_fronts(folder: Path, copy: Path) -> Path:
    """A copy of the design folder whose design.json has precision fronts (as optimize
    --fronts writes them), so that their page is drawn too: three panels across the page."""
    shutil.copytree(folder, copy)
    record = json.loads((copy / "design.json").read_text())
    record["fronts"] = {
        axis: {
            "label": label,
            "flat_reason": None,
            "points": [
                {"value": v, "infeasible": "infeasible" if i == 3 else None}
                | {"predicted_error_m": 1e-3 * (1.7 + 0.1 * i), "confirmed_error_m": 1.9e-3}
                for i, v in enumerate((0.0, 1.0, 2.0, 3.0))
            ],
        }
        for axis, label in fronts.AXES.items()
    }
    (copy / "design.json").write_text(json.dumps(record))
    return copy


def _areas(fig):
    """(figure area, its plotted axes) of a page and each of its sub-figures."""
    yield fig, [ax for ax in fig.axes if ax.axison]
    for sub in fig.subfigs:
        yield from _areas(sub)


def _plotted_axes(figures) -> list[Axes]:
    return [ax for fig in figures for _, axes in _areas(fig) for ax in axes]


def test_the_report_has_the_figures_a_reader_expects(drawn):
    # Per run: positions (4 panels), forces (1), torques (2); two histograms; the Pareto front.
    figures = drawn.figures
    axes = _plotted_axes(figures)
    assert len(axes) >= 4 * (4 + 1 + 2) + 2 + 2


def test_every_axis_is_named_with_its_unit(drawn):
    figures = drawn.figures
    for ax in _plotted_axes(figures):
        y = ax.get_ylabel().replace("\n", " ")
        assert UNIT.search(y) or y in COUNTS, (ax.get_title(), y)
        shows_x = any(t.get_visible() and t.get_text() for t in ax.get_xticklabels())
        if shows_x:  # panels stacked over a shared time axis name it once, at the bottom
            assert UNIT.search(ax.get_xlabel()), (ax.get_title(), y, ax.get_xlabel())


def _line_points(line: Line2D, renderer) -> np.ndarray:
    """A line's points in display coordinates, each segment sampled (a straight reference
    line is two points at the axes' edges)."""
    xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy) < 2:
        return xy
    s = np.linspace(0.0, 1.0, 50)[:, None]
    return np.concatenate([a + s * (b - a) for a, b in zip(xy[:-1], xy[1:], strict=True)])


def _inside(points: np.ndarray, box) -> np.ndarray:
    return (
        (points[:, 0] > box.x0)
        & (points[:, 0] < box.x1)
        & (points[:, 1] > box.y0)
        & (points[:, 1] < box.y1)
    )


def test_legends_do_not_hide_the_data(drawn):
    figures = drawn.figures
    renderer = figures[0].canvas.get_renderer()  # the same dpi for every page
    checked = 0
    for ax in _plotted_axes(figures):
        legend = ax.get_legend()
        if legend is None:
            continue
        box = legend.get_window_extent(renderer)
        frame = ax.get_window_extent(renderer)
        for line in ax.get_lines():
            points = _line_points(line, renderer)
            points = points[_inside(points, frame.padded(-1.0))]  # what the axes show
            if not len(points) or not line.get_visible() or line.get_linestyle() == "None":
                continue
            covered = float(np.mean(_inside(points, box)))
            straight = len(line.get_xydata()) == 2
            limit = REFERENCE_COVER if straight else 0.0
            assert covered <= limit, (ax.get_title(), ax.get_ylabel(), line.get_label(), covered)
        for patch in ax.patches:
            if isinstance(patch, Rectangle) and patch.get_height() > 0:
                assert not box.overlaps(patch.get_window_extent(renderer)), ax.get_title()
        checked += 1
    assert checked >= 10


def test_text_stays_inside_its_figure_area(drawn):
    # A run's plots are stacked on the page: a time axis' label or tick labels outside its
    # sub-figure run into the next plot (or off the page).
    figures = drawn.figures
    renderer = figures[0].canvas.get_renderer()  # the same dpi for every page
    for fig in figures:
        for area, axes in _areas(fig):
            if area is fig:
                continue
            outer = area.bbox.padded(1.0)
            for ax in axes:
                box = ax.get_tightbbox(renderer)
                assert outer.containsx(box.x0) and outer.containsx(box.x1), ax.get_title()
                assert outer.containsy(box.y0) and outer.containsy(box.y1), (
                    ax.get_title(),
                    ax.get_ylabel(),
                    box,
                    outer,
                )
            for text in area.texts:  # a sub-figure's title
                box = text.get_window_extent(renderer)
                assert outer.containsy(box.y0) and outer.containsy(box.y1), text.get_text()


def _labels(ax, renderer) -> list:
    """An axes' own labels and drawn tick labels (what runs into a neighbour; matplotlib keeps
    tick labels outside the view limits, undrawn)."""
    frame = ax.get_window_extent(renderer).padded(1.0)
    shown = [ax.xaxis.label, ax.yaxis.label]
    shown += [t for t in ax.get_xticklabels() if frame.containsx(_middle(t, renderer)[0])]
    shown += [t for t in ax.get_yticklabels() if frame.containsy(_middle(t, renderer)[1])]
    return [t for t in shown if t.get_visible() and t.get_text()]


def _middle(text, renderer) -> tuple[float, float]:
    box = text.get_window_extent(renderer)
    return 0.5 * (box.x0 + box.x1), 0.5 * (box.y0 + box.y1)


def test_panels_side_by_side_keep_their_labels_apart(drawn):
    # Panels in one figure (the fronts, the histograms, stacked run panels): no label or tick
    # label of one axes lies on another axes' frame or labels.
    figures = drawn.figures
    renderer = figures[0].canvas.get_renderer()
    clashes, pairs = [], 0
    for fig in figures:
        for _, axes in _areas(fig):
            for i, a in enumerate(axes):
                for b in axes[i + 1 :]:
                    pairs += 1
                    for one, other in ((a, b), (b, a)):
                        frame = other.get_window_extent(renderer)
                        theirs = [
                            (t.get_text(), t.get_window_extent(renderer))
                            for t in _labels(other, renderer)
                        ]
                        for t in _labels(one, renderer):
                            box = t.get_window_extent(renderer)
                            if box.overlaps(frame):
                                clashes.append((t.get_text(), "frame of", other.get_ylabel()))
                            clashes += [(t.get_text(), u) for u, o in theirs if box.overlaps(o)]
    assert pairs >= 10
    assert clashes == []


def _numeric(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


def test_tables_give_units_in_their_headers_not_in_their_cells(drawn):
    tables = drawn.tables
    assert len(tables) >= 8
    for page, header, rows in tables:
        for i, name in enumerate(header):
            cells = [r[i] for r in rows]
            assert not any(NUMBER_WITH_UNIT.match(c) for c in cells), (page, name, cells)
            measured = [v for v in map(_numeric, cells) if v is not None and v != int(v)]
            if measured and header[-1] != "unit":  # a table with a unit column gives it there
                assert "[" in name, (page, header, name, cells)


def test_the_first_page_gives_the_verdict_and_the_key_results_as_assessed(drawn, demo_folder):
    # The verdict is assess()'s over the same folders; the key results are each run's
    # summary.json numbers (margin = limit - peak, computed here); the campaign sentence
    # gives the bound with its confidence and the number of sampled worlds it rests on.
    design = load_design(demo_folder)
    runs = [load_run(p) for p in design.run_dirs]
    campaign = json.loads((demo_folder / "campaign" / "campaign.json").read_text())
    verdict = assess_folders(design, runs, campaign).verdict
    first = " ".join(pypdf.PdfReader(drawn.pdf).pages[0].extract_text().split())
    assert f"Overall verdict: {verdict}" in first and verdict == campaign["verdict"]
    for run in runs:
        s = run.summary
        if s.get("peak_body_force_N") is None:
            continue
        margin = s["force_limit_N"] - s["peak_body_force_N"]
        row = f"{run.name} {fmt(s['peak_body_force_N'])} {fmt(s['force_limit_N'])} {fmt(margin)}"
        assert row in first, row
    n = campaign["samples"]
    assert f"{campaign['runs']} runs" in first
    assert (
        f"From these {n} sampled worlds, P(violation) <= "
        f"{fmt(campaign['violation_probability_bound'])} with confidence "
        f"{fmt(campaign['confidence'])}" in first
    ) == (n > 0)


def test_the_false_stop_floor_reads_as_its_parts_add_up(demo_folder):
    # design.json robustness: floor (the notes' number) is the sum of floor_parts; floor_N is
    # it plus the unmodelled mass's share in motion. The text's numbers add up the same way.
    r = json.loads((demo_folder / "design.json").read_text())["robustness"]
    text = floor_text(r)
    numbers = [float(x) for x in re.findall(r"(-?\d+(?:\.\d+)?(?:e-?\d+)?) N\b", text)]
    total, static, *parts, moving = numbers
    assert total == pytest.approx(static + moving, abs=1e-3)
    assert static == pytest.approx(sum(parts), abs=1e-3)
    assert static == pytest.approx(r["floor"], rel=1e-4)
    assert total == pytest.approx(r["floor_N"], rel=1e-4)


def test_the_certificates_coverage_is_the_range_they_were_computed_over(demo_folder):
    # The robust_stability certificate's own detail names the stiffness range it covers
    # (hrisafe.optimization.certificates); the design records it, it spans the set's band
    # (k_H x stiffness_scale), and the report's sentence names that range.
    d = json.loads((demo_folder / "design.json").read_text())
    stability = d["certificates"]["robust_stability"]
    (k_max,) = re.findall(r"of \[0, ([\d.e+]+)\] N/m", stability["detail"])
    scale = d["robustness"]["stiffness_scale"]
    k = load_region(d["region"], d["table"]).spring_constant
    assert scale > 1.0
    assert float(k_max) == pytest.approx(k * scale, rel=1e-5)
    assert stability["stiffness_max_N_per_m"] == pytest.approx(k * scale, rel=1e-12)
    text = certificate_coverage(d)
    assert f"[0, {fmt(k * scale)}] N/m" in text and f"x {scale:g}" in text
    assert "not on a Lyapunov certificate" not in text
    # A record certified over the table's k only (no recorded range) says what is not covered.
    del stability["stiffness_max_N_per_m"]
    text = certificate_coverage(d)
    assert f"[0, {fmt(k)}] N/m" in text and "not on a Lyapunov certificate" in text


def test_annotations_do_not_overlap_each_other(drawn):
    # The force plot names its peak, the first impact and the force held after a stop: each
    # must be readable, not printed over another.
    figures = drawn.figures
    renderer = figures[0].canvas.get_renderer()
    annotated = 0
    for ax in _plotted_axes(figures):
        boxes = [t.get_window_extent(renderer) for t in ax.texts if t.get_text()]
        for i, a in enumerate(boxes):
            for b in boxes[i + 1 :]:
                assert not a.overlaps(b), (ax.get_title(), [t.get_text() for t in ax.texts])
        annotated += len(boxes) >= 2
    assert annotated >= 2  # the clamping runs (peak, held) and the collision (impact, peak)


def test_a_failing_report_names_its_failed_checks_on_the_first_page(demo_folder, tmp_path):
    # A certificate that does not hold (design.json edited): the first page says FAIL, names
    # that check, and the checks page lists it as FAIL.
    folder = shutil.copytree(demo_folder, tmp_path / "design")
    record = json.loads((folder / "design.json").read_text())
    record["certificates"]["passivity"]["holds"] = False
    (folder / "design.json").write_text(json.dumps(record))
    result = build_report(tmp_path / "r.pdf", load_design(folder), [])
    first, checks = (
        " ".join(p.extract_text().split()) for p in pypdf.PdfReader(result.path).pages[:2]
    )
    (failed,) = [c.what for c in result.checks if c.passed is False]
    assert "Overall verdict: FAIL" in first and "1 of" in first and failed[:40] in first
    assert "FAIL: the checks named above fail" in first
    assert f"FAIL {failed[:40]}" in checks


#: The smallest text a page may set [pt] (printed, the figures drawn at their page size).
MIN_TEXT_PT = 8.0


def _font_sizes(pdf: Path) -> list[tuple[float, str]]:
    """(size [pt], text) of every text run the PDF draws: the font size times the scale of its
    text and current transformation matrices, as a reader renders it."""
    sizes = []

    def visit(text, cm, tm, font, size):
        if text.strip():
            a, b = tm[0] * cm[0] + tm[1] * cm[2], tm[0] * cm[1] + tm[1] * cm[3]
            sizes.append((float(size) * float(np.hypot(a, b)), text.strip()))

    for page in pypdf.PdfReader(pdf).pages:
        page.extract_text(visitor_text=visit)
    return sizes


def test_no_text_under_8_pt_on_any_page(drawn):
    # Every text object of the figures as drawn (legends, annotations, ticks, titles) ...
    small = []
    for fig in drawn.figures:
        for text in fig.findobj(lambda a: isinstance(a, Text)):
            if text.get_visible() and text.get_text().strip():
                if text.get_fontsize() < MIN_TEXT_PT - 1e-9:
                    small.append((text.get_text(), text.get_fontsize()))
    assert small == []
    # ... and every text run in the PDF itself, tables and the appendix included.
    sizes = _font_sizes(drawn.pdf)
    assert len(sizes) > 500
    assert [s for s in sizes if s[0] < MIN_TEXT_PT - 1e-3] == []


def _force_axes(figures) -> list[Axes]:
    return [ax for ax in _plotted_axes(figures) if ax.get_ylabel() == "force magnitude [N]"]


def _references(ax) -> list[Line2D]:
    """The horizontal reference lines (threshold, limit) of a force plot: axhline's two points
    at one height."""
    out = []
    for line in ax.get_lines():
        y = np.asarray(line.get_ydata(), dtype=float)
        if len(y) == 2 and y[0] == y[1] and list(line.get_xdata()) == [0, 1]:
            out.append(line)
    return out


def test_force_axes_span_their_data_and_show_near_references(drawn):
    axes = _force_axes(drawn.figures)
    assert len(axes) >= 4  # three runs and the campaign's worst
    for ax in axes:
        traces = [
            np.asarray(line.get_ydata(), dtype=float)
            for line in ax.get_lines()
            if len(line.get_ydata()) > 2
        ]
        peak = max(float(np.nanmax(y)) for y in traces)
        low, top = ax.get_ylim()
        assert low == 0.0 and top >= peak
        refs = [float(line.get_ydata()[0]) for line in _references(ax)]
        # A reference within 1.5 x the peak is on the axis; the axis is not stretched past
        # twice the largest of the peak and those references (the collision's 2 N on 0-50 N).
        near = [r for r in refs if r <= 1.5 * max(peak, 1.0)]
        assert all(r < top for r in near), (ax.get_title(), refs, top)
        shown = [r for r in refs if r < top]
        assert top <= 2.0 * max([peak, *shown, 1.0]), (ax.get_title(), peak, refs, top)
        assert all(r <= 2.0 * max(peak, 1.0) for r in shown)  # not stretched to a far limit


def test_annotations_do_not_cross_the_reference_lines(drawn):
    renderer = drawn.figures[0].canvas.get_renderer()
    checked = 0
    for ax in _force_axes(drawn.figures):
        heights = [
            float(ax.transData.transform((0.0, float(line.get_ydata()[0])))[1])
            for line in _references(ax)
        ]
        for text in ax.texts:
            box = text.get_window_extent(renderer)
            for y in heights:
                assert not box.y0 < y < box.y1, (ax.get_title(), text.get_text())
            checked += 1
    assert checked >= 4


def test_the_desired_line_shows_where_the_admittance_line_lies_on_it(drawn):
    checked = 0
    for ax in _plotted_axes(drawn.figures):
        lines = {line.get_label(): line for line in ax.get_lines()}
        if {"desired", "admittance"} <= set(lines):
            desired, admittance = lines["desired"], lines["admittance"]
            # Drawn over it, dashed: the admittance line shows through its gaps.
            assert desired.get_zorder() > admittance.get_zorder()
            assert desired.get_linestyle() not in ("-", "solid")
            assert desired.get_linewidth() < admittance.get_linewidth()
            checked += 1
    assert checked >= 3 * 4  # x, y, z of the three runs and the worst run


def _pdf_pages(pdf: Path) -> list[str]:
    return [" ".join(p.extract_text().split()) for p in pypdf.PdfReader(pdf).pages]


def test_the_worlds_read_one_way_on_every_page(drawn, demo_folder):
    # campaign.json counts the fixed worlds (the nominal one included) as "corners"; the
    # campaign.csv rows give each scenario's runs, counted here.
    s = json.loads((demo_folder / "campaign" / "campaign.json").read_text())
    text = " ".join(_pdf_pages(drawn.pdf))
    fixed, n = s["corners"], s["samples"]
    phrase = f"{fixed + n} worlds: {fixed} fixed (the nominal world and {fixed - 1} corner"
    assert text.count(phrase) >= 2  # the summary and the campaign page
    assert f"{fixed} fixed worlds" in text  # the check behind the verdict
    # No other count of worlds: every "<number> worlds" / "<number> fixed worlds" is one of them.
    # (and the sampled worlds a bound of 0.01 needs, ceil(ln(1 - confidence) / ln(0.99))).
    needed = math.ceil(math.log(1.0 - s["confidence"]) / math.log(1.0 - 0.01))
    counts = {int(m) for m in re.findall(r"(\d+) (?:fixed |sampled )?worlds\b", text)}
    assert counts <= {fixed, n, fixed + n, needed}, counts
    rows = [r for r in load_campaign(demo_folder / "campaign").rows if not r.get("fault")]
    for name, sc in s["scenarios"].items():
        mine = [r for r in rows if r["scenario"] == name]
        fixed_runs = sum(not r["sample"] for r in mine)
        assert sc["runs"] == len(mine)
        assert f"{name} {len(mine)} = {fixed_runs} fixed + {len(mine) - fixed_runs} sampled" in text


def test_a_check_not_applicable_is_not_then_passed(drawn, demo_folder):
    # A run whose body-region trace (contact - push, from its log) never leaves zero touched
    # nothing: its ISO/TS 15066 check is not applicable, and no line of the report passes it.
    design = load_design(demo_folder)
    verdict = assess_folders(design, [load_run(p) for p in design.run_dirs])
    text = " ".join(_pdf_pages(drawn.pdf))
    untouched = 0
    for path in design.run_dirs:
        with np.load(path / "log.npz") as log:
            body = np.linalg.norm(log["contact_force"] - log["push_force"], axis=1)
        name = path.name
        iso = [c for c in verdict.checks if c.what.startswith(f"run {name}: ISO/TS 15066 force")]
        assert len(iso) == 1
        if float(body.max()) < 1e-9:
            untouched += 1
            assert iso[0].passed is None, iso[0].what
            assert f"PASS run {name}: ISO/TS 15066 force" not in text
            assert re.search(rf"{name} no contact - - - - -(?! -)", text)
            assert f"{name}: PASS against" not in text
        else:
            assert iso[0].passed is not None
    assert untouched == 1  # move_to_position: nobody on the path


def test_the_pareto_front_carries_the_stop_threshold_and_marks_rows_not_permitted(
    drawn, demo_folder
):
    import csv

    with (demo_folder / "pareto.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert "stop_threshold_N" in rows[0]
    design = json.loads((demo_folder / "design.json").read_text())
    assert any(r["stop_threshold_N"] for r in rows)
    # The design's own row carries the design's threshold.
    mine = next(r for r in rows if float(r["force_limit_N"]) == design["force_limit_N"])
    assert float(mine["stop_threshold_N"]) == pytest.approx(design["stop_threshold_N"], rel=1e-6)
    region = load_region(design["region"], design["table"])
    permitted = min(region.quasi_static_force, region.transient_force)
    titles = drawn.result.page_titles
    page = next(
        p for p, t in zip(_pdf_pages(drawn.pdf), titles, strict=True) if "Pareto front" in t
    )
    assert "stop threshold [N]" in page and "permitted" in page
    for r in rows:
        # pareto.csv's own permitted column (1/0) is the table's limit, as the page marks it.
        flag = r.pop("permitted")
        assert flag == ("1" if float(r["force_limit_N"]) <= permitted else "0")
        cells = [fmt(float(v)) if v else "-" for v in r.values()]
        mark = "yes" if float(r["force_limit_N"]) <= permitted else "NO"
        assert " ".join([*cells, mark]) in page, (cells, mark)
    assert any(float(r["force_limit_N"]) > permitted for r in rows)  # the test marks some NO


def test_the_bias_reads_one_way_and_the_delays_side_by_side(drawn, demo_folder):
    design = json.loads((demo_folder / "design.json").read_text())
    r = design["robustness"]
    text = " ".join(_pdf_pages(drawn.pdf))
    along, norm = fmt(r["bias_axis"]), fmt(r["floor_parts"]["bias"])
    quoted = re.findall(r"bias along the task axis (\S+) N", text)
    quoted += re.findall(r"up to (\S+) N low \(its bias", text)
    quoted += re.findall(r"(\S+) N along the task axis \(bias_axis", text)
    assert len(quoted) >= 3 and set(quoted) == {along}, quoted
    in_norm = re.findall(r"bias \(norm\) (\S+) N", text) + re.findall(r"(\S+) N in norm", text)
    assert len(in_norm) >= 2 and set(in_norm) == {norm}, in_norm
    assert not re.search(r"\d N low \(bias\)", text)  # the old, second rounding
    # The design's detection delay (1/g + 3 dt, written out here) beside the campaign's.
    config = load_run(load_design(demo_folder).run_dirs[0]).config
    delay = 1.0 / config.estimator.gain + 3.0 * design["period_s"]
    assert f"the design assumed {fmt(1e3 * delay, 'ms')}" in text
    assert "the campaign's longest stop latency is" in text


def test_runs_take_two_pages_and_pages_are_packed(drawn):
    result = drawn.result
    sections = [t.split("; ")[-1].removesuffix(" (continued)") for t in result.page_titles]
    for name in ("move_to_position", "clamping", "collision"):
        assert sections.count(f"Run: {name}") == 2, name  # was three, the last half empty
    # The worst run opens with why it is shown, not a page of its own for that paragraph.
    worst = [i for i, t in enumerate(sections) if t.startswith("Campaign: worst run")]
    assert worst and "The worst run: " in _pdf_pages(drawn.pdf)[worst[0]]
    # A page under half full is followed by a run's first page (a run, the campaign's worst
    # too, is laid out from the top of a page of its own): any other section is packed onto it.
    # A run packs onto a page that only a few spilled lines begin (the single-fault table's
    # last three rows were a page of their own): no page but the last is under a fifth full.
    titles, fill = result.page_titles, result.page_fill
    assert min(fill[:-1]) >= 0.2, list(zip(titles, fill, strict=True))
    half = [
        (t, titles[i + 1])
        for i, (t, f) in enumerate(zip(titles[:-1], fill[:-1], strict=True))
        if f < 0.5 and not titles[i + 1].startswith(("Run:", "Campaign: worst run"))
    ]
    assert half == []
