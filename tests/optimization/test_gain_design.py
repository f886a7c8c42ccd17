"""Gain design against a brute-force grid on the reduced model, closed-form optima, infeasible
requests, the Pareto front's monotonicity and the config round trip."""

import dataclasses as dc
import math
import re

import numpy as np
import pytest

from hrisafe.errors import InfeasibleError, ParameterError, UnknownNameError
from hrisafe.optimization.design import design_problem as dp
from hrisafe.optimization.design import gain_design as gd
from hrisafe.optimization.design.design_spec import STIFFNESS_BOUNDS, DesignSpec
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.optimization.model import reduced_model as rm


def _grid_check(spec, design, Ks, zetas, rel=0.01):
    """No grid point is feasible on the reduced model and better than the optimum."""
    problem = dp.make_problem(spec)
    threshold = design.stop_threshold
    n_feasible = 0
    for K in Ks:
        for z in zetas:
            B = z * 2.0 * math.sqrt(K * design.mass)
            ev = dp.evaluate(problem, K, B, threshold=threshold)
            if ev.feasible:
                n_feasible += 1
                assert ev.steady_error >= design.steady_error * (1 - rel), (K, B, ev)
    return n_feasible


@pytest.mark.slow  # a brute-force grid of designs: make test-all
def test_failed_stop_design_beats_a_brute_force_grid():
    spec = DesignSpec(rely_on_stop=False)
    d = gd.design_gains(spec)
    # Its constraints, re-checked on the discrete model.
    ev = dp.evaluate(dp.make_problem(spec), d.stiffness, d.damping)
    assert ev.feasible and ev.peak_force_clamping <= 35.0
    assert 0.7 - 1e-6 <= d.damping_ratio <= 2.0
    n = _grid_check(spec, d, Ks=np.geomspace(90.0, 220.0, 9), zetas=np.linspace(0.7, 2.0, 6))
    assert n > 0  # the grid is not vacuous
    # The clamping bound is active: 3 % more stiffness at the same zeta breaks it.
    K2 = 1.03 * d.stiffness
    B2 = d.damping_ratio * 2 * math.sqrt(K2 * d.mass)
    assert not dp.evaluate(dp.make_problem(spec), K2, B2).feasible


def test_single_layer_design_is_the_closed_form_optimum():
    # With the stop alone accepted (single_layer), e(K, B) = F_d (1/K + 1/Kp) + B v / K
    # + b v / Kp falls with K and rises with B, so the optimum has the lowest damping ratio,
    # B = 2 * 0.7 sqrt(K M), and the largest K allowed. The coupled loop's robust bound is out
    # of reach at zeta 0.7 and the exact filter has none of its own, so K sits on the
    # stiffness box's end.
    spec = DesignSpec(single_layer=True)
    d = gd.design_gains(spec)
    assert d.single_layer and d.force_cap is None
    M = 2.0
    K_top = STIFFNESS_BOUNDS[1]
    assert d.stiffness == pytest.approx(K_top, rel=1e-4)
    assert d.damping == pytest.approx(1.4 * math.sqrt(K_top * M), rel=1e-4)
    expected = 2.0 * (1 / K_top + 1 / 1800.0) + d.damping * 0.03 / K_top
    expected += rm.LoopParams().arm_damping * 0.03 / 1800.0
    assert d.steady_error == pytest.approx(expected, rel=1e-6)
    assert d.peak_force_clamping <= 35.0 and d.peak_force_collision <= 35.0
    assert d.stop_threshold is not None and d.stop_threshold < 35.0 - 2.0  # F_d + overshoot
    # The threshold it returns is tight: 0.5 N higher breaks the limit.
    ev = dp.evaluate(
        dp.make_problem(spec), d.stiffness, d.damping, threshold=d.stop_threshold + 0.5
    )
    assert ev.peak_force_clamping > 35.0
    # One layer: with the stop failed this stiff design presses the actuators' limit.
    (compliance,) = [x for x in d.layers if x["name"] == "compliance"]
    assert not compliance["required"] and not compliance["holds"]
    assert any("rests on one protective layer" in n for n in d.notes)


def test_fixed_threshold_design_beats_grid():
    spec = DesignSpec(stop_threshold=25.0, stiffness_bounds=(1.0, 1200.0), single_layer=True)
    d = gd.design_gains(spec)
    assert d.stop_threshold == 25.0
    _grid_check(spec, d, Ks=np.geomspace(200.0, 1200.0, 6), zetas=np.linspace(0.7, 2.0, 4))


def test_ipopt_converges():
    # Its wall time is a `make bench` figure (benchmarks/run.py), not a unit-test assertion.
    d = gd.design_gains(DesignSpec(rely_on_stop=False))
    assert d.solver_status == "Solve_Succeeded" and d.iterations > 0
    assert len(d.solve_times) >= 1 and all(t > 0.0 for t in d.solve_times)


@pytest.mark.slow  # a full design or a report per case: make test-all
def test_infeasible_collision_limit_says_the_highest_speed():
    # No disturbance (F_d = 2 N alone would exceed a 1 N clamping limit, see the next test), the
    # stop trusted at a 0.5 N threshold, the nominal world: the collision binds. (With the stop
    # failed, 1 N needs K < 4 N/m, whose damping at zeta <= 2 is too small for the estimator-
    # lagged contact stiffness: no robustly stable gains exist, at any speed.)
    spec = DesignSpec(
        force_limit=1.0,
        disturbance=0.0,
        uncertainty=None,
        min_stop_threshold=0.5,
        single_layer=True,
    )
    with pytest.raises(InfeasibleError, match="highest speed") as err:
        gd.design_gains(spec)
    vmax = float(str(err.value).split("about ")[1].split(" m/s")[0])
    # Independent check of the suggestion: the two-body peak v sqrt(mu k_H) at that speed is
    # within the 1 N limit and near it (the speed offered is the reduced model's edge, or a
    # little below it where a design there fails its certificates).
    lam = rm.LoopParams().arm_mass
    assert 0.8 <= cf.transient_peak(vmax, 1.2, lam, 1e4) <= 1.0 * 1.05
    # Below that speed both limits hold.
    d = gd.design_gains(dc.replace(spec, speed=0.95 * vmax))
    assert d.peak_force_collision <= 1.0 and d.peak_force_clamping <= 1.0


def _lowest_suggested(err) -> float:
    text = str(err.value).split("lowest force limit with a design at ")[1]
    return float(text.split(" is ")[1].split(" N")[0])


def test_infeasible_clamping_limit_says_the_lowest_limit():
    # F_d = 2 N presses the body even at rest, so 1.5 N cannot hold if the stop fails (nominal
    # world, no cap: the single layer here is the compliance).
    spec = DesignSpec(
        force_limit=1.5, speed=0.005, rely_on_stop=False, uncertainty=None, disturbance=2.0
    )
    with pytest.raises(InfeasibleError, match="1.5 N") as err:
        gd.design_gains(spec)
    text = str(err.value)
    assert "force limit of at least" in text
    low = float(text.split("force limit of at least ")[1].split(" N")[0])
    assert low > 1.5
    d = gd.design_gains(dc.replace(spec, force_limit=low))
    assert d.peak_force_clamping <= low


@pytest.mark.slow  # a full design or a report per case: make test-all
def test_low_limit_with_the_stop_names_the_floor_and_a_feasible_limit():
    # 4 N at 3 cm/s (the audit's request) with the stop alone: the stop threshold cannot go
    # below the false-stop floor, and soft gains that keep the force under 4 N leave an error
    # above the path.
    with pytest.raises(InfeasibleError) as err:
        gd.design_gains(DesignSpec(force_limit=4.0, single_layer=True))
    text = str(err.value)
    floor = dp.make_problem(DesignSpec(force_limit=4.0)).stop_floor()
    assert f"{floor:.3f}" in text or f"{floor:.4g}" in text
    low = _lowest_suggested(err)
    assert 4.0 < low
    # The suggestion is feasible: a design at it exists and keeps its limit.
    d = gd.design_gains(DesignSpec(force_limit=1.01 * low, single_layer=True))
    assert d.peak_force_clamping <= 1.01 * low
    assert d.stop_threshold is not None and floor <= d.stop_threshold < 1.01 * low


@pytest.mark.slow  # a full design or a report per case: make test-all
def test_the_world_forces_above_the_limit_leave_no_cap_and_name_a_feasible_limit():
    # 4 N with every layer: the disturbance, payload weight and friction of gen3_realistic
    # alone (13.67 N) exceed it; the refusal names a limit at which a design exists, and not
    # --single-layer, which has none at 4 N (the false-stop floor is 17.6 N).
    with pytest.raises(InfeasibleError, match="no force cap") as err:
        gd.design_gains(DesignSpec(force_limit=4.0))
    text = str(err.value)
    assert "--single-layer" not in text
    with pytest.raises(InfeasibleError):
        gd.design_gains(DesignSpec(force_limit=4.0, single_layer=True))
    low = float(text.split("force limit of at least ")[1].split(" N")[0])
    d = gd.design_gains(DesignSpec(force_limit=low))
    assert all(x["holds"] for x in d.layers)


def test_pareto_front_is_monotone():
    rows = gd.pareto_front(DesignSpec(rely_on_stop=False), limits=(35.0, 45.0, 70.0, 100.0))
    errors = [r.steady_error for r in rows]
    assert all(np.isfinite(errors))
    assert all(b <= a * (1 + 1e-6) for a, b in zip(errors, errors[1:], strict=False))
    assert all(r.peak_force <= r.force_limit for r in rows)


def test_design_yaml_loads_as_a_scenario_config(tmp_path):
    from hrisafe.config import load_scenario
    from hrisafe.optimization.design.design_io import design_yaml

    d = gd.design_gains()
    path = tmp_path / "design.yaml"
    path.write_text(design_yaml(d))
    cfg = load_scenario("move_to_position", config_file=path)
    assert cfg.admittance.stiffness == pytest.approx([d.stiffness] * 3)
    assert cfg.admittance.damping == pytest.approx(
        [d.transverse_damping, d.damping, d.transverse_damping]
    )
    assert cfg.admittance.law == d.law
    assert cfg.safety.stop_threshold == pytest.approx(d.stop_threshold)
    # The limit the threshold protects travels with it: the thesis's 35 N (both kinds).
    assert cfg.safety.force_limit == pytest.approx(35.0)
    assert cfg.safety.stop is True
    assert (cfg.human.region, cfg.human.table) == (d.region, d.table)


def test_design_that_does_not_trust_the_stop_disarms_it(tmp_path):
    # The design was checked with the reference going on to the goal (no stop); a design.yaml
    # that left the 35 N stop armed would run a different loop than the one designed.
    d = gd.design_gains(DesignSpec(rely_on_stop=False))
    assert d.stop_threshold is None
    from hrisafe.config import load_scenario
    from hrisafe.optimization.design.design_io import design_yaml

    path = tmp_path / "design.yaml"
    path.write_text(design_yaml(d))

    assert load_scenario("clamping", config_file=path).safety.stop is False
    # The cap travels with it (the compliance and the cap are its layers), and apply_to sets it.
    assert load_scenario("clamping", config_file=path).cartesian_pd.force_cap == d.force_cap
    assert d.apply_to(load_scenario("clamping")).cartesian_pd.force_cap == d.force_cap


def test_bad_requests_name_the_parameter():
    with pytest.raises(ParameterError, match="force_limit"):
        DesignSpec(force_limit=-1.0)
    with pytest.raises(UnknownNameError, match="neck_front_larynx"):
        DesignSpec(region="nek")
    with pytest.raises(UnknownNameError, match="tracking"):
        DesignSpec(law="nope")
    # Bounds are checked in one place, also on a re-design by dataclasses.replace.
    with pytest.raises(ParameterError, match="limit_margin"):
        dc.replace(DesignSpec(), limit_margin=1.0)


def test_a_design_runs_at_its_controller_period():
    # The reduced loop, its filter and the stability bound's bands take the spec's period.
    spec = DesignSpec(period=0.002)
    problem = dp.make_problem(spec)
    assert problem.loop.dt == 0.002 and problem.loop.admittance_law().period == 0.002
    assert all(bands.dt == 0.002 for bands in problem.boundary.axes)
    with pytest.raises(ParameterError, match=r"period \[s\] must be <= 0.01; got 0.05"):
        DesignSpec(period=0.05)


@pytest.mark.slow  # a full design or a report per case: make test-all
@pytest.mark.parametrize(
    "spec",
    [
        DesignSpec(force_limit=20.0, single_layer=True),  # the clamping binds
        DesignSpec(force_limit=10.0, speed=0.25),  # the collision binds
    ],
    ids=["single_layer_20N", "collision_10N_at_0.25"],
)
def test_every_request_a_refusal_names_has_a_design(spec):
    """A refusal names only requests that design: each force limit and speed it offers is
    designed here, independently of the refusal, and the design holds the offered limit."""
    with pytest.raises(InfeasibleError) as err:
        gd.design_gains(spec)
    text = str(err.value)
    limits = re.findall(r"raise force_limit to at least ([0-9.]+) N", text)
    limits += re.findall(r"with a design at [0-9.]+ m/s is ([0-9.]+) N", text)
    speeds = re.findall(r"about ([0-9.]+) m/s", text) + re.findall(r"or ([0-9.]+) m/s meets", text)
    offered = [dc.replace(spec, force_limit=float(f)) for f in limits]
    offered += [dc.replace(spec, speed=float(v)) for v in speeds]
    for request in offered:
        d = gd.design_gains(request)
        assert d.peak_force_clamping <= request.force_limit
    if not limits:  # then the refusal says that no higher limit has one
        assert "no higher force limit has a design" in text, text
