"""Whole scenarios through both implementations of the Cartesian loop, the compiled kernel and
the Python reference systems: the same trajectories to rounding, one simulator step per tick,
the same gain schedule, and the Python fallback when no compiler is found."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrisafe import codegen
from hrisafe.config import load_scenario
from hrisafe.defaults import CONTROL_PERIOD, KP_POSITION
from hrisafe.diagrams.station import build_station
from hrisafe.models.perception import ScheduledGains
from hrisafe.optimization.model.arm_axis import arm_axis
from hrisafe.optimization.model.closed_forms import ramp_lag
from hrisafe.systems.admittance_filter import AdmittanceFilter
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
    return _simulate(cfg, kernels, online_monitor)


def _simulate(cfg, kernels: str, online_monitor=False):
    station = build_station(cfg, kernels=kernels, online_monitor=online_monitor)
    sim = Simulator(station.diagram)
    sim.Initialize()
    sim.AdvanceTo(cfg.duration)
    logs = {k: s.FindLog(sim.get_context()).data() for k, s in station.loggers.items()}
    return station, sim, logs


#: Signals whose rounding is another's amplified, by the scale of that one: the PD's commanded
#: force is Kp (p_d - p), the flange positions' rounding (of their ~1 m scale) times Kp.
AMPLIFIED_SCALE = {"commanded_force": KP_POSITION * 1.0}  # [N]


def _assert_same_logs(reference: dict, other: dict, tol: float = TOL) -> None:
    assert reference.keys() == other.keys()
    for key, ref in reference.items():
        scale = max(1.0, float(np.abs(ref).max()), AMPLIFIED_SCALE.get(key, 0.0))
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
    ticks = round(seconds / CONTROL_PERIOD)
    assert python_sim.get_num_steps_taken() == ticks
    assert kernel_sim.get_num_steps_taken() == ticks


def _wobble(x: np.ndarray) -> float:
    """Peak-to-peak of ``x`` about its straight-line fit."""
    n = np.arange(x.size)
    return float(np.ptp(x - np.polyval(np.polyfit(n, x, 1), n)))


@needs_compiler
@pytest.mark.parametrize(
    ("name", "seconds", "period"),
    [("move_to_position", 4.0, 0.002), ("clamping", 5.0, 0.002), ("clamping", 5.0, 0.004)],
)
def test_both_paths_agree_and_stay_stable_at_a_longer_period(name, seconds, period):
    """``controller.period`` 2 or 4 ms: every controller updates at it (the plant keeps its
    1 ms step), the two paths give the same run, and it stays stable: the tool lags the line by
    the closed form and, clamped, the body force rises with a decaying wobble at most."""
    overrides = [f"controller.period={period}"]
    runs = [_run(name, seconds, mode, overrides) for mode in ("off", "on")]
    _assert_same_logs(runs[0][2], runs[1][2])
    for station, sim, logs in runs:
        controller = station.systems["controller"]
        assert controller.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == period
        assert sim.get_num_steps_taken() == round(seconds / CONTROL_PERIOD)  # the plant's 1 ms
        assert not np.isnan(logs["actual_position"]).any()
        lag = np.linalg.norm(logs["actual_position"] - logs["desired_position"], axis=0)
        if name == "move_to_position":  # the thesis law's ramp lag, closed form
            cfg = station.config
            B, K = cfg.admittance.damping[1], cfg.admittance.stiffness[1]
            expected = ramp_lag(B, cfg.trajectory.speed, K, "thesis", 1800.0, arm_axis().damping)
            assert lag[-1] == pytest.approx(expected, rel=0.02)  # [m] mid-line at 4 s
            assert lag.max() < 1.1 * expected  # the start's transient included
        else:
            force = np.linalg.norm(logs["body_force"], axis=0)
            assert 1.0 < force.max() < 100.0  # [N] the contact happened and stayed bounded
            # The tool keeps pressing at 3 cm/s: about the force's linear rise, the contact's
            # onset leaves a wobble that decays (or none), where an unstable loop's grows.
            late, early = _wobble(force[-100:]), _wobble(force[-200:-100])  # [N]
            assert late < max(early, 0.01)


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


#: A world far from the nominal in every key of ``gen3_realistic`` the sensors and the arm
#: add: per-joint torque gains and biases of both signs, noise, link-mass errors, viscous and
#: Coulomb friction, a disturbance off the path, a burst of missed control cycles, latency.
REALISTIC_WORLD = [
    "sensing.torque_scale=[1.02,0.98,1.02,0.98,1.01,0.99,1.02]",
    "sensing.torque_bias=[-0.2,0.2,-0.2,0.2,-0.1,0.1,0.2]",
    "sensing.torque_noise_std=0.05",
    "sensing.latency_steps=2",
    "world.link_mass_scale=[1.05,0.95,1.05,0.95,1.05,0.95,1.05]",
    "world.viscous_friction=[0.2,0.1,0.2,0.1,0.2,0.1,0.2]",
    "world.coulomb_friction=[0.3,0.3,0.3,0.3,0.3,0.3,0.3]",
    "push.force=[1.5,-2.0,1.0]",
    "push.start=0.2",
    "faults.missed_cycles=3",
    "faults.start_time=0.7",
]


@needs_compiler
def test_both_paths_agree_in_a_realistic_world():
    """The sensors' gains, biases and noise, the arm's errors and a missed-cycle burst reach the
    kernel and the Python loop alike (they act outside the loop, on what both read)."""
    _, _, python = _run("move_to_position", 1.5, "off", REALISTIC_WORLD)
    _, _, kernel = _run("move_to_position", 1.5, "on", REALISTIC_WORLD)
    _, _, nominal = _run("move_to_position", 1.5, "on")
    _assert_same_logs(python, kernel)
    # The world changed the run (the comparison is not of two nominal runs).
    assert np.abs(kernel["estimated_force"] - nominal["estimated_force"]).max() > 0.1  # [N]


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


#: region_switch with the chest nearest from 3.7 s, made a protective stop: the hand's gains (the
#: fallback) until the first certain forearm report (3.17 s), then the forearm's and the
#: fallback's as the report comes and goes, and the 0 N stop from the first chest report.
SCHEDULED_SECONDS, CHEST_NEAREST = 4.2, 3.7  # [s]


def _scheduled_config():
    base = load_scenario("region_switch", overrides=[f"duration={SCHEDULED_SECONDS}"])
    regions = dict(base.schedule.regions)
    regions["chest"] = ScheduledGains(action="protective_stop")
    nearest = [
        dc.replace(n, start=CHEST_NEAREST) if n.region == "chest" else n
        for n in base.perception.nearest
    ]
    return dc.replace(
        base,
        schedule=dc.replace(base.schedule, regions=regions),
        perception=dc.replace(base.perception, nearest=nearest),
    ).validate()


@pytest.fixture(scope="module")
def python_schedule():
    return _simulate(_scheduled_config(), "off")


@needs_compiler
def test_both_paths_run_the_schedule_alike(python_schedule):
    """Scheduled gains and a scheduled 0 N stop: the Python systems (the AdmittanceFilter reading
    its matrices, the latch its threshold, from the scheduler) and the compiled loop (reading the
    whole parameter vector) log the same run (measured: 3.2e-13 of each signal's largest)."""
    station, _, python = python_schedule
    assert isinstance(station.systems["admittance"], AdmittanceFilter)
    kernel_station, _, kernel = _simulate(_scheduled_config(), "on")
    assert isinstance(kernel_station.systems["controller"], CartesianLoop)
    _assert_same_logs(python, kernel)
    assert np.count_nonzero(np.diff(kernel["gain_set"][0])) >= 4  # the gains did change
    assert kernel["stop"].max() == 1.0


def test_python_path_runs_the_scheduled_gains(python_schedule):
    """On the Python systems, the gains in force are the logged set's: with no contact (the
    ideal world's estimate is ~1e-14 N) the thesis law trails the 3 cm/s line by B v / K of
    that set once its transient has died (the sets' filters decay at zeta omega >= 390 1/s:
    0.3 s leave e^-117 of the 34 um step between the hand's lag and the forearm's).
    The stop waits for the protective stop's set (0 N), then latches on the next tick (logged
    every 2 ms)."""
    station, sim, logs = python_schedule
    t = station.loggers["stop"].FindLog(sim.get_context()).sample_times()
    cfg = station.config
    direction = np.subtract(cfg.trajectory.goal, cfg.trajectory.start)
    direction /= np.linalg.norm(direction)
    lag = direction @ (logs["admittance_position"] - logs["desired_position"])  # [m]
    stiffness, damping, threshold = logs["scheduled_gains"]  # [N/m], [N s/m], [N]
    active, held = logs["gain_set"]  # set index, time since it was taken [s]
    settled = (held >= 0.3) & (t > cfg.trajectory.start_time + 0.3)
    expected = -damping * cfg.trajectory.speed / stiffness
    np.testing.assert_allclose(lag[settled], expected[settled], rtol=0, atol=1e-9)
    regions = list(cfg.schedule.regions)
    sets = {regions[i] for i in np.unique(active[settled]).astype(int)}
    assert {"hand_fingers", "lower_arm_wrist"} <= sets  # both gain sets were checked
    hand, forearm = (
        cfg.schedule.regions[r].admittance for r in ("hand_fingers", "lower_arm_wrist")
    )
    gap = hand.damping[1] / hand.stiffness[1] - forearm.damping[1] / forearm.stiffness[1]  # [s]
    assert gap * cfg.trajectory.speed > 3e-5  # [m] the two lags differ by 34 um
    stop = logs["stop"][0]
    chest = regions.index("chest")
    first = t[np.argmax(logs["gain_set"][0] == chest)]
    assert np.all(threshold[t < first] > 100.0) and np.all(stop[t < first] == 0.0)
    stopped = t[np.argmax(stop > 0.5)]
    assert first <= stopped <= first + 2 * CONTROL_PERIOD + 1e-9  # the latch's tick after the set's


def test_online_monitor_stops_at_the_scheduled_threshold():
    """The online ContactSafetyMonitor (in place of the latch) reads the scheduled threshold too:
    the forearm nearest from the start and a protective stop (0 N), so its stop waits for that
    set and comes on the next tick, on each path there is, alike on both."""
    base = load_scenario("region_switch", overrides=["duration=0.5"])
    regions = dict(base.schedule.regions)
    regions["lower_arm_wrist"] = ScheduledGains(action="protective_stop")
    forearm_first = dc.replace(base.perception.nearest[0], region="lower_arm_wrist", start=0.0)
    perception = dc.replace(base.perception, nearest=[forearm_first])
    cfg = dc.replace(
        base, schedule=dc.replace(base.schedule, regions=regions), perception=perception
    ).validate()
    runs = [
        _simulate(cfg, mode, online_monitor=True) for mode in ("off", "on")[: 1 + HAVE_COMPILER]
    ]
    forearm = list(cfg.schedule.regions).index("lower_arm_wrist")
    for station, sim, logs in runs:
        assert "monitor_online" in {s.get_name() for s in station.diagram.GetSystems()}
        t = station.loggers["stop"].FindLog(sim.get_context()).sample_times()
        first = t[np.argmax(logs["gain_set"][0] == forearm)]
        assert 0.1 < first < 0.4  # [s] the camera's latency and votes
        stopped = t[np.argmax(logs["stop"][0] > 0.5)]
        assert first <= stopped <= first + 2 * CONTROL_PERIOD + 1e-9
    if len(runs) == 2:
        _assert_same_logs(runs[0][2], runs[1][2])
