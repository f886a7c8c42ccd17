"""Parameter sweeps: one scenario run per point of a Cartesian grid of config values.

A sweep takes a scenario (built-in name or YAML file), an optional ``--config`` file and
``--set`` overrides as :func:`hrisafe.config.load_scenario` does, and a *grid* (syntax in
:mod:`hrisafe.analysis.batch.grid`). Every point is resolved into a validated config **before
anything runs**, then each point is one job of the run engine (:mod:`hrisafe.analysis.batch`):
a *runner* ``(ScenarioConfig) -> dict`` called in a worker process, or on a Dask cluster with
``scheduler="tcp://..."``. The rows do not depend on where or in what order the points ran
(each point's config carries its ``seed``; wall-clock keys excepted).

Outputs, all in ``out_dir``:

* ``rows.jsonl``: the journal (:mod:`hrisafe.analysis.batch.journal`): one record per finished
  point, keyed by the SHA-256 of the point's resolved config. With ``resume=True`` the points
  finished there without an error are not run again; without it the journal starts anew.
* ``results.csv``: one row per grid point in grid order (first key varies slowest): the grid
  keys' values, the runner's summary keys, ``error`` (encoding in
  :mod:`hrisafe.analysis.batch.tables`: vectors of the summary flattened as ``name[i]``, vector
  grid values JSON-encoded, empty cell = null, floats round-trip exact).
* ``results.parquet``: the same table, only if ``pyarrow`` is importable.
* ``plot_<metric>.png``: each metric of :data:`~hrisafe.analysis.batch.plots.PLOT_METRICS`
  present against the first grid key, drawn on the sweep's workers.
* ``sweep.json`` (what was swept, how the table is encoded), ``scenario.yaml`` (the base
  config) and ``sweep_request.json`` (the request, written before the first point runs: a
  resume reads it, :func:`read_request`).
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
import functools
import json
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

from hrisafe.analysis.batch.engine import Job, JobResult, RunsInterrupted, check_backend, run_jobs
from hrisafe.analysis.batch.grid import (
    SweepPoint,
    resolve_points,
)
from hrisafe.analysis.batch.journal import check_resumable, finished_records
from hrisafe.analysis.batch.plots import metrics_present, plot_metric, plot_sweep
from hrisafe.analysis.batch.tables import (
    ENCODING,
    build_table,
    plain,
    record_row,
    write_csv,
    write_parquet,
)
from hrisafe.analysis.batch.workers import runner_ref
from hrisafe.config import ScenarioConfig, dump_scenario, load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.errors import ConfigError, HrisafeError
from hrisafe.io import write_json, write_text
from hrisafe.processes import SIMULATION_MODULES, check_workers, worker_pool
from hrisafe.progress import ProgressBar

#: Journal, table and manifest file names inside the sweep's output folder.
JOURNAL_NAME = "rows.jsonl"
CSV_NAME = "results.csv"
PARQUET_NAME = "results.parquet"
MANIFEST_NAME = "sweep.json"
#: The request (scenario, config file, overrides, grid), written before the first point runs:
#: ``hrisafe sweep --resume DIR`` takes what it needs from it.
REQUEST_NAME = "sweep_request.json"


def run_scenario_summary(cfg: ScenarioConfig) -> dict:
    """The default runner: ``hrisafe.diagrams.simulate.run_scenario(cfg).summary``."""
    return dict(run_scenario(cfg).summary)


@dc.dataclass
class SweepResult:
    """What a sweep produced.

    Attributes:
        rows: one dict per grid point, in grid order, keyed by :attr:`columns`.
        columns: grid keys, then summary keys (vectors flattened as ``name[i]``), then ``error``.
        paths: ``journal``, ``csv``, ``manifest`` and, when written, ``scenario`` (the base
            config validates alone), ``parquet`` (pyarrow importable) and ``plot_<metric>``.
        ran: number of points run by this call.
        reused: number of points taken from the journal (``resume=True``).
        failed: number of points whose runner raised (their ``error`` cell says why).
    """

    rows: list[dict[str, Any]]
    columns: list[str]
    paths: dict[str, Path]
    ran: int
    reused: int
    failed: int


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C (or a ``KeyboardInterrupt``); its finished rows are journaled.

    Attributes:
        done: points in the journal when it stopped; total: points in the grid;
        journal: path of the journal. Re-run with ``resume=True`` to finish.
    """

    def __init__(self, done: int, total: int, journal: Path):
        self.done, self.total, self.journal = done, total, journal
        super().__init__(
            f"{done} of {total} points finished and kept in {journal}; "
            "re-run with --resume to run the rest"
        )


def run_sweep(
    scenario: str | os.PathLike,
    grid,
    *,
    config_file: str | os.PathLike | None = None,
    overrides: Sequence[str] = (),
    workers: int | None = None,
    scheduler: str | None = None,
    out_dir: str | os.PathLike = "runs/sweep",
    resume: bool = False,
    progress: bool = True,
    runner: Callable[[ScenarioConfig], Mapping] | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    pool: Executor | None = None,
) -> SweepResult:
    """Run ``scenario`` at every point of ``grid``; write the journal, tables and plots.

    Runs Drake simulations, one per grid point (on worker processes or a Dask cluster).

    Args:
        scenario: built-in scenario name or YAML file (as :func:`hrisafe.config.load_scenario`).
        grid: ``{"dotted.key": [values]}`` or ``KEY=VALUES`` strings
            (:mod:`hrisafe.analysis.batch.grid`).
        config_file: YAML merged on top of the scenario before the overrides.
        overrides: ``"dotted.key=value"`` strings applied to every point (``--set``); a grid key
            may not also appear here.
        workers: local worker processes; default ``os.cpu_count()``, never more than the points
            left to run. Ignored with ``scheduler`` (the cluster sizes itself) or ``pool``.
        scheduler: address of a Dask distributed scheduler (``"tcp://host:8786"``); the points
            run as tasks on its workers, which must have hrisafe installed.
        out_dir: output folder (created).
        resume: reuse the points already in ``out_dir``'s journal (matched by resolved config)
            and run only the others; without it the journal is started anew.
        progress: draw a progress bar (points done/total, elapsed, ETA) on stderr.
        runner: a picklable top-level callable ``(ScenarioConfig) -> dict`` summary; default
            :func:`run_scenario_summary`.
        on_row: called in this process with each finished row (after it is journaled).
        pool: a warm worker pool (:func:`hrisafe.processes.worker_pool`) shared by the sweeps of
            one command; the caller shuts it down.

    Returns:
        The :class:`SweepResult`.

    Raises:
        HrisafeError: bad grid, key, value, ``workers`` or runner (nothing has run), or a
            missing Dask install with ``scheduler``.
        SweepInterrupted: on ``KeyboardInterrupt``; finished rows stay in the journal.
    """
    points = resolve_points(scenario, grid, config_file=config_file, overrides=overrides)
    base_yaml = _base_yaml(scenario, config_file, overrides)
    simulate = runner is None
    runner = run_scenario_summary if runner is None else runner
    runner_ref(runner)
    if scheduler is None and pool is None:
        workers = check_workers(workers)
    check_backend(workers, scheduler, pool)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    journal = out / JOURNAL_NAME
    if resume:  # before scenario.yaml is written: another sweep's folder is left as it was
        check_resumable(journal, {p.key for p in points})
    paths = {"journal": journal}
    grid_keys = list(points[0].values)
    paths["request"] = write_json(
        out / REQUEST_NAME,
        {
            "scenario": _stable_path(scenario),
            "config_file": None if config_file is None else _stable_path(config_file),
            "overrides": list(overrides),
            "grid": {k: _unique_values(p.values[k] for p in points) for k in grid_keys},
        },
    )
    if base_yaml is not None:
        paths["scenario"] = write_text(out / "scenario.yaml", base_yaml)
    jobs = [Job(p.config, p.values, p.key) for p in points]
    left = _points_left(points, journal, resume)
    bar = functools.partial(ProgressBar, label="sweep", unit="points", enabled=progress)

    def row_done(result: JobResult) -> None:
        if on_row is not None:
            on_row(record_row(result.record(), grid_keys))

    try:
        with _sweep_pool(pool, scheduler, workers, left, simulate) as runs_pool:
            results = run_jobs(
                jobs,
                runner,
                scheduler=scheduler,
                pool=runs_pool,
                workers=0,
                journal=journal,
                resume=resume,
                progress=bar,
                on_result=row_done,
            )
            rows, columns = build_table([r.record() for r in results], grid_keys)
            paths.update(_write_tables(out, rows, columns, grid_keys, runs_pool))
    except RunsInterrupted as stop:
        raise SweepInterrupted(stop.done, stop.total, journal) from None
    failed = sum(1 for r in rows if r["error"])
    ran = len({r.job.key for r in results if not r.reused})
    reused = len({r.job.key for r in results if r.reused})
    paths["manifest"] = write_json(
        out / MANIFEST_NAME,
        {
            "scenario": str(scenario),
            "config_file": None if config_file is None else str(config_file),
            "overrides": list(overrides),
            "grid": {k: [plain(p.values[k]) for p in points] for k in grid_keys},
            "grid_keys": grid_keys,
            "points": len(points),
            "ran": ran,
            "reused": reused,
            "failed": failed,
            "scheduler": scheduler,
            "workers": None if scheduler is not None or pool is not None else workers,
            "columns": columns,
            "encoding": ENCODING,
        },
    )
    return SweepResult(rows, columns, paths, ran=ran, reused=reused, failed=failed)


def _stable_path(name) -> str:
    """A scenario or config file as an absolute path (a resume may run from another folder);
    a built-in scenario's name as it is."""
    path = Path(name)
    return str(path.resolve()) if path.is_file() else str(name)


def _unique_values(values) -> list:
    """The distinct values, in their first order (JSON form)."""
    out = []
    for value in values:
        value = plain(value)
        if value not in out:
            out.append(value)
    return out


def read_request(folder: str | os.PathLike) -> dict:
    """The request of the sweep in ``folder`` (:data:`REQUEST_NAME`): ``scenario``,
    ``config_file``, ``overrides`` and ``grid`` (``{key: [values]}``, for :func:`run_sweep`).

    Raises:
        ConfigError: the folder holds none (a sweep of an earlier version), or a broken one.
    """
    path = Path(folder) / REQUEST_NAME
    if not (Path(folder) / JOURNAL_NAME).is_file():
        raise ConfigError(f"--resume {str(folder)!r} is not a sweep folder (no {JOURNAL_NAME})")
    if not path.is_file():
        raise ConfigError(
            f"--resume {str(folder)!r} holds no {REQUEST_NAME} (a sweep started before it was "
            "written): give its SCENARIO and --grid again"
        )
    try:
        request = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ConfigError(f"--resume: cannot read {str(path)!r}: {err}") from None
    keys = ("scenario", "config_file", "overrides", "grid")
    if not isinstance(request, dict) or any(k not in request for k in keys):
        raise ConfigError(f"--resume: {str(path)!r} must hold {', '.join(keys)}")
    return request


def _base_yaml(scenario, config_file, overrides) -> str | None:
    """The base config's YAML; None when it does not validate alone (a grid key may be what
    makes it valid)."""
    try:
        return dump_scenario(load_scenario(scenario, config_file, overrides=overrides))
    except HrisafeError:
        return None


def _points_left(points: Sequence[SweepPoint], journal: Path, resume: bool) -> int:
    """Distinct configs still to run (all of them without ``resume``)."""
    keys = {p.key for p in points}
    return len(keys - set(finished_records(journal, keys))) if resume else len(keys)


@contextlib.contextmanager
def _sweep_pool(pool, scheduler, workers, left: int, simulate: bool) -> Iterator[Executor | None]:
    """The pool the sweep's runs and plots share: the caller's, or one of its own sized to the
    points left (None on a Dask cluster or with nothing left to run)."""
    if pool is not None or scheduler is not None or left == 0:
        yield pool
        return
    with worker_pool(min(workers, left), SIMULATION_MODULES if simulate else ()) as own:
        yield own


def _write_tables(
    out: Path, rows: list[dict], columns: list[str], grid_keys: list[str], pool: Executor | None
) -> dict[str, Path]:
    """CSV, Parquet and the plots (on ``pool`` while the tables are written here, if given)."""
    metrics = metrics_present(rows)
    plots = [pool.submit(plot_metric, rows, grid_keys, out, m) for m in metrics] if pool else []
    paths = {"csv": write_csv(out / CSV_NAME, rows, columns)}
    parquet = write_parquet(out / PARQUET_NAME, rows, columns)
    if parquet is not None:
        paths["parquet"] = parquet
    if pool is not None:
        drawn = dict(zip(metrics, (f.result() for f in plots), strict=True))
    else:
        drawn = plot_sweep(rows, grid_keys, out)
    paths.update({f"plot_{metric}": path for metric, path in drawn.items()})
    return paths
