"""Worker-process pools shared by sweeps, design confirmation and campaigns.

Drake's Python systems hold the GIL, so parallel simulations run in processes. On Linux the
workers are forked from a fork server (``forkserver``), a fresh single-threaded interpreter
started once per command that imports Drake and the station (:data:`SIMULATION_MODULES`) while
the command goes on: every worker after it starts in milliseconds with Drake loaded, whatever
threads the command itself runs (a plain ``fork`` of the command would copy locks held by its
other threads). Elsewhere (macOS, Windows) the workers are spawned and import the modules
themselves. The method is chosen explicitly (:data:`START_METHOD`), since Python 3.14 changed the
default. A pool is kept warm across the runs of one command, and Ctrl-C is left to the parent,
which cancels the queue and ends the workers (:func:`stop_pool`).
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, wait
from multiprocessing import forkserver

from hrisafe.errors import ParameterError
from hrisafe.io import remove_pending

#: Start methods a pool may be given: a fork server (Linux) or a fresh interpreter per worker.
START_METHODS = ("forkserver", "spawn")
#: Start method of the local worker processes.
START_METHOD = "forkserver" if sys.platform.startswith("linux") else "spawn"
#: Modules a simulation worker imports when it starts (Drake, the station, its plots, and the
#: loop kernel built); the fork server imports them once for all the workers it forks.
SIMULATION_MODULES = (
    "hrisafe.diagrams.simulate",
    "hrisafe.diagrams.station",
    "hrisafe.diagrams.plots",
    "hrisafe.diagrams.worker_warmup",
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


def check_start_method(method: str) -> str:
    """``method`` if it is one of :data:`START_METHODS` this platform has.

    Raises:
        ParameterError: another name, or one the platform lacks.
    """
    available = [m for m in START_METHODS if m in multiprocessing.get_all_start_methods()]
    if method not in available:
        raise ParameterError(f"start method must be one of {', '.join(available)}; got {method!r}")
    return method


def prepare_workers(method: str = START_METHOD) -> None:
    """Start the fork server now (``forkserver``) so that it imports :data:`SIMULATION_MODULES`
    while the caller goes on; nothing for ``spawn``. Returns at once; later calls do nothing.

    The server is started from a fresh interpreter (never forked from this process), keeps the
    modules of its first start for the life of this process, and ends with it. It starts with
    Ctrl-C ignored (an ignored signal stays ignored across exec), so that a Ctrl-C while it
    imports leaves the interrupt to this process instead of printing the server's traceback.
    """
    if check_start_method(method) != "forkserver":
        return
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(SIMULATION_MODULES))
    if threading.current_thread() is not threading.main_thread():
        forkserver.ensure_running()
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        forkserver.ensure_running()
    finally:
        signal.signal(signal.SIGINT, previous)


def init_worker(preload: Sequence[str] = (), environment: dict[str, str] | None = None) -> None:
    """Worker start-up: leave Ctrl-C to the parent, end at once on SIGTERM (what
    :func:`stop_pool` sends) leaving no temporary file of a write in progress
    (:func:`hrisafe.io.remove_pending`), take the parent's ``environment`` (a worker forked
    from the fork server has the server's, from the time it started), import the ``preload``
    modules once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _end_worker)
    if environment is not None and environment != os.environ:
        os.environ.clear()
        os.environ.update(environment)
    for module in preload:
        importlib.import_module(module)


def _end_worker(signum, _frame) -> None:
    remove_pending()
    os._exit(128 + signum)


class Terminated(KeyboardInterrupt):
    """SIGTERM received by a command (:func:`sigterm_interrupts`): handled as Ctrl-C is, so the
    workers are stopped, finished runs kept and temporary files removed on the way out."""


def _raise_terminated(signum, _frame) -> None:
    raise Terminated(f"terminated by signal {signum}")


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """Inside the block SIGTERM raises :class:`Terminated` (a ``KeyboardInterrupt``) in the main
    thread, instead of ending the process on the spot: the worker pools, the fork server's
    folder (``/tmp/pymp-*``) and their semaphores are then released as after Ctrl-C. Outside the
    main thread the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _ready() -> int:
    return os.getpid()


def start_pool(
    workers: int,
    preload: Sequence[str] = (),
    *,
    wait_ready: bool = False,
    method: str = START_METHOD,
) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes started with ``method``.

    ``spawn``: every worker is started now and imports ``preload`` while the caller goes on.
    ``forkserver``: the fork server is started now (:func:`prepare_workers`), and the workers are
    forked from it as the jobs arrive (milliseconds each, Drake already imported), so the caller
    is not held up while the server imports. Each worker runs :func:`init_worker` (``preload``
    imported, if the server has not). The caller ends the pool: ``shutdown()`` when done,
    :func:`stop_pool` on an error or an interrupt (or use :func:`worker_pool`).

    Args:
        workers: number of processes (>= 1).
        preload: modules each worker imports when it starts.
        wait_ready: return only once every worker has started and imported ``preload``.
        method: ``forkserver`` or ``spawn`` (:data:`START_METHODS`).
    """
    workers = check_workers(workers)
    prepare_workers(method)
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context(method),
        initializer=init_worker,
        initargs=(tuple(preload), dict(os.environ)),
    )
    if method == "spawn" or wait_ready:
        # The executor starts a process per submission while none is idle: one task per worker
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
            if proc.is_alive():  # a worker stuck in C++ past its SIGTERM
                proc.kill()
                proc.join(timeout=5.0)


@contextlib.contextmanager
def worker_pool(
    workers: int, preload: Sequence[str] = (), *, method: str = START_METHOD
) -> Iterator[ProcessPoolExecutor]:
    """:func:`start_pool` as a context: shut down cleanly on exit, stopped at once on an error.

    Example::

        with worker_pool(2, SIMULATION_MODULES) as pool:
            first = run_sweep(..., pool=pool)
            second = run_sweep(..., pool=pool)  # the same warm workers
    """
    pool = start_pool(workers, preload, method=method)
    try:
        yield pool
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)


@contextlib.contextmanager
def deferred_interrupt() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) or SIGTERM that arrives inside the block until the block has
    finished.

    For bookkeeping that must not be cut in two, such as a journal record and the result it
    stands for. The held signal is then raised again to the handler that was in place (the
    usual one raises ``KeyboardInterrupt``). Outside the main thread (where Python cannot
    change signal handlers) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = []
    previous = {
        sig: signal.signal(sig, lambda signum, _frame: held.append(signum))
        for sig in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for sig in dict.fromkeys(held):
            signal.raise_signal(sig)
