"""`make bench`: speed of the full scenario stacks against C++-only floors, measured in one run.

Printed, never asserted. Every variant below is timed ``--repeats`` times (default 5),
interleaved in one process, in wall time and in the process's CPU time; the median is printed
with the ratio to its floor, the median over rounds of each round's ratio, because the machine
is shared and absolute figures drift with its load between rounds. The CPU-time ratio is the
cost that load changes least (a process waiting for a core uses none); wall-time ratios are
printed beside it.

* floor: the station's plant (1 ms SAP, point contact, the Gen3 with its ActuatorModel) held at
  home by Drake's C++ ``JointStiffnessController``, no Python in the loop;
* pressed floor: the same with the clamping scenario's region pressed 2 mm against the tool;
* ``move_to_position`` full stack, as ``hrisafe simulate`` runs it (``run_scenario``: every
  system, the loggers, the human model) for the scenario's whole duration, with the compiled
  loop kernel (the default) and with the Python reference systems;
* ``clamping`` full stack in a window with the tool pressed into the region (6-9 s), against the
  pressed floor.

Targets: ``move_to_position`` >= 15x real time and <= 2.0x the floor's cost per tick; clamping
<= 1.6x the pressed floor.

Then the per-tick breakdown of the ``move_to_position`` stack (a 1-3 s window, both loop
implementations): the floor (plant step + a C++ controller), the station's C++ wiring and
dispatch (the stack with its Python callbacks idle and no loggers, minus the floor), the
loggers (the stack minus the stack logging once per run), each Python callback (in the loop:
the stack minus the stack with that callback idle; and its body called directly on a live
context), and the controller-loop configurations of ``benchmarks/controller_loop.py`` (Python,
separate kernels, fused kernel).

Then the worker pool and the command: a real 12-point sweep (``benchmarks/sweep_speedup.py``:
``static_push`` at its own 4 s over 12 stiffnesses, 1 and 2 workers alternating, 3 each, from
the warm fork server) and its speed-up (target >= 1.8x on 2 workers); and ``hrisafe optimize``
on the thesis's question (``hrisafe.commands.demo.THESIS_QUESTION``) with its Drake
confirmation, as a user runs it (a fresh interpreter each time), median of 3 (target < 8 s).
Then a lone ``hrisafe simulate move_to_position``'s time outside stepping
(``benchmarks/simulate_overhead.py``, median of 3, target < 1.5 s). Last, the campaign figure
(``benchmarks/campaign_rate.py``): ``hrisafe verify`` of that design on one worker, without the
search, its runs per core-second and the fraction of the floor (target >= 0.5).
The machine's load average is printed at the start and the end.

Usage: ``python benchmarks/run.py [--quick] [--repeats N]`` (``--quick``: 3 s instead of the
full ``move_to_position`` run, 3 repeats).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses as dc
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import tree_cpu
from floor import Cost, Stopwatch, floor_cost
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector

from hrisafe.codegen import MODE_ENV
from hrisafe.commands.demo import THESIS_QUESTION
from hrisafe.config import load_scenario
from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.diagrams.simulate import simulate_station
from hrisafe.diagrams.station import build_station
from hrisafe.systems import cartesian_pd_controller as pd_module
from hrisafe.systems import external_wrench_estimator as est_module
from hrisafe.systems import loop_kernels

TARGET_RTF = 15.0  # [-] move_to_position, x real time
TARGET_FLOOR_RATIO = 2.0  # [-] move_to_position per tick / floor per tick
TARGET_PRESSED_RATIO = 1.6  # [-] clamping (pressed window) per tick / pressed floor per tick
TARGET_SWEEP_SPEEDUP = 1.8  # [-] 12-point sweep, 1 worker's wall time / 2 workers'
TARGET_OPTIMIZE_S = 8.0  # [s] hrisafe optimize with confirmation, wall time
COMMAND_REPEATS = 3  # sweeps of each worker count, optimize runs (median)
SWEEP_GRID = {
    "admittance.stiffness": [150, 300, 750, 3000, 50, 1500, 100, 500, 200, 1000, 400, 2000]
}
CLAMP_WINDOW = (6.0, 3.0)  # [s] start, length: the tool pressed into the region
BREAKDOWN_WINDOW = (1.0, 2.0)  # [s] start, length: move_to_position moving
QUIET_LOG_PERIOD = 100.0  # [s] loggers that record once per window


@contextlib.contextmanager
def kernel_mode(mode: str) -> Iterator[None]:
    """Build stations with ``kernels=mode`` (through the environment, as a user would)."""
    before = os.environ.get(MODE_ENV)
    os.environ[MODE_ENV] = mode
    try:
        yield
    finally:
        if before is None:
            del os.environ[MODE_ENV]
        else:
            os.environ[MODE_ENV] = before


def full_stack_cost(name: str, mode: str, duration: float | None) -> Cost:
    """Cost per tick of a whole run as ``run_scenario`` simulates it (``simulate_station``: the
    station's every system, loggers and human, its divergence checks; what its summary's
    ``wall_time_s`` times)."""
    overrides = [] if duration is None else [f"duration={duration}"]
    with kernel_mode(mode):
        station = build_station(load_scenario(name, overrides=overrides))
    clock = Stopwatch()
    _, info = simulate_station(station)
    return clock.per_tick(info["sim_time_s"])


def window_cost(
    name: str, mode: str, window: tuple[float, float], *, quiet_loggers: bool = False
) -> Cost:
    """Cost per tick of the stack over ``window`` (start, length) [s] of the run."""
    start, seconds = window
    overrides = [f"duration={start + seconds}"]
    if quiet_loggers:
        overrides.append(f"log_period={QUIET_LOG_PERIOD}")
    with kernel_mode(mode):
        station = build_station(load_scenario(name, overrides=overrides))
    simulator = Simulator(station.diagram)
    simulator.Initialize()
    simulator.AdvanceTo(start)
    clock = Stopwatch()
    simulator.AdvanceTo(start + seconds)
    return clock.per_tick(seconds)


@contextlib.contextmanager
def idle(*callbacks: tuple[type, str, Callable]) -> Iterator[None]:
    """Replace methods (class, name, replacement) for the duration: callbacks that do nothing."""
    saved = [(cls, name, getattr(cls, name)) for cls, name, _ in callbacks]
    for cls, name, replacement in callbacks:
        setattr(cls, name, replacement)
    try:
        yield
    finally:
        for cls, name, original in saved:
            setattr(cls, name, original)


def _no_update(self, context, discrete_state):
    return None


_ZEROS6 = np.zeros(6)


def _zero_wrench(self, context, output):
    output.SetFromVector(_ZEROS6)


IDLE_KERNEL = ((loop_kernels.KernelSystem, "_update", _no_update),)
IDLE_PD = ((pd_module.CartesianPdController, "_update", _no_update),)
IDLE_MAP = ((est_module._WrenchMap, "_calc", _zero_wrench),)


def direct_callback_seconds(repeats: int = 2000) -> dict[str, float]:
    """Each Python callback's body [s of CPU per call], called directly on a live context of
    the ``move_to_position`` stack (no framework dispatch), and the bare kernel call."""
    out = {}
    for mode in ("on", "off"):
        with kernel_mode(mode):
            station = build_station(load_scenario("move_to_position", overrides=["duration=2"]))
        simulator = Simulator(station.diagram)
        simulator.Initialize()
        simulator.AdvanceTo(1.0)
        context = simulator.get_context()
        controller = station.systems["controller"]
        if mode == "on":
            kernel = controller.GetSubsystemByName("kernel")
            sub = kernel.GetMyContextFromRoot(context)
            calls = {
                "kernel system update": (kernel._update, sub, sub.get_discrete_state().Clone()),
                "compiled kernel call alone": (_call_kernel, kernel._kernel, None),
            }
        else:
            wrench_map = station.systems["estimator"].GetSubsystemByName("wrench_map")
            sub = controller.GetMyContextFromRoot(context)
            calls = {
                "Python PD update": (controller._update, sub, sub.get_discrete_state().Clone()),
                "Python wrench map": (
                    wrench_map._calc,
                    wrench_map.GetMyContextFromRoot(context),
                    BasicVector(6),
                ),
            }
        for label, (fn, sub, arg) in calls.items():
            fn(sub, arg)
            t0 = time.process_time()
            for _ in range(repeats):
                fn(sub, arg)
            out[label] = (time.process_time() - t0) / repeats
    return out


def ipopt_solve_seconds() -> list[float]:
    """Wall time of every IPOPT solve of the thesis request's failed-stop design [s]."""
    from hrisafe.optimization.design.design_spec import DesignSpec
    from hrisafe.optimization.design.gain_design import design_gains

    design_gains(DesignSpec(rely_on_stop=False))  # build the NLP once (CasADi code generation)
    return design_gains(DesignSpec(rely_on_stop=False)).solve_times


@dc.dataclass(frozen=True)
class CommandRun:
    """One run of a command: wall time [s], CPU time of its whole process tree [s], exit code."""

    wall: float
    cpu: float
    returncode: int


def optimize_run(out: Path) -> CommandRun:
    """``hrisafe optimize`` on the thesis's question with its confirmation, in a fresh
    interpreter as a user runs it, under ``tree_cpu.py`` (which counts its workers' CPU too)."""
    command = [sys.executable, "-m", "hrisafe", "optimize", *THESIS_QUESTION, "--out", str(out)]
    record = tree_cpu.measure(command)
    return CommandRun(record["wall_s"], record["cpu_s"], record["returncode"])


def _load() -> str:
    return ", ".join(f"{v:.2f}" for v in os.getloadavg())


def _call_kernel(kernel, _unused) -> None:
    kernel()


def interleave(variants: dict[str, Callable[[], Cost]], repeats: int) -> dict[str, list[Cost]]:
    """Run every variant ``repeats`` times, round-robin; the runs of each."""
    runs: dict[str, list[Cost]] = {name: [] for name in variants}
    for _ in range(repeats):
        for name, run in variants.items():
            runs[name].append(run())
    return runs


def _us(seconds: float) -> str:
    return f"{seconds * 1e6:7.1f}"


def round_ratio(runs: list[Cost], reference: list[Cost], clock: str = "cpu") -> float:
    """The median over rounds of each round's ratio runs / reference (``clock``: ``wall`` or
    ``cpu``): the machine's load drifts between rounds far more than within one."""
    pairs = zip(runs, reference, strict=True)
    return statistics.median(getattr(r, clock) / getattr(f, clock) for r, f in pairs)


def _median(runs: list[Cost], clock: str) -> float:
    return statistics.median(getattr(r, clock) for r in runs)


def _row(label: str, runs: list[Cost], reference: list[Cost]) -> str:
    wall, cpu = _median(runs, "wall"), _median(runs, "cpu")
    spread = ", ".join(f"{r.cpu * 1e6:.0f}" for r in runs)
    wall_ratio = round_ratio(runs, reference, "wall")
    return (
        f"  {label:<44}{_us(wall)}{CONTROL_PERIOD / wall:7.1f}{wall_ratio:6.2f}"
        f"{_us(cpu)}{round_ratio(runs, reference):6.2f}   ({spread})"
    )


def _verdict(value: float, ok: bool) -> str:
    return f"{value:.2f} ({'yes' if ok else 'no'})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 s stack runs, 3 repeats")
    parser.add_argument("--repeats", type=int, default=None, help="rounds (median)")
    args = parser.parse_args(argv)
    repeats = args.repeats or (3 if args.quick else 5)
    duration = 3.0 if args.quick else None
    print(f"load average (1, 5, 15 min) at the start: {_load()} ({os.cpu_count()} cores)")

    # Compile (or load) the kernel before timing anything.
    window_cost("move_to_position", "on", (0.0, 0.01))
    stacks = interleave(
        {
            "floor": lambda: floor_cost(),
            "move_to_position kernel": lambda: full_stack_cost("move_to_position", "on", duration),
            "move_to_position python": lambda: full_stack_cost("move_to_position", "off", duration),
            "pressed floor": lambda: floor_cost(pressed=True),
            "clamping kernel": lambda: window_cost("clamping", "on", CLAMP_WINDOW),
            "clamping python": lambda: window_cost("clamping", "off", CLAMP_WINDOW),
        },
        repeats,
    )
    floor, pressed = stacks["floor"], stacks["pressed floor"]
    print(f"hrisafe bench: 1 ms SAP plant, one process, medians of {repeats} interleaved rounds")
    print(
        f"  {'':<44}{'wall us':>7}{'x real':>7}{'/floor':>6}{'CPU us':>7}{'/floor':>6}   "
        "(runs, CPU us/tick)"
    )
    print(_row("floor: plant + C++ JointStiffnessController", floor, floor))
    label = "move_to_position full stack" + (" (3 s)" if args.quick else "")
    print(_row(f"{label}, kernel", stacks["move_to_position kernel"], floor))
    print(_row(f"{label}, Python systems", stacks["move_to_position python"], floor))
    print(_row("pressed floor: one SAP contact, C++ only", pressed, pressed))
    print(_row("clamping, tool pressed (6-9 s), kernel", stacks["clamping kernel"], pressed))
    print(_row("clamping, tool pressed (6-9 s), Python", stacks["clamping python"], pressed))
    rtf = CONTROL_PERIOD / _median(stacks["move_to_position kernel"], "wall")
    mtp = {c: round_ratio(stacks["move_to_position kernel"], floor, c) for c in ("cpu", "wall")}
    clamp = {c: round_ratio(stacks["clamping kernel"], pressed, c) for c in ("cpu", "wall")}
    print(
        f"targets (ratios: medians of the rounds' ratios, CPU time / wall time): "
        f"move_to_position {rtf:.1f}x real time (>= {TARGET_RTF:.0f}x: "
        f"{'yes' if rtf >= TARGET_RTF else 'no'}), the floor x "
        + " / ".join(_verdict(mtp[c], mtp[c] <= TARGET_FLOOR_RATIO) for c in ("cpu", "wall"))
        + f" (<= {TARGET_FLOOR_RATIO}); clamping, the pressed floor x "
        + " / ".join(_verdict(clamp[c], clamp[c] <= TARGET_PRESSED_RATIO) for c in ("cpu", "wall"))
        + f" (<= {TARGET_PRESSED_RATIO})"
    )

    window = BREAKDOWN_WINDOW
    mtp_name = "move_to_position"
    parts = interleave(
        {
            "floor": lambda: floor_cost(window[1]),
            "kernel stack": lambda: window_cost(mtp_name, "on", window),
            "kernel quiet": lambda: window_cost(mtp_name, "on", window, quiet_loggers=True),
            "kernel idle": lambda: _idle_window(IDLE_KERNEL, "on", window),
            "python stack": lambda: window_cost(mtp_name, "off", window),
            "python quiet": lambda: window_cost(mtp_name, "off", window, quiet_loggers=True),
            "python pd idle": lambda: _idle_window(IDLE_PD, "off", window),
            "python map idle": lambda: _idle_window(IDLE_MAP, "off", window),
            "python idle": lambda: _idle_window(IDLE_PD + IDLE_MAP, "off", window),
        },
        repeats,
    )
    direct = direct_callback_seconds()

    def gap(a: str, b: str) -> float:
        """Median over rounds of a - b in CPU time (paired within each round)."""
        return statistics.median(x.cpu - y.cpu for x, y in zip(parts[a], parts[b], strict=True))

    print(
        f"per-tick breakdown, move_to_position {window[0]:.0f}-{sum(window):.0f} s [CPU us/tick] "
        f"(medians over {repeats} rounds of each round's difference between variants):"
    )
    for path, idle_key in (("kernel", "kernel idle"), ("python", "python idle")):
        print(
            f"  {path:<7} stack {_us(_median(parts[f'{path} stack'], 'cpu'))} = plant step "
            f"+ C++ controller (floor) {_us(_median(parts['floor'], 'cpu'))} + C++ wiring and "
            f"dispatch {_us(gap(idle_key, 'floor'))} + Python callbacks "
            f"{_us(gap(f'{path} quiet', idle_key))} + loggers "
            f"{_us(gap(f'{path} stack', f'{path} quiet'))}"
        )
    print(
        f"  Python path, each callback in the loop: PD update "
        f"{_us(gap('python stack', 'python pd idle'))}, wrench map "
        f"{_us(gap('python stack', 'python map idle'))}"
    )
    print("  callback bodies called directly on a live context (no dispatch) [CPU us/call]:")
    for label, seconds in direct.items():
        print(f"    {label:<32}{_us(seconds)}")
    solves = ipopt_solve_seconds()
    print(
        f"gain design (failed-stop bound, thesis request): median IPOPT solve "
        f"{np.median(solves) * 1e3:.2f} ms over {len(solves)} solves (target < 1 s)"
    )

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import controller_loop

    print(f"controller loop at home (benchmarks/controller_loop.py, median of {repeats} x 2 s):")
    rows = controller_loop.measure(seconds=2.0, repeats=repeats)
    for config, row in rows.items():
        print(
            f"  {config:<22}{row['us_per_tick']:7.1f} us/tick {row['realtime_factor']:6.1f}x "
            f"real time, {row['ratio_to_floor']:.2f} x its floor"
        )

    import sweep_speedup

    grid = {"admittance.stiffness": list(sweep_speedup.STIFFNESSES)}
    with tempfile.TemporaryDirectory(prefix="hrisafe-bench-") as tmp:
        speed = sweep_speedup.measure_speedup("static_push", grid, [], COMMAND_REPEATS, Path(tmp))
        print("\n".join(sweep_speedup.report_lines(speed, "static_push", grid)))
        runs = [optimize_run(Path(tmp) / f"optimize{i}") for i in range(COMMAND_REPEATS)]
        import simulate_overhead  # a lone simulate's time outside stepping

        lone = simulate_overhead.measure(repeats=COMMAND_REPEATS)
        import campaign_rate  # the default design's campaign, on the design optimize just made

        samples = campaign_rate.SAMPLES
        rate = campaign_rate.measure(Path(tmp) / "optimize0", samples, Path(tmp) / "campaign")
    optimize_s = statistics.median(r.wall for r in runs)
    print(
        f"hrisafe optimize {' '.join(THESIS_QUESTION)} (with confirmation, fresh interpreter): "
        f"{optimize_s:.2f} s wall, median of {', '.join(f'{r.wall:.2f}' for r in runs)}; CPU "
        f"of its process tree {statistics.median(r.cpu for r in runs):.2f} s (median of "
        f"{', '.join(f'{r.cpu:.2f}' for r in runs)}; exit codes "
        f"{', '.join(str(r.returncode) for r in runs)})"
    )
    print(
        f"targets: sweep speed-up {speed.ratio:.2f}x on 2 workers (>= {TARGET_SWEEP_SPEEDUP}: "
        f"{'yes' if speed.ratio >= TARGET_SWEEP_SPEEDUP else 'no'}); optimize {optimize_s:.2f} s "
        f"(< {TARGET_OPTIMIZE_S:.0f} s: {'yes' if optimize_s < TARGET_OPTIMIZE_S else 'no'})"
    )
    print(simulate_overhead.report_line(lone))
    print(campaign_rate.report_line(rate, samples))
    print(f"load average (1, 5, 15 min) at the end: {_load()}")
    return 0


def _idle_window(callbacks, mode: str, window: tuple[float, float]) -> Cost:
    """The stack with ``callbacks`` idle and quiet loggers: wiring and dispatch only."""
    with idle(*callbacks):
        return window_cost("move_to_position", mode, window, quiet_loggers=True)


if __name__ == "__main__":
    sys.exit(main())
