"""What the push-and-release experiments (the thesis, sections 6.1.1 and 6.1.2) share: the
family, the class of a release run, the closed-form checks, the release figure and the report.

Each is a :class:`ReleaseExperiment`: the robot holds p_home with one admittance gain at zero,
a person pushes and lets go, over a few values of the other gain; :func:`analyse_release` turns
its runs into the report with the experiment's own rows, comparisons and display row.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable

from hrisafe.defaults import THESIS_P_HOME
from hrisafe.thesis import plots as tp
from hrisafe.thesis.metrics import classify_release
from hrisafe.thesis.results import (
    CHECK_RELATIVE,
    Check,
    Comparison,
    Context,
    ExperimentReport,
    value,
)
from hrisafe.thesis.setup import START_TIME, Family, Plan, family, static_push_overrides


@dc.dataclass(frozen=True)
class ReleaseExperiment:
    """One push-and-release experiment.

    Attributes:
        name: the experiment's name, its family's id and its figure's prefix ("b0").
        title: the report's section title.
        family_title: the family's title ("6.1.1 B = 0").
        zero: the override holding one gain at zero ("admittance.damping=0").
        swept: the config key of the other gain ("admittance.stiffness") and its values.
        hold: how long the person pushes before letting go [s].
        run_label: the figure's label of a run, formatted with the swept value.
        check: the closed-form check's label (formatted with a result row), its closed-form
            column and the simulated column it is checked against.
        closed_form_legend: the figure's legend of the closed-form levels.
        figure_title: the figure's title.
    """

    name: str
    title: str
    family_title: str
    zero: str
    swept: str
    values: tuple[float, ...]
    hold: float  # [s]
    run_label: str
    check: tuple[str, str, str]
    closed_form_legend: str
    figure_title: str

    def families(self, plan: Plan) -> list[Family]:
        """The push and release with one gain at zero, over the other."""
        overrides = static_push_overrides(f"thesis_{self.name}", plan, self.hold) + [self.zero]
        return [family(self.name, self.family_title, overrides, {self.swept: list(self.values)})]


@dc.dataclass(frozen=True)
class ReleaseParts:
    """The experiment's own parts of its report (its rows, comparisons, display and set-up)."""

    result_row: Callable[[float, dict], dict]  # (swept value, sweep row) -> result row
    comparisons: Callable[[list[dict]], list[Comparison]]
    display_header: list[str]
    display_row: Callable[[dict], list[str]]
    setup: str


def release_class(row: dict) -> str:
    """The behaviour class of a push-and-release run, from its tool's release metrics."""
    return classify_release(
        int(value(row, "act_reversals")),
        value(row, "act_persistence"),
        value(row, "act_final_displacement_m"),
        value(row, "act_max_displacement_m"),
    )


def release_checks(rows: list[dict], label: str, closed_form: str, simulated: str) -> list[Check]:
    """One closed-form check per row: ``label`` (formatted with the row), two of its columns."""
    return [
        Check(label.format(**r), r[closed_form], r[simulated], CHECK_RELATIVE, "m") for r in rows
    ]


def release_figure(
    ctx: Context,
    traces: list,
    labels: list[str],
    hold: float,
    closed_form: tuple[list[float], str],
    title: str,
    name: str,
) -> list[str]:
    """The runs' position along the push beside the closed form (none without every trace)."""
    if not all(tr is not None for tr in traces):
        return []
    levels, levels_label = closed_form
    release = [START_TIME + hold] * len(traces)
    fig = tp.plot_release(traces, labels, 1, THESIS_P_HOME[1], release, levels, levels_label, title)
    return [ctx.figure(fig, name)]


def analyse_release(ctx: Context, exp: ReleaseExperiment, parts: ReleaseParts) -> ExperimentReport:
    """The experiment's runs against the thesis's words, its closed forms and its figure."""
    fam = ctx.runs[exp.name]
    grid_key = exp.swept.replace(".", "__")
    runs = [fam.row(**{grid_key: v}) for v in exp.values]
    rows = [parts.result_row(v, row) for v, row in zip(exp.values, runs, strict=True)]
    label, closed_form, simulated = exp.check
    figures = release_figure(
        ctx,
        [fam.trace(row) for row in runs],
        [exp.run_label.format(v) for v in exp.values],
        exp.hold,
        ([r[closed_form] for r in rows], exp.closed_form_legend),
        exp.figure_title,
        f"{exp.name}_release.png",
    )
    return ExperimentReport(
        exp.name,
        exp.title,
        parts.setup,
        list(rows[0]),
        rows,
        parts.comparisons(rows),
        checks=release_checks(rows, label, closed_form, simulated),
        display=[parts.display_header] + [parts.display_row(r) for r in rows],
        figures=figures,
    )
