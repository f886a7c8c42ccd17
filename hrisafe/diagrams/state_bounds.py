"""Physical bounds on a run's states, and the Simulator monitor that ends the run on leaving one.

A run has diverged the moment any bounded signal leaves its bound (the constants below say
where each number comes from):

* ``robot_state``: each joint within its limits + :data:`JOINT_LIMIT_MARGIN`, each joint
  speed below :data:`JOINT_SPEED_FACTOR` x its limit (both from the model file);
* ``robot_sample``: the flange speed below :data:`TOOL_SPEED_BOUND` (Kinova's 0.5 m/s x 4);
* ``admittance_position``: the commanded position within :data:`COMMAND_REACH` of the
  shoulder (Kinova's 0.902 m reach + 0.1 m); ``admittance_velocity`` below the tool's bound;
* ``joint_desired_state`` (the joint task's command): as ``robot_state``;
* ``estimated_force``: below :data:`ESTIMATE_BOUND`;
* ``human_state``: the region's displacement within the reach, its rate below the tool's bound.

Every check is a strict inequality, so a NaN or an infinite value leaves its bound too. The
bounded signals are gathered by one C++ ``Multiplexer`` when the station is built
(:func:`add_bounded_signals`), and a C++ ``VectorLogSink`` records that vector after every
step. :class:`BoundMonitor` scans what it recorded since its last scan, all steps at once, and
names the first step outside a bound (:class:`Violation`); the run is then cut back to that
step (:func:`hrisafe.diagrams.simulate.simulate_station`), so the run ends where a check after
every step would have ended it, without a Python call per step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.primitives import Multiplexer, VectorLogSink

from hrisafe.config.sections import MAX_TOOL_SPEED, SHOULDER_POINT
from hrisafe.models.gen3 import MAX_REACH, NUM_JOINTS, VELOCITY_LIMITS
from hrisafe.systems.robot_sample import SAMPLE

#: How far past a joint limit the state may go before the run counts as diverged [rad].
#: ASSUMPTION: SAP holds joint limits as stiff constraints; 0.05 rad beyond one is a blow-through.
JOINT_LIMIT_MARGIN = 0.05
#: A joint faster than this multiple of its speed limit (``VELOCITY_LIMITS``: 80 deg/s for joints
#: 1-4, 70 deg/s for 5-7, the model file's) has diverged [-]. ASSUMPTION: the limits are where
#: the Gen3's firmware faults (``joint_speed_limit_exceeded`` flags a run that needs more), not
#: what its motors can do; the simulated arm has no such fault, and the thesis's undamped
#: reproduction (``static_push_b0``) swings joint 5 at 2.0 x its limit without diverging.
JOINT_SPEED_FACTOR = 3.0
#: The fastest flange (and commanded) translation a run may show [m/s]: four times Kinova's
#: maximum Cartesian translation speed of 0.5 m/s (thesis Table 2). ASSUMPTION: the factor
#: leaves room for a collision's rebound and a person's shove; the arm itself cannot move faster.
TOOL_SPEED_BOUND = 4.0 * MAX_TOOL_SPEED
#: Beyond its reach from the shoulder the arm cannot follow a command [m]: Kinova's 0.902 m
#: (Gen3 specification, thesis Table 2) plus 0.1 m. ASSUMPTION: the margin admits an admittance
#: yielding past the workspace's edge under a push near it.
COMMAND_REACH = MAX_REACH + 0.1
#: Largest estimated contact force that is a reading, not a numerical blow-up [N].
#: ASSUMPTION: over a hundred times what the Gen3's actuators can press at the tool (~66 N along
#: the task axis, :func:`hrisafe.optimization.model.force_capacity.force_capacity`).
ESTIMATE_BOUND = 1.0e4


@dataclass(frozen=True)
class StateBound:
    """One bound on (part of) one signal.

    Attributes:
        signal: the station's port name (``Station.ports``).
        rows: the rows of the signal it bounds.
        what: the quantity in words, e.g. ``"joint speed"``.
        unit: its unit.
        norm: True: the Euclidean norm of the rows about ``centre`` is below ``upper`` (one
            number); False: each row lies strictly between ``lower`` and ``upper``.
        lower, upper: the bounds (per row, or ``upper`` alone for a norm).
        centre: the point a norm is measured from.
        source: where the bound comes from.
        labels: per-row names (entry bounds), e.g. ``joint_1``.
    """

    signal: str
    rows: slice
    what: str
    unit: str
    norm: bool
    upper: np.ndarray
    lower: np.ndarray | None = None
    centre: np.ndarray | None = None
    source: str = ""
    labels: tuple[str, ...] = ()

    @property
    def size(self) -> int:
        return self.rows.stop - self.rows.start

    def describe(self) -> str:
        """The bound in words, e.g. ``"|x - shoulder| < 1.002 m"``."""
        if self.norm:
            about = "" if self.centre is None or not np.any(self.centre) else " from the shoulder"
            return f"below {float(self.upper):.4g} {self.unit}{about} ({self.source})"
        return f"within its bound ({self.source})"


@dataclass(frozen=True)
class Violation:
    """The first bound a run left: which signal, which quantity, its value and bound, when."""

    time_s: float
    signal: str
    what: str
    value: float
    bound: float
    unit: str
    source: str
    label: str = ""

    def sentence(self) -> str:
        """``"the commanded position (admittance_position) is 3.2e+05 m from the shoulder ..."``"""
        who = f"{self.what}" + (f" of {self.label}" if self.label else "")
        value = "NaN" if np.isnan(self.value) else f"{self.value:.4g}"
        return (
            f"{who} ({self.signal}) reached {value} {self.unit} at t = {self.time_s:.3f} s, "
            f"beyond its bound {self.bound:.4g} {self.unit} ({self.source})"
        )

    def to_dict(self) -> dict:
        return {
            "time_s": self.time_s,
            "signal": self.signal,
            "what": self.what + (f" of {self.label}" if self.label else ""),
            "value": None if not np.isfinite(self.value) else self.value,
            "bound": self.bound,
            "unit": self.unit,
            "source": self.source,
        }


def _joint_bounds(signal: str, lower_q, upper_q, command: bool) -> list[StateBound]:
    who = "commanded " if command else ""
    labels = tuple(f"joint_{i + 1}" for i in range(NUM_JOINTS))
    speed = JOINT_SPEED_FACTOR * VELOCITY_LIMITS
    return [
        StateBound(
            signal,
            slice(0, NUM_JOINTS),
            f"{who}joint position",
            "rad",
            False,
            np.asarray(upper_q) + JOINT_LIMIT_MARGIN,
            np.asarray(lower_q) - JOINT_LIMIT_MARGIN,
            source=f"the model's joint limits + {JOINT_LIMIT_MARGIN} rad",
            labels=labels,
        ),
        StateBound(
            signal,
            slice(NUM_JOINTS, 2 * NUM_JOINTS),
            f"{who}joint speed",
            "rad/s",
            False,
            speed,
            -speed,
            source=f"{JOINT_SPEED_FACTOR:g} x the model file's joint speed limits",
            labels=labels,
        ),
    ]


def _norm(signal, rows, what, unit, bound, source, centre=None) -> StateBound:
    return StateBound(
        signal,
        rows,
        what,
        unit,
        True,
        np.asarray(float(bound)),
        centre=None if centre is None else np.asarray(centre, dtype=float),
        source=source,
    )


def station_bounds(station) -> list[StateBound]:
    """The bounds of the station's signals (module docstring); only the signals it has."""
    plant, gen3 = station.plant, station.gen3
    lower = plant.GetPositionsFromArray(gen3.model_instance, plant.GetPositionLowerLimits())
    upper = plant.GetPositionsFromArray(gen3.model_instance, plant.GetPositionUpperLimits())
    ports = station.ports
    tool = f"4 x Kinova's {MAX_TOOL_SPEED} m/s maximum Cartesian speed"
    bounds = []
    if "robot_state" in ports:
        bounds += _joint_bounds("robot_state", lower, upper, command=False)
    if "joint_desired_state" in ports:
        bounds += _joint_bounds("joint_desired_state", lower, upper, command=True)
    if "robot_sample" in ports:
        v_WE = slice(SAMPLE.V_WE.start + 3, SAMPLE.V_WE.stop)
        bounds.append(_norm("robot_sample", v_WE, "tool speed", "m/s", TOOL_SPEED_BOUND, tool))
    if "admittance_position" in ports:
        bounds.append(
            _norm(
                "admittance_position",
                slice(0, 3),
                "commanded position's distance from the shoulder",
                "m",
                COMMAND_REACH,
                f"Kinova's {MAX_REACH} m reach + 0.1 m",
                centre=SHOULDER_POINT,
            )
        )
    if "admittance_velocity" in ports:
        bounds.append(
            _norm(
                "admittance_velocity", slice(0, 3), "commanded speed", "m/s", TOOL_SPEED_BOUND, tool
            )
        )
    if "estimated_force" in ports:
        bounds.append(
            _norm(
                "estimated_force",
                slice(0, 3),
                "estimated contact force",
                "N",
                ESTIMATE_BOUND,
                "ASSUMPTION: 150 x the arm's force capacity",
            )
        )
    if "human_state" in ports:
        bounds.append(
            StateBound(
                "human_state",
                slice(0, 2),
                "body region's state",
                "m or m/s",
                False,
                np.array([MAX_REACH, TOOL_SPEED_BOUND]),
                -np.array([MAX_REACH, TOOL_SPEED_BOUND]),
                source=f"Kinova's {MAX_REACH} m reach; {tool}",
                labels=("its displacement [m]", "its rate [m/s]"),
            )
        )
    return bounds


@dataclass(frozen=True)
class BoundedSignals:
    """The bounds, the one port that gathers their signals and the sink that records that port
    after every step (:func:`add_bounded_signals`)."""

    bounds: tuple[StateBound, ...]
    system: Multiplexer
    offsets: dict  # signal -> first row in the gathered vector
    sink: VectorLogSink  # the gathered vector at the end of every step (and at initialisation)


def add_bounded_signals(builder, station) -> BoundedSignals | None:
    """Gather every bounded signal of the open station into one ``Multiplexer`` and record it
    after every step in one ``VectorLogSink`` (both C++)."""
    bounds = station_bounds(station)
    signals = list(dict.fromkeys(b.signal for b in bounds))
    if not signals:
        return None
    ports = [station.ports[name] for name in signals]
    mux = builder.AddNamedSystem("bounded_signals", Multiplexer([p.size() for p in ports]))
    offsets, start = {}, 0
    for i, (name, port) in enumerate(zip(signals, ports, strict=True)):
        builder.Connect(port, mux.get_input_port(i))
        offsets[name] = start
        start += port.size()
    sink = builder.AddNamedSystem("bounded_log", VectorLogSink(start, publish_period=0.0))
    builder.Connect(mux.get_output_port(0), sink.get_input_port())
    return BoundedSignals(tuple(bounds), mux, offsets, sink)


class BoundMonitor:
    """Finds the first recorded step outside a bound (:meth:`scan`).

    Args:
        bounded: the station's :class:`BoundedSignals`.
        root_context: the simulator's (root) context.

    Attributes:
        violation: the first :class:`Violation` found, or None.
    """

    def __init__(self, bounded: BoundedSignals, root_context):
        self._bounded = bounded
        self._root = root_context
        entries = [b for b in bounded.bounds if not b.norm]
        norms = [b for b in bounded.bounds if b.norm]
        off = bounded.offsets
        self._entry_rows = np.concatenate(
            [np.arange(b.rows.start, b.rows.stop) + off[b.signal] for b in entries] or [[]]
        ).astype(int)
        self._entry_lower = np.concatenate([b.lower for b in entries] or [[]])
        self._entry_upper = np.concatenate([b.upper for b in entries] or [[]])
        self._norms = [
            (
                np.arange(b.rows.start, b.rows.stop) + off[b.signal],
                np.zeros(b.size) if b.centre is None else b.centre,
                float(b.upper) ** 2,
            )
            for b in norms
        ]
        self.violation: Violation | None = None

    def scan(self) -> Violation | None:
        """The first bound left in the steps recorded since the last scan (which are then
        dropped from the sink), or None; once found, it is kept as :attr:`violation` and
        returned by every later scan."""
        if self.violation is not None:
            return self.violation
        log = self._bounded.sink.FindMutableLog(self._root)
        if log.num_samples() == 0:
            return None
        v, times = log.data().T, log.sample_times()
        log.Clear()
        bad = np.flatnonzero(~self._inside(v))
        if bad.size:
            self.violation = self.find(v[bad[0]], float(times[bad[0]]))
        return self.violation

    def check(self, v: np.ndarray, time_s: float = 0.0) -> Violation | None:
        """The first bound the gathered vector ``v`` breaks at ``time_s`` [s], or None."""
        v = np.asarray(v, dtype=float)
        return None if self._inside(v[None, :])[0] else self.find(v, time_s)

    def _inside(self, v: np.ndarray) -> np.ndarray:
        """Per row of ``v`` (one gathered vector a row): inside every bound."""
        x = v[:, self._entry_rows]
        inside = np.all((x > self._entry_lower) & (x < self._entry_upper), axis=1)
        with np.errstate(over="ignore", invalid="ignore"):
            for rows, centre, r2 in self._norms:
                d = v[:, rows] - centre
                inside &= np.einsum("ij,ij->i", d, d) < r2
        return inside

    def find(self, v: np.ndarray, time_s: float) -> Violation:
        """The first bound the gathered vector ``v`` breaks (bounds in their listed order)."""
        for b in self._bounded.bounds:
            rows = np.arange(b.rows.start, b.rows.stop) + self._bounded.offsets[b.signal]
            x = v[rows]
            if b.norm:
                centre = np.zeros(b.size) if b.centre is None else b.centre
                with np.errstate(over="ignore", invalid="ignore"):
                    value = float(np.linalg.norm(x - centre))
                if not value < float(b.upper):
                    return Violation(
                        time_s, b.signal, b.what, value, float(b.upper), b.unit, b.source
                    )
                continue
            bad = np.flatnonzero(~((x > b.lower) & (x < b.upper)))
            if bad.size:
                i = int(bad[0])
                bound = float(b.upper[i] if not x[i] < b.upper[i] else b.lower[i])
                label = b.labels[i] if b.labels else f"[{i}]"
                return Violation(
                    time_s, b.signal, b.what, float(x[i]), bound, b.unit, b.source, label
                )
        raise AssertionError("find() called without a violated bound")  # pragma: no cover
