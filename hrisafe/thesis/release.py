"""What the push-and-release experiments (the thesis, sections 6.1.1 and 6.1.2) share: the class
of a release run, the closed-form checks and the release figure."""

from __future__ import annotations

from hrisafe.thesis import plots as tp
from hrisafe.thesis.constants import THESIS_P_HOME
from hrisafe.thesis.metrics import classify_release
from hrisafe.thesis.results import CHECK_RELATIVE, Check, Context, value
from hrisafe.thesis.setup import START_TIME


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
