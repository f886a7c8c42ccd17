"""Re-record the figures ``test_recorded_figures.py`` compares with: the explicit step a deliberate
change to the reproduction's or the design's figures needs.

    .venv/bin/python tests/thesis/record_figures.py [quick] [full] [design]

(default: all three; the full reproduction takes about a minute on 2 cores). Commit the changed
files in tests/thesis/data with a message saying what changed and why.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import tempfile
from pathlib import Path

from _recorded import DATA, THESIS_DESIGN, design_figures, document_figures, mask_wall_time

from hrisafe.cli import main
from hrisafe.thesis import runner
from hrisafe.thesis.runner import reproduce
from hrisafe.thesis.setup import make_plan

#: Sweep-row columns that are not figures (wall time; the trace file, named by a config hash).
UNRECORDED_ROW_KEYS = ("trace", "wall_time_s")


def _write(name: str, about: str, content: dict) -> None:
    path = DATA / f"{name}.json"
    path.write_text(json.dumps({"about": about, **content}, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {path}")


def record_reproduction(plan: str) -> None:
    """Run ``hrisafe reproduce`` (``plan`` quick or full) and record its figures and rows."""
    with tempfile.TemporaryDirectory() as tmp:
        result = reproduce(Path(tmp) / "out", quick=plan == "quick", workers=2)
        markdown = result.paths["markdown"].read_text(encoding="utf-8")
    rows = {
        fid: [{k: v for k, v in row.items() if k not in UNRECORDED_ROW_KEYS} for row in fam.rows]
        for fid, fam in result.family_runs.items()
    }
    families = {
        fid: {"scenario": f.scenario, "overrides": list(f.overrides), "grid": f.grid}
        for fid, f in runner.families(make_plan(plan == "quick")).items()
    }
    flag = " --quick" if plan == "quick" else ""
    _write(
        f"reproduce_{plan}",
        f"hrisafe reproduce{flag} (every experiment); regenerate only on purpose: "
        "python tests/thesis/record_figures.py",
        {
            "document": document_figures(result.document),
            "markdown": mask_wall_time(markdown),
            "families": families,
            "family_rows": rows,
        },
    )


def record_design() -> None:
    """Run ``hrisafe optimize`` on the thesis's question and record the design."""
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()) as out:
        code = main([*THESIS_DESIGN, "--out", str(Path(tmp) / "design")])
    if code != 0:
        raise SystemExit(f"hrisafe optimize exited {code}")
    _write(
        "design_default",
        f"hrisafe {' '.join(THESIS_DESIGN)} (the thesis's design, the default when first "
        "recorded); regenerate only on purpose: "
        "python tests/thesis/record_figures.py",
        {"design": design_figures(json.loads(out.getvalue()))},
    )


if __name__ == "__main__":
    wanted = sys.argv[1:] or ["quick", "full", "design"]
    for what in wanted:
        record_design() if what == "design" else record_reproduction(what)
