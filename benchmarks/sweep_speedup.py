"""Wall time of one small real sweep on 1 worker process and on 2: the speed-up. Asserts nothing.

The sweep: ``static_push`` (or ``--scenario``) at ``--duration`` seconds of simulated time over
``--points`` stiffness values, run twice through :func:`hrisafe.analysis.sweep.run_sweep` with
the real ``run_scenario``: once with ``workers=1``, once with ``workers=2``. Each wall time
includes starting the worker processes (each imports Drake and builds its own diagram), as a
user's sweep does. Each is repeated ``--repeats`` times, alternating, and the median is
reported with the load average before and after (the machine's 2 cores are shared: other load
shows up directly in the speed-up). The rows of both runs are compared (wall-clock keys
excepted) to show that the pool changes the speed and nothing else.

Usage::

    .venv/bin/python benchmarks/sweep_speedup.py [--scenario static_push] [--duration 2]
        [--points 4] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

STIFFNESSES = (150.0, 300.0, 750.0, 3000.0, 50.0, 1500.0, 100.0, 500.0)  # [N/m]
WALL_CLOCK_KEYS = ("wall_time_s", "realtime_factor")


def _timed_sweep(scenario: str, grid: dict, overrides: list[str], workers: int, out: Path):
    from hrisafe.analysis.sweep import run_sweep

    start = time.perf_counter()
    result = run_sweep(
        scenario, grid, overrides=overrides, workers=workers, out_dir=out, progress=False
    )
    return time.perf_counter() - start, result


def _strip(rows):
    return [
        {k: v for k, v in row.items() if not any(k.startswith(w) for w in WALL_CLOCK_KEYS)}
        for row in rows
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="static_push")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time [s]")
    parser.add_argument("--points", type=int, default=4, choices=range(1, len(STIFFNESSES) + 1))
    parser.add_argument("--repeats", type=int, default=3, help="runs of each, median reported")
    args = parser.parse_args(argv)
    try:
        import hrisafe.diagrams.simulate  # noqa: F401
    except ImportError as err:
        print(f"sweep_speedup: run_scenario is not available ({err}); nothing measured")
        return 1
    grid = {"admittance.stiffness": list(STIFFNESSES[: args.points])}
    overrides = [f"duration={args.duration:g}"]
    load_before = os.getloadavg()[0]
    times1, times2 = [], []
    with tempfile.TemporaryDirectory(prefix="hrisafe-sweep-bench-") as tmp:
        for i in range(max(1, args.repeats)):
            t1, r1 = _timed_sweep(args.scenario, grid, overrides, 1, Path(tmp) / f"w1_{i}")
            t2, r2 = _timed_sweep(args.scenario, grid, overrides, 2, Path(tmp) / f"w2_{i}")
            times1.append(t1)
            times2.append(t2)
    load_after = os.getloadavg()[0]
    t1, t2 = statistics.median(times1), statistics.median(times2)
    sims = [row.get("wall_time_s") for row in r1.rows]
    print(
        f"sweep {args.scenario}: {args.points} points x {args.duration:g} s simulated, "
        f"admittance.stiffness={grid['admittance.stiffness']}"
    )
    if all(isinstance(s, float) for s in sims):
        print(
            f"  per-point simulation wall time (1 worker): {', '.join(f'{s:.2f}' for s in sims)} s"
        )
    print(f"  1 worker : {t1:7.2f} s wall (median of {', '.join(f'{t:.2f}' for t in times1)})")
    print(f"  2 workers: {t2:7.2f} s wall (median of {', '.join(f'{t:.2f}' for t in times2)})")
    print(f"  speed-up : {t1 / t2:7.2f}x  (ideal 2.00x on 2 free cores)")
    print(f"  failed points: {r1.failed} (1 worker), {r2.failed} (2 workers)")
    print(f"  rows identical apart from wall-clock keys: {_strip(r1.rows) == _strip(r2.rows)}")
    print(
        f"  1-min load average: {load_before:.2f} before, {load_after:.2f} after "
        f"({os.cpu_count()} cores)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
