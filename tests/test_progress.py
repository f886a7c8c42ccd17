"""Tests of hrisafe.progress: the bar's text, ETA arithmetic, and when it draws."""

import io

from hrisafe import progress as pg


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_log_lines_one_per_finished_run_with_elapsed_and_eta(monkeypatch):
    clock = FakeClock()
    monkeypatch.setattr(pg.time, "monotonic", clock)
    out = io.StringIO()  # not a terminal: one line per whole unit, nothing at 0
    bar = pg.ProgressBar(10, "sweep", "points", stream=out, width=10)
    clock.now += 6.0
    bar.update(3)  # 6 s for 3 points: 14 s for the 7 left
    clock.now += 74.0
    bar.update(8)  # 80 s for 8: 20 s left
    bar.close()
    assert out.getvalue().splitlines() == [
        "sweep [###.......] 3/10 points, 0:06 elapsed, ETA 0:14",
        "sweep [########..] 8/10 points, 1:20 elapsed, ETA 0:20",
    ]
    bar.update(9)  # after close: nothing
    assert len(out.getvalue().splitlines()) == 2


def test_terminal_redraws_in_place_at_most_every_period(monkeypatch):
    clock = FakeClock()
    monkeypatch.setattr(pg.time, "monotonic", clock)
    out = Terminal()
    bar = pg.ProgressBar(2.0, "", "s simulated", stream=out, width=4)
    clock.now += 0.05
    bar.update(0.5)  # within REDRAW_PERIOD of the first draw: skipped
    clock.now += pg.REDRAW_PERIOD
    bar.update(1.0)
    bar.update(2.0)  # the end is always drawn
    bar.close()
    text = out.getvalue()
    assert text.count("\r") == 3 and text.endswith("\n")
    assert "[##..] 1.00/2.00 s simulated" in text and "0.50/" not in text
    assert "[####] 2.00/2.00 s simulated, 0:00 elapsed, ETA 0:00" in text
    assert pg.clock(3725.4) == "1:02:05"


def test_disabled_or_empty_bar_writes_nothing():
    out = Terminal()
    pg.ProgressBar(5, enabled=False, stream=out).update(5)
    pg.ProgressBar(0, stream=out).update(0)
    assert out.getvalue() == ""
