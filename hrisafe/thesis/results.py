"""What an experiment of the reproduction reads and returns: a family's sweep rows, comparisons
with the thesis, closed-form checks and the experiment's report, plus the agreement rules.

Agreement rules (stated, not tuned per row): a thesis number agrees with a simulated one within
:data:`AGREE_RELATIVE` (25 %: the thesis's values come from one person's push on one arm, read
off plots); a thesis band (e.g. "1-5 mm") agrees when the simulated value lies in it with its
edges widened by :data:`BAND_TOLERANCE` (10 %); a behaviour word agrees when the class derived
with the thresholds of :mod:`hrisafe.thesis.metrics` is the same word.
"""

from __future__ import annotations

import dataclasses as dc
import math
from pathlib import Path

import numpy as np

from hrisafe.io import save_figure
from hrisafe.thesis.setup import Family, Plan

#: A thesis number and a simulated one agree within this relative difference [-].
AGREE_RELATIVE = 0.25
#: A thesis band's edges are widened by this fraction when checking a simulated value [-].
BAND_TOLERANCE = 0.10
#: Closed-form checks (simulation against its own model's closed form) pass within this [-].
CHECK_RELATIVE = 0.05


@dc.dataclass
class FamilyRuns:
    """The rows of one family's sweep and where its traces are."""

    family: Family
    rows: list[dict]
    folder: Path

    def row(self, **values) -> dict:
        """The row whose grid values match ``values`` (keys with '.' spelled as '__')."""
        for row in self.rows:
            if all(_same(row.get(k.replace("__", ".")), v) for k, v in values.items()):
                return row
        raise KeyError(f"no run of family {self.family.id} with {values}")

    def trace(self, row: dict) -> dict | None:
        """The decimated trace of ``row``'s run (None when the run kept none)."""
        name = row.get("trace")
        if not name:
            return None
        with np.load(self.folder / "traces" / name) as data:
            return {k: data[k] for k in data.files}


def _same(a, b) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b or a == b
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return a == b


@dc.dataclass
class Comparison:
    """One thesis statement against the simulation.

    Attributes:
        quantity: what is compared.
        thesis: the thesis's value or words (as printed).
        simulated: the simulated value or derived words.
        agree: True / False, or None when the thesis gives nothing to compare with.
        cause: why they differ (or, when they agree, the mechanism seen in the simulation).
    """

    quantity: str
    thesis: str
    simulated: str
    agree: bool | None
    cause: str = ""


@dc.dataclass
class Check:
    """A simulated value against the closed form of the simulated model itself."""

    quantity: str
    closed_form: float
    simulated: float
    tolerance: float
    unit: str = ""

    @property
    def passed(self) -> bool:
        if not (math.isfinite(self.closed_form) and math.isfinite(self.simulated)):
            return False
        scale = max(abs(self.closed_form), 1e-12)
        return abs(self.simulated - self.closed_form) <= self.tolerance * scale


@dc.dataclass
class ExperimentReport:
    """What one experiment produced (rows go to its CSV; the rest to reproduce.md / JSON)."""

    name: str
    title: str
    setup: str
    columns: list[str]
    rows: list[dict]
    comparisons: list[Comparison]
    checks: list[Check] = dc.field(default_factory=list)
    display: list[list[str]] = dc.field(default_factory=list)
    figures: list[str] = dc.field(default_factory=list)
    csv: str = ""
    notes: list[str] = dc.field(default_factory=list)

    @property
    def agree(self) -> int:
        """How many comparisons agree."""
        return sum(1 for c in self.comparisons if c.agree is True)

    @property
    def disagree(self) -> int:
        """How many comparisons disagree."""
        return sum(1 for c in self.comparisons if c.agree is False)

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "title": self.title,
            "setup": self.setup,
            "rows": self.rows,
            "comparisons": [dc.asdict(c) for c in self.comparisons],
            "checks": [dict(dc.asdict(c), passed=c.passed) for c in self.checks],
            "figures": self.figures,
            "csv": self.csv,
            "notes": self.notes,
            "agree": self.agree,
            "disagree": self.disagree,
        }


@dc.dataclass
class Context:
    """What an experiment's analysis gets: the plan, every family's runs, its output folder."""

    plan: Plan
    runs: dict[str, FamilyRuns]
    folder: Path

    def figure(self, fig, name: str) -> str:
        """Save ``fig`` as ``name`` in the experiment's folder; return the name."""
        save_figure(fig, self.folder / name, dpi=110)
        return name


def value(row: dict, key: str) -> float:
    """A row's number (NaN when the run left it out)."""
    v = row.get(key)
    return float("nan") if v is None or v == "" else float(v)


def failure(row: dict) -> str | None:
    """Why a run failed (raised or diverged), or None."""
    if row.get("error"):
        return str(row["error"])
    if row.get("diverged"):
        return str(row.get("message") or "diverged")
    return None


def agree_value(thesis: float, simulated: float) -> bool:
    """A thesis number against a simulated one (:data:`AGREE_RELATIVE`)."""
    return abs(simulated - thesis) <= AGREE_RELATIVE * abs(thesis)


def in_band(x: float, band: tuple[float | None, float | None]) -> bool:
    """A simulated value in a thesis band widened by :data:`BAND_TOLERANCE`."""
    lo, hi = band
    if lo is not None and x < lo * (1.0 - BAND_TOLERANCE):
        return False
    return not (hi is not None and x > hi * (1.0 + BAND_TOLERANCE))
