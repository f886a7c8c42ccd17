"""The link-reaction page: runs of one link contact under different reactions, side by side.

Shown when the report holds two or more link-contact runs (``human.link`` a link) that differ in
``reaction.mode`` or the tool-force stop: each run's peak link force against its region's
limit, the tool's task error, the stop and the run's verdict
(:func:`hrisafe.analysis.link_reactions.reaction_row`, judged by the one assessment).
"""

from __future__ import annotations

from collections.abc import Sequence

from hrisafe.analysis.link_reactions import COLUMNS, is_link_run, reaction_row, row_cells
from hrisafe.reports.document import Document
from hrisafe.reports.inputs import RunFolder

#: The page's title.
LINK_REACTIONS = "Link reactions"


def reaction_runs(runs: Sequence[RunFolder]) -> list[RunFolder]:
    """The link-contact runs, when they compare at least two reactions (else none)."""
    linked = [r for r in runs if is_link_run(r.config)]
    kinds = {(r.config.reaction.mode, bool(r.config.safety.stop)) for r in linked}
    return linked if len(kinds) >= 2 else []


def add_reaction_page(doc: Document, runs: Sequence[RunFolder]) -> None:
    """Add the comparison of :func:`reaction_runs` (nothing when there is none)."""
    chosen = reaction_runs(runs)
    if not chosen:
        return
    doc.new_page(LINK_REACTIONS)
    doc.paragraph(
        "The same contact away from the tool under each reaction (the thesis, section 7.1): "
        "none (the tool-force stop alone, or nothing), stop (a per-joint threshold on the "
        "estimator's residual, beside the tool-force stop), yield_then_stop (the touched "
        "link yields in the null space of the tool's task, then the same stop). Peak link "
        "force: the body region's force (simulated truth) against the region's limit for the "
        "contact kind; tool error: the flange's largest distance from its reference, and from "
        "the goal at the end; verdict: hrisafe.assess of the run alone.",
        size=8,
    )
    rows = [reaction_row(r.config, r.summary, r.log) for r in chosen]
    doc.table(COLUMNS, [row_cells(r) for r in rows], align="ll" + "r" * 6 + "ll")
    for r in chosen:
        doc.paragraph(f"{r.config.reaction.mode}: {r.path}", size=8)
