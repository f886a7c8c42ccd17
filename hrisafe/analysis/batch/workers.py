"""What runs the jobs: runners made sendable to workers, and the three backends of the engine.

A runner reaches a spawned process or a Dask worker by module and name (:class:`RunnerRef`);
:class:`Call` wraps one call so that a runner's exception becomes an error text (or is raised).
The backends call ``finished(index, summary, error)`` here, in the calling process, as each job
ends: in this process one after another, on a local process pool (each batch of finished jobs in
job order, before an interrupt raised by one of them is acted on), or on a Dask cluster.
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
import importlib
import itertools
import os
import pickle
import sys
import types
import uuid
from collections.abc import Callable, Mapping
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from hrisafe.errors import HrisafeError, ParameterError

#: Called with each finished job's ``(index, summary, error)``.
Finished = Callable[[int, Mapping | None, str | None], None]


# ----------------------------------------------------------------------------------------------
# Runners


@dc.dataclass(frozen=True)
class RunnerRef:
    """A top-level function named by module and qualified name, importable in any worker.

    Spawned processes and Dask workers import a pickled function's module by name; a module that
    is importable in the parent only because of how it was loaded (a test file that pytest put on
    ``sys.path``) would fail there. The reference carries the folder its module was imported from
    and puts it on the worker's ``sys.path`` before importing.
    """

    module: str
    qualname: str
    root: str | None

    def resolve(self) -> Callable[[Any], Mapping]:
        try:
            mod = importlib.import_module(self.module)
        except ImportError:
            if self.root is None or self.root in sys.path:
                raise
            sys.path.insert(0, self.root)
            mod = importlib.import_module(self.module)
        obj: Any = mod
        for part in self.qualname.split("."):
            obj = getattr(obj, part)
        return obj

    def __call__(self, config: Any) -> Mapping:
        return self.resolve()(config)


def runner_ref(runner) -> Callable:
    """Check ``runner`` can be sent to a worker; wrap plain functions in a :class:`RunnerRef`.

    Raises:
        ParameterError: not callable, a lambda or nested function, or not picklable.
    """
    if not callable(runner):
        raise ParameterError(f"runner must be callable (config) -> dict; got {runner!r}")
    if isinstance(runner, types.FunctionType):
        if "<" in runner.__qualname__:  # lambdas and nested functions: '<lambda>', '<locals>'
            raise ParameterError(
                "runner must be a top-level function (picklable by name); "
                f"got {runner.__module__}.{runner.__qualname__}"
            )
        if runner.__module__ != "__main__":
            return RunnerRef(runner.__module__, runner.__qualname__, _import_root(runner))
    try:
        pickle.dumps(runner)
    except Exception as err:
        raise ParameterError(f"runner must be picklable; got {runner!r} ({err})") from None
    return runner


def _import_root(func: types.FunctionType) -> str | None:
    """The folder ``func``'s top-level package (or module) was imported from."""
    file = getattr(sys.modules.get(func.__module__), "__file__", None)
    if file is None:
        return None
    root = Path(file).resolve().parent
    for _ in range(func.__module__.count(".")):
        root = root.parent
    return str(root)


@dc.dataclass(frozen=True)
class Call:
    """One job's call in a worker: ``(index, summary, None)`` or ``(index, None, error text)``.

    With ``capture`` an exception of the runner becomes the error text; ``KeyboardInterrupt``
    always propagates.
    """

    runner: Callable[[Any], Mapping]
    capture: bool

    def __call__(self, index: int, config: Any) -> tuple[int, Mapping | None, str | None]:
        try:
            summary = self.runner(config)
            if not isinstance(summary, Mapping):
                raise TypeError(f"runner returned {type(summary).__name__}, not a mapping")
            return index, {str(k): v for k, v in summary.items()}, None
        except Exception as err:
            if not self.capture:
                raise
            return index, None, f"{type(err).__name__}: {err}"


# ----------------------------------------------------------------------------------------------
# Backends


def run_here(call: Call, jobs, todo: list[int], finished: Finished, meanwhile) -> None:
    if meanwhile is not None:
        meanwhile()
    for i in todo:
        finished(*call(i, jobs[i].config))


def run_pool(call: Call, jobs, todo: list[int], pool: Executor, finished: Finished, meanwhile):
    """Run ``todo`` on ``pool``; journal each batch that completes in job order.

    At most :func:`in_flight` jobs are submitted at a time, the next ones as these finish: a
    campaign of 10^5 runs neither holds 10^5 futures (each wait would visit them all) nor leaves
    them queued when it is interrupted."""
    futures: dict = {}
    waiting = iter(todo)
    pending: set = set()

    def submit(count: int) -> None:
        for i in itertools.islice(waiting, count):
            try:
                future = pool.submit(call, i, jobs[i].config)
            except BrokenProcessPool:
                raise _worker_died() from None
            futures[future] = i
            pending.add(future)

    try:
        submit(in_flight())
        if meanwhile is not None:
            meanwhile()
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            submit(len(done))
            interrupted = False
            # Journal every finished job of this batch before acting on an interrupt raised by
            # one of them.
            for future in sorted(done, key=futures.pop):
                try:
                    outcome = future.result()
                except KeyboardInterrupt:
                    interrupted = True
                    continue
                except BrokenProcessPool:
                    raise _worker_died() from None
                finished(*outcome)
            if interrupted:
                raise KeyboardInterrupt
    except BaseException:
        for future in pending:
            future.cancel()
        raise


def _worker_died() -> HrisafeError:
    return HrisafeError(
        "a worker process died (crashed or was killed); the finished runs are in the journal, "
        "if any: re-run with --resume"
    )


def in_flight() -> int:
    """Jobs a local pool holds submitted at once: four per core, at least 16 (every worker of
    a pool no larger than the machine busy, with the next job queued behind it)."""
    return max(16, 4 * (os.cpu_count() or 1))


#: How long connecting to a Dask scheduler may take (a Dask duration string).
CONNECT_TIMEOUT = "10s"


def import_distributed():
    """The ``distributed`` module, or a clear error naming the extra to install."""
    try:
        import distributed  # an optional extra: imported only when a scheduler is given
    except ImportError:
        raise HrisafeError(
            "--scheduler needs Dask distributed, which is not installed; "
            "install it with: pip install 'hrisafe[dask]'"
        ) from None
    return distributed


def connect(address: str):
    """A client of the Dask scheduler at ``address``; HrisafeError when it cannot be reached
    within :data:`CONNECT_TIMEOUT`."""
    distributed = import_distributed()
    try:
        return distributed.Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError) as err:
        raise HrisafeError(f"cannot connect to the Dask scheduler at {address!r}: {err}") from None


def check_scheduler(address: str) -> None:
    """Connect to the scheduler at ``address`` and leave: a command refuses an unreachable one
    before it makes its output folder (which would then hold an empty journal)."""
    connect(address).close()


def run_dask(call: Call, jobs, todo: list[int], address: str, finished: Finished, meanwhile):
    """Run ``todo`` as tasks on the Dask cluster at ``address``."""
    distributed = import_distributed()
    client = connect(address)
    futures = []
    run_id = uuid.uuid4().hex[:12]  # task keys unique to this call on a shared cluster
    try:
        futures = [
            client.submit(call, i, jobs[i].config, pure=False, key=f"hrisafe-{run_id}-{i}")
            for i in todo
        ]
        if meanwhile is not None:
            meanwhile()
        for future in distributed.as_completed(futures, loop=client.loop):
            if future.status == "error":
                exc = future.exception()
                if isinstance(exc, KeyboardInterrupt):
                    raise KeyboardInterrupt
                if not call.capture:
                    raise exc
                raise HrisafeError(f"a task failed on the Dask cluster: {exc!r}")
            finished(*future.result())
    except BaseException:
        with contextlib.suppress(Exception):
            client.cancel(futures)
        raise
    finally:
        client.close()
