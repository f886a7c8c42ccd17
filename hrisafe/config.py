"""Scenario configuration: typed sections with defaults, loaded in layers as Drake loads YAML.

A scenario is one :class:`ScenarioConfig`. It is resolved as a stack of layers, each read with
``pydrake.common.yaml.yaml_load_typed(..., defaults=<the stack so far>)`` (the way Drake's
``examples/hardware_sim`` stacks a scenario file and ``--scenario_text``): the dataclass
defaults, then a built-in scenario (``hrisafe/scenarios/<name>.yaml``) or a YAML file, then an
optional ``--config`` file, then each ``--set dotted.key=value`` as a nested one-key YAML layer.
A layer names only the keys it changes; a section it mentions keeps its other keys, and a list
is replaced whole.

Each layer is checked against the schema before it is merged (unknown keys, wrong types, a
scalar for a 3-vector is repeated on every axis), and the result is checked section by section
(``validate``, with the ``require_*`` rules of :mod:`hrisafe.errors`) before anything is built.
Every error names the key, and where it was set: ``file.yaml:12:14`` or ``--set key=value``.

Defaults reproduce the thesis's set-up: Cartesian PD gains of section 6 (Kp = 1800 position,
200 orientation; Kd from eqs. 5.9-5.10), virtual mass 2 kg (Table 7), the final admittance design
of section 6.2.3 (B = 25 N s/m, K = 150 N/m), the 35 N stop of section 6.2.2, and the
move-to-position task of section 6.2 (p_home -> p_desired along -y at 3 cm/s).
"""

import dataclasses as dc
import math
import types
import typing
from importlib import resources
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump, yaml_dump_typed, yaml_load_data, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

from hrisafe.errors import (
    ConfigError,
    HrisafeError,
    ParameterError,
    UnknownNameError,
    require_choice,
    require_in_range,
    require_integer,
    require_positive,
    require_vector,
)
from hrisafe.models.body_regions import load_region
from hrisafe.models.gen3 import MAX_REACH, ActuatorModel
from hrisafe.models.gen3.links import CONTACT_PARTS, TOOL
from hrisafe.models.reaction import ReactionConfig
from hrisafe.models.sensing import SensingConfig
from hrisafe.models.world import WorldConfig
from hrisafe.thesis.constants import (
    ADMITTANCE_LAWS,
    DAMPING,
    FORCE_LIMIT,
    KP_ORIENTATION,
    KP_POSITION,
    SPEED,
    STIFFNESS,
    THESIS_P_DESIRED,
    THESIS_P_HOME,
    TIME_STEP,
    VIRTUAL_MASS,
)

#: Centre of joint 2 (the shoulder) in the base frame at any configuration [m]: joint_1 z
#: 0.15643 + joint_2 0.12838 (GEN3_URDF_V12). Reach (902 mm) is measured from here.
SHOULDER_POINT = (0.0, 0.0, 0.15643 + 0.12838)
#: Kinova's maximum Cartesian translation speed [m/s] (thesis Table 2).
MAX_TOOL_SPEED = 0.5
#: Longest simulated duration a command runs without ``--force`` [s]: ten times the longest
#: built-in scenario (12 s). A typo such as ``duration=1e9`` would otherwise run for days.
MAX_DURATION = 120.0
#: Largest discrete plant step accepted [s]: ten arm-loop periods.
MAX_PLANT_TIME_STEP = 10 * TIME_STEP

PUSH_PROFILES = ("none", "impulse", "constant", "hold_release")
HUMAN_MODES = ("none", "collision", "clamping")
TASKS = ("cartesian", "joint_admittance")
#: MultibodyPlantConfig.contact_model values.
CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
#: MultibodyPlantConfig.discrete_contact_approximation values solved by SAP (TAMSI, Drake's
#: deprecated solver, is left out on purpose).
SAP_APPROXIMATIONS = ("sap", "similar", "lagged")


def _vec3(x: float, y: float | None = None, z: float | None = None):
    values = [x, x if y is None else y, x if z is None else z]
    return dc.field(default_factory=lambda: list(values))


# ----------------------------------------------------------------------------------------------
# Sections. Each has ``validate(key)``, ``key`` being the section's name in the scenario.


@dc.dataclass
class PlantConfig:
    """The discrete MultibodyPlant: the fields of Drake's ``MultibodyPlantConfig`` we set.

    Defaults are the plant every hrisafe result so far was computed with: a 1 ms step (the
    arm's 1 kHz loop), point contact, and Drake's SAP solver with its lagged approximation
    (the default ``MultibodyPlantConfig`` of drake 1.51, written out so that a newer Drake
    with other defaults simulates the same plant).
    """

    time_step: float = TIME_STEP  # [s] discrete plant period
    contact_model: str = "point"  # point | hydroelastic | hydroelastic_with_fallback
    discrete_contact_approximation: str = "lagged"  # sap | similar | lagged (all solved by SAP)
    penetration_allowance: float = 1e-3  # [m]
    stiction_tolerance: float = 1e-4  # [m/s]

    def validate(self, key: str = "plant") -> None:
        require_in_range(
            f"{key}.time_step [s]",
            self.time_step,
            lower=0.0,
            upper=MAX_PLANT_TIME_STEP,
            lower_inclusive=False,
        )
        require_choice(f"{key}.contact_model", self.contact_model, CONTACT_MODELS)
        require_choice(
            f"{key}.discrete_contact_approximation",
            self.discrete_contact_approximation,
            SAP_APPROXIMATIONS,
        )
        require_positive(f"{key}.penetration_allowance", self.penetration_allowance)
        require_positive(f"{key}.stiction_tolerance", self.stiction_tolerance)

    def multibody_plant_config(self) -> MultibodyPlantConfig:
        """The same settings as Drake's ``MultibodyPlantConfig`` (for ``AddMultibodyPlant``)."""
        return MultibodyPlantConfig(**dc.asdict(self))


@dc.dataclass
class AdmittanceConfig:
    """Virtual dynamics of the admittance filter, per Cartesian axis (x, y, z)."""

    mass: list[float] = _vec3(VIRTUAL_MASS)  # [kg] virtual mass M (thesis Table 7)
    damping: list[float] = _vec3(DAMPING)  # [N s/m] B (thesis section 6.2.3)
    stiffness: list[float] = _vec3(STIFFNESS)  # [N/m] K (thesis section 6.2.3)
    law: str = "thesis"  # "thesis" (section 5.4.5 code) or "tracking" (eq. 6.1)

    def validate(self, key: str = "admittance") -> None:
        require_choice(f"{key}.law", self.law, ADMITTANCE_LAWS)
        require_positive(f"{key}.mass", require_vector(f"{key}.mass", self.mass, 3))
        for name in ("damping", "stiffness"):
            value = require_vector(f"{key}.{name}", getattr(self, name), 3)
            require_positive(f"{key}.{name}", value, allow_zero=True)


@dc.dataclass
class CartesianPdConfig:
    """Cartesian PD gains (thesis section 6: kp_pos 1800, kp_ori 200; eqs. 5.9-5.10)."""

    kp_position: float = KP_POSITION  # [N/m]
    kp_orientation: float = KP_ORIENTATION  # [N m/rad]
    kd_position: float | None = None  # [N s/m]; None: 1.6 sqrt(kp_position), eq. 5.9
    kd_orientation: float | None = None  # [N m s/rad]; None: 0.4 sqrt(kp_orientation), eq. 5.10
    nullspace: bool = True  # null-space posture/damping term for the redundant joint

    def validate(self, key: str = "cartesian_pd") -> None:
        require_positive(f"{key}.kp_position", self.kp_position)
        require_positive(f"{key}.kp_orientation", self.kp_orientation)
        for name in ("kd_position", "kd_orientation"):
            if getattr(self, name) is not None:
                require_positive(f"{key}.{name}", getattr(self, name), allow_zero=True)


@dc.dataclass
class TrajectoryConfig:
    """Straight Cartesian line of the tool flange at constant speed (thesis eqs. 6.2-6.3)."""

    start: list[float] = dc.field(default_factory=lambda: list(THESIS_P_HOME))  # [m]
    goal: list[float] = dc.field(default_factory=lambda: list(THESIS_P_DESIRED))  # [m]
    speed: float = SPEED  # [m/s] (thesis section 6.2: 3 cm/s)
    start_time: float = 0.5  # [s] hold at start before moving

    def validate(self, key: str = "trajectory") -> None:
        for name in ("start", "goal"):
            _require_reachable(f"{key}.{name}", getattr(self, name))
        require_in_range(
            f"{key}.speed [m/s] (Kinova's Cartesian limit)",
            self.speed,
            lower=0.0,
            upper=MAX_TOOL_SPEED,
            lower_inclusive=False,
        )
        require_positive(f"{key}.start_time", self.start_time, allow_zero=True)


def _require_reachable(key: str, point) -> None:
    p = require_vector(key, point, 3)
    reach = float(np.linalg.norm(p - np.asarray(SHOULDER_POINT)))
    if reach > MAX_REACH:
        raise ParameterError(
            f"{key} {p.tolist()} is {reach:.3f} m from the shoulder; "
            f"the Gen3 reaches at most {MAX_REACH} m",
            key=key,
        )


@dc.dataclass
class PushConfig:
    """A person pushing the tool (force on the tool, in the world frame)."""

    profile: str = "none"  # none | impulse | constant | hold_release
    force: list[float] = dc.field(default_factory=lambda: [0.0, 10.0, 0.0])  # [N]
    start: float = 0.5  # [s]
    duration: float = 2.0  # [s] how long the force acts (impulse: its width)

    def validate(self, key: str = "push") -> None:
        require_choice(f"{key}.profile", self.profile, PUSH_PROFILES)
        require_vector(f"{key}.force", self.force, 3)
        require_positive(f"{key}.start", self.start, allow_zero=True)
        require_positive(f"{key}.duration", self.duration)


@dc.dataclass
class HumanConfig:
    """The body region the robot may touch (ISO/TS 15066 Annex A two-body model)."""

    mode: str = "none"  # none | collision (free region) | clamping (region backed by a wall)
    region: str = "neck"
    table: str = "iso_ts_15066"  # iso_ts_15066 | thesis_table_1
    position: list[float] = dc.field(
        default_factory=lambda: [0.447, -0.12, 0.431]
    )  # [m] point on the region's surface facing the tool
    # The person as they really are, within bands around the table's values (ISO/TS 15066
    # Annex A gives one value per region; people differ):
    stiffness_scale: float = 1.0  # [-] true / table effective spring constant
    mass_scale: float = 1.0  # [-] true / table effective mass
    contact_offset: list[float] = _vec3(0.0)  # [m] shift of the face point, in W
    approach_angle: float = 0.0  # [rad] tilt of the face normal from the approach, about z
    # Where on the arm the region is met: the tool tip (at ``position``), or a moving link, the
    # region then placed ``link_gap`` ahead of the link's surface at ``link_point`` (see
    # hrisafe.diagrams.link_placement); ``position`` is then not used.
    link: str = TOOL  # tool | shoulder_link .. bracelet_link
    link_point: list[float] = _vec3(0.0)  # [m] point in the link's frame (onto its cylinder axis)
    link_gap: float = 0.03  # [m] link surface to the region's face at the start, along the motion

    def validate(self, key: str = "human") -> None:
        require_choice(f"{key}.mode", self.mode, HUMAN_MODES)
        require_choice(f"{key}.link", self.link, CONTACT_PARTS)
        require_vector(f"{key}.link_point", self.link_point, 3)
        require_positive(f"{key}.link_gap [m]", self.link_gap)
        require_vector(f"{key}.position", self.position, 3)
        require_positive(f"{key}.stiffness_scale", self.stiffness_scale)
        require_positive(f"{key}.mass_scale", self.mass_scale)
        require_vector(f"{key}.contact_offset", self.contact_offset, 3)
        require_in_range(
            f"{key}.approach_angle [rad]",
            self.approach_angle,
            lower=-math.pi / 2,
            upper=math.pi / 2,
            lower_inclusive=False,
            upper_inclusive=False,
        )
        try:
            load_region(self.region, self.table)  # the error lists the valid names
        except UnknownNameError as err:
            err.key = f"{key}.table" if err.name == self.table else f"{key}.region"
            raise


@dc.dataclass
class SafetyConfig:
    """The force stop, and the contact-force limit it protects (two different numbers).

    ``stop_threshold`` is what the stop acts on: the estimated force magnitude that latches it.
    ``force_limit`` is the limit on the force the person feels, which the threshold must keep
    the contact below (the force overshoots the threshold while the arm stops); ``None`` means
    the body region's own limit for the contact kind (quasi-static for clamping, transient for
    collision). Files written before this split used ``force_limit`` for the threshold, so a
    file (or the ``--set`` overrides) giving ``force_limit`` without ``stop_threshold`` is
    refused as ambiguous (:func:`check_safety_keys`).
    """

    stop_threshold: float = FORCE_LIMIT  # [N] |F_hat| that latches the stop (thesis section 6.2.2)
    force_limit: float | None = None  # [N] limit the stop protects; None: the region's limit
    stop: bool = True  # latch a stop when the estimated contact force passes stop_threshold

    def validate(self, key: str = "safety") -> None:
        require_positive(f"{key}.stop_threshold", self.stop_threshold)
        if self.force_limit is not None:
            require_positive(f"{key}.force_limit", self.force_limit)


@dc.dataclass
class EstimatorConfig:
    """Generalised-momentum observer and the imperfections of the joint torque signals."""

    gain: float = 200.0  # [1/s] observer bandwidth
    noise_std: float = 0.0  # [N m] white noise on the joint torque signal
    bias: list[float] = dc.field(default_factory=lambda: [0.0] * 7)  # [N m] per joint
    cutoff_hz: float = 0.0  # [Hz] first-order low-pass on the force; 0: none
    deadband: float = 0.0  # [N] forces below this magnitude read as zero

    def validate(self, key: str = "estimator") -> None:
        require_positive(f"{key}.gain", self.gain)
        require_vector(f"{key}.bias", self.bias, 7)
        for name in ("noise_std", "cutoff_hz", "deadband"):
            require_positive(f"{key}.{name}", getattr(self, name), allow_zero=True)


@dc.dataclass
class JointAdmittanceConfig:
    """Single-joint adaptive admittance (thesis section 5.1; joint 6)."""

    joint: int = 6  # 1-based joint number
    inertia: float = 0.05  # [kg m^2] virtual inertia
    damping: float = 2.0  # [N m s/rad]
    stiffness: float = 20.0  # [N m/rad] nominal (released) stiffness
    min_stiffness: float = 2.0  # [N m/rad] softest, reached under large torque
    softening_torque: float = 2.0  # [N m] |tau_ext| at which K is midway between K_0 and K_min
    recovery_rate: float = 20.0  # [N m/rad/s] fastest stiffness rise after release
    push_torque: float = 1.5  # [N m] external torque a person applies on the joint
    push_start: float = 0.5  # [s]
    push_duration: float = 2.0  # [s]

    def validate(self, key: str = "joint_admittance") -> None:
        require_integer(f"{key}.joint", self.joint, lower=1, upper=7)
        positive = ("inertia", "damping", "stiffness", "softening_torque", "recovery_rate")
        for name in positive:
            require_positive(f"{key}.{name}", getattr(self, name))
        require_in_range(
            f"{key}.min_stiffness (<= {key}.stiffness)",
            self.min_stiffness,
            lower=0.0,
            upper=self.stiffness,
            lower_inclusive=False,
        )
        require_in_range(f"{key}.push_torque", self.push_torque)
        require_positive(f"{key}.push_start", self.push_start, allow_zero=True)
        require_positive(f"{key}.push_duration", self.push_duration)


@dc.dataclass
class ScenarioConfig:
    """Everything a simulation needs. Field names are the public config keys."""

    name: str = "custom"
    task: str = "cartesian"  # cartesian | joint_admittance
    duration: float = 10.0  # [s] simulated time
    seed: int = 0  # seed of the random generators (sensor noise)
    log_period: float = 0.002  # [s] sample period of the loggers
    plant: PlantConfig = dc.field(default_factory=PlantConfig)
    admittance: AdmittanceConfig = dc.field(default_factory=AdmittanceConfig)
    cartesian_pd: CartesianPdConfig = dc.field(default_factory=CartesianPdConfig)
    trajectory: TrajectoryConfig = dc.field(default_factory=TrajectoryConfig)
    push: PushConfig = dc.field(default_factory=PushConfig)
    human: HumanConfig = dc.field(default_factory=HumanConfig)
    safety: SafetyConfig = dc.field(default_factory=SafetyConfig)
    estimator: EstimatorConfig = dc.field(default_factory=EstimatorConfig)
    joint_admittance: JointAdmittanceConfig = dc.field(default_factory=JointAdmittanceConfig)
    actuator: ActuatorModel = dc.field(default_factory=ActuatorModel)
    world: WorldConfig = dc.field(default_factory=WorldConfig)  # the true arm (not the model)
    sensing: SensingConfig = dc.field(default_factory=SensingConfig)
    reaction: ReactionConfig = dc.field(default_factory=ReactionConfig)  # link contacts

    def validate(self) -> "ScenarioConfig":
        """Check every key; raise a ``HrisafeError`` naming the key, its bound and the value."""
        if not self.name or any(c in self.name for c in "/\\") or self.name in (".", ".."):
            raise ParameterError(
                f"name must be a non-empty word without path separators; got {self.name!r}",
                key="name",
            )
        require_choice("task", self.task, TASKS)
        require_positive("duration [s]", self.duration)
        require_integer("seed", self.seed, lower=0, upper=2**32 - 1)
        require_positive("log_period [s]", self.log_period)
        for field in dc.fields(self):
            section = getattr(self, field.name)
            if dc.is_dataclass(section):
                section.validate(field.name)
        return self


# ----------------------------------------------------------------------------------------------
# Layers


@dc.dataclass(frozen=True)
class ConfigLayer:
    """One YAML mapping of config keys and where it came from (for error messages)."""

    source: str  # a file name, or "--set key=value"
    data: dict
    marks: dict[str, str] = dc.field(default_factory=dict)  # dotted key -> "line:column"

    def where(self, key: str | None) -> str:
        mark = self.marks.get(key or "")
        return f"{self.source}:{mark}" if mark else self.source

    def leaf_keys(self) -> list[str]:
        return list(_leaf_keys(self.data))


def scenario_dir() -> Path:
    """Folder of the built-in scenario library (package data)."""
    return Path(str(resources.files("hrisafe").joinpath("scenarios")))


def builtin_scenarios() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def scenario_layer(scenario: str | Path) -> ConfigLayer:
    """The layer of a built-in scenario name or a scenario YAML file (``name`` defaulted)."""
    path = Path(scenario)
    if path.suffix in (".yaml", ".yml"):
        layer = file_layer(path, what="scenario file")
    else:
        names = builtin_scenarios()
        if str(scenario) not in names:
            raise UnknownNameError("scenario", str(scenario), names)
        layer = file_layer(scenario_dir() / f"{scenario}.yaml", what="scenario")
    if "name" not in layer.data:
        layer.data["name"] = path.stem
    return layer


def file_layer(path: str | Path, what: str = "config file") -> ConfigLayer:
    """A YAML file as a layer; a missing, unreadable or malformed file is a ``ConfigError``."""
    path = Path(path)
    if not path.is_file():
        state = "is a folder" if path.is_dir() else "does not exist"
        raise ConfigError(f"{what} {str(path)!r} {state}")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"cannot read {what} {str(path)!r}: {err.strerror}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{what} {str(path)!r} is not UTF-8 text") from None
    return text_layer(text, source=str(path))


def text_layer(text: str, source: str = "config text") -> ConfigLayer:
    """YAML text as a layer; syntax errors name the line and column."""
    try:
        data = yaml_load_data(text)
        marks = _marks(yaml.compose(text, Loader=yaml.SafeLoader))
    except yaml.MarkedYAMLError as err:
        raise ConfigError(_yaml_syntax_message(err, source)) from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{source}: YAML error: {' '.join(str(err).split())}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source} must hold a mapping of config keys; got a {_kind(data)} ({data!r:.40})"
        )
    return ConfigLayer(source=source, data=data, marks=marks)


def _yaml_syntax_message(err: yaml.MarkedYAMLError, source: str) -> str:
    """``file:line:column: YAML syntax error: <problem> (<context> at line:column)``."""

    def at(mark) -> str:
        return f"{mark.line + 1}:{mark.column + 1}"

    mark = err.problem_mark or err.context_mark
    where = f"{source}:{at(mark)}" if mark else source
    text = f"{where}: YAML syntax error: {err.problem or err.context or 'malformed'}"
    if err.problem and err.context and err.context_mark:
        text += f" ({err.context} at {at(err.context_mark)})"
    return text


def override_layer(item: str) -> ConfigLayer:
    """``--set dotted.key=value`` as the nested one-key layer ``{dotted: {key: value}}``.

    The value is YAML (``25``, ``[10, 20, 30]``, ``impulse``, ``true``).
    """
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"--set takes dotted.key=value; got {item!r}")
    source = f"--set {item}"
    try:
        value = yaml_load_data(text) if text.strip() else None
    except yaml.YAMLError:
        raise ConfigError(f"{source}: the value {text!r} is not a YAML value") from None
    for part in reversed(key.split(".")):
        value = {part: value}
    return ConfigLayer(source=source, data=value)


def apply_layer(cfg: ScenarioConfig, layer: ConfigLayer) -> ScenarioConfig:
    """``cfg`` with ``layer`` merged on top (``yaml_load_typed`` with ``defaults=cfg``)."""
    try:
        data = _checked_mapping(type(cfg), layer.data, prefix="")
    except HrisafeError as err:
        raise err.at(layer.where(err.key)) from None
    try:
        return yaml_load_typed(schema=type(cfg), data=yaml_dump(data), defaults=cfg)
    except (RuntimeError, ValueError, TypeError) as err:  # not expected after the check
        raise ConfigError(f"{layer.source}: {' '.join(str(err).split())}") from None


def stack_layers(
    layers: typing.Iterable[ConfigLayer], base: ScenarioConfig | None = None
) -> ScenarioConfig:
    """Merge ``layers`` in order onto ``base`` (default: the defaults), then validate.

    A bound broken by the merged result names the layer that set the key.
    """
    cfg = ScenarioConfig() if base is None else base
    origin: dict[str, str] = {}
    for layer in layers:
        cfg = apply_layer(cfg, layer)
        origin.update({key: layer.where(key) for key in layer.leaf_keys()})
    try:
        return cfg.validate()
    except HrisafeError as err:
        where = origin.get(err.key or "")
        raise (err.at(where) if where else err) from None


def load_scenario(
    scenario: str | Path,
    config_file: str | Path | None = None,
    overrides: typing.Sequence[str] = (),
) -> ScenarioConfig:
    """Resolve a scenario: built-in name or YAML path, then ``config_file``, then overrides.

    Args:
        scenario: a built-in scenario name (see :func:`builtin_scenarios`) or a YAML file path.
        config_file: optional YAML file merged on top (e.g. a design written by ``optimize``).
        overrides: ``"dotted.key=value"`` strings; values are parsed as YAML
            (``admittance.damping=25`` or ``trajectory.goal=[0.4,-0.2,0.4]``).

    Returns:
        The validated :class:`ScenarioConfig`.
    """
    layers = [scenario_layer(scenario)]
    if config_file is not None:
        layers.append(file_layer(config_file, what="config file"))
    sets = [override_layer(item) for item in overrides]
    cfg = stack_layers(layers + sets)  # malformed values first, named by their layer
    for layer in layers:
        check_safety_keys(layer.data, layer.source)
    check_safety_keys(_merged(layer.data for layer in sets), "--set")
    return cfg


def config_from_dict(data: dict) -> ScenarioConfig:
    """Build and validate a :class:`ScenarioConfig` from a plain mapping (strict keys)."""
    cfg = stack_layers([ConfigLayer(source="config", data=dict(data))])
    check_safety_keys(data, "config")
    return cfg


def check_safety_keys(data: dict, source: str) -> None:
    """Refuse ``safety.force_limit`` without ``safety.stop_threshold`` in one source (a file, or
    the ``--set`` overrides together): ambiguous, since files from before the split
    (:class:`SafetyConfig`) meant the stop threshold by ``safety.force_limit``."""
    safety = data.get("safety") if isinstance(data, dict) else None
    if isinstance(safety, dict) and "force_limit" in safety and "stop_threshold" not in safety:
        raise ConfigError(
            f"{source}: safety.force_limit ({safety['force_limit']!r}) is given without "
            "safety.stop_threshold: safety.force_limit is now the contact-force limit the stop "
            "protects and safety.stop_threshold the force that trips the stop (files from "
            "before the split used safety.force_limit for the threshold: rename it to "
            "safety.stop_threshold); give safety.stop_threshold too",
            key="safety.force_limit",
        )


def _merged(parts: typing.Iterable[dict]) -> dict:
    """Nested mappings merged in order (later keys win), as plain dicts."""
    out: dict = {}
    for part in parts:
        for key, value in part.items():
            if isinstance(value, dict) and isinstance(out.get(key), dict):
                out[key] = _merged([out[key], value])
            else:
                out[key] = value
    return out


def check_duration(cfg: ScenarioConfig, force: bool = False) -> None:
    """Refuse a simulated ``duration`` above :data:`MAX_DURATION` unless ``force``."""
    if cfg.duration > MAX_DURATION and not force:
        raise ParameterError(
            f"duration must be <= {MAX_DURATION:g} s unless --force is given (ten times the "
            f"longest built-in scenario); got {cfg.duration:g}",
            key="duration",
        )


def dump_scenario(cfg: ScenarioConfig) -> str:
    """The resolved config as YAML text, loadable by :func:`load_scenario`."""
    return yaml_dump_typed(cfg)


def to_dict(cfg) -> dict:
    """A dataclass config as a plain nested dict."""
    return dc.asdict(cfg)


# ----------------------------------------------------------------------------------------------
# Schema check of a raw layer (before yaml_load_typed sees it)


def _checked_mapping(schema, data, prefix: str) -> dict:
    """``data`` checked against the dataclass ``schema``: known keys, values of the right type.

    Returns a copy with numbers as floats (YAML 1.1 reads ``1e3`` as text) and a scalar given
    for a vector repeated to the default's length.
    """
    section = prefix.rstrip(".") or "the top level"
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{section} must be a mapping of keys; got {data!r}", key=prefix.rstrip(".")
        )
    hints = typing.get_type_hints(schema)
    defaults = schema()
    out = {}
    for key, value in data.items():
        path = f"{prefix}{key}"
        if key not in hints:
            raise UnknownNameError(f"config key in {section}", str(key), hints, key=path)
        out[key] = _checked_value(path, hints[key], value, getattr(defaults, key))
    return out


def _checked_value(key: str, hint, value, default):
    if dc.is_dataclass(hint):
        return _checked_mapping(hint, value, prefix=f"{key}.")
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        return _checked_value(key, args[0], value, default)
    if typing.get_origin(hint) is list:
        (item,) = typing.get_args(hint)
        if isinstance(value, list):
            return [_checked_value(f"{key}[{i}]", item, v, None) for i, v in enumerate(value)]
        size = len(default) if isinstance(default, list) else 0
        scalar = _number(value) if item is float and size else None
        if scalar is None:
            want = f"a list of {size} numbers (or one number for all)" if size else "a list"
            raise ConfigError(f"{key} must be {want}; got {_shown(value)}", key=key)
        return [scalar] * size
    if hint is float:
        number = _number(value)
        if number is None:
            raise ConfigError(f"{key} must be a number; got {_shown(value)}", key=key)
        return number
    if hint is int:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key} must be an integer; got {_shown(value)}", key=key)
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key} must be true or false; got {_shown(value)}", key=key)
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key} must be a name (text); got {_shown(value)}", key=key)
        return value
    return value


def _number(value) -> float | None:
    """``value`` as a float if it is a number or numeric text (not a bool), else None."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    return None


def _shown(value) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, dict):
        return f"a mapping {value!r:.60}"
    return f"{value!r:.60}"


def _kind(value) -> str:
    return {list: "list", str: "text"}.get(type(value), type(value).__name__)


def _marks(node, prefix: str = "") -> dict[str, str]:
    """Dotted key -> "line:column" (1-based) of its value, for every key of a YAML node."""
    out: dict[str, str] = {}
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = f"{prefix}{key_node.value}"
            out[key] = f"{value_node.start_mark.line + 1}:{value_node.start_mark.column + 1}"
            out.update(_marks(value_node, f"{key}."))
    return out


def _leaf_keys(data: dict, prefix: str = ""):
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _leaf_keys(value, f"{prefix}{key}.")
        yield f"{prefix}{key}"
