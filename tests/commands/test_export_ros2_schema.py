"""``hrisafe export --format ros2-admittance`` against ros2_controllers' own parameter schema.

The schema below is this project's table of what the controller's parameter definition
requires. It was written by reading ros2_controllers'
``admittance_controller/src/admittance_controller_parameters.yaml`` (generate_parameter_library;
last changed in ros-controls/ros2_controllers commit a048212b694af6b0c0e5f17fe3e14eb024c3246c,
read at 94e74de35f9d04f313aca8f29df66c3a76004aa7); the file itself is not copied here. A key
without ``default_value`` there is required (the controller does not configure without it); a
key with one is listed when the export sets it. Types follow generate_parameter_library's
(``double`` must be written as a float: ``2`` is an integer parameter and refused, the reason
the controller's own test file insists on the ".0"). The controller_manager's entry (``type``,
the plugin class of ``admittance_controller.xml``; ``update_rate`` an integer [Hz]) is
controller_manager's. The allowed command and state interfaces (position, velocity,
acceleration; the position state required) are ``admittance_controller.hpp`` /
``admittance_controller.cpp``'s ``on_configure``.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
from pydrake.common.yaml import yaml_load

from hrisafe.cli import main
from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.optimization.design.design_io import load_design

#: key path -> (type, required, validation): fixed_size, element_bounds (lo, hi), gt_eq.
SCHEMA = {
    "joints": ("string_array", True, {}),
    "command_joints": ("string_array", False, {}),
    "command_interfaces": ("string_array", True, {}),
    "state_interfaces": ("string_array", True, {}),
    "chainable_command_interfaces": ("string_array", False, {}),
    "kinematics.plugin_name": ("string", True, {}),
    "kinematics.plugin_package": ("string", True, {}),
    "kinematics.base": ("string", True, {}),
    "kinematics.tip": ("string", True, {}),
    "kinematics.alpha": ("double", False, {}),
    "ft_sensor.name": ("string", True, {}),
    "ft_sensor.frame.id": ("string", True, {}),
    "ft_sensor.filter_coefficient": ("double", False, {}),
    "control.frame.id": ("string", True, {}),
    "fixed_world_frame.frame.id": ("string", True, {}),
    "gravity_compensation.frame.id": ("string", True, {}),
    "gravity_compensation.CoG.pos": ("double_array", True, {"fixed_size": 3}),
    "gravity_compensation.CoG.force": ("double", False, {}),
    "admittance.selected_axes": ("bool_array", True, {"fixed_size": 6}),
    "admittance.mass": (
        "double_array",
        True,
        {"fixed_size": 6, "element_bounds": (0.0001, 1000000.0)},
    ),
    "admittance.damping_ratio": ("double_array", True, {"fixed_size": 6}),
    "admittance.stiffness": (
        "double_array",
        True,
        {"fixed_size": 6, "element_bounds": (0.0, 100000000.0)},
    ),
    "admittance.joint_damping": ("double", False, {"gt_eq": 0.0}),
    "enable_parameter_update_without_reactivation": ("bool", False, {}),
    # controller_interface's own parameter: the controller's rate [Hz].
    "update_rate": ("int", False, {"gt_eq": 0}),
}
#: Interface names the controller accepts (admittance_controller.hpp, allowed_interface_types_).
ALLOWED_INTERFACES = {"position", "velocity", "acceleration"}
CONTROLLER_TYPE = "admittance_controller/AdmittanceController"


def _is_type(value, kind: str) -> bool:
    scalar = {
        "string": lambda v: isinstance(v, str) and v != "",
        "double": lambda v: isinstance(v, float),  # an int is not a double parameter
        "bool": lambda v: isinstance(v, bool),
        "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
    }
    if kind.endswith("_array"):
        return isinstance(value, list) and all(scalar[kind[:-6]](v) for v in value)
    return scalar[kind](value)


def _lookup(params: dict, dotted: str):
    node = params
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(dotted)
        node = node[part]
    return node


def _leaves(node: dict, prefix: str = "") -> list[str]:
    out = []
    for key, value in node.items():
        path = f"{prefix}{key}"
        out += _leaves(value, f"{path}.") if isinstance(value, dict) else [path]
    return out


def schema_problems(params: dict) -> list[str]:
    """What in ``params`` (the controller's ``ros__parameters``) the schema refuses."""
    problems = []
    for key in _leaves(params):
        if key not in SCHEMA:
            problems.append(f"{key}: not a parameter of the controller")
    for key, (kind, required, rules) in SCHEMA.items():
        try:
            value = _lookup(params, key)
        except KeyError:
            if required:
                problems.append(f"{key}: required, missing")
            continue
        if not _is_type(value, kind):
            problems.append(f"{key}: not a {kind}: {value!r}")
            continue
        values = value if isinstance(value, list) else [value]
        if "fixed_size" in rules and len(values) != rules["fixed_size"]:
            problems.append(f"{key}: {len(values)} entries, not {rules['fixed_size']}")
        if kind.startswith(("string", "bool")):
            continue
        lo, hi = rules.get("element_bounds", (-math.inf, math.inf))
        if any(not lo <= v <= hi for v in values):
            problems.append(f"{key}: an entry outside [{lo}, {hi}]: {values}")
        if "gt_eq" in rules and any(v < rules["gt_eq"] for v in values):
            problems.append(f"{key}: below {rules['gt_eq']}: {value}")
    for key in ("command_interfaces", "state_interfaces", "chainable_command_interfaces"):
        extra = set(params.get(key, [])) - ALLOWED_INTERFACES
        if extra:
            problems.append(f"{key}: {sorted(extra)} not among {sorted(ALLOWED_INTERFACES)}")
    if "position" not in params.get("state_interfaces", []):
        problems.append("state_interfaces: the position state is required")
    return problems


def _export_text(folder, capsys) -> str:
    assert main(["export", str(folder), "--out", "-"]) == 0
    return capsys.readouterr().out


def test_the_schema_table_refuses_what_the_controller_refuses():
    # The checker itself can fail: an empty file, an int for a double, a short array, a mass
    # of zero, an effort interface (not allowed by the controller).
    assert "joints: required, missing" in schema_problems({})
    bad = {
        "joints": ["j"],
        "command_interfaces": ["effort"],
        "state_interfaces": ["velocity"],
        "kinematics": {"plugin_name": "p", "plugin_package": "q", "base": "b", "tip": "t"},
        "ft_sensor": {"name": "s", "frame": {"id": "f"}},
        "control": {"frame": {"id": "c"}},
        "fixed_world_frame": {"frame": {"id": "w"}},
        "gravity_compensation": {"frame": {"id": "g"}, "CoG": {"pos": [0.0, 0.0, 0.0]}},
        "admittance": {
            "selected_axes": [True] * 6,
            "mass": [0.0] + [1.0] * 5,
            "damping_ratio": [1.0] * 5,
            "stiffness": [1] * 6,
            "joint_damping": -1.0,
        },
        "admitance": {"mass": [1.0] * 6},
    }
    problems = "\n".join(schema_problems(bad))
    for expected in (
        "admittance.mass: an entry outside",
        "admittance.damping_ratio: 5 entries",
        "admittance.stiffness: not a double_array",
        "admittance.joint_damping: below 0.0",
        "command_interfaces: ['effort']",
        "the position state is required",
        "admitance.mass: not a parameter",
    ):
        assert expected in problems


def test_the_export_loads_against_the_controllers_schema(optimize_folder, capsys):
    doc = yaml_load(data=_export_text(optimize_folder, capsys))
    assert set(doc) == {"controller_manager", "admittance_controller"}
    manager = doc["controller_manager"]["ros__parameters"]
    params = doc["admittance_controller"]["ros__parameters"]
    assert schema_problems(params) == []
    assert manager["admittance_controller"] == {"type": CONTROLLER_TYPE}
    # The rate is the confirmed period's: the design sets none, so the package's 1 ms loop.
    assert manager["update_rate"] == params["update_rate"] == round(1.0 / CONTROL_PERIOD)
    assert 1.0 / manager["update_rate"] == pytest.approx(CONTROL_PERIOD, rel=1e-12)
    # The frames and joints are the model file's (read here with Drake, not with the export's
    # own URDF reader): the base, the flange and its seven moving joints in chain order.
    from hrisafe.models.gen3 import make_gen3_plant

    arm, _ = make_gen3_plant()
    moving = [
        arm.get_joint(i).name()
        for i in arm.GetJointIndices()
        if arm.get_joint(i).num_positions() == 1
    ]
    assert params["joints"] == moving
    assert arm.HasFrameNamed(params["kinematics"]["base"])
    assert arm.HasFrameNamed(params["kinematics"]["tip"])
    assert params["kinematics"]["tip"] == params["ft_sensor"]["frame"]["id"] == "end_effector"
    # hrisafe's admittance axes are the base frame's; no joint-space damping was confirmed.
    assert params["control"]["frame"]["id"] == params["kinematics"]["base"]
    assert params["admittance"]["joint_damping"] == 0.0


def test_the_design_round_trips(optimize_folder, capsys):
    params = yaml_load(data=_export_text(optimize_folder, capsys))["admittance_controller"][
        "ros__parameters"
    ]["admittance"]
    g = json.loads((optimize_folder / "design.json").read_text())["gains"]
    # Exactly the design's numbers (YAML text back to the same doubles), and the controller's
    # D = zeta 2 sqrt(M K) (admittance_rule_impl.hpp) gives the design's damping back.
    assert params["mass"][:3] == g["mass"] and params["stiffness"][:3] == g["stiffness"]
    for axis in range(3):
        m, k, zeta = g["mass"][axis], g["stiffness"][axis], params["damping_ratio"][axis]
        assert zeta == g["damping"][axis] / (2.0 * math.sqrt(k * m))
        assert zeta * 2.0 * math.sqrt(m * k) == pytest.approx(g["damping"][axis], rel=1e-14)
    assert params["selected_axes"] == [True, True, True, False, False, False]


def test_the_header_says_what_ros_does_differently(optimize_folder, capsys):
    text = _export_text(optimize_folder, capsys)
    head = " ".join(" ".join(ln[1:].split()) for ln in text.splitlines() if ln.startswith("#"))
    record = json.loads((optimize_folder / "design.json").read_text())
    for phrase in (
        "The Gen3 has no such sensor",
        "estimated the wrench from the joint torques",
        "it has no force stop",
        "Cartesian PD",
        "update_rate 1000 Hz",
        "joint_damping 0",
    ):
        assert phrase in head
    # The header agrees with design.json: a single-layer design relies on its stop; otherwise
    # every layer that holds the limit alone is named, and none is said to be indispensable.
    if record["rely_on_stop"] and record["single_layer"]:
        assert "RELIES on a latched stop" in head
    else:
        assert "RELIES" not in head and "limit is not held" not in head
        held = [x["name"] for x in record["layers"] if x["holds"]]
        assert f"protective layers ({', '.join(held)}), each of which alone holds" in head


@pytest.mark.parametrize(("period", "rate"), [(0.001, 1000), (0.002, 500), (0.004, 250)])
def test_the_update_rate_is_the_designs_period(optimize_folder, period, rate):
    from hrisafe.optimization.design.design_export import ros2_parameters

    design = load_design(optimize_folder)
    edited = dataclasses.replace(
        design, design_yaml=design.design_yaml + f"controller: {{period: {period}}}\n"
    )
    doc = ros2_parameters(edited)
    assert doc["controller_manager"]["ros__parameters"]["update_rate"] == rate
    assert doc["admittance_controller"]["ros__parameters"]["update_rate"] == rate


def test_a_period_of_no_whole_rate_is_refused(optimize_folder):
    from hrisafe.errors import ConfigError
    from hrisafe.optimization.design.design_export import ros2_parameters

    design = load_design(optimize_folder)
    edited = dataclasses.replace(
        design, design_yaml=design.design_yaml + "controller: {period: 0.0015}\n"
    )
    with pytest.raises(ConfigError, match=r"controller.period.*0.0015"):
        ros2_parameters(edited)
