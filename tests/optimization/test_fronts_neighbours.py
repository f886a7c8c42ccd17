"""Precision fronts (where flat, and why) and the neighbour-dominance rule; the Drake neighbour
table of the default design is a slow test."""

import dataclasses as dc

import pytest

from hrisafe.optimization.confirmation import fronts as fr
from hrisafe.optimization.confirmation import neighbours as nb
from hrisafe.optimization.design import design_problem as dp
from hrisafe.optimization.design import gain_design as gd
from hrisafe.optimization.design.design_spec import DesignSpec
from hrisafe.optimization.model.robust_bounds import OVERSHOOT_SIGMAS


def test_latency_front_keeps_the_gains_and_gives_up_threshold_at_the_clamping_rate():
    # More latency to tolerate: the gains stay on their upper bound (the stiffness box's end;
    # the coupled loop stays stable with the extra samples), so the error is flat, and
    # the threshold drops by the force's rise during the extra samples, rate x dt per sample.
    # The stop alone (single layer): the compliance and the cap would hold K soft and the
    # threshold under the cap's reach.
    spec = DesignSpec(single_layer=True)
    points = fr.front(spec, "latency_steps", (0, 2, 4))
    assert all(p.feasible for p in points)
    assert len({round(p.predicted_error_m, 12) for p in points}) == 1
    K, v = points[0].stiffness, spec.speed
    problem = dp.make_problem(spec)
    rate = problem.clamping_rate(K, v)  # [N/s]
    drops = [a.stop_threshold - b.stop_threshold for a, b in zip(points, points[1:], strict=False)]
    assert drops == pytest.approx([2 * 1e-3 * rate] * 2, rel=0.02)
    reason = fr.flat_reason(spec, points)
    assert reason is not None and "stiffness box" in reason and "threshold absorbs" in reason


@pytest.mark.slow  # a full design or a report per case: make test-all
def test_estimate_error_front_bends_where_the_stop_window_closes():
    # Three times the set's bias and noise lift the false-stop floor and the overshoot until no
    # stop threshold fits under 35 N: with the stop alone (single layer) the request is refused
    # there (soft gains whose force never reaches the stop would lean on the compliance, not the
    # stop); below that the front is flat. The stop alone then peaks at floor + F_d + overshoot.
    spec = DesignSpec(single_layer=True)
    points = fr.front(spec, "estimate_error_scale", (0.0, 1.0, 3.0))
    stiff, refused = points[1], points[2]
    assert stiff.feasible and not refused.feasible
    problem3 = dp.make_problem(dc.replace(spec, robust_overrides={"estimate_error_scale": 3.0}))
    lowest = problem3.stop_floor() + 2.0 + problem3.robust.overshoot(0.0)
    assert lowest > 35.0
    b1 = dp.make_problem(spec).robust
    b3 = b1.scaled(estimate_error_scale=3.0)
    assert b3.bias_axis == pytest.approx(3 * b1.bias_axis)
    assert b3.overshoot(0.0) == pytest.approx(3 * (b1.bias_axis + OVERSHOOT_SIGMAS * b1.noise_axis))
    span = fr.flat_span(points)
    assert [p.value for p in span] == [0.0, 1.0]


def test_limit_front_refuses_limits_the_table_does_not_permit():
    points = fr.front(DesignSpec(single_layer=True), "force_limit", (30.0, 50.0))  # 35 N neck
    assert points[0].feasible
    assert not points[1].feasible and "use at most 35 N" in points[1].infeasible


def _row(name, world, error, within=True, admissible=True):
    forces = dict(clamping_N=30.0, collision_N=3.0, false_stop=False, diverged=False)
    return nb.NeighbourRow(
        name, 1.0, 1.0, world, error, **forces, within=within, admissible=admissible
    )


def test_a_neighbour_dominates_only_with_lower_error_within_limits_in_every_world():
    rows = [
        _row("design", "nominal", 3.0e-3),
        _row("design", "worst", 3.5e-3),
        _row("K x 1.25", "nominal", 2.9e-3),  # better in both worlds, within: dominates
        _row("K x 1.25", "worst", 3.4e-3),
        _row("B x 0.8", "nominal", 2.8e-3),  # better but over a limit in the worst world
        _row("B x 0.8", "worst", 3.3e-3, within=False),
        _row("K x 0.8", "nominal", 2.9e-3),  # better in one world only
        _row("K x 0.8", "worst", 3.6e-3),
        _row("B x 1.25", "nominal", 2.0e-3, admissible=False),  # damping ratio out of bounds
        _row("B x 1.25", "worst", 2.0e-3, admissible=False),
    ]
    assert nb.dominating(rows) == ["K x 1.25"]
    record = nb.neighbour_record(rows)
    assert record["worlds"] == ["nominal", "worst"]
    assert record["better_but_inadmissible"] == ["B x 1.25"]


def test_neighbours_scale_the_gains_and_keep_the_rest():
    d = gd.design_gains()
    n = nb.neighbour(d, 1.25, 0.8)
    assert n.stiffness == pytest.approx(1.25 * d.stiffness)
    assert n.damping == pytest.approx(0.8 * d.damping)
    assert dc.replace(n, stiffness=d.stiffness, damping=d.damping) == d


@pytest.mark.slow
def test_no_drake_neighbour_dominates_the_default_design():
    # The design sits on the stiffness box's end: K x 1.25 is past it (not admissible); K x 0.8
    # has the larger error; B x 0.8 has a damping ratio 0.56, below the request's 0.7.
    d = gd.design_gains()
    rows = nb.neighbour_table(d, workers=2)
    design = [r for r in rows if r.name == "design"]
    assert all(r.within for r in design), design  # the design itself holds in both worlds
    assert nb.dominating(rows) == [], [dc.asdict(r) for r in rows]


@pytest.mark.slow
def test_optimize_fronts_writes_the_fronts_and_says_why_flat(tmp_path, capsys):
    import json

    from hrisafe.cli import main

    out = tmp_path / "opt"
    argv = ["optimize", "--table", "thesis_table_1", "--region", "neck_front_larynx"]
    assert main([*argv, "--no-confirm", "--fronts", "--out", str(out)]) == 0
    record = json.loads((out / "design.json").read_text())
    assert set(record["fronts"]) == set(fr.AXES) and (out / "fronts.png").is_file()
    assert "stiffness box" in record["fronts"]["latency_steps"]["flat_reason"]
    assert "front latency_steps: flat" in capsys.readouterr().err
