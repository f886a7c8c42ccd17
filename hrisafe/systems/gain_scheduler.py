"""The gain set the loop runs, chosen from the perceived body region (thesis 7.2).

Each tick the scheduler maps the perception's report to a gain set: the region's own set, its
protective-stop set, or the fallback set when the report is uncertain or stale. A change is
taken only once the active set has been kept ``min_interval`` s (the dwell time of the
switching certificate; 0 when arbitrary switching is certified); until then the request waits.
Its outputs are state: the loop reads the active set's whole parameter vector without a Python
call, and the log reads which set is active and its K, B and stop threshold.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from hrisafe.errors import ParameterError, require_integer, require_positive


class GainScheduler(LeafSystem):
    """Region report -> active gain set, with a smallest time between changes.

    .. pydrake_system::

        name: GainScheduler
        input_ports:
        - region
        output_ports:
        - params
        - gain_set
        - gains

    Ports:
        region (1): the perceived region index, or a negative number (uncertain or stale).
        params (p): the active set's parameter vector (a row of ``table``).
        gain_set (2): [active set index, time since the last change [s]].
        gains (3): the active set's [K [N/m], B [N s/m], stop threshold [N]] (``summary``).

    Args:
        table: (sets, p) parameter vectors, one row per gain set.
        summary: (sets, 3) [K, B, stop threshold] per set, for the log.
        region_sets: the set index of each region the report may name.
        fallback: the set used while the report is uncertain or stale (and at the start).
        min_interval: smallest time a set is kept before the next change [s].
        time_step: update period [s] (the loop's tick).
    """

    def __init__(
        self,
        table,
        summary,
        region_sets,
        fallback: int,
        *,
        min_interval: float = 0.0,
        time_step: float,
    ):
        super().__init__()
        self._table = np.array(table, dtype=float)
        self._summary = np.array(summary, dtype=float)
        if self._table.ndim != 2 or self._table.shape[0] == 0:
            raise ParameterError(f"table must be (sets, p); got shape {self._table.shape}")
        sets = self._table.shape[0]
        if self._summary.shape != (sets, 3):
            raise ParameterError(f"summary must be ({sets}, 3); got {self._summary.shape}")
        self._region_sets = np.asarray(region_sets, dtype=int)
        if np.any(self._region_sets < 0) or np.any(self._region_sets >= sets):
            raise ParameterError(f"region_sets must lie in [0, {sets}); got {region_sets!r}")
        self._fallback = require_integer("fallback", fallback, lower=0, upper=sets - 1)
        self._min_interval = float(
            require_positive("min_interval [s]", min_interval, allow_zero=True)
        )
        self._dt = float(require_positive("time_step [s]", time_step))
        self._region = self.DeclareVectorInputPort("region", 1)
        # Time since the last change starts at min_interval: the first report may switch at once.
        self._status = self.DeclareDiscreteState(BasicVector([self._fallback, self._min_interval]))
        self._params = self.DeclareDiscreteState(BasicVector(self._table[self._fallback]))
        self._gains = self.DeclareDiscreteState(BasicVector(self._summary[self._fallback]))
        self.DeclareStateOutputPort("params", self._params)
        self.DeclareStateOutputPort("gain_set", self._status)
        self.DeclareStateOutputPort("gains", self._gains)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)

    def requested(self, region: float) -> int:
        """The set a report asks for (the fallback for an uncertain or unknown region)."""
        i = int(round(region))
        if i < 0 or i >= self._region_sets.size:
            return self._fallback
        return int(self._region_sets[i])

    def _update(self, context: Context, state) -> None:
        active, since = context.get_discrete_state(self._status).get_value()
        want = self.requested(self._region.Eval(context)[0])
        since += self._dt
        if want != int(active) and since >= self._min_interval - 1e-9:
            active, since = want, 0.0
            state.set_value(self._params, self._table[want])  # the other groups keep theirs
            state.set_value(self._gains, self._summary[want])
        state.set_value(self._status, [active, since])
