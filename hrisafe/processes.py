"""Worker-process pools shared by sweeps and design verification.

Drake's Python systems hold the GIL, so parallel simulations run in processes. Pools start with
the ``spawn`` method: forking a process that has loaded Drake is not safe.
"""

from __future__ import annotations

import contextlib
from concurrent.futures import ProcessPoolExecutor


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel queued work and end the pool's workers now, without waiting for running jobs."""
    terminate = getattr(pool, "terminate_workers", None)  # public from Python 3.14
    if terminate is not None:
        terminate()
        return
    # Python < 3.14 has no public way to end running workers; CPython keeps them in the pool's
    # `_processes` dict (pid -> multiprocessing.Process), which shutdown() clears.
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.terminate()
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(timeout=5.0)
