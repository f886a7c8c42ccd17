"""The open station: a logger a user adds before ``Build()`` (through the ``prebuild`` callback
or the ``build=False`` form) records exactly the signal the station's own logger records, and a
built station cannot be built twice."""

import numpy as np
import pytest
from pydrake.systems.primitives import VectorLogSink

from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import simulate_station
from hrisafe.diagrams.station import build_station
from hrisafe.errors import ParameterError

#: A short static push (0.5 s hold, then the 10 N impulse of thesis section 6.1 begins).
OVERRIDES = ["duration=0.8"]


def _add_copy(builder, station, signal: str, name: str) -> VectorLogSink:
    port = station.ports[signal]
    sink = builder.AddNamedSystem(name, VectorLogSink(port.size(), station.config.log_period))
    builder.Connect(port, sink.get_input_port())
    station.loggers[name] = sink  # collected into the run's log like the station's own
    return sink


def test_a_logger_added_by_the_prebuild_callback_records_the_stations_signal():
    cfg = load_scenario("static_push", None, OVERRIDES)
    added = {}

    def prebuild(builder, station):
        assert station.diagram is None  # still open
        added["sink"] = _add_copy(builder, station, "estimated_force", "my_estimate")

    station = build_station(cfg, prebuild=prebuild)
    assert station.builder is None and station.diagram is not None
    log, info = simulate_station(station)
    assert not info["diverged"]
    # The push is under way by the end: the signal is not trivially zero.
    assert np.max(np.abs(log["estimated_force"][:, 1])) > 1.0
    np.testing.assert_array_equal(log["my_estimate"], log["estimated_force"])


def test_the_open_form_returns_the_builder_and_builds_once():
    cfg = load_scenario("static_push", None, OVERRIDES)
    station = build_station(cfg, build=False)
    assert station.diagram is None and station.builder is not None
    _add_copy(station.builder, station, "contact_force", "my_contact_force")
    station.build()
    log, _ = simulate_station(station)
    assert np.max(np.abs(log["contact_force"][:, 1])) > 1.0
    np.testing.assert_array_equal(log["my_contact_force"], log["contact_force"])
    with pytest.raises(ParameterError, match="already built"):
        station.build()
