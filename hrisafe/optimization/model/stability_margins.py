"""A design's margins to the coupled loop's stability edges: K x2, B x0.5, M x0.5 and a 2 ms period.

:func:`stability_margins` checks the coupled loop of
:mod:`hrisafe.optimization.model.loop_stability` (the filter, the delayed PD on the arm, the
observer, the person's stiffness range, over the uncertainty bands of the design's own
constraint along the motion axis) with one parameter changed at a time: the stiffness K [N/m]
doubled, the damping B [N s/m] or the virtual mass M [kg] halved, or the controller's period
set to :data:`~hrisafe.optimization.model.stiffness_boundary.LONG_PERIOD` (the factors are
the design constraint's, :data:`~hrisafe.optimization.model.stiffness_boundary.MARGIN_FACTORS`:
a design is made to hold them, and this measures how far it is from each edge). For each it
reports whether the loop stays robustly stable there
and the factor on that parameter, in the same direction, at which it first stops being so
(scanned, then bisected in log factor to :data:`FACTOR_RESOLUTION`; None when it stays stable
up to the searched limit). ``optimize`` writes the result into design.json
(``stability_margins``), its summary and the report print it.
"""

from __future__ import annotations

import math

import numpy as np

from hrisafe.config import MAX_CONTROL_PERIOD
from hrisafe.optimization.model import stiffness_boundary as sb
from hrisafe.optimization.model.loop_stability import robustly_stable
from hrisafe.optimization.model.reduced_model import LoopParams
from hrisafe.optimization.model.stiffness_boundary import LONG_PERIOD, MARGIN_FACTORS

#: How far each factor is searched for the edge: K up 100 times, B and M down 100 times (the
#: period: up to :data:`~hrisafe.config.MAX_CONTROL_PERIOD` or the estimator's step).
SEARCH_SPAN = 100.0
#: Relative resolution of the bisected edge factor [-].
FACTOR_RESOLUTION = 0.02
#: Points per decade of the factor's scan before bisection.
SCAN_PER_DECADE = 6


def _stable(loop: LoopParams, latencies: tuple[int, ...]) -> bool:
    """Robustly stable over the design constraint's bands (the motion axis)."""
    axes = sb.loop_axes(loop, latencies)
    return all(robustly_stable(b, loop.mass, loop.damping, loop.stiffness) for b in axes)


def _changed(loop: LoopParams, parameter: str, factor: float) -> LoopParams:
    name = "dt" if parameter == "period" else parameter
    return loop.replace(**{name: getattr(loop, name) * factor})


def _edge(loop, latencies, parameter: str, limit: float) -> float | None:
    """The factor (from 1 towards ``limit``) at which the loop first loses robust stability:
    the first unstable point of a log grid (:data:`SCAN_PER_DECADE`), bisected in log factor
    against the last stable one; None when every grid point is stable (an unstable band
    narrower than the grid's step can fall between two points); 1 when it is not stable at
    the design's own value."""
    if not _stable(loop, latencies):
        return 1.0
    num = max(2, int(math.ceil(SCAN_PER_DECADE * abs(math.log10(limit)))) + 1)
    good = 1.0
    for factor in np.geomspace(1.0, limit, num)[1:]:
        if not _stable(_changed(loop, parameter, float(factor)), latencies):
            bad = float(factor)
            break
        good = float(factor)
    else:
        return None
    while abs(math.log(bad / good)) > math.log1p(FACTOR_RESOLUTION):
        mid = math.sqrt(good * bad)
        if _stable(_changed(loop, parameter, mid), latencies):
            good = mid
        else:
            bad = mid
    return bad


def stability_margins(loop: LoopParams, latencies: tuple[int, ...] = (0, 1, 2)) -> dict:
    """The margins of ``loop``'s gains (module docstring), as design.json records them.

    Args:
        loop: the design's reduced loop (its M, B, K, period ``dt``, arm, PD and body region).
        latencies: the extra measurement latencies [samples] the design holds over.

    Returns:
        ``{name: {"parameter", "factor", "stable", "edge_factor", "searched_to"}}`` for
        ``stiffness_x2``, ``damping_x0.5``, ``mass_x0.5`` and ``period_<LONG_PERIOD>s``:
        ``stable`` at ``factor``, and the edge factor (None: none up to ``searched_to``); the
        period's entry also ``pd_holds``: whether the PD alone holds the longer period
        (:func:`~hrisafe.optimization.model.stiffness_boundary.pd_holds`; if not, no gains do).
    """
    latencies = tuple(int(v) for v in latencies)
    cases = [(p, f, SEARCH_SPAN if f > 1.0 else 1.0 / SEARCH_SPAN) for p, f in MARGIN_FACTORS]
    # The period is searched up to the longest the config accepts and the reduced loop's
    # estimator step (g dt <= 1) allows.
    longest = min(MAX_CONTROL_PERIOD, 1.0 / loop.estimator_gain)  # [s]
    cases.append(("period", LONG_PERIOD / loop.dt, longest / loop.dt))
    out = {}
    for parameter, factor, limit in cases:
        name = f"period_{LONG_PERIOD:g}s" if parameter == "period" else f"{parameter}_x{factor:g}"
        changed = _changed(loop, parameter, factor)
        out[name] = {
            "parameter": parameter,
            "factor": float(factor),
            "stable": _stable(changed, latencies),
            "edge_factor": _edge(loop, latencies, parameter, limit),
            "searched_to": float(limit),
        }
        if parameter == "period":
            out[name]["pd_holds"] = sb.pd_holds(sb.loop_axes(changed, latencies), loop.mass)
    return out
