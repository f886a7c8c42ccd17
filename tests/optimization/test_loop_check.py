"""Slow: the coupled loop's predicted stability bound against full Drake simulations, and the
settling prediction's stated factor."""

import numpy as np
import pytest

from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.optimization.design import gain_design as gd
from hrisafe.optimization.design import prediction as vp
from hrisafe.optimization.model import loop_check as lc
from hrisafe.optimization.model import loop_stability as ls

pytestmark = pytest.mark.slow

#: Stated agreement: Drake's edge lies within this factor of the predicted one (measured by
#: benchmarks/loop_boundary.py: 1.6-2.0 x on y at B 25, 0.8-1.0 x on x at B 25).
FACTOR = 2.0


def test_low_damping_band_on_the_motion_axis_starts_within_a_factor_two():
    # B 25 against the neck's 10 kN/m: stable below the predicted edge, oscillating past 2x.
    edge = lc.predicted_limit(25.0, "clamping", "y").high
    assert 5e3 < edge < 2e4
    assert not lc.stability_run(0.5 * edge, 25.0, "clamping", "y").unstable
    assert lc.stability_run(FACTOR * edge, 25.0, "clamping", "y").unstable


def test_thesis_gains_oscillate_when_clamped_along_x_as_predicted():
    # Along x the arm is 2.67 kg and 12.5 N s/m: at B 25 K must exceed the predicted lower edge;
    # the thesis's K = 150 N/m is far below it and oscillates in Drake.
    edge = lc.predicted_limit(25.0, "clamping", "x").low
    assert edge > 150.0
    assert lc.stability_run(150.0, 25.0, "clamping", "x").unstable
    assert lc.stability_run(edge / FACTOR, 25.0, "clamping", "x").unstable
    assert not lc.stability_run(FACTOR * edge, 25.0, "clamping", "x").unstable


def test_free_filter_has_no_stiffness_edge_and_drake_stays_bounded():
    # Free motion at B 140: the filter drives the PD (a cascade), and its exact discretisation
    # is stable at every K, so no edge up to the scan's top; Drake stays bounded at 2e7 N/m,
    # 2.6 times the semi-implicit filter's Jury bound there ((4 - 2 B dt / M) M / dt^2).
    edge = lc.predicted_limit(140.0, "free", "y").high
    assert edge == ls.K_SCAN_MAX
    assert 2e7 > 2.5 * (4.0 - 2.0 * 140.0 * 1e-3 / 2.0) * 2.0 / 1e-6
    assert not lc.stability_run(2e7, 140.0, "free", "y").unstable


def test_drake_settles_within_the_stated_factor_of_the_prediction():
    design = gd.design_gains()
    predicted = vp.prediction(design)["settling_time_s"]
    cfg = design.apply_to(load_scenario("move_to_position"))
    run = run_scenario(cfg)
    length = float(np.linalg.norm(np.subtract(cfg.trajectory.goal, cfg.trajectory.start)))
    t_end = cfg.trajectory.start_time + length / cfg.trajectory.speed  # [s] end of the line
    drake = vp.settling_after(run.log["time"], run.log["actual_position"], t_end)
    assert predicted is not None and drake is not None
    assert predicted <= drake <= vp.SETTLING_FACTOR * predicted
