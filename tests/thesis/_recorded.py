"""The figures of ``hrisafe reproduce`` and the default design recorded before the reproduction
moved to ``hrisafe/thesis``, and the comparison the behaviour tests make against them.

Every recorded key must be there with its value; keys added since (a new figure) are allowed.
Tolerances (stated once, used by every test):

* :data:`EXACT` (1e-9 relative): numbers that are a deterministic function of their inputs: the
  analysis of recorded sweep rows and the default gain design. Text must be identical.
* :data:`SIMULATED_REL` / :data:`SIMULATED_ABS` (1e-4 relative, plus 1e-6 absolute in the
  figure's own SI unit): figures of fresh Drake runs. A deliberate change to a system (e.g. the
  estimator's timing) may move them by about 1e-5; anything beyond 0.01 % is a real change. A
  number printed in a sentence may differ by one unit of its last printed digit (rounding), and
  the words around it must be identical.

When a change to the figures is intended, re-record them (``.venv/bin/python
tests/thesis/record_figures.py``) and commit the data files with a message saying why.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

DATA = Path(__file__).parent / "data"
EXACT = 1e-9
SIMULATED_REL = 1e-4
SIMULATED_ABS = 1e-6
#: What reproduce.md says about wall time (the one thing in it that is not a figure).
WALL_PATTERN = re.compile(r"\d+ s wall")
WALL_MASK = "<wall> s wall"
#: Keys of design.json that are timings, versions or a hash of them, not figures.
DESIGN_UNRECORDED = (
    "solve_time_s",
    "confirm_time_s",
    "design_time_s",
    "ipopt_last_solve_s",
    "versions",
    "config_hash",
    "out_dir",  # where --json says it wrote
)
#: Keys of reproduce.json that are not figures.
DOCUMENT_UNRECORDED = ("wall_time_s", "workers", "out_dir")
#: The design the thesis asks for (section 6.2: 35 N at the neck front, 3 cm/s), the default of
#: ``hrisafe optimize`` when it was recorded (its default region is now ISO/TS 15066's neck).
THESIS_DESIGN = (
    "optimize",
    "--table",
    "thesis_table_1",
    "--region",
    "neck_front_larynx",
    "--no-confirm",
    "--json",
)
RERECORD = "if this change is intended, re-record: .venv/bin/python tests/thesis/record_figures.py"

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def load(name: str) -> dict:
    """A recorded data file (``reproduce_quick``, ``reproduce_full``, ``design_default``)."""
    return json.loads((DATA / f"{name}.json").read_text(encoding="utf-8"))


def document_figures(document: dict) -> dict:
    """reproduce.json without wall time and worker count."""
    return {k: v for k, v in document.items() if k not in DOCUMENT_UNRECORDED}


def design_figures(design: dict) -> dict:
    """design.json without timings, versions and the config hash."""
    return {k: v for k, v in design.items() if k not in DESIGN_UNRECORDED}


def mask_wall_time(markdown: str) -> str:
    return WALL_PATTERN.sub(WALL_MASK, markdown)


def _close(a: float, b: float, rel: float, abs_: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= rel * max(abs(a), abs(b)) + abs_


def _last_digit(token: str) -> float:
    """Place value of the last printed digit of a number as printed ("2.8" -> 0.1)."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def _text_mismatch(a: str, b: str, rel: float) -> bool:
    """True when the words differ or a printed number differs by more than rounding."""
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
        return True
    for x, y in zip(_NUMBER.findall(a), _NUMBER.findall(b), strict=True):
        slack = 1.01 * max(_last_digit(x), _last_digit(y))
        if abs(float(x) - float(y)) > slack + rel * abs(float(x)):
            return True
    return False


def mismatches(recorded, new, rel: float, abs_: float = 0.0, exact_text: bool = True, at=""):
    """Every place where ``new`` differs from ``recorded`` beyond the tolerance, as text."""
    if isinstance(recorded, dict) and isinstance(new, dict):
        if not set(recorded) <= set(new):  # a figure added since is no changed figure
            return [f"{at}: keys {sorted(set(recorded) - set(new))} missing"]
        out = []
        for key in recorded:
            out += mismatches(recorded[key], new[key], rel, abs_, exact_text, f"{at}.{key}")
        return out
    if isinstance(recorded, list) and isinstance(new, list):
        if len(recorded) != len(new):
            return [f"{at}: {len(recorded)} items recorded, {len(new)} now"]
        out = []
        for i, (r, n) in enumerate(zip(recorded, new, strict=True)):
            out += mismatches(r, n, rel, abs_, exact_text, f"{at}[{i}]")
        return out
    numbers = (int, float)
    is_number = isinstance(recorded, numbers) and not isinstance(recorded, bool)
    if is_number and isinstance(new, numbers) and not isinstance(new, bool):
        same = _close(float(recorded), float(new), rel, abs_)
    elif isinstance(recorded, str) and isinstance(new, str) and not exact_text:
        same = not _text_mismatch(recorded, new, rel)
    else:
        same = recorded == new and type(recorded) is type(new)
    return [] if same else [f"{at}: recorded {recorded!r}, now {new!r}"]


def report(found: list[str], limit: int = 12) -> str:
    """A failure message: the first mismatches and how to re-record on purpose."""
    lines = found[:limit] + ([f"... and {len(found) - limit} more"] if len(found) > limit else [])
    return "\n".join([f"{len(found)} figure(s) changed:", *lines, RERECORD])
