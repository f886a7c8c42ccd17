"""A helper process that draws a run folder's plots while the command goes on.

A lone ``hrisafe simulate`` spends about half a second of one core importing matplotlib and
drawing its plots after the simulation. :class:`PlotHelper` starts ``python -m
hrisafe.diagrams.plot_helper`` as the command starts: the helper imports the plot module on
another core while the command builds and steps the diagram, then draws each run folder it is
sent while the command writes the rest of the folder. It draws with the same function on the
same arrays (the folder's ``log.npz``) and the same summary, so the plots are the bytes the
command would have drawn. If the helper cannot start, dies or reports an error, the command
draws the plots itself: the helper changes when they are drawn, never what.

Protocol: one request line on the helper's stdin per folder, JSON ``{"folder": path,
"summary": base64 pickle of the summary dict}``; one answer line on its stdout, ``ok`` or
``error: <text>``; the end of its stdin ends it.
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

#: How long closing waits for the helper to end before killing it [s].
CLOSE_TIMEOUT_S = 5.0


class PlotHelper:
    """The helper process (module docstring); use as a context manager, which ends it.

    Every method is safe to call when the helper failed to start or has died: :meth:`request`
    then returns False and the caller draws the plots itself.
    """

    def __init__(self) -> None:
        try:
            self._proc: subprocess.Popen | None = subprocess.Popen(
                [sys.executable, "-m", __name__],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
            )
        except OSError:
            self._proc = None
        self._pending = False

    def request(self, folder: str | os.PathLike, summary: dict) -> bool:
        """Ask the helper to draw ``folder``'s plots (its ``log.npz`` must be written); False
        when the helper is not there to ask."""
        if self._proc is None or self._proc.poll() is not None:
            return False
        line = json.dumps(
            {
                "folder": str(folder),
                "summary": base64.b64encode(pickle.dumps(summary)).decode("ascii"),
            }
        )
        try:
            self._proc.stdin.write(line + "\n")
            self._proc.stdin.flush()
        except OSError:
            return False
        self._pending = True
        return True

    def wait(self) -> bool:
        """Wait for the answer to the last request: True when the helper drew the plots."""
        if not self._pending or self._proc is None:
            return False
        self._pending = False
        try:
            answer = self._proc.stdout.readline()
        except OSError:
            return False
        return answer.strip() == "ok"

    def close(self) -> None:
        """End the helper: its stdin closed, then killed if it has not ended in
        :data:`CLOSE_TIMEOUT_S`."""
        if self._proc is None:
            return
        proc, self._proc = self._proc, None
        try:
            proc.stdin.close()
            proc.wait(timeout=CLOSE_TIMEOUT_S)
        except (OSError, subprocess.TimeoutExpired):
            proc.kill()
            proc.wait()
        finally:
            proc.stdout.close()

    def __enter__(self) -> PlotHelper:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _draw(request: str) -> str:
    import numpy as np  # the helper's own imports: the command that starts it needs neither

    from hrisafe.diagrams.plots import save_run_plots  # imported by main() before the first request

    message = json.loads(request)
    folder = Path(message["folder"])
    summary = pickle.loads(base64.b64decode(message["summary"]))
    with np.load(folder / "log.npz") as data:
        log = {name: data[name] for name in data.files}
    save_run_plots(log, summary, folder)
    return "ok"


def main() -> None:
    """The helper's loop (module docstring). Ctrl-C is left to the command, which closes the
    helper's stdin."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import hrisafe.diagrams.plots  # noqa: F401  (matplotlib: imported while the command steps)

    for line in sys.stdin:
        try:
            answer = _draw(line)
        except Exception as err:  # the command draws the plots itself and reports its own error
            answer = f"error: {type(err).__name__}: {err}".replace("\n", " ")
        sys.stdout.write(answer + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
