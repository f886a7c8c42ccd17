"""Helper processes that draw a run folder's plots while the command goes on.

A lone ``hrisafe simulate`` would spend about a second of one core importing matplotlib and
drawing its plots after the simulation. :class:`PlotHelper` starts ``python -m
hrisafe.diagrams.plot_helper`` (twice, by default) as the command starts: each helper imports
the plot module while the command builds and steps the diagram, then draws its share of each
run folder it is sent while the command writes the rest of the folder. It draws with the same
function on the same arrays (the log, pickled) and the same summary, so the plots are the bytes
the command would have drawn. If a helper cannot start, dies or reports an error, the command
draws the plots itself: the helpers change when they are drawn, never what.

Protocol: per folder, two lines on a helper's stdin: JSON ``{"folder": path, "share": [part,
parts]}``, then the base64 pickle of ``(log, summary)``; one answer line on its stdout, ``ok``
or ``error: <text>``; the end of its stdin ends it (at once: it has nothing left to write).
"""

from __future__ import annotations

import base64
import json
import os
import pickle
import signal
import subprocess
import sys
from pathlib import Path

#: How much lower than the command's the helper's scheduling priority is (``os.nice``).
HELPER_NICENESS = 10

#: How long closing waits for the helper to end before killing it [s].
CLOSE_TIMEOUT_S = 5.0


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
                self._procs.append(
                    subprocess.Popen(
                        [sys.executable, "-m", __name__],
                        stdin=subprocess.PIPE,
                        stdout=subprocess.PIPE,
                        stderr=subprocess.DEVNULL,
                        text=True,
                    )
                )
            except OSError:
                break
        self._pending: list[subprocess.Popen] = []

    def request(self, folder: str | os.PathLike, log: dict, summary: dict) -> bool:
        """Ask the helpers to draw the plots of ``log`` and ``summary`` into ``folder``, a share
        each; False when a helper is not there to ask (none is then drawing)."""
        procs = self._procs
        if not procs or any(proc.poll() is not None for proc in procs):
            return False
        run = base64.b64encode(pickle.dumps((log, summary), protocol=pickle.HIGHEST_PROTOCOL))
        asked = []
        for part, proc in enumerate(procs):
            line = json.dumps({"folder": str(folder), "share": [part, len(procs)]})
            try:
                proc.stdin.write(line + "\n" + run.decode("ascii") + "\n")
                proc.stdin.flush()
            except OSError:
                self._pending = asked
                self.wait()  # those already asked finish before the caller draws in their place
                return False
            asked.append(proc)
        self._pending = asked
        return True

    def wait(self) -> bool:
        """Wait for every answer to the last request: True when the helpers drew all plots."""
        pending, self._pending = self._pending, []
        answers = []
        for proc in pending:
            try:
                answers.append(proc.stdout.readline().strip())
            except OSError:
                answers.append("")
        return bool(answers) and all(answer == "ok" for answer in answers)

    def close(self) -> None:
        """End the helpers: their stdin closed, then killed if one has not ended in
        :data:`CLOSE_TIMEOUT_S`."""
        procs, self._procs, self._pending = self._procs, [], []
        for proc in procs:
            try:
                proc.stdin.close()
            except OSError:
                pass
        for proc in procs:
            try:
                proc.wait(timeout=CLOSE_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            finally:
                proc.stdout.close()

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


def main() -> None:
    """The helper's loop (module docstring). Ctrl-C is left to the command, which closes the
    helper's stdin."""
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
