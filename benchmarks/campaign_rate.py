"""The campaign figure: runs per core-second of ``hrisafe verify`` on the default design, and the
fraction of the floor it reaches. Printed, never asserted.

The design is ``hrisafe optimize``'s default (made once into a temporary folder, or ``--design
DIR``). The campaign is ``hrisafe verify DESIGN --samples N --workers 1 --faults none
--search-budget 0`` run as a user runs it, in a fresh interpreter under ``tree_cpu.py``, which
counts the CPU time of its whole process tree (the worker processes too): that CPU time is the
campaign's core-seconds. The search for the worst world that ``verify`` runs first by default
is left out: its simulations are not campaign.csv's rows (``benchmarks/worst_search.py``
measures it).

The floor (issue 22) is the C++-only loop of ``benchmarks/floor.py``'s :func:`floor_cost` (the
station's plant held by Drake's ``JointStiffnessController`` at 1 ms) stepping the campaign's
planned simulated time (every run at its planned duration, :func:`plan_campaign`); the fraction
of the floor is that CPU time over the campaign's. Ending runs early (the default; ``--full-runs``
turns it off) simulates less than planned, and so counts towards the fraction.

Usage: ``python benchmarks/campaign_rate.py [--design DIR] [--samples N] [--full-runs]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import tree_cpu

from hrisafe.defaults import CONTROL_PERIOD

#: Sampled worlds of the benchmark's campaign (besides the nominal world and every corner).
SAMPLES = 2
#: The fraction of the floor issue 22 asks of the default design's campaign [-].
TARGET_FLOOR_FRACTION = 0.5


def make_design(out: Path) -> Path:
    """``hrisafe optimize``'s default design into ``out``."""
    command = [sys.executable, "-m", "hrisafe", "optimize", "--out", str(out)]
    subprocess.run(command, capture_output=True, text=True, check=True)
    return out


def planned_simulated_s(design: Path, samples: int) -> float:
    """The campaign's planned simulated time [s]: every run of its plan at its duration."""
    from hrisafe.analysis.campaign import plan_campaign
    from hrisafe.analysis.uncertainty import load_uncertainty
    from hrisafe.commands.verify import DESIGN_UNCERTAINTY, design_scenarios
    from hrisafe.optimization.design.design_io import load_design

    scenarios = design_scenarios(load_design(design, what="DESIGN_DIR"))
    uncertainty = load_uncertainty(DESIGN_UNCERTAINTY, scenarios[0].config)
    return sum(r.config.duration for r in plan_campaign(scenarios, uncertainty, samples, 0))


def measure(design: Path, samples: int, out: Path, full_runs: bool = False) -> dict:
    """Run the campaign; its runs, core-seconds, simulated time and the floor's figures."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from floor import floor_cost

    command = [sys.executable, "-m", "hrisafe", "verify", str(design), "--samples", str(samples)]
    command += ["--workers", "1", "--faults", "none", "--search-budget", "0", "--out", str(out)]
    command += ["--full-runs"] if full_runs else []
    tree = tree_cpu.measure(command)
    summary = json.loads((out / "campaign.json").read_text(encoding="utf-8"))
    rows = _rows(out / "campaign.csv")
    planned = planned_simulated_s(design, samples)
    simulated = sum(float(r["sim_time_s"]) for r in rows if r.get("sim_time_s"))
    floor = floor_cost().cpu / CONTROL_PERIOD  # [core-s per simulated s]
    return {
        "runs": int(summary["runs"]),
        "core_s": tree["cpu_s"],
        "wall_s": tree["wall_s"],
        "runs_per_core_s": int(summary["runs"]) / tree["cpu_s"],
        "planned_simulated_s": planned,
        "simulated_s": simulated,
        "floor_core_s_per_simulated_s": floor,
        "floor_fraction": planned * floor / tree["cpu_s"],
        "returncode": tree["returncode"],
    }


def _rows(path: Path) -> list[dict]:
    import csv

    with path.open(encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def report_line(m: dict, samples: int) -> str:
    """The figure in one line."""
    return (
        f"campaign, default design ({m['runs']} runs: nominal + corners + {samples} sampled worlds "
        f"of each scenario, no search, 1 worker): {m['runs_per_core_s']:.3f} runs per core-second "
        f"({m['core_s']:.1f} core-s, {m['wall_s']:.1f} s wall); {m['simulated_s']:.0f} s "
        f"simulated of {m['planned_simulated_s']:.0f} s planned; the floor steps the plan in "
        f"{m['planned_simulated_s'] * m['floor_core_s_per_simulated_s']:.1f} core-s: "
        f"{m['floor_fraction']:.2f} of the floor (target >= {TARGET_FLOOR_FRACTION}: "
        f"{'yes' if m['floor_fraction'] >= TARGET_FLOOR_FRACTION else 'no'})"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", type=Path, help="design folder (default: optimize's, made)")
    parser.add_argument("--samples", type=int, default=SAMPLES)
    parser.add_argument("--full-runs", action="store_true", help="every run to its duration")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="hrisafe-campaign-") as tmp:
        design = args.design or make_design(Path(tmp) / "design")
        m = measure(design, args.samples, Path(tmp) / "campaign", args.full_runs)
    print(report_line(m, args.samples))
    return 0


if __name__ == "__main__":
    sys.exit(main())
