"""Tests of hrisafe.analysis.batch.grid: KEY=VALUES parsing, the product, points and their keys."""

import math

import numpy as np
import pytest

from hrisafe.analysis.batch.grid import config_key, expand_grid, parse_grid_spec, resolve_points
from hrisafe.errors import ConfigError, ParameterError

GRID = {"admittance.stiffness": [50, 150, 300, 750, 3000], "admittance.damping": [25, 250]}


def test_expand_grid_is_the_cartesian_product_first_key_slowest():
    points = expand_grid({"a": [1, 2, 3], "b": ["x", "y"]})
    assert points == [
        {"a": 1, "b": "x"},
        {"a": 1, "b": "y"},
        {"a": 2, "b": "x"},
        {"a": 2, "b": "y"},
        {"a": 3, "b": "x"},
        {"a": 3, "b": "y"},
    ]
    # The same grid written as command-line specs.
    assert expand_grid(["a=1,2,3", "b=x;y"]) == points
    assert len(expand_grid(GRID)) == 10


def test_parse_grid_spec_vectors_separators_and_numbers():
    key, items = parse_grid_spec("admittance.stiffness=[50,50,300];[150, 150, 600],750")
    assert key == "admittance.stiffness"
    assert [v for v, _ in items] == [[50, 50, 300], [150, 150, 600], 750]
    assert parse_grid_spec("k=[1,2],[3,4]")[1] == [([1, 2], "[1,2]"), ([3, 4], "[3,4]")]
    # Exponent notation is a number (YAML 1.1 would read '3e3' as a string).
    (_, items) = parse_grid_spec("admittance.stiffness=3e3,1.5e-1")
    assert [v for v, _ in items] == [3000, 0.15]
    assert [v for v, _ in parse_grid_spec("admittance.law=thesis,tracking")[1]] == [
        "thesis",
        "tracking",
    ]
    for bad in ("admittance.stiffness", "=1,2", "k=", "k=1,,2", "k=[1,2", "k=1]"):
        with pytest.raises(ConfigError):
            parse_grid_spec(bad)
    with pytest.raises(ConfigError, match="given twice"):
        expand_grid(["k=1", "k=2"])


def test_points_carry_their_overrides_and_a_key_per_resolved_config():
    points = resolve_points(
        "static_push",
        ["admittance.stiffness=150;[150,150,150];300"],
        overrides=["duration=0.5"],
    )
    assert [p.index for p in points] == [0, 1, 2]
    assert points[0].overrides == ("duration=0.5", "admittance.stiffness=150")
    assert list(points[2].config.admittance.stiffness) == [300.0, 300.0, 300.0]
    assert points[2].config.duration == 0.5
    # A scalar broadcasts to the vector: points 1 and 2 are one config, so one key.
    assert points[0].key == points[1].key == config_key(points[1].config)
    assert points[0].key != points[2].key and len(points[0].key) == 64


def test_non_finite_grid_values_are_refused():
    for bad in (math.nan, math.inf, np.float64("-inf")):
        with pytest.raises(ParameterError, match="grid values must be finite"):
            expand_grid({"admittance.stiffness": [150.0, bad]})
