"""The plot helper process: the plots it draws are the bytes the command draws itself, and a
helper that is gone or fails leaves the command to draw them (the folder is complete)."""

from __future__ import annotations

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


def test_the_helper_draws_the_same_bytes_as_the_command(result, tmp_path):
    here = write_run_folder(result, tmp_path / "here", None)
    answers = []
    with PlotHelper() as helper:
        wait = helper.wait
        helper.wait = lambda: answers.append(wait()) or answers[-1]
        there = write_run_folder(result, tmp_path / "helper", None, plots=helper)
    assert answers == [True]  # the helper drew them, not the fallback
    assert _pngs(there) == _pngs(here)


def test_a_dead_or_failing_helper_leaves_the_plots_to_the_command(result, tmp_path):
    here = write_run_folder(result, tmp_path / "here", None)
    with PlotHelper() as helper:
        helper._proc.kill()
        helper._proc.wait()
        assert helper.request(tmp_path, {}) is False
        folder = write_run_folder(result, tmp_path / "dead", None, plots=helper)
    assert _pngs(folder) == _pngs(here)
    with PlotHelper() as helper:
        assert helper.request(tmp_path / "no such folder", {}) is True
        assert helper.wait() is False  # it answered with an error
        folder = write_run_folder(result, tmp_path / "after", None, plots=helper)
    assert _pngs(folder) == _pngs(here)
