"""A batch's plan, said before it starts: how many runs, of what, and about how long.

A command that starts many simulations (``sweep``, ``verify``) prints its :class:`Plan` on
stderr before it resolves or runs anything, and refuses a batch of more than :data:`MAX_RUNS`
runs unless ``--force`` is given (:meth:`Plan.check_size`): a mistyped grid or sample count
otherwise kept the machine busy for hours with nothing said.

The estimate is ``runs x (RUN_OVERHEAD_S + simulated seconds x wall per simulated second) /
workers``. The wall time per simulated second is measured when the command has runs of the
same loop to measure (a design folder's confirmation runs record ``wall_time_s`` and
``sim_time_s``), else :data:`WALL_PER_SIMULATED_S`, a stated constant.
"""

from __future__ import annotations

import dataclasses as dc
import math

from hrisafe.defaults import MAX_RUNS
from hrisafe.errors import ConfigError

#: Wall time per simulated second of one run [s] when none is measured. ASSUMPTION: the
#: compiled loop kernel runs the station 5 to 15 times faster than real time on one core
#: (the ``realtime_factor`` of the built-in scenarios' summaries); 0.2 s is the slow end.
WALL_PER_SIMULATED_S = 0.2
#: Wall time to build one run's diagram and write its results [s]. ASSUMPTION (same source).
RUN_OVERHEAD_S = 1.0


@dc.dataclass(frozen=True)
class Plan:
    """What a batch will run.

    Attributes:
        command: the command's name (``sweep``, ``verify``).
        runs: the number of simulations.
        what: what they are, in words ("6 x 5 grid points of static_push").
        simulated_s: simulated time of all the runs together [s] (None: not known yet).
        workers: processes running them at once (None: a Dask cluster, sized by itself).
        wall_per_simulated_s: wall time per simulated second of one run [s].
        measured: the wall time per simulated second was measured (else the stated constant).
    """

    command: str
    runs: int
    what: str
    simulated_s: float | None
    workers: int | None
    wall_per_simulated_s: float = WALL_PER_SIMULATED_S
    measured: bool = False

    def estimate_s(self) -> float | None:
        """Wall time the batch should take [s] (None when the simulated time or the worker
        count is not known)."""
        if self.simulated_s is None or not self.workers:
            return None
        total = self.runs * RUN_OVERHEAD_S + self.simulated_s * self.wall_per_simulated_s
        return total / min(self.workers, max(self.runs, 1))

    def text(self) -> str:
        """One line: ``hrisafe CMD: plan: R runs (what), S s simulated, on W workers: about
        T (how the estimate was made)``."""
        where = "on the Dask cluster" if self.workers is None else f"on {self.workers} worker(s)"
        parts = [f"hrisafe {self.command}: plan: {self.runs} run(s) ({self.what})"]
        if self.simulated_s is not None:
            parts.append(f"{self.simulated_s:.0f} s simulated")
        estimate = self.estimate_s()
        if estimate is None:
            parts.append(where)
            return ", ".join(parts)
        how = (
            f"{self.wall_per_simulated_s:.2f} s per simulated second measured on this design's runs"
            if self.measured
            else f"a stated {self.wall_per_simulated_s:g} s per simulated second"
        )
        parts.append(
            f"{where}: about {duration_text(estimate)} "
            f"({how}, {RUN_OVERHEAD_S:g} s per run; the progress bar's ETA then measures it)"
        )
        return ", ".join(parts)

    def check_size(self, force: bool) -> None:
        """Refuse more than :data:`MAX_RUNS` runs without ``force``.

        Raises:
            ConfigError: naming the size, the bound and how to force it.
        """
        if self.runs > MAX_RUNS and not force:
            estimate = self.estimate_s()
            about = "" if estimate is None else f", about {duration_text(estimate)}"
            raise ConfigError(
                f"{self.runs} runs ({self.what}{about}) is more than the {MAX_RUNS} a "
                f"{self.command} starts without --force; make it smaller, or add --force to "
                "run it"
            )


def duration_text(seconds: float) -> str:
    """A wall time as ``42 s``, ``12 min`` or ``3.5 h``."""
    if not math.isfinite(seconds):
        return "unknown"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def measured_cost(summaries) -> float | None:
    """Wall time per simulated second [s] over run summaries with ``wall_time_s`` and
    ``sim_time_s`` (None when none has both)."""
    wall = sim = 0.0
    for s in summaries:
        w, t = s.get("wall_time_s"), s.get("sim_time_s")
        if isinstance(w, int | float) and isinstance(t, int | float) and t > 0:
            wall, sim = wall + float(w), sim + float(t)
    return wall / sim if sim > 0 else None
