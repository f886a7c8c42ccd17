"""Worker-process pools shared by sweeps, design verification and campaigns.

Drake's Python systems hold the GIL, so parallel simulations run in processes. Pools start with
the ``spawn`` method: forking a process that has loaded Drake is not safe. A pool is started once
per command and kept warm across its runs: each worker imports the modules it will need (Drake,
the station) once, when it starts, and Ctrl-C is left to the parent, which cancels the queue and
ends the workers (:func:`stop_pool`).
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing
import os
import signal
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, wait

from hrisafe.errors import ParameterError

#: Start method of the local worker processes: never fork a process that has loaded Drake.
START_METHOD = "spawn"
#: Modules a simulation worker imports when it starts (Drake, the station and its plots).
SIMULATION_MODULES = (
    "hrisafe.diagrams.simulate",
    "hrisafe.diagrams.station",
    "hrisafe.diagrams.plots",
)


def check_workers(workers, *, name: str = "workers", allow_zero: bool = False) -> int:
    """``workers`` as a count of processes; None is the machine's CPU count.

    Raises:
        ParameterError: not an integer, or below 1 (below 0 with ``allow_zero``).
    """
    if workers is None:
        return os.cpu_count() or 1
    lowest = 0 if allow_zero else 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < lowest:
        raise ParameterError(f"{name} must be an integer >= {lowest}; got {workers!r}")
    return workers


def init_worker(preload: Sequence[str] = ()) -> None:
    """Worker start-up: leave Ctrl-C to the parent; import the ``preload`` modules once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for module in preload:
        importlib.import_module(module)


def _ready() -> int:
    return os.getpid()


def start_pool(
    workers: int, preload: Sequence[str] = (), *, wait_ready: bool = False
) -> ProcessPoolExecutor:
    """A spawn-started pool of ``workers`` processes, every one of them started now.

    Each worker runs :func:`init_worker` (``preload`` imported) while the caller goes on with
    other work. The caller ends the pool: ``shutdown()`` when done, :func:`stop_pool` on an error
    or an interrupt (or use :func:`worker_pool`).

    Args:
        workers: number of processes (>= 1).
        preload: modules each worker imports when it starts.
        wait_ready: return only once every worker has started and imported ``preload``.
    """
    workers = check_workers(workers)
    ctx = multiprocessing.get_context(START_METHOD)
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=init_worker, initargs=(tuple(preload),)
    )
    # The executor spawns a process per submission while none is idle: one task per worker
    # starts them all now rather than at the first real job.
    started = [pool.submit(_ready) for _ in range(workers)]
    if wait_ready:
        wait(started)
    return pool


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


@contextlib.contextmanager
def worker_pool(workers: int, preload: Sequence[str] = ()) -> Iterator[ProcessPoolExecutor]:
    """:func:`start_pool` as a context: shut down cleanly on exit, stopped at once on an error.

    Example::

        with worker_pool(2, SIMULATION_MODULES) as pool:
            first = run_sweep(..., pool=pool)
            second = run_sweep(..., pool=pool)  # the same warm workers
    """
    pool = start_pool(workers, preload)
    try:
        yield pool
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)


@contextlib.contextmanager
def deferred_interrupt() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) that arrives inside the block until the block has finished.

    For bookkeeping that must not be cut in two, such as a journal record and the result it
    stands for. The held signal is then raised again to the handler that was in place (the
    usual one raises ``KeyboardInterrupt``). Outside the main thread (where Python cannot
    change signal handlers) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: held.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if held:
            signal.raise_signal(signal.SIGINT)
