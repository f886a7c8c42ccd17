"""The speed supervision (``safety.max_tool_speed``), the protective layer that rests on the joint
encoders alone: it latches the stop on the tick the tool tip's measured speed passes its bound,
alike on both loop paths and in the online monitor, and the bound it is derived from, ISO/TS
15066 Annex A's transient peak F = v sqrt(mu k_H), predicts a Drake collision of the arm
driven with the force estimate lost."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrisafe.config import load_scenario
from hrisafe.defaults import KP_POSITION
from hrisafe.diagrams.station import build_station
from hrisafe.errors import ParameterError
from hrisafe.models.body_regions import load_region
from hrisafe.models.gen3 import TOOL_TIP_OFFSET
from hrisafe.optimization import protective_layers as pl
from hrisafe.optimization.model.arm_axis import arm_axis
from hrisafe.optimization.model.closed_forms import transient_peak
from hrisafe.systems.contact_safety_monitor import ContactSafetyMonitor
from hrisafe.systems.robot_sample import SAMPLE, tool_tip_velocity

needs_compiler = pytest.mark.needs_compiler
TOL = 1e-10  # between the paths, of each signal's scale (tests/diagrams/test_loop_paths.py)
SCALE = {"commanded_force": KP_POSITION * 1.0}  # [N]


def _simulate(cfg, kernels, online_monitor=False):
    station = build_station(cfg, kernels=kernels, online_monitor=online_monitor)
    sim = Simulator(station.diagram)
    sim.Initialize()
    sim.AdvanceTo(cfg.duration)
    logs = {k: s.FindLog(sim.get_context()) for k, s in station.loggers.items()}
    out = {k: log.data().T for k, log in logs.items()}
    out["time"] = logs["stop"].sample_times()[:, None]
    return out


def _assert_same_logs(reference, other):
    assert reference.keys() == other.keys()
    for key, ref in reference.items():
        scale = max(1.0, float(np.abs(ref).max()), SCALE.get(key, 0.0))
        np.testing.assert_allclose(other[key], ref, atol=TOL * scale, rtol=0, err_msg=key)


def test_tool_tip_velocity_is_the_rigid_body_formula():
    rng = np.random.default_rng(3)
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    w, v = rng.normal(size=3), rng.normal(size=3)
    kin = np.concatenate([R.reshape(-1), w, v])
    expected = v + np.cross(w, R @ np.array([0.0, 0.0, TOOL_TIP_OFFSET]))
    np.testing.assert_allclose(tool_tip_velocity(kin), expected, rtol=0, atol=1e-15)


def test_max_tool_speed_is_checked():
    for value in ("0", "-0.1", "0.6"):
        with pytest.raises(ParameterError, match=r"safety\.max_tool_speed") as err:
            load_scenario("clamping", overrides=[f"safety.max_tool_speed={value}"]).validate()
        assert value.lstrip("-") in str(err.value)


def test_the_online_monitor_trips_on_the_speed_alone():
    def stop_after_one_tick(speed):
        monitor = ContactSafetyMonitor(stop_threshold=30.0, max_tool_speed=0.1)
        context = monitor.CreateDefaultContext()
        monitor.GetInputPort("contact_force").FixValue(context, np.zeros(3))
        kin = np.concatenate([np.eye(3).reshape(-1), np.zeros(3), [0.0, -speed, 0.0]])
        monitor.GetInputPort("tip_kinematics").FixValue(context, kin)
        sim = Simulator(monitor, context)
        sim.AdvanceTo(0.0015)  # the updates at 0 and 1 ms
        return monitor.GetOutputPort("stop").Eval(context)[0]

    assert stop_after_one_tick(0.099) == 0.0
    assert stop_after_one_tick(0.101) == 1.0


#: Free motion at 0.1 m/s with the bound at 0.06 m/s: the tool passes it while accelerating.
FAST = [
    "duration=1.2",
    "trajectory.speed=0.1",
    "trajectory.start_time=0.1",
    "safety.max_tool_speed=0.06",
]


def _tip_speed(logs) -> np.ndarray:
    """The tool tip's speed [m/s] from the logged tool positions (central differences)."""
    t, p = logs["time"][:, 0], logs["actual_position"]
    return np.linalg.norm(np.gradient(p, t, axis=0), axis=1)


@needs_compiler
def test_the_speed_trip_is_the_same_on_both_loop_paths_and_in_the_online_monitor():
    cfg = load_scenario("move_to_position", overrides=FAST)
    python, kernel = _simulate(cfg, "off"), _simulate(cfg, "on")
    _assert_same_logs(python, kernel)
    online = _simulate(cfg, "on", online_monitor=True)
    t = python["time"][:, 0]
    first = {
        name: t[np.argmax(logs["stop"][:, 0] > 0.5)]
        for name, logs in (("python", python), ("online", online))
    }
    assert python["stop"][-1, 0] == 1.0 and online["stop"][-1, 0] == 1.0
    # The online monitor reads the same bus on the same tick (one log period of slack).
    assert abs(first["online"] - first["python"]) <= 2 * (t[1] - t[0])
    # The stop came as the measured speed crossed the bound, not before and not late: the
    # differenced speed is below it a tick before the trip and reached it by the trip.
    speed = _tip_speed(python)
    before = t < first["python"] - 0.004
    assert speed[before].max() < 0.06
    assert speed[t <= first["python"]].max() > 0.06 * 0.97
    # Without the bound the same run never stops (no contact, no force to trip on).
    free = load_scenario("move_to_position", overrides=FAST[:-1])
    assert _simulate(free, "on")["stop"][-1, 0] == 0.0


#: The neck (thesis Table 1) in collision, the force estimate lost from the start (no yield, no
#: force stop), the PD capped at the default design's 21.3 N: the arm meets the region at the
#: reference's speed.
def _driven_collision(speed):
    return load_scenario(
        "collision",
        overrides=[
            "duration=1.6",
            "trajectory.start_time=0.1",
            f"trajectory.speed={speed}",
            "faults.estimate=zero",
            "cartesian_pd.force_cap=21.33",
        ],
    )


@needs_compiler
@pytest.mark.parametrize("speed", [0.1, 0.2])
def test_annex_a_predicts_the_peak_of_a_driven_collision(speed):
    """The closed form v sqrt(mu k_H), mu from the region's m_H and the model arm's Lambda along
    the motion, is the peak of the simulated impact within 10 %: the capped PD keeps driving
    (it adds) and the tool meets the body a little slower than the reference (it takes)."""
    cfg = _driven_collision(speed)
    region = load_region(cfg.human.region, cfg.human.table)
    lam = arm_axis().mass  # [kg], the reduced model's Lambda at HOME_Q along -y
    predicted = transient_peak(speed, region.effective_mass, lam, region.spring_constant)
    logs = _simulate(cfg, "on")
    peak = np.linalg.norm(logs["body_force"], axis=1).max()
    assert peak == pytest.approx(predicted, rel=0.10)


@needs_compiler
def test_the_speed_bound_holds_the_transient_limit_the_estimate_lost():
    """The reference at 0.3 m/s into the neck, the bound derived for a 10 N limit (0.07 m/s):
    met 2 to 5 cm from the start, the region feels up to 18 N unsupervised; supervised, the
    stop latches on the speed and the impact (met while the hold brakes, or never) stays
    under the limit."""
    region = load_region("neck_front_larynx", "thesis_table_1")
    lam = arm_axis().mass  # [kg]
    bound = pl.speed_bound(10.0, region.effective_mass, lam, region.spring_constant)
    peak_at_bound = transient_peak(bound, region.effective_mass, lam, region.spring_constant)
    assert peak_at_bound == pytest.approx((1.0 - pl.SPEED_MARGIN) * 10.0)
    peaks = {}
    for face_y in (-0.02, -0.025, -0.05):  # [m] the region's face along the path
        for supervised in (False, True):
            cfg = _driven_collision(0.3)
            cfg.human.position = [0.447, face_y, 0.431]
            cfg.safety.max_tool_speed = bound if supervised else None
            logs = _simulate(cfg.validate(), "on")
            peaks[face_y, supervised] = np.linalg.norm(logs["body_force"], axis=1).max()
            assert (logs["stop"][-1, 0] == 1.0) == supervised  # no force stop: the estimate is 0
    assert peaks[-0.05, False] > 15.0
    for face_y in (-0.02, -0.025, -0.05):
        assert peaks[face_y, True] <= min(10.0, peaks[face_y, False])


def test_a_design_sets_the_speed_bound_it_names_as_a_layer():
    assert pl.RELIES_ON["speed"] == "encoders"
    assert pl.supervised_speed(0.001, 0.03) == pytest.approx(pl.SPEED_HEADROOM * 0.03)
    assert pl.supervised_speed(5.0, 0.03) == pytest.approx(0.5)
    assert SAMPLE.tip_kinematics.stop - SAMPLE.tip_kinematics.start == 15
