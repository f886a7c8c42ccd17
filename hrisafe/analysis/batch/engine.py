"""The run engine: a list of jobs, each one call of a runner, on worker processes or a Dask cluster.

Sweeps, design confirmation and Monte Carlo campaigns all run through :func:`run_jobs`. A
:class:`Job` is what the runner is called with (a :class:`~hrisafe.config.ScenarioConfig` for
sweeps and campaigns) plus a label (the row values: grid point, sample) and a key (its identity in
the journal). The engine

* runs the jobs on a local process pool (its own, or a warm one the command started once,
  :func:`hrisafe.processes.start_pool`), in this process (``workers=0``), or as
  tasks on a Dask distributed cluster (``scheduler``; optional extra ``hrisafe[dask]``);
* runs jobs that share a key once, and with a journal and ``resume`` skips the keys already
  finished there;
* journals each result as it finishes (:mod:`~hrisafe.analysis.batch.journal`), draws progress,
  and on Ctrl-C stops the workers and raises :class:`RunsInterrupted` with the finished results
  kept;
* returns the results **in job order**, whatever the order they finished in, so the same jobs
  give the same table with any number of workers (each job's config carries its seed).
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

from hrisafe.analysis.batch.grid import config_key
from hrisafe.analysis.batch.journal import Journal, check_resumable, finished_records
from hrisafe.analysis.batch.tables import plain
from hrisafe.analysis.batch.workers import (
    Call,
    import_distributed,
    run_dask,
    run_here,
    run_pool,
    runner_ref,
)
from hrisafe.config import ScenarioConfig
from hrisafe.errors import ParameterError
from hrisafe.processes import check_workers, deferred_interrupt, start_pool, stop_pool
from hrisafe.progress import ProgressBar


@dc.dataclass(frozen=True)
class Job:
    """One call of the runner.

    Attributes:
        config: what the runner is called with: a :class:`~hrisafe.config.ScenarioConfig` for
            sweeps and campaigns, or any picklable value the runner takes.
        label: the job's row values (a sweep's grid point, a campaign's scenario and sample),
            JSON-able; journaled with the result.
        key: the job's identity: jobs with one key run once, and the journal matches results by
            it. Default: :func:`~hrisafe.analysis.batch.grid.config_key` of a ScenarioConfig,
            None (never shared, never journaled) for other configs.
    """

    config: Any
    label: Mapping[str, Any] = dc.field(default_factory=dict)
    key: str | None = None

    def __post_init__(self):
        if self.key is None and isinstance(self.config, ScenarioConfig):
            object.__setattr__(self, "key", config_key(self.config))


@dc.dataclass(frozen=True)
class JobResult:
    """What one job gave.

    Attributes:
        index: the job's position in the list given to :func:`run_jobs`.
        job: the job.
        summary: the runner's mapping (None when it raised); taken from the journal
            (``reused``) it is its JSON form (numpy as lists, non-finite floats as None).
        error: ``"ExceptionType: message"`` when the runner raised, else None.
        reused: taken from the journal of an earlier call (``resume``), not run now.
    """

    index: int
    job: Job
    summary: dict | None
    error: str | None = None
    reused: bool = False

    @property
    def ok(self) -> bool:
        return self.error is None

    def record(self) -> dict[str, Any]:
        """The journal record (JSON-able)."""
        return {
            "key": self.job.key,
            "point": plain(dict(self.job.label)),
            "summary": None if self.summary is None else plain(self.summary),
            "error": self.error,
        }


class RunsInterrupted(KeyboardInterrupt):
    """Jobs stopped by Ctrl-C (a ``KeyboardInterrupt``); the finished ones are kept.

    Attributes:
        results: the jobs finished (or reused) before the stop, in job order.
        done: distinct jobs (by key) finished without an error; total: distinct jobs;
        journal: the journal holding them (None if none was kept).
    """

    def __init__(self, results: list[JobResult], total: int, journal: Path | None):
        self.results, self.total, self.journal = results, total, journal
        self.done = len({_identity(r.job, r.index) for r in results if r.ok})
        where = f" and kept in {journal}; re-run with --resume to run the rest" if journal else ""
        super().__init__(f"{self.done} of {total} runs finished{where}")


def run_jobs(
    jobs: Sequence[Job],
    runner: Callable[[Any], Mapping],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    pool: Executor | None = None,
    preload: Sequence[str] = (),
    journal: str | Path | None = None,
    resume: bool = False,
    progress: bool | Callable[[int], ProgressBar] = False,
    on_result: Callable[[JobResult], None] | None = None,
    meanwhile: Callable[[], None] | None = None,
    capture_errors: bool = True,
) -> list[JobResult]:
    """Run every job (``runner(job.config)``); return one :class:`JobResult` per job, in order.

    Args:
        jobs: the :class:`Job` list.
        runner: a picklable top-level callable ``(config) -> Mapping`` (a plain function is sent
            by module and name, :class:`RunnerRef`).
        workers: local worker processes (default the CPU count, never more than the jobs left);
            0 runs the jobs here, one after another. Ignored with ``pool`` or ``scheduler``.
        scheduler: address of a Dask distributed scheduler (``"tcp://host:8786"``); its workers
            must have hrisafe installed.
        pool: a warm pool (:func:`hrisafe.processes.start_pool`) the caller started for the
            whole command and shuts down itself; on an interrupt or error its queued jobs are
            cancelled (end it with :func:`~hrisafe.processes.stop_pool`).
        preload: modules the engine's own pool workers import when they start.
        journal: file receiving one record per finished job (needs every job's ``key``).
        resume: keep the results of the keys the journal already holds without an error.
        progress: draw a progress bar on stderr; or a factory ``(total) -> ProgressBar``.
        on_result: called here with each result run now, after it is journaled.
        meanwhile: called once here while the jobs run (before them with ``workers=0``).
        capture_errors: a runner's exception becomes the result's ``error``; if False it is
            raised here (after stopping the other jobs).

    Raises:
        ParameterError: a bad job, runner, ``workers`` or ``scheduler``; jobs without a key and
            a ``journal``.
        HrisafeError: a worker process died, or Dask is not installed or not reachable.
        RunsInterrupted: on ``KeyboardInterrupt``, with the finished results (journaled).
    """
    jobs = _check_jobs(jobs, journal)
    call = Call(runner_ref(runner), capture_errors)
    n_workers = check_backend(workers, scheduler, pool)
    journal_path = None if journal is None else Path(journal)
    reused = {}
    if resume and journal_path is not None:
        check_resumable(journal_path, {j.key for j in jobs})
        reused = finished_records(journal_path, {j.key for j in jobs})
    collect = _Collector(jobs, reused, progress, on_result)
    todo = collect.todo
    try:
        with contextlib.ExitStack() as stack:
            if journal_path is not None:
                collect.journal = stack.enter_context(Journal(journal_path, resume=resume))
            stack.callback(collect.bar.close)
            if not todo:
                if meanwhile is not None:
                    meanwhile()
            elif scheduler is not None:
                run_dask(call, jobs, todo, scheduler, collect.finished, meanwhile)
            elif pool is not None:
                run_pool(call, jobs, todo, pool, collect.finished, meanwhile)
            elif n_workers == 0:
                run_here(call, jobs, todo, collect.finished, meanwhile)
            else:
                own = start_pool(min(n_workers, len(todo)), preload)
                try:
                    run_pool(call, jobs, todo, own, collect.finished, meanwhile)
                except BaseException:
                    stop_pool(own)
                    raise
                own.shutdown(wait=True)
    except KeyboardInterrupt:
        total = len({_identity(j, i) for i, j in enumerate(jobs)})
        raise RunsInterrupted(collect.in_order(), total, journal_path) from None
    return collect.in_order()


# ----------------------------------------------------------------------------------------------
# Bookkeeping


def _identity(job: Job, index: int):
    return job.key if job.key is not None else ("job", index)


def _check_jobs(jobs, journal) -> list[Job]:
    jobs = list(jobs)
    for i, job in enumerate(jobs):
        if not isinstance(job, Job):
            raise ParameterError(f"jobs[{i}] must be a Job; got {type(job).__name__}")
        if journal is not None and job.key is None:
            raise ParameterError(f"jobs[{i}] needs a key to be journaled; got key=None")
    return jobs


def check_backend(workers, scheduler, pool) -> int:
    """Validate where jobs will run; the local worker count (0: not a pool of the engine's).

    Raises:
        ParameterError: a bad ``workers`` (>= 0) or ``scheduler`` address.
        HrisafeError: ``scheduler`` without Dask installed.
    """
    if scheduler is not None:
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise ParameterError(f"scheduler must be a Dask scheduler address; got {scheduler!r}")
        import_distributed()
        return 0
    if pool is not None:
        return 0
    return check_workers(workers, allow_zero=True)


def _progress_bar(progress, total: int) -> ProgressBar:
    if callable(progress):
        return progress(total)
    return ProgressBar(total, "runs", "runs", enabled=bool(progress))


class _Collector:
    """The results as they arrive: journal, progress, shared keys, and their order."""

    def __init__(self, jobs: list[Job], reused: dict[str, dict], progress, on_result):
        self.jobs, self.on_result, self.journal = jobs, on_result, None
        self.results: dict[int, JobResult] = {}
        self.todo: list[int] = []  # the first job of each key left to run
        self.followers: dict[int, list[int]] = {}  # that job -> later jobs with its key
        first: dict[Any, int] = {}
        for i, job in enumerate(jobs):
            if job.key in reused:
                self.results[i] = JobResult(i, job, reused[job.key]["summary"], reused=True)
            elif _identity(job, i) in first:
                self.followers[first[_identity(job, i)]].append(i)
            else:
                first[_identity(job, i)] = i
                self.followers[i] = []
                self.todo.append(i)
        self.ran = 0
        self.bar = _progress_bar(progress, len(self.todo))

    def finished(self, index: int, summary: Mapping | None, error: str | None) -> None:
        job = self.jobs[index]
        result = JobResult(index, job, None if summary is None else dict(summary), error)
        # The record (JSON-able: every array as lists) only when it is journaled; a
        # confirmation run's summary carries its whole log.
        record = None if self.journal is None else result.record()
        with deferred_interrupt():  # journaled means kept: a Ctrl-C cannot fall in between
            if record is not None:
                self.journal.append(record)
            for i in (index, *self.followers[index]):
                self.results[i] = dc.replace(result, index=i, job=self.jobs[i])
        self.ran += 1
        self.bar.update(self.ran)
        if self.on_result is not None:
            self.on_result(result)

    def in_order(self) -> list[JobResult]:
        return [self.results[i] for i in sorted(self.results)]
