"""The run engine shared by sweeps, design confirmation and campaigns.

:func:`run_jobs` runs a list of :class:`Job` on a local process pool (its own, or a warm one the
command started once), in this process, or on a Dask cluster, with a journal for resume, a
progress bar, and Ctrl-C that keeps the finished results; results come back in job order.
``grid`` parses sweep grids, ``tables`` writes the result table (CSV, Parquet), ``plots`` draws
a sweep's metrics.
"""

from hrisafe.analysis.batch.engine import Job, JobResult, RunsInterrupted, run_jobs
from hrisafe.analysis.batch.grid import config_key
from hrisafe.analysis.batch.journal import Journal, read_journal
from hrisafe.analysis.batch.tables import build_table, plain, write_csv, write_parquet
from hrisafe.analysis.batch.workers import RunnerRef, runner_ref

__all__ = [
    "Job",
    "JobResult",
    "Journal",
    "RunnerRef",
    "RunsInterrupted",
    "build_table",
    "config_key",
    "plain",
    "read_journal",
    "run_jobs",
    "runner_ref",
    "write_csv",
    "write_parquet",
]
