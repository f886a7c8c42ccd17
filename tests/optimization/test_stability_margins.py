"""The design's stability margins against the coupled loop's own stable interval of K (found by
a different search, loop_stability's scan), and the margins' record."""

import math

import pytest

from hrisafe.optimization.certificates import design_loop
from hrisafe.optimization.design import design_problem as dp
from hrisafe.optimization.design import gain_design as gd
from hrisafe.optimization.design import record
from hrisafe.optimization.design.design_spec import DesignSpec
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


def _robust_everywhere(axes, M, B, K) -> bool:
    return all(ls.robustly_stable(b, M, B, K) for b in axes)


def test_a_design_holds_its_margins_where_the_unconstrained_one_sat_on_an_edge():
    # ISO/TS 15066's hand at its own 140 N: unconstrained, the gains went stiff to the K x2
    # edge (x1.05). Made to hold the margins, each changed gain set is robustly stable on the
    # design's own bands, checked here directly; the margins' record agrees.
    spec = DesignSpec(region="hand_fingers", table="iso_ts_15066", force_limit=None)
    design = gd.design_gains(spec)
    M, B, K = design.mass, design.damping, design.stiffness
    axes = dp.make_problem(spec).boundary.axes
    for m, b, k in ((M, B, K), (M, B, 2 * K), (M, 0.5 * B, K), (0.5 * M, B, K)):
        assert _robust_everywhere(axes, m, b, k), (m, b, k)
    margins = record.design_margins(design)
    assert all(margins[n]["stable"] for n in ("stiffness_x2", "damping_x0.5", "mass_x0.5"))
    # At 2 ms the PD alone is not robustly stable against the hand (held still admittance),
    # so no gains on a grid are either: the period is a limit of the controller, not required.
    period = margins["period_0.002s"]
    assert period["pd_holds"] is False and not period["stable"]
    long_axes = sb.loop_axes(design_loop(design).replace(dt=sb.LONG_PERIOD), (0, 1, 2))
    assert not any(
        _robust_everywhere(long_axes, M, b, k)
        for b in (25.0, 300.0, 3000.0, 3e4)
        for k in (10.0, 1e3, 1e5)
    )


def test_a_design_does_not_depend_on_the_designs_made_before_it():
    # The stability bound's table is refined by each design alone (its grid values cached):
    # the hand's design is the same before and after a stiff wrist design refined its cells.
    hand = DesignSpec(region="hand_fingers", table="iso_ts_15066", force_limit=None)
    first = gd.design_gains(hand)
    gd.design_gains(DesignSpec(region="lower_arm_wrist", table="iso_ts_15066", force_limit=160.0))
    again = gd.design_gains(hand)
    assert (again.stiffness, again.damping, again.stop_threshold) == (
        first.stiffness,
        first.damping,
        first.stop_threshold,
    )


def test_the_damping_across_the_motion_is_the_smallest_that_holds_the_margins_there():
    # The thesis question: along x the arm is heavier and less damped, and the motion's B is
    # not robustly stable there in contact; the transverse B is, with K x2, B x0.5 and M x0.5,
    # on both axes across the motion (checked directly on their bands), and one step less is not.
    design = gd.design_gains(DesignSpec())
    M, B, K, bt = design.mass, design.damping, design.stiffness, design.transverse_damping
    axes = sb.other_axes(design_loop(design))
    assert not _robust_everywhere(axes, M, B, K)
    for m, b, k in ((M, bt, K), (M, bt, 2 * K), (M, 0.5 * bt, K), (0.5 * M, bt, K)):
        assert _robust_everywhere(axes, m, b, k), (m, b, k)
    less = bt / sb.TRANSVERSE_STEP
    assert not all(
        _robust_everywhere(axes, m, b, k)
        for m, b, k in ((M, less, K), (M, less, 2 * K), (M, 0.5 * less, K), (0.5 * M, less, K))
    )
    # The scenario gets it on x and z (the motion is along -y); the record checks it.
    assert design.to_config_dict()["admittance"]["damping"] == [bt, B, bt]
    assert record.transverse_record(design) == {
        "damping_N_s_per_m": bt,
        "stable": True,
        "pd_holds": True,
    }
