"""The :class:`Station` handle and the wiring pieces both tasks' loops share.

Split from :mod:`hrisafe.diagrams.station` so the Cartesian and the joint-task wiring can use
the same logger, sensor and estimator helpers without importing the station's entry point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    MatrixGain,
    Multiplexer,
    VectorLogSink,
)

from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.faults import fault_tick, lost_signal
from hrisafe.diagrams.human import Human
from hrisafe.diagrams.placement import DEFAULT_APPROACH
from hrisafe.diagrams.sensing import (
    add_joint_friction,
    encoder_sensor,
    exact_state,
    measured_signal,
    torque_sensor,
)
from hrisafe.diagrams.state_bounds import BoundedSignals, add_bounded_signals
from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import NUM_JOINTS, Gen3
from hrisafe.systems.external_wrench_estimator import ExternalWrenchEstimator
from hrisafe.systems.robot_sample import SAMPLE


@dataclass(frozen=True)
class SignalSamples:
    """One signal's part of a log: its rows of the log's data, sample by sample."""

    log: object  # the VectorLog of the station's log sink
    rows: slice

    def sample_times(self) -> np.ndarray:
        """The sample times [s]."""
        return self.log.sample_times()

    def data(self) -> np.ndarray:
        """The signal's values, (signal size, samples), as ``VectorLog.data()``."""
        return self.log.data()[self.rows]


@dataclass(frozen=True)
class SignalLog:
    """One signal of the station's shared log sink, read as a ``VectorLogSink`` is read:
    ``FindLog(context)`` gives its ``sample_times()`` and ``data()``."""

    sink: VectorLogSink
    rows: slice

    def FindLog(self, context) -> SignalSamples:  # VectorLogSink's name for it
        return SignalSamples(self.sink.FindLog(context), self.rows)


@dataclass
class Station:
    """A built scenario diagram and handles into it.

    Attributes:
        config: the scenario it was built from.
        diagram: the Diagram.
        plant, scene_graph: the MultibodyPlant and its SceneGraph.
        gen3: the arm's handles; ``q0`` [rad] its initial configuration (also the plant's default).
        human: the body-region handles, or ``None``.
        systems: the loop's systems by name. Cartesian task: ``trajectory``, ``admittance``
            (the C++ LinearSystem), ``controller``, ``estimator``, ``monitor`` (the stop latch,
            or the ContactSafetyMonitor with ``online_monitor``), ``push`` (with a push).
            Joint task: ``joint_controller``,
            ``joint_admittance``, ``sampler``, ``estimator``, ``push_torque``.
        loggers: the logged signals by name (module docstring), once built: each reads like a
            ``VectorLogSink`` (``FindLog(context)`` -> ``sample_times()``, ``data()``). The
            station's own signals are :class:`SignalLog` s of one shared sink (one periodic
            event per sample for all of them, not one per signal); a ``VectorLogSink`` you add
            (before building) is collected with them.
        ports: the output port each logged signal comes from, by the same names (connect
            your own systems to them before the diagram is built), and two signals that are
            not logged: ``robot_sample`` (the robot sample bus) and, in the Cartesian task,
            ``admittance_velocity`` (the admittance filter's v [m/s]).
        logged: the signals :func:`log_signal` recorded for the shared sink, in order.
        approach: unit approach direction u [-].
        start_position: flange p_WE at ``q0`` [m].
        builder: the ``DiagramBuilder`` while the station is open (``build_station(...,
            build=False)``); None once :meth:`build` has made ``diagram``.
        bounded: the signals the run's divergence monitor reads, gathered when the station is
            built (:mod:`hrisafe.diagrams.state_bounds`).
    """

    config: ScenarioConfig
    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    gen3: Gen3
    q0: np.ndarray
    human: Human | None
    systems: dict = field(default_factory=dict)
    loggers: dict = field(default_factory=dict)
    ports: dict = field(default_factory=dict)
    approach: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_APPROACH))
    start_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    generalized_forces: list = field(default_factory=list)  # joint-torque sources [N m]
    logged: list = field(default_factory=list)  # (name, OutputPort) for the shared log sink
    builder: DiagramBuilder | None = None
    bounded: BoundedSignals | None = None  # the signals the run's divergence monitor reads

    def log_names(self) -> list[str]:
        """Names of the logged signals."""
        if self.diagram is None:  # open: the station's signals are not in loggers yet
            return [name for name, _ in self.logged] + list(self.loggers)
        return list(self.loggers)

    def build(self) -> Station:
        """Build the open station's diagram (after adding your own systems); returns self."""
        if self.builder is None:
            raise ParameterError("the station is already built (build_station(..., build=True))")
        self._add_log_sink()
        self.bounded = add_bounded_signals(self.builder, self)
        self.diagram = self.builder.Build()
        self.diagram.set_name(f"station_{self.config.name}")
        self.builder = None
        return self

    def _add_log_sink(self) -> None:
        """One ``VectorLogSink`` at ``log_period`` for every signal :func:`log_signal` recorded
        (through a ``Multiplexer``): each sink costs its own periodic event per step, ~4 us/tick
        of CPU for each of a station's 11 (``make bench``'s clamping window). The station's
        signals come first in :attr:`loggers`, in the order they were recorded, then any sink
        added by the caller."""
        if not self.logged:
            return
        sizes = [port.size() for _, port in self.logged]
        mux = self.builder.AddNamedSystem("log_signals", Multiplexer(sizes))
        for i, (_, port) in enumerate(self.logged):
            self.builder.Connect(port, mux.get_input_port(i))
        sink = self.builder.AddNamedSystem("log", VectorLogSink(sum(sizes), self.config.log_period))
        self.builder.Connect(mux.get_output_port(0), sink.get_input_port())
        views, start = {}, 0
        for (name, _), size in zip(self.logged, sizes, strict=True):
            views[name] = SignalLog(sink, slice(start, start + size))
            start += size
        added = {name: log for name, log in self.loggers.items() if name not in views}
        self.loggers = {**views, **added}


def log_signal(builder: DiagramBuilder, station: Station, name: str, port: OutputPort) -> None:
    """Log ``port`` as signal ``name`` at ``log_period``: the station's shared log sink records
    it (:meth:`Station.build`); ``station.ports[name]`` is the port."""
    del builder  # the sink is added when the station is built
    station.logged.append((name, port))
    station.ports[name] = port


def sum_forces(builder: DiagramBuilder, ports: list[OutputPort]) -> OutputPort:
    """The sum of the 3-vector force ``ports`` [N] (a zero source when there are none)."""
    if not ports:
        return builder.AddNamedSystem(
            "no_contact", ConstantVectorSource(np.zeros(3))
        ).get_output_port()
    if len(ports) == 1:
        return ports[0]
    adder = builder.AddNamedSystem("contact_force_sum", Adder(len(ports), 3))
    for i, p in enumerate(ports):
        builder.Connect(p, adder.get_input_port(i))
    return adder.get_output_port()


def apply_generalized_forces(builder: DiagramBuilder, station: Station) -> None:
    """Sum what acts on the joints besides the actuators (a person's joint torque, the world's
    joint friction) into the plant's applied generalized force input."""
    sources = list(station.generalized_forces)
    if station.config.world.has_coulomb_friction():
        sources.append(add_joint_friction(builder, station.gen3, station.config.world))
    if not sources:
        return
    port = sources[0]
    if len(sources) > 1:
        adder = builder.AddNamedSystem("generalized_force_sum", Adder(len(sources), port.size()))
        for i, source in enumerate(sources):
            builder.Connect(source, adder.get_input_port(i))
        port = adder.get_output_port()
    builder.Connect(port, station.plant.get_applied_generalized_force_input_port())


def run_ticks(cfg: ScenarioConfig) -> int:
    """Control ticks a run of ``cfg`` reads, from tick 0 to one past its duration [-]."""
    return int(np.ceil(cfg.duration / cfg.controller.period)) + 2


def measured_state(builder: DiagramBuilder, station: Station) -> OutputPort:
    """The joint state [q; v] as the arm's encoders report it (``sensing``)."""
    cfg = station.config
    return measured_signal(
        builder,
        station.plant.get_state_output_port(station.gen3.model_instance),
        name="state",
        initial=np.concatenate([station.q0, np.zeros(NUM_JOINTS)]),
        sensing=cfg.sensing,
        sensor=encoder_sensor(cfg.sensing),
        seed=cfg.seed,
        time_step=cfg.controller.period,
        ticks=run_ticks(cfg),
    )


def measured_torque(
    builder: DiagramBuilder, station: Station, applied: OutputPort, initial=None
) -> OutputPort:
    """The applied joint torque as the joint torque sensors report it (``sensing``); before
    the first sample the latency line holds ``initial`` (default: the value of ``applied`` in
    its system's default context, the command the controller starts with). With
    ``faults.lost_joint`` that joint's reading is 0 from the fault's tick
    (:func:`~hrisafe.diagrams.faults.lost_signal`)."""
    cfg = station.config
    if initial is None and cfg.sensing.latency_steps > 0:
        initial = applied.Eval(applied.get_system().CreateDefaultContext())
    measured = measured_signal(
        builder,
        applied,
        name="torque",
        initial=initial,
        sensing=cfg.sensing,
        sensor=torque_sensor(cfg.sensing),
        seed=cfg.seed,
        time_step=cfg.controller.period,
        ticks=run_ticks(cfg),
    )
    joint = cfg.faults.lost_joint
    if joint is None:
        return measured
    start = fault_tick(cfg.faults.start_time, cfg.controller.period)
    lost = builder.AddNamedSystem(
        "lost_torque_signal", lost_signal(NUM_JOINTS, joint - 1, start, cfg.controller.period)
    )
    builder.Connect(measured, lost.get_input_port())
    return lost.get_output_port()


def log_tool_position(builder: DiagramBuilder, station: Station, bus: OutputPort) -> None:
    """Log the flange position p_WE [m]: ``actual_position`` is the truth, what the plots and
    the metrics use; with sensing that changes the measured state (latency, encoders, drops)
    the bus's own position, what the controllers saw, is logged as ``measured_position``.

    The bus holds the state the loop sampled, which a logger sees at the same instant as the
    plant's state (``robot_state``). With exact sensing that is the true state, so the bus's
    position is the truth; otherwise the truth is computed from the logged ``robot_state`` after
    the run (:func:`true_flange_positions`), so nothing is added to the loop.
    """
    name = "actual_position" if exact_state(station.config.sensing) else "measured_position"
    p_WE = builder.AddNamedSystem(name, MatrixGain(selector(SAMPLE.p_WE, SAMPLE.size)))
    builder.Connect(bus, p_WE.get_input_port())
    log_signal(builder, station, name, p_WE.get_output_port())
    station.ports["robot_sample"] = bus  # not logged; its flange speed is bounded


def true_flange_positions(station: Station, states: np.ndarray) -> np.ndarray:
    """p_WE [m] (N, 3) of the arm's logged true states [q; v] (N, 14), from the station's plant."""
    plant, gen3 = station.plant, station.gen3
    context = plant.CreateDefaultContext()
    out = np.empty((len(states), 3))
    for i, x in enumerate(states):
        plant.SetPositions(context, gen3.model_instance, x[:NUM_JOINTS])
        out[i] = plant.CalcRelativeTransform(
            context, plant.world_frame(), gen3.end_effector_frame
        ).translation()
    return out


def selector(rows: slice, size: int) -> np.ndarray:
    """The 0/1 matrix that picks ``rows`` out of a vector of ``size``."""
    S = np.zeros((rows.stop - rows.start, size))
    S[np.arange(rows.stop - rows.start), np.arange(rows.start, rows.stop)] = 1.0
    return S


def make_estimator(cfg: ScenarioConfig, initial_state: np.ndarray, initial_torque=None):
    """The estimator of ``cfg``, its sample hold starting from the initial (state, torque)."""
    return ExternalWrenchEstimator(
        actuator=cfg.actuator,
        time_step=cfg.controller.period,
        initial_state=initial_state,
        initial_torque=initial_torque,
        **estimator_settings(cfg),
    )


def estimator_settings(cfg: ScenarioConfig) -> dict:
    """The estimator keyword arguments of ``cfg`` (shared by both loop paths)."""
    e = cfg.estimator
    return dict(
        gain=e.gain,
        cutoff_hz=e.cutoff_hz,
        deadband=e.deadband,
    )
