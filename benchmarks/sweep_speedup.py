"""Wall time of one real sweep on 1 worker process and on 2: the speed-up. Asserts nothing.

The sweep: ``static_push`` (or ``--scenario``) at its own duration (or ``--duration`` seconds)
over ``--points`` stiffness values (12 by default), run through
:func:`hrisafe.analysis.sweep.run_sweep` with the real ``run_scenario``: once with
``workers=1``, once with ``workers=2``, alternating, ``--repeats`` times; the medians and their
ratio are printed with the 1-minute load average before and after (the machine's cores are
shared: other load shows up directly in the speed-up). Each wall time includes starting the
worker processes, the runs, the table and the plots, as a user's sweep does. The fork server
(``hrisafe.processes``: it imports Drake and builds the loop kernel once, then forks every
worker in milliseconds) is started once before the timed sweeps, as it is once per command;
with ``spawn`` (macOS, Windows) each worker imports Drake itself. The phases of the last
2-worker sweep are printed (start to first point, points, last point to the end). The rows
of both are compared (wall-clock keys excepted) to show that the pool changes the speed and
nothing else.

``--warm`` also times what a warm pool saves a command that runs several sweeps (as
``hrisafe reproduce`` does): the same points as two sweeps of half the points each, on one
:func:`hrisafe.processes.worker_pool` shared by both, against each sweep starting its own.

Usage::

    .venv/bin/python benchmarks/sweep_speedup.py [--scenario static_push] [--duration S]
        [--points 12] [--repeats 3] [--warm]
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from hrisafe.analysis.sweep import SweepResult, run_sweep
from hrisafe.processes import SIMULATION_MODULES, START_METHOD, start_pool, worker_pool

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


@dc.dataclass(frozen=True)
class Speedup:
    """Wall times [s] of the same sweep on 1 and 2 workers (alternating runs), and the last
    run of each (its timeline and result)."""

    one: list[float]
    two: list[float]
    last_one: tuple[Timeline, SweepResult]
    last_two: tuple[Timeline, SweepResult]

    @property
    def ratio(self) -> float:
        return statistics.median(self.one) / statistics.median(self.two)

    @property
    def rows_equal(self) -> bool:
        return strip(self.last_one[1].rows) == strip(self.last_two[1].rows)


def measure_speedup(scenario, grid, overrides, repeats: int, out: Path) -> Speedup:
    """``repeats`` sweeps on 1 worker and on 2, alternating, after the fork server has started
    (once per process, as a command starts it; ``spawn`` platforms have none)."""
    start_pool(1, wait_ready=True).shutdown()
    one, two = [], []
    for i in range(max(1, repeats)):
        last_one = timed_sweep(scenario, grid, overrides, 1, out / f"w1_{i}")
        last_two = timed_sweep(scenario, grid, overrides, 2, out / f"w2_{i}")
        one.append(last_one[0].end - last_one[0].start)
        two.append(last_two[0].end - last_two[0].start)
    return Speedup(one, two, last_one, last_two)


def strip(rows):
    return [
        {k: v for k, v in row.items() if not any(k.startswith(w) for w in WALL_CLOCK_KEYS)}
        for row in rows
    ]


def _times(runs: list[float]) -> str:
    return (
        f"{statistics.median(runs):7.2f} s wall (median of {', '.join(f'{t:.2f}' for t in runs)})"
    )


def report_lines(speed: Speedup, scenario: str, grid: dict) -> list[str]:
    """The speed-up's printed lines."""
    (line1, r1), (line2, r2) = speed.last_one, speed.last_two
    lines = [
        f"sweep {scenario}: {len(r1.rows)} points x "
        f"{r1.rows[0].get('sim_time_s')} s simulated, admittance.stiffness="
        f"{grid['admittance.stiffness']}, workers started with {START_METHOD}"
    ]
    sims = [row.get("wall_time_s") for row in r1.rows]
    if all(isinstance(s, float) for s in sims):
        median_sim = statistics.median(sims)
        lines.append(f"  per-point simulation wall time (1 worker): median {median_sim:.2f} s")
    lines += [
        f"  1 worker : {_times(speed.one)}",
        f"  2 workers: {_times(speed.two)}",
        f"  speed-up : {speed.ratio:7.2f}x  (ideal 2.00x on 2 free cores; target >= 1.8x)",
        f"  last 2-worker sweep: {line2.phases()}",
        f"  last 1-worker sweep: {line1.phases()}",
        f"  failed points: {r1.failed} (1 worker), {r2.failed} (2 workers); rows identical "
        f"apart from wall-clock keys: {speed.rows_equal}",
    ]
    return lines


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
    warm, cold = [], []
    with tempfile.TemporaryDirectory(prefix="hrisafe-sweep-bench-") as tmp:
        speed = measure_speedup(args.scenario, grid, overrides, args.repeats, Path(tmp))
        if args.warm:
            for i in range(max(1, args.repeats)):
                w, c = warm_versus_cold(args.scenario, grid, overrides, Path(tmp) / f"h{i}")
                warm.append(w)
                cold.append(c)
    load_after = os.getloadavg()
    print("\n".join(report_lines(speed, args.scenario, grid)))
    if args.warm:
        w, c = statistics.median(warm), statistics.median(cold)
        print(
            f"  two sweeps of {args.points // 2} points, 2 workers: {w:.2f} s on one shared "
            f"pool, {c:.2f} s each with its own (medians; saves {c - w:.2f} s)"
        )
    print(
        "  load average (1, 5, 15 min): "
        f"{', '.join(f'{v:.2f}' for v in load_before)} before, "
        f"{', '.join(f'{v:.2f}' for v in load_after)} after ({os.cpu_count()} cores)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
