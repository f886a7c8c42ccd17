"""Scenario configuration: typed sections with defaults, loaded in layers as Drake loads YAML.

A scenario is one :class:`ScenarioConfig`. It is resolved as a stack of layers, each read with
``pydrake.common.yaml.yaml_load_typed(..., defaults=<the stack so far>)`` (the way Drake's
``examples/hardware_sim`` stacks a scenario file and ``--scenario_text``): the dataclass
defaults, then a built-in scenario (``hrisafe/scenarios/<name>.yaml``) or a YAML file, then an
optional ``--config`` file, then each ``--set dotted.key=value`` as a nested one-key YAML layer.
A layer names only the keys it changes; a section it mentions keeps its other keys, and a list
is replaced whole (so is a schedule's ``regions``: two schedules never mix).

Each layer is checked against the schema before it is merged (unknown keys, wrong types, a
scalar for a 3-vector is repeated on every axis), and the result is checked section by section
(``validate``, with the ``require_*`` rules of :mod:`hrisafe.errors`) before anything is built.
Every error names the key, and where it was set: ``file.yaml:12:14`` or ``--set key=value``.

The package: :mod:`~hrisafe.config.sections` (the typed sections and :class:`ScenarioConfig`),
:mod:`~hrisafe.config.layers` (the layers and :func:`load_scenario`),
:mod:`~hrisafe.config.schema` (the check of a raw layer). Its names are imported from
``hrisafe.config`` throughout the package, so they are gathered here.
"""

from hrisafe.config.layers import (
    ConfigLayer,
    apply_layer,
    builtin_scenarios,
    check_duration,
    check_safety_keys,
    config_from_dict,
    dump_scenario,
    file_layer,
    load_named_yaml,
    load_scenario,
    override_layer,
    scenario_dir,
    scenario_layer,
    stack_layers,
    text_layer,
    to_dict,
    yaml_file_data,
)
from hrisafe.config.sections import (
    CONTACT_MODELS,
    ESTIMATE_FAULTS,
    HUMAN_MODES,
    MAX_CONTROL_PERIOD,
    MAX_PLANT_TIME_STEP,
    MAX_TOOL_SPEED,
    PUSH_PROFILES,
    SAP_APPROXIMATIONS,
    SHOULDER_POINT,
    TASKS,
    AdmittanceConfig,
    CartesianPdConfig,
    ControllerConfig,
    EstimatorConfig,
    FaultsConfig,
    HumanConfig,
    JointAdmittanceConfig,
    PlantConfig,
    PushConfig,
    SafetyConfig,
    ScenarioConfig,
    TrajectoryConfig,
)

__all__ = [
    "CONTACT_MODELS",
    "ESTIMATE_FAULTS",
    "HUMAN_MODES",
    "MAX_CONTROL_PERIOD",
    "MAX_PLANT_TIME_STEP",
    "MAX_TOOL_SPEED",
    "PUSH_PROFILES",
    "SAP_APPROXIMATIONS",
    "SHOULDER_POINT",
    "TASKS",
    "AdmittanceConfig",
    "CartesianPdConfig",
    "ConfigLayer",
    "ControllerConfig",
    "EstimatorConfig",
    "FaultsConfig",
    "HumanConfig",
    "JointAdmittanceConfig",
    "PlantConfig",
    "PushConfig",
    "SafetyConfig",
    "ScenarioConfig",
    "TrajectoryConfig",
    "apply_layer",
    "builtin_scenarios",
    "check_duration",
    "check_safety_keys",
    "config_from_dict",
    "dump_scenario",
    "file_layer",
    "load_scenario",
    "override_layer",
    "scenario_dir",
    "scenario_layer",
    "stack_layers",
    "text_layer",
    "to_dict",
    "load_named_yaml",
    "yaml_file_data",
]
