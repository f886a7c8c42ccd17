"""Wall time of one real sweep on 1 worker process and on 2: the speed-up. Asserts nothing.

The sweep: ``static_push`` (or ``--scenario``) at its own duration (or ``--duration`` seconds)
over ``--points`` stiffness values (12 by default), run through
:func:`hrisafe.analysis.sweep.run_sweep` with the real ``run_scenario``: once with
``workers=1``, once with ``workers=2``, alternating, ``--repeats`` times; the medians and their
ratio are printed with the 1-minute load average before and after (the machine's cores are
shared: other load shows up directly in the speed-up). Each wall time includes starting the
worker processes (each imports Drake once), the runs, the table and the plots, as a user's
sweep does; the phases of the last 2-worker sweep are printed (start to first point, points,
last point to the end). The rows of both are compared (wall-clock keys excepted) to show that
the pool changes the speed and nothing else.

``--warm`` also times what a warm pool saves a command that runs several sweeps (as
``hrisafe reproduce`` does): the same points as two sweeps of half the points each, on one
:func:`hrisafe.processes.worker_pool` shared by both, against each sweep starting its own.

Usage::

    .venv/bin/python benchmarks/sweep_speedup.py [--scenario static_push] [--duration S]
        [--points 12] [--repeats 3] [--warm]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from hrisafe.analysis.sweep import run_sweep
from hrisafe.processes import SIMULATION_MODULES, worker_pool

STIFFNESSES = (150, 300, 750, 3000, 50, 1500, 100, 500, 200, 1000, 400, 2000)  # [N/m]
WALL_CLOCK_KEYS = ("wall_time_s", "realtime_factor")


class Timeline:
    """Wall-clock times of a sweep's start, each finished point and its end."""

    def __init__(self):
        self.start = time.perf_counter()
        self.points: list[float] = []
        self.end = self.start

    def on_row(self, _row) -> None:
        self.points.append(time.perf_counter())

    def phases(self) -> str:
        first, last = self.points[0], self.points[-1]
        return (
            f"start to first point {first - self.start:.2f} s, points {last - first:.2f} s, "
            f"last point to end (tables, plots, pool shut down) {self.end - last:.2f} s"
        )


def timed_sweep(scenario, grid, overrides, workers, out, pool=None):
    timeline = Timeline()
    result = run_sweep(
        scenario,
        grid,
        overrides=overrides,
        workers=workers,
        out_dir=out,
        progress=False,
        on_row=timeline.on_row,
        pool=pool,
    )
    timeline.end = time.perf_counter()
    return timeline, result


def halves(grid: dict) -> list[dict]:
    values = grid["admittance.stiffness"]
    mid = len(values) // 2
    return [{"admittance.stiffness": values[:mid]}, {"admittance.stiffness": values[mid:]}]


def warm_versus_cold(scenario, grid, overrides, out: Path) -> tuple[float, float]:
    """Wall time of two half sweeps on one shared 2-worker pool, and each on its own pool."""
    start = time.perf_counter()
    with worker_pool(2, SIMULATION_MODULES) as pool:
        for i, half in enumerate(halves(grid)):
            timed_sweep(scenario, half, overrides, None, out / f"warm{i}", pool=pool)
    warm = time.perf_counter() - start
    start = time.perf_counter()
    for i, half in enumerate(halves(grid)):
        timed_sweep(scenario, half, overrides, 2, out / f"cold{i}")
    return warm, time.perf_counter() - start


def strip(rows):
    return [
        {k: v for k, v in row.items() if not any(k.startswith(w) for w in WALL_CLOCK_KEYS)}
        for row in rows
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="static_push")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: its own)")
    parser.add_argument("--points", type=int, default=12, choices=range(2, len(STIFFNESSES) + 1))
    parser.add_argument("--repeats", type=int, default=3, help="runs of each, median reported")
    parser.add_argument("--warm", action="store_true", help="also time a pool shared by sweeps")
    args = parser.parse_args(argv)
    grid = {"admittance.stiffness": list(STIFFNESSES[: args.points])}
    overrides = [] if args.duration is None else [f"duration={args.duration:g}"]
    load_before = os.getloadavg()
    times1, times2, warm, cold = [], [], [], []
    with tempfile.TemporaryDirectory(prefix="hrisafe-sweep-bench-") as tmp:
        for i in range(max(1, args.repeats)):
            line1, r1 = timed_sweep(args.scenario, grid, overrides, 1, Path(tmp) / f"w1_{i}")
            line2, r2 = timed_sweep(args.scenario, grid, overrides, 2, Path(tmp) / f"w2_{i}")
            times1.append(line1.end - line1.start)
            times2.append(line2.end - line2.start)
            if args.warm:
                w, c = warm_versus_cold(args.scenario, grid, overrides, Path(tmp) / f"h{i}")
                warm.append(w)
                cold.append(c)
    load_after = os.getloadavg()
    t1, t2 = statistics.median(times1), statistics.median(times2)
    sims = [row.get("wall_time_s") for row in r1.rows]
    print(
        f"sweep {args.scenario}: {args.points} points x {r1.rows[0].get('sim_time_s')} s "
        f"simulated, admittance.stiffness={grid['admittance.stiffness']}"
    )
    if all(isinstance(s, float) for s in sims):
        median_sim = statistics.median(sims)
        print(f"  per-point simulation wall time (1 worker): median {median_sim:.2f} s")
    print(f"  1 worker : {t1:7.2f} s wall (median of {', '.join(f'{t:.2f}' for t in times1)})")
    print(f"  2 workers: {t2:7.2f} s wall (median of {', '.join(f'{t:.2f}' for t in times2)})")
    print(f"  speed-up : {t1 / t2:7.2f}x  (ideal 2.00x on 2 free cores; target 1.8x)")
    print(f"  last 2-worker sweep: {line2.phases()}")
    print(f"  last 1-worker sweep: {line1.phases()}")
    if args.warm:
        w, c = statistics.median(warm), statistics.median(cold)
        print(
            f"  two sweeps of {args.points // 2} points, 2 workers: {w:.2f} s on one shared "
            f"pool, {c:.2f} s each with its own (medians; saves {c - w:.2f} s)"
        )
    print(f"  failed points: {r1.failed} (1 worker), {r2.failed} (2 workers)")
    print(f"  rows identical apart from wall-clock keys: {strip(r1.rows) == strip(r2.rows)}")
    print(
        "  load average (1, 5, 15 min): "
        f"{', '.join(f'{v:.2f}' for v in load_before)} before, "
        f"{', '.join(f'{v:.2f}' for v in load_after)} after ({os.cpu_count()} cores)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
