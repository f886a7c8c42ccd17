"""The design's stability margins against the coupled loop's own stable interval of K (found by
a different search, loop_stability's scan), and the margins' record."""

import math

import pytest

from hrisafe.optimization.model import loop_stability as ls
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.optimization.model import stability_margins as smg
from hrisafe.optimization.model import stiffness_boundary as sb


def test_the_stiffness_margin_is_the_distance_to_the_loops_edge():
    # B 25 N s/m against the neck: along the motion axis an unstable band of K opens at
    # ~1e4 N/m (the filter's mode meets the PD's contact mode). At 0.6 of the band's start,
    # doubling K crosses it, and the edge factor is the start over K (the scan's top of the
    # first stable interval).
    probe = rm.LoopParams(damping=25.0, stiffness=100.0)
    axes = sb.loop_axes(probe, (0,))
    top = min(ls.stiffness_interval(b, probe.mass, probe.damping).high for b in axes)  # [N/m]
    loop = probe.replace(stiffness=0.6 * top)
    margins = smg.stability_margins(loop, (0,))
    k = margins["stiffness_x2"]
    assert k["factor"] == 2.0 and not k["stable"]
    # Both searches bisect to ~1-2 %: the edges agree within their resolutions.
    assert k["edge_factor"] == pytest.approx(1.0 / 0.6, rel=0.04)
    assert set(margins) == {"stiffness_x2", "damping_x0.5", "mass_x0.5", "period_0.002s"}


def _robust_at(loop, latencies) -> bool:
    axes = sb.loop_axes(loop, latencies)
    return all(ls.robustly_stable(b, loop.mass, loop.damping, loop.stiffness) for b in axes)


def test_the_period_margin_is_the_loop_rebuilt_at_the_longer_period():
    # zeta 0.7 at K 2e4 N/m, the loop rebuilt at 2 ms (estimator step, delays in samples) and at
    # the reported edge on either side of it, each checked directly.
    K, M = 2e4, 2.0
    loop = rm.LoopParams(stiffness=K, damping=1.4 * math.sqrt(K * M), mass=M)
    period = smg.stability_margins(loop, (0, 1))["period_0.002s"]
    assert period["factor"] == pytest.approx(2.0)
    assert period["stable"] == _robust_at(loop.replace(dt=0.002), (0, 1))
    edge = period["edge_factor"]
    assert edge is not None and 1.0 < edge
    assert _robust_at(loop.replace(dt=1e-3 * edge / 1.03), (0, 1))
    assert not _robust_at(loop.replace(dt=1e-3 * edge), (0, 1))
    # The period is searched no further than the estimator's step allows (g dt <= 1).
    assert period["searched_to"] == pytest.approx(min(0.01, 1.0 / loop.estimator_gain) / 1e-3)
