"""The region_switch scenario: the gains the loop runs (compiled, or the Python systems without
a compiler) follow the perceived region (each logged gain set is the report's region's, or the
fallback's while uncertain), and a scheduled protective stop latches the loop's stop within a
few ticks of the first report naming that region (the loop reads its scheduled threshold), not
before; a schedule on the tracking law follows the line; the Python systems refuse sets that
differ in more than the parts they read."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hrisafe.config import load_scenario
from hrisafe.diagrams.gain_schedule import GainSchedule, ScheduleTable, scheduled_parts
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.errors import ParameterError
from hrisafe.models.perception import ScheduledGains
from hrisafe.systems.kernel_laws import LOOP_PARAMS


@pytest.fixture(scope="module")
def base():
    return dc.replace(load_scenario("region_switch"), duration=4.0)


def test_gains_follow_the_report(base):
    run = run_scenario(base)
    log, s = run.log, run.summary
    regions = s["schedule_regions"]
    fallback = regions.index(s["schedule_fallback"])
    report = log["perceived_region"][:, 0]
    active = log["gain_set"][:, 0]
    # The scheduler acts on the tick after the report: compare with the previous sample.
    want = np.where(report[:-1] < 0, fallback, report[:-1])
    same = active[1:] == want
    assert np.mean(same) > 0.99  # all but the samples at a change
    threshold = log["scheduled_gains"][:, 2]
    forearm = base.schedule.regions["lower_arm_wrist"].stop_threshold
    t = log["time"]
    assert np.any(np.isclose(threshold[t > 3.2], forearm))  # the forearm's 157.6 N
    assert np.all(threshold[t < 3.0] < forearm)  # never before the forearm is near
    assert s["gain_switches"] > 0 and not s["diverged"]


def test_protective_stop_latches_on_the_report(base):
    regions = dict(base.schedule.regions)
    regions["lower_arm_wrist"] = ScheduledGains(action="protective_stop")
    cfg = dc.replace(base, schedule=dc.replace(base.schedule, regions=regions)).validate()
    run = run_scenario(cfg)
    log = run.log
    t = log["time"]
    forearm = list(cfg.schedule.regions).index("lower_arm_wrist")
    first = t[np.argmax(log["perceived_region"][:, 0] == forearm)]
    stop = log["stop"][:, 0]
    assert np.all(stop[t < first] == 0)
    stopped = t[np.argmax(stop > 0.5)]
    assert first <= stopped <= first + 0.01  # within 10 ms (report, scheduler, latch ticks)


def test_a_tracking_law_schedule_follows_the_line(base):
    """Every set on the tracking law (error coordinates, starting on the line): with no contact
    (the ideal world's estimate is ~1e-14 N) the reference is the line itself, through the
    line's start at 0.5 s and the gains the report brings."""
    regions = {
        name: dc.replace(g, admittance=dc.replace(g.admittance, law="tracking"))
        for name, g in base.schedule.regions.items()
    }
    cfg = dc.replace(base, duration=1.2, schedule=dc.replace(base.schedule, regions=regions))
    log = run_scenario(cfg.validate()).log
    deviation = np.abs(log["admittance_position"] - log["desired_position"]).max()
    assert deviation < 1e-9  # [m]
    assert np.ptp(log["desired_position"][:, 1]) > 0.01  # [m] the line moved


def test_python_systems_take_only_the_matrices_and_the_threshold():
    """The Python systems read two parts of each set's loop parameters; sets that differ
    elsewhere (here a PD gain) are refused by name instead of running the first set's."""
    rows = np.zeros((2, LOOP_PARAMS.size))
    rows[1, LOOP_PARAMS.A] = 1.0  # the admittance's matrices and the threshold may differ
    rows[1, LOOP_PARAMS.stop_threshold] = 50.0  # [N]

    def parts(params):
        builder = DiagramBuilder()
        source = builder.AddSystem(ConstantVectorSource(params[1]))
        table = ScheduleTable(("a", "b"), params, np.zeros((2, 3)), (0, 1), 0)
        return scheduled_parts(builder, GainSchedule(table, source.get_output_port()))

    got = parts(rows)
    assert got.admittance.size() == LOOP_PARAMS.D.stop - LOOP_PARAMS.A.start
    assert got.stop_threshold.size() == 1
    context = got.stop_threshold.get_system().CreateDefaultContext()
    got.stop_threshold.get_system().get_input_port(0).FixValue(context, rows[1])
    assert got.stop_threshold.Eval(context)[0] == 50.0
    rows[1, LOOP_PARAMS.kp_p] = 1800.0  # [N/m]
    with pytest.raises(ParameterError, match="differ in kp_p"):
        parts(rows)
