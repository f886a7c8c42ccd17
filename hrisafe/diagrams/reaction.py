"""Wiring of the link-contact reaction (``cfg.reaction``) around the Cartesian loop.

:meth:`LinkReaction.add` adds the null-space yield (``yield_then_stop``) before the loop is
built, so its torque can join the loop's command; :meth:`LinkReaction.connect` feeds it the
measured state and the estimator's residual once the loop exists; :meth:`LinkReaction.stop_with`
puts the residual stop (``stop``, ``yield_then_stop``) beside the tool-force stop. Both loop
paths (compiled kernel, Python systems) get the same systems, so they stay equal. Logged:
``link_stop`` (the residual latch) and ``yield_torque``.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import Multiplexer

from hrisafe.diagrams.station_parts import Station, log_signal
from hrisafe.systems.link_reaction import NullSpaceYield, any_stop, residual_latch


@dataclass
class LinkReaction:
    """The reaction's systems in one station (none of them with ``reaction.mode: none``).

    Attributes:
        station: the station being built.
        yielding: the :class:`NullSpaceYield`, or None.
        residual: the estimator's external joint torque (after :meth:`connect`).
    """

    station: Station
    yielding: NullSpaceYield | None = None
    residual: OutputPort | None = None

    @classmethod
    def add(cls, builder: DiagramBuilder, station: Station) -> LinkReaction:
        cfg = station.config
        reaction = cls(station)
        if cfg.reaction.yields:
            reaction.yielding = builder.AddNamedSystem(
                "link_yield",
                NullSpaceYield(
                    cfg.reaction.yield_gain,
                    cfg.reaction.yield_deadband,
                    actuator=cfg.actuator,
                    time_step=cfg.controller.period,
                ),
            )
            station.systems["link_yield"] = reaction.yielding
            log_signal(builder, station, "yield_torque", reaction.yielding.get_output_port())
        return reaction

    @property
    def torque(self) -> OutputPort | None:
        """The yield torque [N m] to add to the loop's command, or None."""
        return None if self.yielding is None else self.yielding.get_output_port()

    def connect(self, builder: DiagramBuilder, state: OutputPort, residual: OutputPort) -> None:
        """Feed the yield the measured [q; v] and the residual; add the residual latch."""
        self.residual = residual
        if self.yielding is not None:
            builder.Connect(state, self.yielding.GetInputPort("robot_state"))
            builder.Connect(residual, self.yielding.GetInputPort("external_joint_torque"))

    def stop_with(self, builder: DiagramBuilder, tool_stop: OutputPort | None):
        """The stop the PD obeys: the tool-force stop (or None), with the residual stop when
        the reaction has one (the arm stops when either does); None: no stop at all."""
        cfg = self.station.config
        if not cfg.reaction.stops:
            return tool_stop
        latch = builder.AddNamedSystem(
            "link_stop_latch", residual_latch(cfg.reaction.joint_threshold, cfg.controller.period)
        )
        builder.Connect(self.residual, latch.get_input_port())
        self.station.systems["link_stop"] = latch
        log_signal(builder, self.station, "link_stop", latch.get_output_port())
        if tool_stop is None:
            return latch.get_output_port()
        either = builder.AddNamedSystem("stop_any", any_stop(2))
        mux = builder.AddNamedSystem("stops", Multiplexer([1, 1]))
        builder.Connect(tool_stop, mux.get_input_port(0))
        builder.Connect(latch.get_output_port(), mux.get_input_port(1))
        builder.Connect(mux.get_output_port(0), either.get_input_port())
        return either.get_output_port()
