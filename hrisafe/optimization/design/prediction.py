"""What a gain design predicts, in the terms its Drake confirmation measures.

The reduced model (:mod:`hrisafe.optimization.model.reduced_model`) of a design along its motion
axis
with its body region (:func:`hrisafe.optimization.certificates.design_loop`): its free-motion
run measured like the Drake run (:func:`prediction`), the 2 % settling time after the motion
(:func:`settling_after`, applied to both) and the time of the reduced clamping run's latched
stop (:func:`predicted_stop_time`, which sets how long the shortened clamping run lasts).

Settling time [s]: after the end of the motion, the time until the position stays within
:data:`SETTLE_FRACTION` (2 %) of the end-of-motion transient around its final value (at least
:data:`SETTLE_FLOOR`), for :data:`metrics.SETTLING_HOLD`.
"""

from __future__ import annotations

import math

import numpy as np

from hrisafe import metrics
from hrisafe.optimization.certificates import design_loop
from hrisafe.optimization.model import reduced_model as rm

#: Simulated time after the end of the motion [s], of the prediction and of the Drake
#: ``move_to_position`` run alike. ASSUMPTION: enough for the 2 % settling plus its 0.5 s hold
#: (the reduced model settles in ~0.15 s, Drake in ~0.4 s for the default design); a Drake run
#: that has not settled is re-run at the scenario's full duration.
MOVE_TAIL = 1.5
#: Settling band: a fraction of the end-of-motion transient [-], with a floor [m].
SETTLE_FRACTION = 0.02
SETTLE_FLOOR = 1e-6
#: Stated tolerance of the settling prediction: Drake settles within [1, SETTLING_FACTOR] x the
#: reduced model's time [-]. Measured on the thesis's question: 0.371 s in Drake against
#: 0.104 s predicted (K 3955, B 124.5; ratio 3.6) and 0.514 s against 0.154 s (K 2.13e6,
#: B 2887; 3.3; along the motion axis alone 0.472 s, 3.1). Why: the axis model's arm lets its
#: ramp lag b v / Kp go through the PD's mode ((Kd + b) / (2 Lambda) = 56 1/s); the 7-joint
#: arm's lag sits in its joints' damped self-motion, which first grows (0.32 to 0.34 mm over
#: the 50-100 ms after the motion ends) and only then decays. A one-axis mass cannot hold it.
SETTLING_FACTOR = 4.0


def settling_after(t, x, t_end) -> float | None:
    """2 % settling time after ``t_end`` [s] (module docstring), or None."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    i = int(np.searchsorted(t, t_end))
    if i >= t.size - 1:
        return None
    final = x[-1]
    amplitude = float(metrics.norms(np.atleast_1d(x[i] - final)).max())
    band = max(SETTLE_FRACTION * amplitude, SETTLE_FLOOR)
    ts = metrics.settling_time(t[i:], x[i:], final, band=band)
    return None if ts is None else float(ts - t_end)


def prediction(design, tail: float = MOVE_TAIL) -> dict:
    """What ``design`` (a :class:`~hrisafe.optimization.design.design_spec.GainDesign`) predicts,
    in the confirmation's terms.

    Keys: ``steady_error_m`` (the design's objective, worst error over the task),
    ``goal_error_m``, ``peak_contact_force_N`` (max of the two simulated peaks below),
    ``peak_force_clamping_N``, ``peak_force_collision_N``, ``settling_time_s`` (the reduced
    model's 2 % settling after the motion, the metric applied to Drake),
    ``settling_time_upper_s`` (:data:`SETTLING_FACTOR` times it, the stated upper bound),
    ``settling_time_slowest_mode_s`` (the design's), ``stop_threshold_N`` and ``reduced_model``:
    the reduced model's own free-motion simulation with F_d against the motion, measured like
    the Drake run (``steady_error_m``, ``goal_error_m``, ``settling_time_s``).
    """
    loop = design_loop(design, disturbance=-abs(design.disturbance)).replace(stop_threshold=None)
    t_move = loop.path_length / loop.speed  # [s]
    n = int(math.ceil((t_move + tail) / loop.dt))
    traj = rm.simulate(loop, "free", num_steps=n)
    s_ref = np.clip(loop.speed * traj.time, 0.0, loop.path_length)
    err = np.abs(s_ref - traj.column("x"))
    settle = settling_after(traj.time, traj.column("x"), t_move)
    return {
        "steady_error_m": float(design.steady_error),
        "goal_error_m": float(design.goal_error),
        "peak_contact_force_N": float(max(design.peak_force_clamping, design.peak_force_collision)),
        "peak_force_clamping_N": float(design.peak_force_clamping),
        "peak_force_collision_N": float(design.peak_force_collision),
        "settling_time_s": settle,
        "settling_time_upper_s": None if settle is None else SETTLING_FACTOR * settle,
        "settling_time_slowest_mode_s": float(design.settling_time),
        "stop_threshold_N": design.stop_threshold,
        "reduced_model": {
            "steady_error_m": float(err.max()),
            "goal_error_m": float(err[-1]),
            "settling_time_s": settle,
        },
    }


def predicted_stop_time(design, clamp_position: float) -> float | None:
    """Time from the start of the motion to the latched stop in the reduced clamping run [s]."""
    if not design.rely_on_stop or design.stop_threshold is None:
        return None
    traj = rm.simulate(design_loop(design), "clamping", clamp_position)
    stop = np.flatnonzero(traj.column("stop") > 0.5)
    return float(traj.time[stop[0]]) if stop.size else None
