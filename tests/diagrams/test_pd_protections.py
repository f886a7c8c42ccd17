"""The PD's protective layers on the whole station, both loop paths: the force cap bounds a static
press against a rigid obstacle whatever the reference asks (statics: at rest J^T F = tau, gravity
compensated, so the body force is the cap plus the person's own push), leaves a run it never
reaches alone, and the stop's hold frees a clamped person by backing off against the PD's own
commanded force, the contact normal whatever the force estimate reads (without the retraction
the old hold keeps pressing with the series-spring force)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrisafe.config import load_scenario
from hrisafe.defaults import KP_POSITION
from hrisafe.diagrams.simulate import FREED_FRACTION, run_scenario
from hrisafe.diagrams.station import build_station
from hrisafe.errors import ParameterError
from hrisafe.models.body_regions import load_region

needs_compiler = pytest.mark.needs_compiler

#: Rounding between the paths through SAP contact (tests/diagrams/test_loop_paths.py), of each
#: signal's scale; the commanded force's scale is Kp times the positions' (~1 m).
TOL = 1e-10
SCALE = {"commanded_force": KP_POSITION * 1.0}  # [N]


def _simulate(cfg, kernels):
    station = build_station(cfg, kernels=kernels)
    sim = Simulator(station.diagram)
    sim.Initialize()
    sim.AdvanceTo(cfg.duration)
    return {k: s.FindLog(sim.get_context()).data().T for k, s in station.loggers.items()}


def _assert_same_logs(reference, other):
    assert reference.keys() == other.keys()
    for key, ref in reference.items():
        scale = max(1.0, float(np.abs(ref).max()), SCALE.get(key, 0.0))
        np.testing.assert_allclose(other[key], ref, atol=TOL * scale, rtol=0, err_msg=key)


# --- the force cap -------------------------------------------------------------------------

CAP, PUSH = 20.0, 5.0  # [N]
#: Clamping with the stop failed and a stiff admittance (it does not yield), the reference
#: driven past the neck's face (y = -0.12 m) to y = -0.33 m (by 1.8 s), the PD's null-space
#: term off (its small leakage into the flange wrench is the one torque the statics below
#: leave out), and the person pushing the tool onto their own neck with PUSH along -y (the
#: known disturbance).
PRESS = [
    "duration=3.0",
    "safety.stop=false",
    "admittance.stiffness=2e6",
    "admittance.damping=2900",
    f"cartesian_pd.force_cap={CAP}",
    "cartesian_pd.nullspace=false",
    "trajectory.start_time=0.1",
    "trajectory.speed=0.2",
    "trajectory.goal=[0.447, -0.33, 0.431]",
    "push.profile=constant",
    f"push.force=[0, {-PUSH}, 0]",
    "push.start=0.0",
    "push.duration=10.0",
]


@needs_compiler
def test_force_cap_bounds_a_static_press_on_both_paths():
    cfg = load_scenario("clamping", overrides=PRESS)
    python, kernel = _simulate(cfg, "off"), _simulate(cfg, "on")
    _assert_same_logs(python, kernel)
    for logs in (python, kernel):
        over_travel = logs["actual_position"][-1, 1] - logs["desired_position"][-1, 1]  # [m]
        assert over_travel > 0.2  # uncapped, the PD would pull Kp 0.2 m = 360 N
        assert np.abs(logs["robot_state"][-1, 7:]).max() < 1e-4  # [rad/s] at rest
        # Statics: the tool's forces balance, body = F_p (capped) + push, all along the normal.
        np.testing.assert_allclose(logs["body_force"][-1], [0.0, CAP + PUSH, 0.0], atol=2e-3)
        np.testing.assert_allclose(logs["commanded_force"][-1], [0.0, -CAP, 0.0], atol=2e-3)
        assert np.linalg.norm(logs["commanded_force"], axis=1).max() <= CAP * (1 + 1e-12)


@needs_compiler
@pytest.mark.parametrize("kernels", ["off", "on"])
def test_a_cap_never_reached_changes_nothing(kernels):
    free = load_scenario("move_to_position", overrides=["duration=2.5"])
    reference = _simulate(free, kernels)
    peak = np.linalg.norm(reference["commanded_force"], axis=1).max()  # [N]
    assert peak > 1.0  # the PD worked
    capped = load_scenario(
        "move_to_position", overrides=["duration=2.5", f"cartesian_pd.force_cap={1.01 * peak}"]
    )
    logs = _simulate(capped, kernels)
    assert logs.keys() == reference.keys()
    for key, values in reference.items():
        np.testing.assert_array_equal(logs[key], values, err_msg=key)  # bit for bit


def test_force_cap_and_retract_distance_are_checked():
    for key, value in (
        ("cartesian_pd.force_cap", "0"),
        ("cartesian_pd.force_cap", "-3"),
        ("safety.retract_distance", "-0.01"),
        ("safety.retract_distance", "0.2"),
    ):
        with pytest.raises(ParameterError, match=key.replace(".", r"\.")) as err:
            load_scenario("clamping", overrides=[f"{key}={value}"]).validate()
        assert value.lstrip("-") in str(err.value)


# --- freeing the person after the stop -----------------------------------------------------

#: Stiff gains like the default design's (K 2e6 N/m, B 2900 N s/m, 29.7 N threshold; the stop
#: trips at ~4.57 s) and the thesis's K 150 / B 25 with a 15 N threshold under their 20.7 N
#: stop-off peak (trips at ~7.61 s); each run to 1.1 s after its stop.
GAINS = {
    "stiff": [
        "admittance.stiffness=2e6",
        "admittance.damping=2900",
        "safety.stop_threshold=29.7",
        "duration=5.7",
    ],
    "thesis": ["safety.stop_threshold=15", "duration=8.75"],
}


def _clamp(gains, retract):
    cfg = load_scenario("clamping", overrides=[*GAINS[gains], f"safety.retract_distance={retract}"])
    return run_scenario(cfg)


@needs_compiler
@pytest.mark.parametrize("gains", list(GAINS))
def test_the_stop_frees_a_clamped_person(gains):
    d = 0.01  # [m]
    result = _clamp(gains, d)
    s, log = result.summary, result.log
    t, stop = log["time"], s["stop_time_s"]
    assert s["stopped"] and t[-1] >= stop + 1.0
    body = np.linalg.norm(log["body_force"], axis=1)
    freed = FREED_FRACTION * s["force_limit_N"]  # 3.5 N
    assert np.all(body[t >= stop + 1.0] < freed)
    assert s["freed_time_s"] is not None and s["freed_time_s"] <= 1.0
    assert np.all(body[t >= stop + s["freed_time_s"]] < freed)
    assert body[t < stop + s["freed_time_s"]].max() >= freed
    # The tool backs off against the PD's commanded force at the stop (the neck's normal, +y)
    # by the retraction, to within the PD's residual error at rest.
    k = np.searchsorted(t, stop)
    # (The last sample before the stop: the PD reads the latch a tick later, within a log period.)
    normal = -log["commanded_force"][k - 1] / np.linalg.norm(log["commanded_force"][k - 1])
    assert normal[1] > 0.999
    moved = log["actual_position"][-1] - log["actual_position"][k]
    assert moved @ normal == pytest.approx(d, abs=3e-4)
    assert np.linalg.norm(moved - (moved @ normal) * normal) < 1e-4


@needs_compiler
def test_the_stop_frees_a_clamped_person_with_a_lost_joint():
    """Joint 1's torque lost (``faults.lost_joint``, the thesis's gains): the estimate misses
    most of the neck's +y force and reads mostly -x when it trips the stop (4.5 s, with the
    neck at ~60 N), so a retraction along it would slide the tool across the neck. The PD's
    own commanded force still points into the neck (statics, whatever the sensors read), and
    backing off against it frees the person within 1 s."""
    cfg = load_scenario("clamping", overrides=["faults.lost_joint=1", "duration=5.7"])
    result = run_scenario(cfg)
    s, log = result.summary, result.log
    t, stop = log["time"], s["stop_time_s"]
    assert s["stopped"] and t[-1] >= stop + 1.0
    k = np.searchsorted(t, stop)
    estimate = log["estimated_force"][k] / np.linalg.norm(log["estimated_force"][k])
    assert estimate[1] < 0.5  # the lost joint: the estimate is off the neck's normal
    away = -log["commanded_force"][k - 1] / np.linalg.norm(log["commanded_force"][k - 1])
    assert away[1] > 0.9  # the commanded force is not
    body = np.linalg.norm(log["body_force"], axis=1)
    freed = FREED_FRACTION * s["force_limit_N"]
    assert body[k] > 10 * freed
    assert s["freed_time_s"] is not None and s["freed_time_s"] <= 1.0
    assert np.all(body[t >= stop + 1.0] < freed)


@needs_compiler
def test_without_the_retraction_the_hold_keeps_pressing():
    """retract_distance 0 is the old hold: the latched pose, against which the compressed neck
    (k_H) and the PD's spring (Kp) settle in series at F_latch Kp / (Kp + k_H)."""
    result = _clamp("stiff", 0.0)
    s, log = result.summary, result.log
    t, stop = log["time"], s["stop_time_s"]
    body = np.linalg.norm(log["body_force"], axis=1)
    k_h = load_region("neck_front_larynx", "thesis_table_1").spring_constant  # [N/m]
    # The latch takes the pose one tick after the logged stop (the PD reads the latch's state).
    latched = body[np.searchsorted(t, stop + 1e-3)]
    expected = latched * KP_POSITION / (KP_POSITION + k_h)
    assert body[-1] == pytest.approx(expected, rel=0.03)
    assert body[-1] > FREED_FRACTION * s["force_limit_N"]
    assert s["freed_time_s"] is None


@needs_compiler
def test_both_paths_retract_alike():
    cfg = load_scenario("clamping", overrides=[*GAINS["stiff"][:3], "duration=4.9"])
    python, kernel = _simulate(cfg, "off"), _simulate(cfg, "on")
    _assert_same_logs(python, kernel)
    assert python["stop"].max() == 1.0  # the stop came and the retraction ran
