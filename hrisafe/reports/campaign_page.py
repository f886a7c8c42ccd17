"""The report's campaign pages: what a Monte Carlo campaign (``hrisafe verify``) found.

A campaign folder holds ``campaign.json`` (the facts and the verdict's checks), ``campaign.csv``
(one row per run) and ``worst_run/`` (the run with the smallest margin, re-simulated as a full
run folder). The pages show how many worlds the campaign covered and the probability bound they
give, per scenario the runs, violations, worst peak, margin, false and missed stops and stop
latency, a histogram of the peak body-region force against the limit, and the worst run: the
world that made it worst (its values unlike the nominal world's) and its plots. A campaign that
ran a fault list (``single_faults`` in campaign.json) gets a page of its own with the fault table:
each fault, what it disables, the peak against the limit, the layer that held, the time to the
safe state and the row's verdict (the fault runs are left out of the worlds' figures). The
verdict is not decided here: the campaign's checks are
:func:`hrisafe.analysis.assessment.assess`'s, on the summary page.
"""

from __future__ import annotations

import csv
import hashlib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hrisafe.analysis.campaign import (
    CSV_DIGEST,
    CSV_NAME,
    JSON_NAME,
    WORST_NAME,
    common_samples,
)
from hrisafe.analysis.uncertainty import samples_needed
from hrisafe.analysis.worst_search import SEARCH_WORLD
from hrisafe.config.units import key_unit as config_unit
from hrisafe.errors import ConfigError
from hrisafe.formatting import fmt
from hrisafe.optimization.design.design_io import read_json, require_keys
from hrisafe.reports.document import Document
from hrisafe.reports.inputs import RunFolder, load_run
from hrisafe.reports.run_pages import add_run_pages

CAMPAIGN = "Campaign"
#: Keys of campaign.json the pages read.
REQUIRED_KEYS = (
    "uncertainty_set",
    "seed",
    "samples",
    "corners",
    "runs",
    "scenarios",
    "violation_probability_bound",
    "confidence",
)
#: Height of the histograms [pt].
HISTOGRAM_HEIGHT = 210.0
#: Bins over the peaks' range; the smallest bin as a share of the span the axis shows [-].
HISTOGRAM_BINS = 12
MIN_BIN_SHARE = 0.025
#: Top of a histogram / its tallest bar [-]: room for the legend above the bars.
HISTOGRAM_HEADROOM = 1.6
#: The probability the page says how many clean worlds would bound P(violation) below [-].
TARGET_EPSILON = 0.01
#: Columns of campaign.csv that are not world values.
_NOT_WORLD = {"run", "scenario", "world", "fault", "sample", "seed", "error"}


@dataclass
class CampaignFolder:
    """A campaign folder, read and checked.

    Attributes:
        path: the folder.
        summary: ``campaign.json``.
        rows: ``campaign.csv``, one dict per run (cells as text).
        worst: ``worst_run/`` read as a run folder, or None when the campaign has none.
    """

    path: Path
    summary: dict
    rows: list[dict]
    worst: RunFolder | None


def find_campaign(design_dir: str | os.PathLike) -> Path | None:
    """The campaign a design folder holds (``DIR/campaign/campaign.json``, as ``hrisafe demo``
    writes it), or None."""
    folder = Path(design_dir) / "campaign"
    return folder if (folder / JSON_NAME).is_file() else None


def load_campaign(path: str | os.PathLike, what: str = "--campaign") -> CampaignFolder:
    """Read and check a campaign folder (module docstring).

    Raises:
        ConfigError: one line naming the file and the problem.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise ConfigError(f"{what} {str(folder)!r} is not a folder")
    summary = read_json(folder / JSON_NAME, what)
    require_keys(summary, REQUIRED_KEYS, folder / JSON_NAME, what)
    csv_path = folder / CSV_NAME
    if not csv_path.is_file():
        raise ConfigError(f"{what}: {str(csv_path)!r} is missing")
    digest = hashlib.sha256(csv_path.read_bytes()).hexdigest()
    if summary.get(CSV_DIGEST) != digest:
        raise ConfigError(
            f"{what}: {str(csv_path)!r} is not the {CSV_NAME} {JSON_NAME} was made from (its "
            f"sha256 {digest[:12]} against {JSON_NAME} {CSV_DIGEST} "
            f"{str(summary.get(CSV_DIGEST))[:12]}): re-run hrisafe verify"
        )
    with csv_path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    _check_counts(summary, rows, folder, what)
    worst_dir = folder / WORST_NAME
    worst = load_run(worst_dir, what=f"{what} worst run") if worst_dir.is_dir() else None
    return CampaignFolder(folder, summary, rows, worst)


def _check_counts(summary: Mapping, rows: list[dict], folder: Path, what: str) -> None:
    """campaign.json's counts of sampled worlds (those every scenario ran), and of those that
    count against the design, must be campaign.csv's (the verdict rests on them).

    Raises:
        ConfigError: the two files disagree.
    """
    sampled = [r for r in rows if r.get("sample") and not r.get("fault")]

    def fails(r) -> bool:  # as the campaign counts it (hrisafe.analysis.campaign._fails)
        flags = ("violation", "diverged")
        nan = r.get("peak_body_force_N") == "nan"
        return (
            any(r.get(f) == "true" for f in flags)
            or nan
            or bool(r.get("error") or r.get("failed_checks"))
        )

    counts = {
        "samples": len(common_samples(sampled)),
        "violating_samples": len({r["sample"] for r in sampled if fails(r)}),
    }
    for key, count in counts.items():
        if int(summary.get(key) or 0) != count:
            raise ConfigError(
                f"{what}: {JSON_NAME} {key} is {summary.get(key)}, but {CSV_NAME} in "
                f"{str(folder)!r} holds {count}: they are not one campaign's"
            )


def _number(text: str | None) -> float | None:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def worlds_text(s: Mapping) -> str:
    """The campaign's worlds, counted one way (every page that counts them uses this):
    ``21 worlds: 17 fixed (the nominal world and 16 corners of SET) and 4 sampled from it``
    (campaign.json ``corners`` counts the fixed worlds, the nominal one included)."""
    fixed, n = int(s["corners"]), int(s.get("samples") or 0)
    corners = max(fixed - 1, 0)
    return (
        f"{fixed + n} worlds: {fixed} fixed (the nominal world and {corners} corner"
        f"{'' if corners == 1 else 's'} of {s['uncertainty_set']}) and {n} sampled from it"
    )


@dataclass(frozen=True)
class ScenarioWorlds:
    """How many of the campaign's worlds one scenario ran in (campaign.csv).

    Attributes:
        fixed, sampled: its runs in fixed and in sampled worlds.
        left_out: the fixed worlds it did not run in (each changes nothing in it).
        searched: its runs in the worst world the search found (0 or 1; not a fixed world).
    """

    fixed: int
    sampled: int
    left_out: tuple[str, ...]
    searched: int = 0

    @property
    def runs(self) -> int:
        return self.fixed + self.sampled + self.searched


def scenario_worlds(campaign: CampaignFolder) -> dict[str, ScenarioWorlds]:
    """Per scenario of campaign.csv (its world rows): its runs in fixed and sampled worlds and
    the fixed worlds left out of it, which is why the scenarios' run counts differ."""
    rows = world_rows(campaign)

    def is_fixed(r) -> bool:
        return not r.get("sample") and r["world"] != SEARCH_WORLD

    fixed_all = list(dict.fromkeys(r["world"] for r in rows if is_fixed(r)))
    out = {}
    for name in dict.fromkeys(r["scenario"] for r in rows):
        mine = [r for r in rows if r["scenario"] == name]
        fixed = {r["world"] for r in mine if is_fixed(r)}
        out[name] = ScenarioWorlds(
            len([r for r in mine if is_fixed(r)]),
            len([r for r in mine if r.get("sample")]),
            tuple(w for w in fixed_all if w not in fixed),
            len([r for r in mine if r["world"] == SEARCH_WORLD]),
        )
    return out


def runs_per_scenario_text(worlds: Mapping[str, ScenarioWorlds], fixed: int) -> str:
    """Why the scenarios' run counts differ: each runs in every sampled world and in the fixed
    worlds that change something in it (a corner of a key the scenario does not use, e.g. the
    person's in a run without one, would repeat its nominal run and is left out)."""
    parts = []
    for name, w in worlds.items():
        found = f" + {w.searched} found by the search" if w.searched else ""
        text = f"{name} {w.runs} = {w.fixed} fixed{found} + {w.sampled} sampled"
        if w.left_out:
            text += f" (left out: {', '.join(w.left_out)})"
        parts.append(text)
    return (
        f"Runs per scenario: each scenario runs in every sampled world and in those of the "
        f"{fixed} fixed worlds that change something in it (a corner of a key it does not use, "
        "such as the person's in a run without one, would repeat its nominal run): "
        + "; ".join(parts)
        + "."
    )


def worst_latency(s: Mapping) -> tuple[str, float] | None:
    """(scenario, seconds) of the campaign's longest stop latency (campaign.json per scenario
    ``stop_latency_s`` max), or None when no run stopped after its force crossed."""
    worst = [
        (name, float(sc["stop_latency_s"]["max"]))
        for name, sc in s["scenarios"].items()
        if (sc.get("stop_latency_s") or {}).get("max") is not None
    ]
    return max(worst, key=lambda w: w[1], default=None)


def latency_longer(s: Mapping, detection_delay_s: float | None) -> bool:
    """Whether the campaign's longest stop latency exceeds the design's detection delay [s]."""
    worst = worst_latency(s)
    return worst is not None and detection_delay_s is not None and worst[1] > detection_delay_s


def latency_text(s: Mapping, detection_delay_s: float | None) -> str:
    """The design's assumed detection delay beside the campaign's longest stop latency, and
    what it means when the campaign's is the longer."""
    worst = worst_latency(s)
    text = (
        "Detection delay: the design assumed "
        + (
            "none (no design given)"
            if detection_delay_s is None
            else f"{fmt(1e3 * detection_delay_s, 'ms')} from the true force crossing the "
            "threshold to the stop (the estimator's lag 1/g and three control periods, "
            "hrisafe.optimization.model.closed_forms.detection_delay)"
        )
        + "; the campaign's longest stop latency is "
        + (
            "none (no run stopped)"
            if worst is None
            else f"{fmt(1e3 * worst[1], 'ms')} ({worst[0]})"
        )
        + "."
    )
    if latency_longer(s, detection_delay_s):
        text += (
            " LONGER THAN THE DESIGN ASSUMED: in that world the estimate reached the threshold "
            "later than the true force (a bias or noise reading low delays the stop on a slowly "
            "rising force). The design budgets that error as force (the worst overshoot of its "
            "stop threshold window), not as time; whether the budget held is the peaks "
            "against the limit above, and the verdict's checks."
        )
    return text


def coverage_text(s: Mapping) -> str:
    """How many worlds the campaign covered and the bound that gives, in one paragraph."""
    n, beta = int(s["samples"]), 1.0 - float(s["confidence"])
    needed = samples_needed(TARGET_EPSILON, beta)
    text = (
        f"The campaign ran {s['runs']} runs of the design's scenarios in {worlds_text(s)} "
        f"(seed {s['seed']}); every fixed world is checked. "
    )
    if n:
        text += (
            f"With {s.get('violating_samples', 0)} of {n} sampled worlds violating, "
            f"P(violation) <= {fmt(s['violation_probability_bound'])} with confidence "
            f"{fmt(s['confidence'])} (the exact binomial bound of the scenario approach). "
        )
    else:
        text += "Without sampled worlds the campaign bounds no probability. "
    return text + (
        f"Bounding P(violation) <= {fmt(TARGET_EPSILON)} at that confidence takes {needed} "
        "sampled worlds without a violation (N >= ln(beta) / ln(1 - epsilon))."
    )


#: The per-scenario tables (units in the header, numbers alone in the cells): the peaks
#: against the limit, then the stop.
FORCE_HEADER = (
    "scenario",
    "runs",
    "fixed",
    "sampled",
    "violations",
    "worst peak [N]",
    "limit [N]",
    "margin min [N]",
    "margin p50 [N]",
)
STOP_HEADER = ("scenario", "false stops", "missed stops", "latency p50 [ms]", "latency max [ms]")


def _ms(seconds: float | None) -> float | None:
    return None if seconds is None else 1e3 * seconds  # [s -> ms]


def _force_rows(s: Mapping, worlds: Mapping[str, ScenarioWorlds]) -> list[tuple[str, ...]]:
    out = []
    for name, sc in s["scenarios"].items():
        margin = sc.get("margin_N") or {}
        w = worlds.get(name)
        out.append(
            (
                name,
                fmt(sc.get("runs")),
                fmt(None if w is None else w.fixed),
                fmt(None if w is None else w.sampled),
                fmt(sc.get("violations")),
                fmt(sc.get("worst_peak_body_force_N")),
                fmt(sc.get("limit_N")),
                fmt(margin.get("min")),
                fmt(margin.get("p50")),
            )
        )
    return out


def _stop_rows(s: Mapping) -> list[tuple[str, ...]]:
    out = []
    for name, sc in s["scenarios"].items():
        latency = sc.get("stop_latency_s") or {}
        out.append(
            (
                name,
                fmt(sc.get("false_stops")),
                fmt(sc.get("missed_stops")),
                fmt(_ms(latency.get("p50"))),
                fmt(_ms(latency.get("max"))),
            )
        )
    return out


def _histograms(campaign: CampaignFolder):
    """Per scenario with a limit: the peak body-region forces, its limit and stop threshold."""
    out = []
    for name, sc in campaign.summary["scenarios"].items():
        if sc.get("limit_N") is None:
            continue
        rows = [r for r in world_rows(campaign) if r["scenario"] == name]
        peaks = [p for p in (_number(r.get("peak_body_force_N")) for r in rows) if p is not None]
        thresholds = {_number(r.get("stop_threshold_N")) for r in rows} - {None}
        if peaks:
            out.append((name, peaks, float(sc["limit_N"]), min(thresholds, default=None)))
    return out


def world_rows(campaign: CampaignFolder) -> list[dict]:
    """The campaign.csv rows of the worlds (not of a fault list's single faults)."""
    return [r for r in campaign.rows if not r.get("fault")]


def histogram_bins(peaks, limit: float, threshold: float | None) -> np.ndarray:
    """Bin edges [N] over the peaks, each bin at least :data:`MIN_BIN_SHARE` of the span the
    axis shows (the peaks, the threshold and the limit), so that a tight cluster of peaks far
    below the limit is drawn as a bar, not a hairline."""
    low, high = float(min(peaks)), float(max(peaks))
    shown = [low, high, limit] + ([] if threshold is None else [threshold])
    width = max((high - low) / HISTOGRAM_BINS, MIN_BIN_SHARE * (max(shown) - min(shown)), 1e-9)
    count = max(int(np.ceil((high - low) / width)), 1)
    middle = 0.5 * (low + high)
    return middle + width * (np.arange(count + 1) - 0.5 * count)


def _draw_histograms(fig, panels) -> None:
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.2, top=0.88, wspace=0.3)
    for ax, (name, peaks, limit, threshold) in zip(axes, panels, strict=True):
        counts, _, _ = ax.hist(
            peaks, bins=histogram_bins(peaks, limit, threshold), color="#4c72b0", label="runs"
        )
        ax.axvline(limit, color="#c62828", lw=1.5, label=f"limit {fmt(limit, 'N')}")
        if threshold is not None:
            ax.axvline(
                threshold,
                color="#555555",
                ls="--",
                lw=1.0,
                label=f"stop threshold {fmt(threshold, 'N')}",
            )
        ax.set_ylim(0.0, HISTOGRAM_HEADROOM * max(float(np.max(counts)), 1.0))
        ax.set_title(f"{name}: peak body-region force", fontsize=8)
        ax.set_xlabel("peak body-region force [N]", fontsize=8)
        ax.set_ylabel("runs (count)", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.legend(loc="upper left", fontsize=8)


def worst_world(campaign: CampaignFolder) -> list[tuple[str, str]]:
    """The worst run's world values that differ from its scenario's nominal world, as (key,
    value) pairs: what made it worst."""
    worst = campaign.summary.get("worst_run") or {}
    rows = [r for r in world_rows(campaign) if r["scenario"] == worst.get("scenario")]
    mine = next((r for r in rows if r["world"] == worst.get("world")), None)
    nominal = next((r for r in rows if r["world"] == "nominal"), None)
    if mine is None or nominal is None:
        return []
    keys = [k for k in mine if "." in k and k not in _NOT_WORLD]
    return [(k, mine[k]) for k in keys if mine[k] != nominal[k]]


def with_unit(key: str, value: str) -> str:
    """A world value with its scenario key's unit (``0.5 kg``; a ``[-]`` key: the value)."""
    unit = config_unit(key)
    return f"{value} {unit}" if unit and unit != "-" else value


def add_campaign_pages(
    doc: Document, campaign: CampaignFolder, detection_delay_s: float | None = None
) -> None:
    """Add the campaign's pages (module docstring); ``detection_delay_s`` [s]: the design's
    assumed detection delay, stated beside the campaign's stop latency."""
    s = campaign.summary
    doc.new_page(f"{CAMPAIGN}: {s['uncertainty_set']}", pack=True)
    doc.paragraph(
        "The design's confirmation scenarios re-run in worlds unlike the nominal model (the "
        "arm's payload, friction and drive train, its sensors, the person): whether the "
        "design keeps the person under the limit when the world is not what the controller "
        f"assumes. Campaign folder {campaign.path} (campaign.json, campaign.csv).",
        size=8,
    )
    doc.paragraph(coverage_text(s), size=8.5)
    worlds = scenario_worlds(campaign)
    doc.paragraph(runs_per_scenario_text(worlds, int(s["corners"])), size=8)
    doc.table(FORCE_HEADER, _force_rows(s, worlds))
    doc.table(STOP_HEADER, _stop_rows(s))
    doc.paragraph(
        "Margin: the limit minus the run's peak body-region force (negative: a violation). "
        "False stop: the stop tripped while nobody touched the arm. Missed stop: the true "
        "force passed the stop threshold and the stop never tripped. Stop latency: from the "
        "true force passing the threshold to the stop.",
        size=8,
    )
    longer = latency_longer(s, detection_delay_s)
    doc.paragraph(
        latency_text(s, detection_delay_s), size=8.5, weight="bold" if longer else "normal"
    )
    panels = _histograms(campaign)
    if panels:
        doc.figure(HISTOGRAM_HEIGHT, lambda fig: _draw_histograms(fig, panels))
    _worst_section(doc, campaign)
    _single_faults_page(doc, s.get("single_faults"))


#: The single-fault table (units in the header).
FAULT_HEADER = (
    "fault",
    "scenario",
    "disables",
    "peak [N]",
    "limit [N]",
    "margin [N]",
    "stop",
    "held by",
    "safe after [s]",
    "verdict",
)


def fault_rows(table: Mapping) -> list[tuple[str, ...]]:
    """The single-fault table's rows (campaign.json ``single_faults``), as text."""
    out = []
    for r in table.get("rows") or []:
        held = "diverged" if r.get("diverged") else ("error" if r.get("error") else None)
        out.append(
            (
                r["fault"],
                r["scenario"],
                ", ".join(r.get("disables") or []) or "-",
                fmt(r.get("peak_body_force_N")),
                fmt(r.get("limit_N")),
                fmt(r.get("margin_N")),
                "tripped" if r.get("stopped") else "no",
                held or r.get("layer_held") or "-",
                fmt(r.get("time_to_safe_state_s")),
                r.get("verdict", "-"),
            )
        )
    return out


def _single_faults_page(doc: Document, table: Mapping | None) -> None:
    if not table:
        return
    doc.new_page(f"{CAMPAIGN}: single faults ({table.get('fault_list')})", pack=True)
    failing, runs = table.get("failing", 0), table.get("runs", 0)
    doc.paragraph(
        "Each protective measure failed alone (and each admittance gain moved to its stability "
        "margin), on the design's clamping and collision in the nominal world: whether the "
        f"person stays under the limit when one layer is gone. {failing} of {runs} runs break "
        "the limit or diverge."
        + (
            " The design accepts one layer (optimize --single-layer): these rows are reported, "
            "they do not decide the verdict."
            if table.get("single_layer")
            else " Any such run fails the campaign's verdict."
        ),
        size=8.5,
    )
    doc.table(FAULT_HEADER, fault_rows(table), align="lll" + "r" * 3 + "llrl")
    doc.paragraph(
        "Disables: the protective layers the fault takes away (compliance: the admittance "
        "yielding to the estimated force; stop: the force stop; force_cap: the cap on the PD's "
        "Cartesian force). Held by: the stop if it tripped, the force cap if the PD's commanded "
        "force reached it, else the compliance; none when the limit broke. Safe after: how long "
        "the person was at risk, from the body force first reaching 10 % of the limit to the "
        "stop, or to the time from which it stays under 10 % (blank: never within the run, or "
        "nobody touched).",
        size=8,
    )
    descriptions = {r["fault"]: r.get("description", "") for r in table.get("rows") or []}
    doc.key_values([(name, text) for name, text in descriptions.items() if text])


def _worst_section(doc: Document, campaign: CampaignFolder) -> None:
    worst = campaign.summary.get("worst_run")
    if not worst:
        return
    made = worst_world(campaign)
    text = (
        f"The worst run: {worst['scenario']} in the world {worst['world']}, peak body-region "
        f"force {fmt(worst.get('peak_body_force_N'), 'N')}, margin "
        f"{fmt(worst.get('margin_N'), 'N')}. "
        + (
            "What made it worst (the values unlike the nominal world's): "
            + "; ".join(f"{k} = {with_unit(k, v)}" for k, v in made)
            + "."
            if made
            else "It is the nominal world: no uncertain value made it worse."
        )
    )
    if campaign.worst is not None:
        add_run_pages(doc, campaign.worst, f"{CAMPAIGN}: worst run, {worst['scenario']}", text)
    else:
        doc.heading("The worst run")
        doc.paragraph(text, size=8.5)
