"""What a lone ``hrisafe simulate`` spends outside stepping: printed, never asserted.

``hrisafe simulate SCENARIO --out DIR`` runs ``--repeats`` times (default 3) as a user runs it,
in a fresh interpreter under ``tree_cpu.py``. Its stepping time is the run's own
``wall_time_s`` (summary.json: the Simulator's ``AdvanceTo`` calls, timed by
``hrisafe.diagrams.simulate.simulate_station``); everything else (the interpreter, imports,
loading the scenario, building the diagram and the loop kernel, the summary, the verdict, the
log files and plots) is the command's wall time less that. Issue 22's target for
``move_to_position``: under :data:`TARGET_OUTSIDE_S`.

Usage: ``python benchmarks/simulate_overhead.py [--scenario NAME] [--repeats N]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

import tree_cpu

#: The time a lone ``simulate move_to_position`` may spend outside stepping [s] (issue 22).
TARGET_OUTSIDE_S = 1.5


def one_run(scenario: str, out: Path) -> dict:
    """One fresh-interpreter run: its wall and tree CPU time, stepping time [s], exit code."""
    command = [sys.executable, "-m", "hrisafe", "simulate", scenario, "--out", str(out)]
    tree = tree_cpu.measure(command)
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    stepping = float(summary["wall_time_s"])
    return {
        "wall_s": tree["wall_s"],
        "cpu_s": tree["cpu_s"],
        "stepping_s": stepping,
        "outside_s": tree["wall_s"] - stepping,
        "returncode": tree["returncode"],
    }


def measure(scenario: str = "move_to_position", repeats: int = 3) -> list[dict]:
    """``repeats`` runs of ``scenario`` (each into a new temporary folder)."""
    with tempfile.TemporaryDirectory(prefix="hrisafe-simulate-") as tmp:
        return [one_run(scenario, Path(tmp) / f"run{i}") for i in range(repeats)]


def report_line(runs: list[dict], scenario: str = "move_to_position") -> str:
    """The medians in one line, with the target."""
    outside = statistics.median(r["outside_s"] for r in runs)
    each = ", ".join(f"{r['outside_s']:.2f}" for r in runs)
    return (
        f"hrisafe simulate {scenario} (fresh interpreter, median of {len(runs)}): "
        f"{statistics.median(r['wall_s'] for r in runs):.2f} s wall, of which stepping "
        f"{statistics.median(r['stepping_s'] for r in runs):.2f} s and outside stepping "
        f"{outside:.2f} s ({each}; target < "
        f"{TARGET_OUTSIDE_S} s: {'yes' if outside < TARGET_OUTSIDE_S else 'no'}); exit codes "
        f"{', '.join(str(r['returncode']) for r in runs)}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="move_to_position")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    print(report_line(measure(args.scenario, args.repeats), args.scenario))
    return 0


if __name__ == "__main__":
    sys.exit(main())
