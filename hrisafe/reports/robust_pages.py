"""The design's robustness on the report: the stop threshold's window over the uncertainty set,
the precision fronts and the neighbour-dominance table (when ``optimize --fronts`` /
``--neighbours`` computed them). Everything is read from ``design.json``."""

from __future__ import annotations

from hrisafe.formatting import fmt
from hrisafe.optimization.confirmation.fronts import draw_fronts
from hrisafe.optimization.design.design_io import DesignFolder
from hrisafe.reports.document import Document

#: Page title of the fronts and neighbours.
ROBUSTNESS = "Robustness: fronts and neighbours"
#: How the false-stop floor's parts (design.json robustness floor_parts) are named on the page.
FLOOR_PART_LABELS = {"bias": "bias (norm)"}


def add_threshold_window(doc: Document, design: DesignFolder) -> None:
    """The stop threshold between the false-stop floor and the limit minus the worst overshoot."""
    d = design.design
    r = d.get("robustness")
    if not r:
        return
    doc.heading(f"Stop threshold over {r['set_name']} (design.json robustness)", size=10)
    doc.key_values(
        [
            ("false-stop floor", floor_text(r)),
            ("stop threshold", fmt(d.get("stop_threshold_N"), "N")),
            (
                "worst overshoot",
                f"{fmt(r['overshoot_N'], 'N')} ({r['latency_steps']} samples of latency, "
                f"bias along the task axis {fmt(r['bias_axis'], 'N')}, "
                f"{r['overshoot_sigmas']:g} x noise {fmt(r['noise_axis'], 'N')})",
            ),
            ("region bands", f"k_H x {r['stiffness_scale']:g}, m_H x {r['mass_scale']:g}"),
        ],
        size=8,
    )
    doc.paragraph(bias_text(r), size=8)


def bias_text(robustness: dict) -> str:
    """The estimate's bias in the set's worst world, the two ways the design uses it (design.json
    robustness, hrisafe.optimization.model.robust_bounds): along the task axis, how far the
    estimate of a force along it may read low (the overshoot); its norm, how much it may read
    with nobody touching the arm (the false-stop floor)."""
    r = robustness
    return (
        f"The estimate's bias over {r['set_name']}: {fmt(r['bias_axis'], 'N')} along the task "
        "axis (bias_axis: how far the estimate of a force along the axis may read low, in the "
        f"overshoot) and {fmt(r['floor_parts'].get('bias'), 'N')} in norm (floor_parts bias: "
        "what it may read with nobody touching the arm, in the false-stop floor); one torque "
        "bias per joint seen through the arm's Jacobian, once projected on the axis, once as a "
        "vector's length."
    )


def add_robustness_page(doc: Document, design: DesignFolder) -> None:
    """The fronts and the neighbour table, on their own page (only when design.json has them)."""
    d = design.design
    fronts, neighbours = d.get("fronts"), d.get("neighbours")
    if not fronts and not neighbours:
        return
    doc.new_page(ROBUSTNESS, pack=True)
    if fronts:
        doc.paragraph(
            "Precision fronts: the request re-solved along each axis (design.json fronts); "
            "predicted worst error beside Drake's move_to_position; dotted: infeasible.",
            size=8.5,
        )
        doc.figure(190.0, lambda sub: draw_fronts(sub, fronts))
        for axis, rec in fronts.items():
            if rec["flat_reason"]:
                doc.paragraph(f"- {axis}: {rec['flat_reason']}", size=8)
    if neighbours:
        doc.heading("Neighbour dominance (full Drake; design.json neighbours)", size=10)
        doc.table(
            ("gains", "K [N/m]", "B [N s/m]", "world", "error [mm]", "clamp [N]", "coll [N]", "ok"),
            [
                (
                    r["name"],
                    fmt(r["stiffness"]),
                    fmt(r["damping"]),
                    r["world"],
                    fmt(1e3 * r["error_m"]),
                    fmt(r["clamping_N"]),
                    fmt(r["collision_N"]),
                    "yes" if r["within"] else "NO",
                )
                for r in neighbours["rows"]
            ],
            align="lrrlrrrl",
        )
        who = neighbours["dominated_by"]
        doc.paragraph(
            "A neighbour dominates when it is within the limits with a lower error in every "
            "world: " + (f"dominated by {', '.join(who)}." if who else "none dominates."),
            size=8,
        )


def floor_text(robustness: dict) -> str:
    """The false-stop floor as its parts add up: what the estimate may read with nobody touching
    the arm (design.json robustness ``floor``, the sum the design's notes quote) plus the
    unmodelled mass times the free motion's peak acceleration (``floor_N``, the floor)."""
    r = robustness
    parts = " + ".join(
        f"{FLOOR_PART_LABELS.get(k, k)} {fmt(v, 'N')}" for k, v in r["floor_parts"].items()
    )
    static = r.get("floor")
    if static is None:
        return f"{fmt(r['floor_N'], 'N')} ({parts}, + unmodelled mass x acceleration)"
    moving = float(r["floor_N"]) - float(static)
    mass = fmt(r.get("unmodelled_mass"), "kg")
    return (
        f"{fmt(r['floor_N'], 'N')} = {fmt(static, 'N')} ({parts}) + {fmt(moving, 'N')} "
        f"(unmodelled mass {mass} x the free motion's peak acceleration)"
    )
