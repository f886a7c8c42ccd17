"""A simulated camera and classifier naming the body region nearest the tool (thesis 7.2).

The thesis proposes recognising the body part near the tool with a camera; this system stands
for it with the imperfections that matter to a gain schedule: frames at a fixed rate, a latency
from exposure to report, frames naming a wrong region, lost frames. Its report is certain when
the last ``vote_frames`` frames agree, and it says "uncertain" (-1) otherwise, or when no frame
has arrived for ``stale_timeout`` (the schedule then uses its fallback gains). Random draws come
from a generator seeded by (seed, frame number), so a run is the same however it is stepped.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from hrisafe.errors import ParameterError, require_in_range, require_integer, require_positive

#: The report when the classifier is not certain or its frames are stale.
UNCERTAIN = -1
#: Time of the last frame before any has arrived [s] (finite: states stay finite).
NEVER = -1e9


class RegionPerception(LeafSystem):
    """Frames naming the region nearest the tool, and the report a schedule acts on.

    .. pydrake_system::

        name: RegionPerception
        output_ports:
        - region
        - frame_region
        - true_region

    Ports:
        region (1): the certain report, an index into the schedule's regions, or -1
            (uncertain or stale) [-].
        frame_region (1): the last frame's label (-1 before the first frame) [-].
        true_region (1): the region nearest the tool now (the world's truth) [-].

    Args:
        starts: times [s] from which ``labels[i]`` is the nearest region (increasing; the
            first applies before it too).
        labels: region index per start, in [0, num_regions).
        num_regions: regions the classifier may name.
        frame_period: time between frames [s] (a multiple of the loop's tick).
        latency: exposure to report [s].
        misclassification_rate: probability that a frame names another region (uniformly).
        drop_rate: probability that a frame is lost.
        vote_frames: agreeing frames for a certain report.
        stale_timeout: no frame for longer than this [s]: the report is stale (None: never).
        seed: seed of the draws.
    """

    def __init__(
        self,
        starts,
        labels,
        num_regions: int,
        *,
        frame_period: float,
        latency: float = 0.0,
        misclassification_rate: float = 0.0,
        drop_rate: float = 0.0,
        vote_frames: int = 1,
        stale_timeout: float | None = None,
        seed: int = 0,
    ):
        super().__init__()
        self._starts = np.asarray(starts, dtype=float)
        self._labels = np.asarray(labels, dtype=int)
        if self._starts.ndim != 1 or self._starts.size == 0:
            raise ParameterError(f"starts must be a non-empty list of times; got {starts!r}")
        if self._labels.shape != self._starts.shape:
            raise ParameterError(
                f"labels must give one region per start ({self._starts.size}); got {labels!r}"
            )
        if np.any(np.diff(self._starts) <= 0.0):
            raise ParameterError(f"starts must increase; got {starts!r}")
        self._n = require_integer("num_regions", num_regions, lower=1)
        if np.any(self._labels < 0) or np.any(self._labels >= self._n):
            raise ParameterError(f"labels must lie in [0, {self._n}); got {labels!r}")
        self._period = float(require_positive("frame_period [s]", frame_period))
        self._latency = float(require_positive("latency [s]", latency, allow_zero=True))
        self._p_wrong = float(
            require_in_range("misclassification_rate", misclassification_rate, lower=0.0, upper=1.0)
        )
        self._p_drop = float(require_in_range("drop_rate", drop_rate, lower=0.0, upper=1.0))
        self._votes = require_integer("vote_frames", vote_frames, lower=1)
        self._stale = np.inf
        if stale_timeout is not None:
            self._stale = float(require_positive("stale_timeout [s]", stale_timeout))
        self._seed = require_integer("seed", seed, lower=0)
        # State: [report, last frame time, history of the last vote_frames labels].
        x0 = np.concatenate([[UNCERTAIN, NEVER], np.full(self._votes, UNCERTAIN)])
        self._state = self.DeclareDiscreteState(BasicVector(x0))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._frame)
        self.DeclareVectorOutputPort(
            "region", 1, self._report, prerequisites_of_calc={self.xd_ticket()}
        )
        self.DeclareVectorOutputPort(
            "frame_region", 1, self._last_frame, prerequisites_of_calc={self.xd_ticket()}
        )
        self.DeclareVectorOutputPort(
            "true_region", 1, self._truth_now, prerequisites_of_calc={self.time_ticket()}
        )

    def truth(self, t: float) -> int:
        """The region nearest the tool at time ``t`` [s]."""
        i = int(np.searchsorted(self._starts, t, side="right")) - 1
        return int(self._labels[max(i, 0)])

    def frame_label(self, k: int, t: float) -> int | None:
        """What frame ``k`` (at time ``t``) reports: a label, or None (lost or not exposed)."""
        exposure = t - self._latency
        if exposure < 0.0:
            return None
        draw = np.random.default_rng([self._seed, k]).random(3)
        if draw[0] < self._p_drop:
            return None
        label = self.truth(exposure)
        if self._n > 1 and draw[1] < self._p_wrong:
            others = [i for i in range(self._n) if i != label]
            label = others[min(int(draw[2] * len(others)), len(others) - 1)]
        return label

    def _frame(self, context: Context, discrete_state) -> None:
        t = context.get_time()
        x = context.get_discrete_state(self._state).get_value().copy()
        label = self.frame_label(int(round(t / self._period)), t)
        if label is not None:
            x[2:] = np.concatenate([x[3:], [label]])
            x[1] = t
        history = x[2:]
        certain = history[0] != UNCERTAIN and np.all(history == history[0])
        fresh = t - x[1] <= self._stale
        x[0] = history[0] if certain and fresh else UNCERTAIN
        discrete_state.set_value(self._state, x)

    def _report(self, context: Context, output) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._state).GetAtIndex(0))

    def _last_frame(self, context: Context, output) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._state).get_value()[-1])

    def _truth_now(self, context: Context, output) -> None:
        output.SetAtIndex(0, float(self.truth(context.get_time())))
