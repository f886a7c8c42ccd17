"""Units of scenario keys, read from their fields' comments: the physical unit of keys whose
dimension is known by hand, and a unit for every key the built-in uncertainty sets vary (what
the campaign page prints beside a world's values)."""

from pathlib import Path

import pytest
import yaml

import hrisafe
from hrisafe.config.units import key_unit


@pytest.mark.parametrize(
    ("key", "unit"),
    [
        ("world.payload_mass", "kg"),  # a mass
        ("world.coulomb_friction", "N m"),  # a joint torque
        ("sensing.torque_bias", "N m"),
        ("sensing.latency_steps", "samples"),  # whole loop ticks, not seconds
        ("human.stiffness_scale", "-"),  # a ratio
        ("admittance.damping", "N s/m"),  # force per speed
        ("safety.stop_threshold", "N"),
        ("duration", "s"),
    ],
)
def test_units_of_keys_known_by_hand(key, unit):
    assert key_unit(key) == unit


def test_unknown_keys_have_no_unit():
    assert key_unit("world.no_such_key") is None
    assert key_unit("no_such_section.mass") is None
    assert key_unit("human.mode") is None  # text: no unit


def test_every_key_the_uncertainty_sets_vary_has_a_unit():
    from hrisafe.analysis.uncertainty import builtin_uncertainty_sets

    folder = Path(hrisafe.__file__).parent / "uncertainty"
    keys = set()
    for name in builtin_uncertainty_sets():  # not the fault lists kept beside them
        keys |= set(yaml.safe_load((folder / f"{name}.yaml").read_text())["parameters"])
    assert len(keys) >= 10
    assert {k: key_unit(k) for k in keys if key_unit(k) is None} == {}
