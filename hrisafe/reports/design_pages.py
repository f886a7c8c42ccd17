"""The design's pages: its gains, predicted beside confirmed, the Pareto front, its certificates.

Everything is read from the design folder (``design.json``, ``pareto.csv``) as written by
``hrisafe optimize``; the Pareto front is drawn as a vector plot with named axes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hrisafe.analysis.assessment import permitted_force_limit
from hrisafe.formatting import fmt, verdict
from hrisafe.models.body_regions import load_region
from hrisafe.optimization.design.design_io import DESIGN_METRICS, PARETO_PERMITTED, DesignFolder
from hrisafe.reports.document import Document
from hrisafe.reports.formatting import key_header, key_unit

#: Page titles.
GAIN_DESIGN = "Gain design"
PARETO = "Pareto front"
CERTIFICATES = "Certificates"
#: Height of the Pareto front's plots [pt].
PARETO_HEIGHT = 200.0
#: Columns of the per-scenario confirmed table (those present are shown).
#: Columns of the per-scenario confirmed tables (those present are shown): the forces, then
#: the motion (two tables: one would be set too small to read).
CONFIRMED_FORCE_KEYS = (
    ("peak_body_force_N", "body peak [N]"),
    ("limit_N", "limit [N]"),
    ("within_design_limit", "within limit"),
    ("peak_contact_force_N", "contact peak [N]"),
    ("peak_estimated_force_N", "estimate peak [N]"),
    ("stopped", "stopped"),
)
CONFIRMED_MOTION_KEYS = (
    ("steady_error_m", "steady error [m]"),
    ("settling_time_s", "settled at [s]"),
    ("duration_s", "simulated [s]"),
    ("full_duration_s", "full run [s]"),
)
CONFIRMED_RUN_KEYS = CONFIRMED_FORCE_KEYS + CONFIRMED_MOTION_KEYS
#: Labels of design.json keys on the gain design page.
DESIGN_LABELS = {
    "within_limit": "confirmed peaks within their limits",
    "force_limit_N": "force limit",
    "speed_m_s": "task speed",
    "law": "admittance law",
    "table": "body-region table",
    "iterations": "IPOPT iterations",
    "redesigns": "re-designs after confirmation",
    "solve_time_s": "solve time",
    "confirm_time_s": "confirmation time",
}
#: Units of each certificate's margin (hrisafe.optimization.certificates).
CERTIFICATE_UNITS = {"robust_stability": "- (decay per step)", "passivity": "N s/m"}
#: Axis labels of pareto.csv columns (the column name where none is listed).
#: Headers of pareto.csv columns in the table (:func:`key_header` where none is listed).
PARETO_HEADERS = {
    "force_limit_N": "limit [N]",
    "steady_error_m": "error [m]",
    "peak_force_N": "peak [N]",
    "damping_Ns_m": "B [N s/m]",
    "stiffness_N_m": "K [N/m]",
    "stop_threshold_N": "stop threshold [N]",
}
PARETO_LABELS = {
    "force_limit_N": "force limit of the design [N]",
    "steady_error_m": "worst steady position error [m]",
    "peak_force_N": "predicted peak body force [N]",
    "damping_Ns_m": "damping B [N s/m]",
    "stiffness_N_m": "stiffness K [N/m]",
}


def add_gain_design_pages(doc: Document, design: DesignFolder) -> None:
    """Add the gain design pages: gains, predicted beside confirmed, the Pareto front."""
    d = design.design
    g = d["gains"]
    doc.new_page(GAIN_DESIGN, pack=True)
    doc.paragraph(
        f"Admittance gains designed by hrisafe optimize ({design.path / 'design.json'}): the "
        "values to set on the arm's controller. Predicted: the reduced loop model the "
        "optimiser solves; confirmed: the Drake simulations of the confirmation scenarios. "
        "How far the two agree says how far the optimiser's margins can be trusted.",
        size=8.5,
    )
    doc.heading("Gains per Cartesian axis")
    doc.table(
        ("gain", "x", "y", "z", "unit"),
        [
            ("mass M", *(fmt(v) for v in g["mass"]), "kg"),
            ("damping B", *(fmt(v) for v in g["damping"]), "N s/m"),
            ("stiffness K", *(fmt(v) for v in g["stiffness"]), "N/m"),
        ],
        align="lrrrl",
    )
    pairs = []
    for key, unit in (
        ("law", None),
        ("speed_m_s", "m/s"),
        ("force_limit_N", "N"),
        ("within_limit", None),
        ("region", None),
        ("table", None),
        ("iterations", None),
        ("redesigns", None),
        ("solve_time_s", "s"),
        ("confirm_time_s", "s"),
    ):
        if key in d:
            pairs.append((DESIGN_LABELS.get(key, key), fmt(d[key], unit)))
    doc.key_values(pairs)
    _layers_table(doc, d)
    _margins_table(doc, d)
    doc.heading("Predicted beside confirmed")
    pred, ver = d["predicted"], d["confirmed"] or {}  # None: not confirmed in Drake
    shared = [
        k
        for k in pred
        if k in ver and k not in DESIGN_METRICS and _is_scalar(pred[k]) and _is_scalar(ver[k])
    ]
    doc.table(
        ("quantity", "predicted", "confirmed", "unit"),
        [
            (k, fmt(pred.get(k)), fmt(ver.get(k)), key_unit(k) or "-")
            for k in (*DESIGN_METRICS, *shared)
        ],
        align="lrrl",
    )
    per_run = {
        name: v
        for name, v in ((d["confirmed"] or {}).get("runs") or {}).items()
        if isinstance(v, dict)
    }
    if per_run:
        doc.heading("Confirmed per scenario (design.json confirmed.runs)")
        doc.paragraph(
            "Body peak: the force between the body region and the arm alone, what the limit "
            "applies to. Contact peak: the external force on the tool, the vector sum of the "
            "body-region force and the confirmation's constant push (with a body region, a "
            "disturbance pressing the tool into it), so the body peak may exceed it by up to "
            "the push. "
            "Estimate peak: the observer's estimate of the contact force, what the stop acts on.",
            size=8,
        )
        for keys in (CONFIRMED_FORCE_KEYS, CONFIRMED_MOTION_KEYS):
            present = [(k, label) for k, label in keys if any(k in v for v in per_run.values())]
            doc.table(
                ("scenario", *(label for _, label in present)),
                [(name, *(fmt(v.get(k)) for k, _ in present)) for name, v in per_run.items()],
            )
    doc.new_page(PARETO, pack=True)
    if not design.pareto_header:
        doc.paragraph(f"No pareto.csv in {design.path}: the Pareto front was not computed.")
        return
    # The table's own permitted column is computed from the region (pareto_cells).
    keep = [i for i, h in enumerate(design.pareto_header) if h != PARETO_PERMITTED]
    header = [design.pareto_header[i] for i in keep]
    rows = [[r[i] for i in keep] for r in design.pareto_rows]
    doc.paragraph(
        f"The Pareto front ({design.path / 'pareto.csv'}): each row re-solves the design "
        "for another force limit (limit), everything else the same: the worst steady position "
        "error (error), the predicted peak body force (peak), the damping B, the stiffness K "
        "and the stop threshold the design sets; "
        "what a tighter limit costs in position error, and where the limit stops binding "
        "(the peak then stays under it); a dash: no design meets that limit.",
        size=8,
    )
    cells, permitted = pareto_cells(header, rows, d)
    names = [PARETO_HEADERS.get(h, key_header(h)) for h in header]
    if permitted is None:
        doc.table(names, cells)
    else:
        doc.table([*names, "permitted"], cells, align="l" + "r" * (len(names) - 1) + "l")
        doc.paragraph(
            f"Permitted: whether {d.get('table')} permits the row's force limit for "
            f"{d.get('region')}: at most {fmt(permitted, 'N')} (the smaller of its "
            "quasi-static and transient limits); a row marked NO is a design the body-region "
            "table does not allow, shown for what the limit costs.",
            size=8,
        )
    doc.plot(PARETO_HEIGHT, lambda fig, rect: _draw_pareto(fig, rect, header, rows, d))


def _layers_table(doc: Document, d: dict) -> None:
    """design.json ``layers``: each protective layer with the others failed, and the speed
    supervision's bound (``max_tool_speed_m_s``)."""
    layers = d.get("layers") or []
    if not layers:
        return
    doc.heading("Protective layers, each alone (design.json layers)")
    doc.table(
        ("layer", "relies on", "peak [N]", "limit [N]", "required", "holds"),
        [
            (
                x["name"],
                x["relies_on"],
                fmt(x.get("peak_N")),
                fmt(x.get("limit_N")),
                "yes" if x.get("required") else "no",
                "yes" if x.get("holds") else "NO",
            )
            for x in layers
        ],
        align="llrrll",
    )
    speed = d.get("max_tool_speed_m_s")
    doc.paragraph(
        "Peak: the predicted body force with the other layers failed. "
        + (
            f"The speed supervision latches the stop when the tool tip passes {fmt(speed)} m/s."
            if speed is not None
            else "No speed supervision."
        ),
        size=8,
    )


#: Labels of design.json ``stability_margins`` entries.
MARGIN_LABELS = {
    "stiffness": "K (stiffness)",
    "damping": "B (damping)",
    "mass": "M (virtual mass)",
    "period": "control period",
}


def _margins_table(doc: Document, d: dict) -> None:
    """design.json ``stability_margins``: stable at K x2, B x0.5, M x0.5 and a 2 ms period, and
    the factor to the nearest edge in that direction."""
    margins = d.get("stability_margins") or {}
    if not margins:
        return
    doc.heading("Stability margins (design.json stability_margins)")
    doc.table(
        ("parameter", "factor", "stable there", "edge at factor", "searched to"),
        [
            (
                MARGIN_LABELS.get(m["parameter"], m["parameter"]),
                f"x{fmt(m['factor'])}",
                "yes" if m["stable"] else "NO",
                "none" if m.get("edge_factor") is None else f"x{fmt(m['edge_factor'])}",
                f"x{fmt(m['searched_to'])}",
            )
            for m in margins.values()
        ],
        align="lrlrr",
    )
    doc.paragraph(
        "The coupled loop (filter, delayed PD, observer, the region's stiffness range, the "
        "uncertainty bands) checked for robust stability with one parameter changed; edge: the "
        "factor in the same direction at which it first loses it.",
        size=8,
    )


def pareto_cells(header, rows, design: dict) -> tuple[list[list[str]], float | None]:
    """The Pareto table's cells (pareto.csv's values, a dash for an empty cell) and the highest
    force limit the design's body-region table permits for its region [N]; with a region, each
    row ends with ``yes`` or ``NO`` (its force limit above that), else the limit is None."""
    cells = [[fmt(None if math.isnan(v) else v) for v in r] for r in rows]
    region, table = design.get("region"), design.get("table")
    if not region or not table or "force_limit_N" not in header:
        return cells, None
    permitted = permitted_force_limit(str(region), str(table))
    i = list(header).index("force_limit_N")
    for r, c in zip(rows, cells, strict=True):
        c.append("yes" if r[i] <= permitted else "NO")
    return cells, permitted


def _design_notes(doc: Document, d: dict) -> None:
    notes = [str(n) for n in d.get("notes") or ()]
    if notes:
        doc.heading("Notes of the design and its confirmation (design.json notes)", size=10)
        for note in notes:
            doc.paragraph(f"- {note}", size=8)


def _is_scalar(value) -> bool:
    return value is None or (isinstance(value, int | float) and not isinstance(value, bool))


def _pareto_label(column: str) -> str:
    return PARETO_LABELS.get(column, column)


def _pareto_columns(header: Sequence[str]) -> tuple[int, int, int | None]:
    low = [h.lower() for h in header]

    def find(word, default):
        return next((i for i, h in enumerate(low) if word in h), default)

    x = find("limit", 0)
    err = find("error", 1 if len(header) > 1 else 0)
    peak = find("peak", None)
    return x, err, peak


def _draw_pareto(fig, rect, header, rows, design: dict) -> None:
    x_i, e_i, p_i = _pareto_columns(header)
    data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    left, bottom, width, height = rect
    ax = fig.add_axes((left + 0.08 * width, bottom + 0.17 * height, 0.38 * width, 0.75 * height))
    ax.plot(data[:, x_i], data[:, e_i], "o-", color="#1f77b4", label="front")
    limit = design.get("force_limit_N")
    err = design.get("predicted", {}).get("steady_error_m")
    if limit is not None and err is not None:
        ax.plot([limit], [err], "s", color="#d62728", ms=8, label="this design (predicted)")
    ys = data[:, e_i][np.isfinite(data[:, e_i])]
    if err is not None:
        ys = np.append(ys, err)
    if ys.size and np.ptp(ys) <= 1e-3 * np.max(np.abs(ys)):
        # A flat front: show it flat, not a 1e-12 spread under an offset label.
        mid = float(np.mean(ys))
        ax.set_ylim(mid - 0.05 * abs(mid) - 1e-12, mid + 0.05 * abs(mid) + 1e-12)
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_xlabel(_pareto_label(header[x_i]))
    ax.set_ylabel(_pareto_label(header[e_i]))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if p_i is not None:
        ax2 = fig.add_axes(
            (left + 0.6 * width, bottom + 0.17 * height, 0.38 * width, 0.75 * height)
        )
        ax2.plot(data[:, x_i], data[:, p_i], "o-", color="#2ca02c", label="peak force")
        lim = data[:, x_i]
        ax2.plot(lim, lim, "--", color="#444444", lw=1.0, label="limit")
        ax2.set_xlabel(_pareto_label(header[x_i]))
        ax2.set_ylabel(_pareto_label(header[p_i]))
        ax2.grid(True, alpha=0.3)
        ax2.legend(fontsize=8)
    for a in fig.axes[-2:]:
        a.tick_params(labelsize=8)
        a.xaxis.label.set_size(8)
        a.yaxis.label.set_size(8)


def add_certificates_page(doc: Document, design: DesignFolder) -> None:
    """Add the certificates page, with the notes of the design and its confirmation."""
    certs = design.design["certificates"]
    doc.new_page(CERTIFICATES, pack=True)
    doc.paragraph(
        "What simulations cannot show: that the loop is stable and the admittance port "
        "passive for every body stiffness in a range, not only at the ones simulated. "
        "Certificates of the design (design.json certificates), computed by "
        "hrisafe.optimization.certificates with cvxpy + Clarabel and re-checked with numpy "
        "eigenvalues. Margins as that module defines them: robust_stability is the certified "
        "decay of a common quadratic Lyapunov function per 1 ms step over the body stiffness "
        "range [-]; passivity is the output-strict passivity index t of the admittance port "
        "F -> v [N s/m] (t > 0: passive).",
        size=8.5,
    )
    doc.table(
        ("certificate", "verdict", "margin", "unit"),
        [
            (n, verdict(bool(c["holds"])), fmt(c.get("margin")), CERTIFICATE_UNITS.get(n, "-"))
            for n, c in certs.items()
        ],
        align="llrl",
    )
    coverage = certificate_coverage(design.design)
    if coverage:
        doc.paragraph(coverage, size=8, weight="bold")
    for name, c in certs.items():
        doc.heading(name, size=10)
        doc.paragraph(str(c.get("detail") or "-"), size=8)
    _design_notes(doc, design.design)


def certificate_coverage(d: dict) -> str | None:
    """What the certificates cover against what the uncertainty set spans. A robust design's
    set scales the region's table stiffness k by its band, and the certificates are computed
    over [0, k x band] (``certificates.certified_stiffness``; design.json records the range as
    ``stiffness_max_N_per_m``). A record without it was certified over [0, k] only: the stiffer
    worlds then rest on the optimiser's spectral-radius bound and the campaign. None without a
    region or a set."""
    r, region, table = d.get("robustness"), d.get("region"), d.get("table")
    if not r or not region or not table or float(r.get("stiffness_scale", 1.0)) <= 1.0:
        return None
    k = load_region(str(region), str(table)).spring_constant  # [N/m]
    scale = float(r["stiffness_scale"])
    stability = (d.get("certificates") or {}).get("robust_stability") or {}
    covered = float(stability.get("stiffness_max_N_per_m", k))  # [N/m]
    if covered >= k * scale * (1.0 - 1e-12):
        return (
            f"Coverage: the certificates hold for body stiffness in [0, {fmt(covered)}] N/m: "
            f"{region}'s k_H {fmt(k)} N/m ({table}) times the band x {scale:g} of the "
            f"uncertainty set {r['set_name']}."
        )
    return (
        f"Coverage: the certificates hold for body stiffness in [0, {fmt(covered)}] N/m "
        f"({region}, {table}); the uncertainty set {r['set_name']} reaches k_H x {scale:g} = "
        f"{fmt(k * scale)} N/m. Above {fmt(covered)} N/m the design's stability rests on the "
        "optimiser's spectral-radius bound over the set's bands and on the campaign's "
        "simulations, not on a Lyapunov certificate."
    )
