"""The plot helper process: the plots it draws are the bytes the command draws itself, and a
helper that is gone or fails leaves the command to draw them (the folder is complete)."""

from __future__ import annotations

import os
import signal
import time

import pytest

from hrisafe.config import load_scenario
from hrisafe.diagrams.plot_helper import PlotHelper
from hrisafe.diagrams.simulate import run_scenario, write_run_folder

PLOTS = ("positions.png", "forces.png", "joint_torques.png")


@pytest.fixture(scope="module")
def result():
    return run_scenario(load_scenario("clamping", overrides=["duration=0.4"]))


def _pngs(folder):
    return {name: (folder / name).read_bytes() for name in PLOTS}


@pytest.mark.parametrize("processes", [1, 2, 3])
def test_the_helpers_draw_the_same_bytes_as_the_command(result, tmp_path, processes):
    here = write_run_folder(result, tmp_path / "here", None)
    answers = []
    with PlotHelper(processes) as helper:
        assert len(helper._procs) == processes
        wait = helper.wait
        helper.wait = lambda: answers.append(wait()) or answers[-1]
        there = write_run_folder(result, tmp_path / "helper", None, plots=helper)
    assert answers == [True]  # the helpers drew them, not the fallback
    assert _pngs(there) == _pngs(here)


def test_no_helper_is_refused():
    with pytest.raises(ValueError, match="processes must be >= 1; got 0"):
        PlotHelper(0)


def test_a_dead_or_failing_helper_leaves_the_plots_to_the_command(result, tmp_path):
    here = write_run_folder(result, tmp_path / "here", None)
    with PlotHelper(2) as helper:
        helper._procs[-1].kill()  # one of the two
        helper._procs[-1].wait()
        assert helper.request(tmp_path, result.log, {}) is False
        folder = write_run_folder(result, tmp_path / "dead", None, plots=helper)
    assert _pngs(folder) == _pngs(here)
    with PlotHelper(2) as helper:
        assert helper.request(tmp_path, {}, {}) is True  # a log without its signals
        assert helper.wait() is False  # it answered with an error
        folder = write_run_folder(result, tmp_path / "after", None, plots=helper)
    assert _pngs(folder) == _pngs(here)


@pytest.mark.parametrize("stopped_before", ["request", "answer"])
def test_a_stopped_helper_is_ended_and_the_command_draws_the_plots(
    result, tmp_path, capsys, stopped_before
):
    """A helper that is alive but does not read its request (the pickled log larger than a
    pipe's buffer) or does not answer it is killed after the timeout; the plots are then the
    command's own bytes."""
    here = write_run_folder(result, tmp_path / "here", None)
    with PlotHelper(2) as helper:
        procs = list(helper._procs)
        start = time.monotonic()
        if stopped_before == "request":
            os.kill(procs[0].pid, signal.SIGSTOP)
            assert helper.request(tmp_path / "x", result.log, result.summary, timeout=1.0) is False
        else:  # a request small enough for the pipe's buffer is taken, never answered
            os.kill(procs[0].pid, signal.SIGSTOP)
            assert helper.request(tmp_path / "x", {}, {}) is True
            assert helper.wait(timeout=1.0) is False
        assert time.monotonic() - start < 30.0
        assert all(proc.poll() is not None for proc in procs)  # ended, the stopped one too
        folder = write_run_folder(result, tmp_path / "after", None, plots=helper)
    assert _pngs(folder) == _pngs(here)
    assert "plot helper(s) did not respond within 1 s; they were ended" in capsys.readouterr().err
