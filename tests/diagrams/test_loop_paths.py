"""Whole scenarios through both implementations of the Cartesian loop, the compiled kernel and
the Python reference systems: the same trajectories to rounding, one simulator step per tick,
and the Python fallback when no compiler is found."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrisafe import codegen
from hrisafe.config import TIME_STEP, load_scenario
from hrisafe.diagrams.station import build_station
from hrisafe.systems.cartesian_pd_controller import CartesianPdController
from hrisafe.systems.loop_kernels import CartesianLoop

TOL = 1e-12  # relative to each signal's largest magnitude
#: Whole 12 s contact scenarios: rounding differences between the two loops grow through the SAP
#: contact: measured at most 2.1e-11 (clamping) and 8.5e-12 (collision) of each signal's largest
#: magnitude, against 1e-12 in the shorter runs above; 1e-10 still catches a real change of law.
TOL_FULL_CONTACT_RUN = 1e-10
HAVE_COMPILER = codegen.find_compiler() is not None
needs_compiler = pytest.mark.needs_compiler


def _run(name: str, seconds: float, kernels: str, overrides=(), online_monitor=False):
    cfg = load_scenario(name, overrides=[f"duration={seconds}", *overrides])
    station = build_station(cfg, kernels=kernels, online_monitor=online_monitor)
    sim = Simulator(station.diagram)
    sim.Initialize()
    sim.AdvanceTo(seconds)
    logs = {k: s.FindLog(sim.get_context()).data() for k, s in station.loggers.items()}
    return station, sim, logs


def _assert_same_logs(reference: dict, other: dict, tol: float = TOL) -> None:
    assert reference.keys() == other.keys()
    for key, ref in reference.items():
        scale = max(1.0, float(np.abs(ref).max()))
        np.testing.assert_allclose(other[key], ref, atol=tol * scale, rtol=0, err_msg=key)


@needs_compiler
@pytest.mark.parametrize(
    ("name", "seconds"),
    # clamping: the tool reaches the region at ~4.1 s; 5 s includes the contact's onset.
    [("move_to_position", 4.0), ("clamping", 5.0)],
)
def test_kernel_and_python_paths_give_the_same_run(name, seconds):
    python_station, python_sim, python = _run(name, seconds, "off")
    kernel_station, kernel_sim, kernel = _run(name, seconds, "on")
    assert isinstance(python_station.systems["controller"], CartesianPdController)
    assert isinstance(kernel_station.systems["controller"], CartesianLoop)
    _assert_same_logs(python, kernel)
    if name == "clamping":
        assert np.linalg.norm(kernel["body_force"], axis=0).max() > 1.0  # the contact happened
    # Every system updates on the plant's ticks: one simulator step per 1 ms tick.
    ticks = round(seconds / TIME_STEP)
    assert python_sim.get_num_steps_taken() == ticks
    assert kernel_sim.get_num_steps_taken() == ticks


@needs_compiler
@pytest.mark.parametrize(
    ("overrides", "online_monitor", "stops"),
    [
        (["safety.stop_threshold=0.5"], False, True),  # the latch trips, the PD holds
        (["safety.stop_threshold=0.5", "safety.stop=false"], False, False),  # logged, not obeyed
        (["safety.stop_threshold=0.5"], True, True),  # the Python monitor's stop
    ],
    ids=["latch", "stop_off", "online_monitor"],
)
def test_both_paths_stop_alike(overrides, online_monitor, stops):
    runs = [_run("clamping", 4.3, mode, overrides, online_monitor) for mode in ("off", "on")]
    _assert_same_logs(runs[0][2], runs[1][2])
    for station, sim, logs in runs:
        assert logs["stop"].max() == 1.0  # the latch (or the monitor) fired
        controller = station.systems["controller"]
        holding = controller.is_holding(controller.GetMyContextFromRoot(sim.get_context()))
        assert holding == stops


@needs_compiler
@pytest.mark.slow
@pytest.mark.parametrize("name", ["move_to_position", "clamping", "collision"])
def test_kernel_and_python_paths_full_scenarios(name):
    seconds = load_scenario(name).duration
    _, _, python = _run(name, seconds, "off")
    _, _, kernel = _run(name, seconds, "on")
    _assert_same_logs(python, kernel, TOL if name == "move_to_position" else TOL_FULL_CONTACT_RUN)


def test_without_a_compiler_the_station_runs_the_python_loop(monkeypatch):
    # The reference: the kernel's run where a compiler exists, else the Python systems' own.
    _, _, reference = _run("clamping", 0.5, "on" if HAVE_COMPILER else "off")
    monkeypatch.setenv("PATH", "")
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(codegen, "_warned_no_compiler", False)
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        station, _, fallback = _run("clamping", 0.5, "auto")
    assert isinstance(station.systems["controller"], CartesianPdController)
    _assert_same_logs(fallback, reference)


@needs_compiler
def test_tracking_law_follows_the_line_exactly_in_both_paths():
    """The tracking law in error coordinates, kernel and Python: the same run, and with no
    contact (the ideal world's estimate is ~1e-14 N) the admittance reference is the line,
    through the velocity steps at its start and its end (0.254 m at 0.25 m/s, 0.5 s to 1.52 s)."""
    overrides = ["admittance.law=tracking", "trajectory.speed=0.25"]
    _, _, python = _run("move_to_position", 2.0, "off", overrides)
    _, _, kernel = _run("move_to_position", 2.0, "on", overrides)
    _assert_same_logs(python, kernel)
    for logs in (python, kernel):
        deviation = np.abs(logs["admittance_position"] - logs["desired_position"]).max()
        assert deviation < 1e-9  # [m]
        assert np.abs(np.diff(logs["desired_position"][:, 1])).max() > 0  # the line moved
