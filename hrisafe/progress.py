"""A one-line progress bar on stderr, shared by simulation runs, sweeps and campaigns.

On a terminal it is redrawn in place (at most :data:`REDRAW_PERIOD` apart, and always at the
end); otherwise it writes one line per update that completes a whole unit of work (a run), so a
log file shows progress without carriage returns. No dependency.
"""

from __future__ import annotations

import sys
import time
from typing import IO

#: Least time between two redraws on a terminal [s].
REDRAW_PERIOD = 0.2


class ProgressBar:
    """``label [####....] done/total unit, elapsed, ETA`` on ``stream`` (stderr by default).

    Args:
        total: work to do, in ``unit`` (runs, points, simulated seconds).
        label: what is in progress (``"sweep"``); empty for none.
        unit: the unit of ``total`` as printed after it (``"points"``, ``"s simulated"``).
        enabled: draw anything at all (False: every method is a no-op).
        stream: where to draw; default ``sys.stderr``.
        width: characters of the bar.
    """

    def __init__(
        self,
        total: float,
        label: str = "",
        unit: str = "runs",
        *,
        enabled: bool = True,
        stream: IO[str] | None = None,
        width: int = 24,
    ):
        self.total, self.label, self.unit, self.width = total, label, unit, width
        self.enabled = bool(enabled) and total > 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.monotonic()
        self.last_draw = -float("inf")
        self.width_drawn = 0
        if self.enabled and self.tty:
            self.update(0, force=True)

    def line(self, done: float) -> str:
        """The bar's text when ``done`` of :attr:`total` is done."""
        elapsed = time.monotonic() - self.start
        eta = elapsed / done * (self.total - done) if done > 0 else None
        filled = int(self.width * min(max(done / self.total, 0.0), 1.0))
        head = f"{self.label} " if self.label else ""
        return (
            f"{head}[{'#' * filled}{'.' * (self.width - filled)}] {_amount(done)}/"
            f"{_amount(self.total)} {self.unit}, {clock(elapsed)} elapsed, "
            f"ETA {'?' if eta is None else clock(eta)}"
        )

    def update(self, done: float, *, force: bool = False) -> None:
        """Show that ``done`` of the work is done."""
        if not self.enabled:
            return
        now = time.monotonic()
        if self.tty:
            if not force and done < self.total and now - self.last_draw < REDRAW_PERIOD:
                return
            text = self.line(done)
            self.stream.write("\r" + text.ljust(self.width_drawn))
            self.width_drawn = len(text)
        elif done > 0 and (force or float(done).is_integer()):
            self.stream.write(self.line(done) + "\n")
        else:
            return
        self.last_draw = now
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line (on a terminal); later updates draw nothing."""
        if self.enabled and self.tty and self.width_drawn:
            self.stream.write("\n")
            self.stream.flush()
        self.enabled = False


def _amount(value: float) -> str:
    return f"{value:d}" if isinstance(value, int) else f"{value:.2f}"


def clock(seconds: float) -> str:
    """``m:ss`` or ``h:mm:ss``."""
    seconds = int(round(seconds))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"
