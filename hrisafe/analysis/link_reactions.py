"""The link reactions compared on one link contact (the thesis, section 7.1).

:func:`compare_reactions` runs one scenario once per reaction (``reaction.mode``: none, stop,
yield_then_stop; everything else equal) and judges every run with :func:`assess`, the one
verdict: the peak body-region force against the region's limit for the contact kind, the
tool's task error (its largest distance from the reference, and from the goal at the end) and
the stop. :func:`reaction_table` lays the rows out as Markdown (the script
``benchmarks/link_reactions.py`` prints it).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hrisafe.analysis.assessment import assess
from hrisafe.analysis.run_checks import RunEvidence
from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.errors import ParameterError
from hrisafe.formatting import fmt
from hrisafe.models.gen3.links import TOOL
from hrisafe.models.reaction import REACTIONS


@dataclass(frozen=True)
class ReactionRow:
    """One reaction's run.

    Attributes:
        reaction: ``reaction.mode``.
        tool_stop: whether the tool-force stop (``safety.stop``) was armed too.
        peak_force_N: peak body-region force (the link's, ground truth) [N].
        force_limit_N: the region's limit for the contact kind [N] (None: not permitted).
        max_tool_error_m: largest |p_WE - p_d| over the run [m].
        final_tool_error_m: |p_WE - goal| at the end [m].
        stop_time_s: when the arm stopped [s] (None: it did not).
        link_stop_time_s: when the residual stop latched [s] (None: not armed or not reached).
        isolated_part: the link contact isolation names at the peak.
        verdict: ``assess``'s PASS / FAIL of the run.
    """

    reaction: str
    tool_stop: bool
    peak_force_N: float
    force_limit_N: float | None
    max_tool_error_m: float
    final_tool_error_m: float
    stop_time_s: float | None
    link_stop_time_s: float | None
    isolated_part: str | None
    verdict: str

    @property
    def force_ratio(self) -> float | None:
        """Peak force / limit [-]."""
        return None if not self.force_limit_N else self.peak_force_N / self.force_limit_N


def compare_reactions(cfg: ScenarioConfig, modes: Sequence[str] = REACTIONS) -> list[ReactionRow]:
    """Run ``cfg`` once per reaction mode (module docstring)."""
    if not is_link_run(cfg):
        raise ParameterError(
            f"compare_reactions needs a link contact (human.mode and human.link); got "
            f"human.mode {cfg.human.mode!r}, human.link {cfg.human.link!r}"
        )
    rows = []
    for mode in modes:
        run_cfg = dataclasses.replace(cfg, reaction=dataclasses.replace(cfg.reaction, mode=mode))
        run_cfg.validate()
        result = run_scenario(run_cfg)
        rows.append(reaction_row(result.config, result.summary, result.log))
    return rows


def is_link_run(config: ScenarioConfig) -> bool:
    """Whether a run's person is met by a link (a run the comparison can take)."""
    return config.human.mode != "none" and config.human.link != TOOL


def reaction_row(config: ScenarioConfig, summary, log) -> ReactionRow:
    """One run (its config, ``summary.json`` and log) as a row, judged by :func:`assess`."""
    s = summary
    link_stop = None
    if "link_stop" in log:
        fired = np.asarray(log["link_stop"])[:, 0] > 0.5
        link_stop = float(log["time"][fired.argmax()]) if fired.any() else None
    run = RunEvidence(str(s["scenario"]), s, config, log, in_design=False)
    return ReactionRow(
        reaction=config.reaction.mode,
        tool_stop=bool(config.safety.stop),
        peak_force_N=float(s["peak_body_force_N"]),
        force_limit_N=s.get("body_region_limit_N"),
        max_tool_error_m=float(s["max_tracking_error_m"]),
        final_tool_error_m=float(s["final_position_error_m"]),
        stop_time_s=s.get("stop_time_s") if config.safety.stop or link_stop else None,
        link_stop_time_s=link_stop,
        isolated_part=s.get("isolated_part"),
        verdict=assess(runs=[run]).verdict,
    )


#: Column titles of the comparison (the report's table and the Markdown one): units in the
#: titles, numbers alone in the cells.
COLUMNS = (
    "reaction",
    "tool stop",
    "peak link force [N]",
    "limit [N]",
    "force / limit [-]",
    "max tool error [mm]",
    "final tool error [mm]",
    "stop at [s]",
    "isolated",
    "verdict",
)


def row_cells(r: ReactionRow) -> list[str]:
    """A row's cells as text, in :data:`COLUMNS` order."""
    return [
        r.reaction,
        "armed" if r.tool_stop else "off",
        fmt(r.peak_force_N),
        fmt(r.force_limit_N),
        fmt(r.force_ratio),
        fmt(1e3 * r.max_tool_error_m),  # [m -> mm]
        fmt(1e3 * r.final_tool_error_m),
        fmt(r.stop_time_s),
        r.isolated_part or "-",
        r.verdict,
    ]


def reaction_table(rows: Sequence[ReactionRow]) -> str:
    """The rows as a Markdown table."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + " --- |" * len(COLUMNS)]
    lines += ["| " + " | ".join(row_cells(r)) + " |" for r in rows]
    return "\n".join(lines)
