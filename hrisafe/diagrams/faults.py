"""The injected faults of a scenario's ``faults`` section, and the world's late commands, as C++
systems on the loop's signals.

Each fault begins on the control tick ``k0`` = :func:`fault_tick` (the first tick at or after
``faults.start_time``; tick k is at t = k dt) and is a ``SymbolicVectorSystem`` whose law reads
the time, so nothing runs in Python on the 1 kHz loop. Its thresholds sit half a tick from the
tick times, so a tick's rounding never moves a fault by a tick:

* :func:`estimate_fault`: the estimated force (3) [N] the filter and the stop read, ``zero``
  from tick k0, or ``frozen`` at its value on tick k0 (a state that follows the input up to
  k0 and is then kept). The compiled loop applies the same law inside its kernel
  (:mod:`hrisafe.systems.kernel_laws`, ``FAULT_PARAMS``).
* :func:`lost_signal`: one entry of a measured signal (a joint's torque) reads 0 from k0.
* :func:`missed_cycles_hold`: the torque (7) [N m] the arm gets is the one of tick k0 - 1 on
  ticks k0 .. k0 + n - 1 (the commands of those ticks never reach it), then the command again.
* :func:`late_commands`: ``world.command_jitter``, each tick's command arriving d_k late.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.symbolic import MakeVectorVariable, Variable, if_then_else, logical_and
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import Multiplexer, SymbolicVectorSystem, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.errors import ParameterError, require_integer, require_positive

#: Stream of the late commands' draws (beside the sensors' streams, hrisafe.systems.joint_sensors).
JITTER_STREAM = 3


def fault_tick(start_time: float, time_step: float) -> int:
    """The first control tick at or after ``start_time`` [s] (ticks at k ``time_step``)."""
    start = float(require_positive("faults.start_time [s]", start_time, allow_zero=True))
    dt = float(require_positive("time_step [s]", time_step))
    return max(0, math.ceil(start / dt - 1e-9))


def estimate_fault(mode: str, start_tick: int, time_step: float) -> SymbolicVectorSystem:
    """The force estimate (3) [N] under fault ``mode`` (``zero`` or ``frozen``) from tick
    ``start_tick``; input and output the force."""
    require_integer("start_tick", start_tick, lower=0)
    t = Variable("t")
    u = MakeVectorVariable(3, "force")
    if mode == "zero":
        on = t >= (start_tick - 0.5) * time_step
        return SymbolicVectorSystem(
            time=t, input=u, output=[if_then_else(on, 0.0, u[i]) for i in range(3)]
        )
    if mode != "frozen":
        raise ParameterError(
            f"faults.estimate must be zero or frozen here; got {mode!r}", key="faults.estimate"
        )
    held = MakeVectorVariable(3, "held")
    following = t < (start_tick + 0.5) * time_step  # up to and with tick k0: the input
    law = [if_then_else(following, u[i], held[i]) for i in range(3)]
    return SymbolicVectorSystem(
        time=t, state=held, input=u, dynamics=law, output=law, time_period=time_step
    )


def lost_signal(size: int, entry: int, start_tick: int, time_step: float) -> SymbolicVectorSystem:
    """The signal (``size``) with entry ``entry`` (0-based) reading 0 from tick ``start_tick``."""
    require_integer("entry", entry, lower=0, upper=size - 1)
    t = Variable("t")
    u = MakeVectorVariable(size, "signal")
    on = t >= (start_tick - 0.5) * time_step
    out = [if_then_else(on, 0.0, u[i]) if i == entry else u[i] + 0.0 for i in range(size)]
    return SymbolicVectorSystem(time=t, input=u, output=out)


def missed_cycles_hold(
    count: int, start_tick: int, time_step: float, initial: np.ndarray
) -> SymbolicVectorSystem:
    """The torque the arm gets when ``count`` cycles from ``start_tick`` are missed: the
    command outside the burst, the last command received (that of tick ``start_tick`` - 1, or
    ``initial`` when the burst starts on tick 0) inside it.

    State: the last command received, and whether one was (a ``SymbolicVectorSystem``'s state
    starts at 0; before the first, ``initial`` stands in).
    """
    require_integer("faults.missed_cycles", count, lower=1)
    x0 = np.asarray(initial, dtype=float)
    n = x0.size
    t = Variable("t")
    u = MakeVectorVariable(n, "command")
    state = MakeVectorVariable(n + 1, "last")  # [last command; received (0/1)]
    missed = logical_and(
        t >= (start_tick - 0.5) * time_step, t < (start_tick + count - 0.5) * time_step
    )
    held = [if_then_else(state[n] > 0.5, state[i], x0[i]) for i in range(n)]
    output = [if_then_else(missed, held[i], u[i]) for i in range(n)]
    dynamics = [if_then_else(missed, state[i], u[i]) for i in range(n)]
    dynamics.append(if_then_else(missed, state[n], 1.0))
    return SymbolicVectorSystem(
        time=t, state=state, input=u, dynamics=dynamics, output=output, time_period=time_step
    )


def late_fractions(jitter: float, time_step: float, duration: float, seed: int) -> np.ndarray:
    """a_k = d_k / ``time_step`` for ticks 0 .. ceil(duration / time_step): the share of tick k
    for which the arm still applies the previous command, d_k uniform in [0, ``jitter``] [s],
    drawn from (``seed``, :data:`JITTER_STREAM`) alone, so a run's draws do not depend on what
    ran before it."""
    ticks = math.ceil(float(duration) / float(time_step) - 1e-9) + 1
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), JITTER_STREAM]))
    return rng.random(ticks) * (float(jitter) / float(time_step))


def late_commands(
    builder: DiagramBuilder,
    command: OutputPort,
    fractions: np.ndarray,
    time_step: float,
    initial: np.ndarray,
) -> OutputPort:
    """The torque (n) [N m] the arm applies when tick k's command arrives a_k ``time_step``
    late (``fractions``, :func:`late_fractions`): the plant, stepped once per tick with its
    actuation held over the step, gets the step's mean torque (1 - a_k) u_k + a_k u_(k-1)
    (u_(-1) = ``initial``), exact for the impulse the step delivers.

    The fractions are a zero-order-hold trajectory whose breaks sit half a tick from the tick
    times (module docstring); past its end the last fraction holds.
    """
    x0 = np.asarray(initial, dtype=float)
    n = x0.size
    a = np.asarray(fractions, dtype=float)
    breaks = (np.arange(a.size + 1) - 0.5) * time_step
    source = builder.AddNamedSystem(
        "command_lateness",
        TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, np.append(a, a[-1])[None, :])),
    )
    mux = builder.AddNamedSystem("command_and_lateness", Multiplexer([n, 1]))
    builder.Connect(command, mux.get_input_port(0))
    builder.Connect(source.get_output_port(), mux.get_input_port(1))
    u = MakeVectorVariable(n + 1, "command_and_lateness")
    state = MakeVectorVariable(n + 1, "previous")  # [previous command; received (0/1)]
    previous = [if_then_else(state[n] > 0.5, state[i], x0[i]) for i in range(n)]
    output = [(1.0 - u[n]) * u[i] + u[n] * previous[i] for i in range(n)]
    dynamics = [u[i] + 0.0 for i in range(n)] + [1.0 + 0.0 * u[n]]
    late = builder.AddNamedSystem(
        "late_commands",
        SymbolicVectorSystem(
            state=state, input=u, dynamics=dynamics, output=output, time_period=time_step
        ),
    )
    builder.Connect(mux.get_output_port(), late.get_input_port())
    return late.get_output_port()
