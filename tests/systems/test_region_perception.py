"""RegionPerception and GainScheduler alone: the report is the truth delayed by the latency and
the votes (computed by hand from the frame times), wrong frames occur at the configured rate
(binomial bound), lost frames make the report stale; the scheduler keeps each set at least its
minimum interval and uses the fallback while the report is uncertain."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.errors import ParameterError
from hrisafe.systems.gain_scheduler import GainScheduler
from hrisafe.systems.region_perception import UNCERTAIN, RegionPerception

DT = 1e-3


def _run_perception(camera, duration):
    b = DiagramBuilder()
    b.AddSystem(camera)
    sinks = {}
    for name in ("region", "frame_region"):
        sinks[name] = b.AddSystem(VectorLogSink(1, DT))
        b.Connect(camera.GetOutputPort(name), sinks[name].get_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(duration)
    ctx = sim.get_context()
    out = {}
    for name, sink in sinks.items():
        log = sink.FindLog(ctx)
        out["time"] = log.sample_times()
        out[name] = log.data()[0]
    return out


def test_report_is_the_truth_delayed():
    period, latency, votes = 0.02, 0.1, 3
    camera = RegionPerception(
        [0.0, 0.5], [0, 1], 2, frame_period=period, latency=latency, vote_frames=votes
    )
    out = _run_perception(camera, 1.0)
    t, report = out["time"], out["region"]
    h = 0.5 * DT  # a sample at a frame's own time may read the state before or after it

    def during(a, b):
        return report[(t > a + h) & (t < b - h)]

    # First frame exposed at t >= latency (t = 0.10); certain after `votes` frames (t = 0.14).
    first_certain = latency + (votes - 1) * period
    assert np.all(during(0.0, first_certain) == UNCERTAIN)
    # The switch at 0.5 s is exposed by the frame at 0.60 s; three agreeing frames at 0.64 s.
    switch = 0.5 + latency + (votes - 1) * period
    assert np.all(during(first_certain, 0.6) == 0)
    assert np.all(during(0.6, switch) == UNCERTAIN)
    assert np.all(during(switch, 1.0) == 1)


def test_misclassification_rate():
    p, frames = 0.2, 2000
    camera = RegionPerception(
        [0.0], [0], 4, frame_period=0.01, misclassification_rate=p, vote_frames=1, seed=7
    )
    wrong = sum(camera.frame_label(k, 0.01 * k) != 0 for k in range(frames))
    sigma = math.sqrt(frames * p * (1 - p))
    assert abs(wrong - p * frames) < 4 * sigma
    # A wrong frame names each other region alike (uniform over the 3 others).
    labels = [camera.frame_label(k, 0.01 * k) for k in range(frames)]
    counts = [labels.count(i) for i in (1, 2, 3)]
    assert max(counts) - min(counts) < 4 * math.sqrt(wrong / 3)


def test_lost_frames_make_the_report_stale():
    camera = RegionPerception(
        [0.0], [0], 1, frame_period=0.02, drop_rate=1.0, stale_timeout=0.05, vote_frames=1
    )
    out = _run_perception(camera, 0.5)
    assert np.all(out["region"] == UNCERTAIN)


def test_rejects_bad_timeline():
    with pytest.raises(ParameterError, match="labels must lie"):
        RegionPerception([0.0], [3], 2, frame_period=0.02)
    with pytest.raises(ParameterError, match="starts must increase"):
        RegionPerception([0.0, 0.0], [0, 1], 2, frame_period=0.02)


def _run_scheduler(scheduler, times, regions, duration):
    b = DiagramBuilder()
    b.AddSystem(scheduler)
    values = np.array([regions], dtype=float)
    src = b.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, values)))
    b.Connect(src.get_output_port(), scheduler.GetInputPort("region"))
    sink = b.AddSystem(VectorLogSink(3, DT))
    b.Connect(scheduler.GetOutputPort("gains"), sink.get_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(duration)
    log = sink.FindLog(sim.get_context())
    return log.sample_times(), log.data().T


def test_scheduler_keeps_each_set_its_minimum_interval():
    table = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    summary = np.array([[100.0, 1.0, 10.0], [200.0, 2.0, 20.0], [300.0, 3.0, 30.0]])
    scheduler = GainScheduler(table, summary, [0, 1, 2], 2, min_interval=0.05, time_step=DT)
    # Reports switch every 10 ms between regions 0 and 1, then uncertain (-1) from 0.3 s.
    times = list(np.arange(0.0, 0.31, 0.01)) + [1.0]
    regions = [i % 2 for i in range(len(times) - 2)] + [-1, -1]
    t, gains = _run_scheduler(scheduler, times, regions, 0.6)
    k = gains[:, 0]
    changes = t[1:][np.diff(k) != 0]
    assert len(changes) >= 3
    assert np.all(np.diff(changes) >= 0.05 - 1e-9)  # never faster than the minimum interval
    assert k[t > 0.45][0] == 300.0  # the fallback while uncertain
    assert k[0] == 300.0  # and before the first report
