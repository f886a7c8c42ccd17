"""Helper processes that draw a run folder's plots while the command goes on.

A lone ``hrisafe simulate`` would spend about a second of one core importing matplotlib and
drawing its plots after the simulation. :class:`PlotHelper` starts ``python -m
hrisafe.diagrams.plot_helper`` (twice, by default) once the command has accepted its input:
each helper imports the plot module while the command builds and steps the diagram, then draws
its share of each run folder it is sent while the command writes the rest of the folder. It
draws with the same function on the same arrays (the log, pickled) and the same summary, so
the plots are the bytes the command would have drawn. If a helper cannot start, dies or
reports an error, the command draws the plots itself, as it does when a helper does not take
a request or answer it within :data:`ANSWER_TIMEOUT_S` (stopped, stuck): the helpers change
when the plots are drawn, never what.

Protocol: per folder, two lines on a helper's stdin: JSON ``{"folder": path, "share": [part,
parts]}``, then the base64 pickle of ``(log, summary)``; one answer line on its stdout, ``ok``
or ``error: <text>``; the end of its stdin ends it (at once: it has nothing left to write),
as does the command's SIGKILL when the command is done with it.
"""

from __future__ import annotations

import base64
import json
import os
import pickle
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

#: How much lower than the command's the helper's scheduling priority is (``os.nice``).
HELPER_NICENESS = 10

#: How long the command waits for the helpers' answers to a request [s]; then it kills them
#: and draws the plots itself (a helper stopped or stuck must not hold the command).
ANSWER_TIMEOUT_S = 60.0


class PlotHelper:
    """The helper processes (module docstring); use as a context manager, which ends them.

    ``processes`` helpers (default: two, one on a single-core machine) share each run's plots
    (``hrisafe.diagrams.plots.save_run_plots``'s ``share``), so that the largest figure and the
    others are drawn at the same time. Every method is safe to call when a helper failed to
    start or has died: :meth:`request` then returns False and the caller draws the plots itself.
    Raises ValueError unless ``processes >= 1``.
    """

    def __init__(self, processes: int | None = None) -> None:
        count = min(2, os.cpu_count() or 1) if processes is None else processes
        if count < 1:
            raise ValueError(f"processes must be >= 1; got {processes!r}")
        self._procs: list[subprocess.Popen] = []
        for _ in range(count):
            try:
                proc = subprocess.Popen(
                    [sys.executable, "-m", __name__],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.DEVNULL,
                )
            except OSError:
                break
            os.set_blocking(proc.stdin.fileno(), False)  # a request never blocks: _send
            self._procs.append(proc)
        self._pending: list[subprocess.Popen] = []

    def request(
        self,
        folder: str | os.PathLike,
        log: dict,
        summary: dict,
        timeout: float = ANSWER_TIMEOUT_S,
    ) -> bool:
        """Ask the helpers to draw the plots of ``log`` and ``summary`` into ``folder``, a share
        each; False when a helper is not there to ask or does not take the request within
        ``timeout`` seconds (every helper is then ended: none is drawing)."""
        procs = self._procs
        if not procs or any(proc.poll() is not None for proc in procs):
            return False
        run = base64.b64encode(pickle.dumps((log, summary), protocol=pickle.HIGHEST_PROTOCOL))
        deadline = time.monotonic() + timeout
        for part, proc in enumerate(procs):
            line = json.dumps({"folder": str(folder), "share": [part, len(procs)]})
            if not _send(proc, line.encode("ascii") + b"\n" + run + b"\n", deadline):
                self._give_up([proc], timeout)
                return False
        self._pending = list(procs)
        return True

    def wait(self, timeout: float = ANSWER_TIMEOUT_S) -> bool:
        """Wait for every answer to the last request: True when the helpers drew all plots.

        When an answer has not come within ``timeout`` seconds, every helper is ended (none
        draws into the folder after this returns): False.
        """
        pending, self._pending = self._pending, []
        deadline = time.monotonic() + timeout
        answers = []
        for proc in pending:
            try:
                left = max(0.0, deadline - time.monotonic())
                ready, _, _ = select.select([proc.stdout], [], [], left)
                answers.append(proc.stdout.readline().strip() if ready else None)
            except (OSError, ValueError):  # the helper's pipe is gone
                answers.append(b"")
        if None in answers:
            self._give_up(
                [proc for proc, answer in zip(pending, answers, strict=True) if answer is None],
                timeout,
            )
        return bool(answers) and all(answer == b"ok" for answer in answers)

    def _give_up(self, silent: list[subprocess.Popen], timeout: float) -> None:
        """:meth:`close`, with a line on stderr saying how many of ``silent`` (those that did
        not respond within ``timeout`` seconds) were still alive."""
        alive = sum(proc.poll() is None for proc in silent)
        if alive:
            print(
                f"hrisafe: {alive} plot helper(s) did not respond within {timeout:g} s; "
                "they were ended and the plots are drawn here",
                file=sys.stderr,
            )
        self.close()

    def close(self) -> None:
        """End the helpers at once (SIGKILL, which ends a stopped one too). A helper has
        nothing to finish: it writes only while a request is pending, into the caller's
        temporary folder, and an answered request has nothing left to write. So a command that
        refuses its input does not wait for its helpers to import matplotlib."""
        procs, self._procs, self._pending = self._procs, [], []
        for proc in procs:
            proc.kill()
        for proc in procs:
            proc.wait()
            for stream in (proc.stdin, proc.stdout):
                try:
                    stream.close()
                except OSError:
                    pass

    def __enter__(self) -> PlotHelper:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _draw(request: str, run: str) -> str:
    # The helper's own import: the command that starts it does not need matplotlib.
    from hrisafe.diagrams.plots import save_run_plots  # imported by main() before the first request

    message = json.loads(request)
    log, summary = pickle.loads(base64.b64decode(run))
    save_run_plots(log, summary, Path(message["folder"]), share=tuple(message["share"]))
    return "ok"


def _send(proc: subprocess.Popen, data: bytes, deadline: float) -> bool:
    """Write ``data`` to ``proc``'s non-blocking stdin by ``deadline`` (``time.monotonic``);
    False when it could not: the deadline passed, or the helper is gone."""
    fd = proc.stdin.fileno()
    view = memoryview(data)
    while view:
        left = deadline - time.monotonic()
        if left <= 0.0:
            return False
        try:
            _, writable, _ = select.select([], [fd], [], left)
            if writable:
                view = view[os.write(fd, view) :]
        except BlockingIOError:  # the pipe filled between select and write
            continue
        except OSError:  # the helper is gone (broken pipe)
            return False
    return True


def main() -> None:
    """The helper's loop (module docstring). Ctrl-C is left to the command, which ends the
    helper (:meth:`PlotHelper.close`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # Below the command's priority: on a machine with fewer free cores than processes, the
    # command's own imports and build come first, the helper's imports fill the idle time.
    os.nice(HELPER_NICENESS)
    import hrisafe.diagrams.plots  # noqa: F401  (matplotlib: imported while the command steps)

    for line in sys.stdin:
        try:
            answer = _draw(line, sys.stdin.readline())
        except Exception as err:  # the command draws the plots itself and reports its own error
            answer = f"error: {type(err).__name__}: {err}".replace("\n", " ")
        sys.stdout.write(answer + "\n")
        sys.stdout.flush()
    # Every plot is written and answered: end without the interpreter's teardown (a few tenths
    # of a second with matplotlib loaded), which the command would wait for.
    os._exit(0)


if __name__ == "__main__":
    main()
