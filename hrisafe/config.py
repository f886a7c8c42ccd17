"""Scenario configuration: dataclasses with defaults, loaded strictly from YAML.

A scenario is described by :class:`ScenarioConfig`. Files are read with
``pydrake.common.yaml.yaml_load_typed`` (unknown keys are errors) and written back with
``yaml_dump_typed`` next to every result, so every result says exactly what produced it.

Loading order: the defaults below, then a built-in scenario (``hrisafe/diagrams/scenarios``) or
a YAML file, then an optional ``--config`` file, then ``--set dotted.key=value`` overrides.
Vector fields (3-vectors) also accept a scalar, which is repeated on every axis.

Defaults reproduce the thesis's set-up: Cartesian PD gains of section 6 (Kp = 1800 position,
200 orientation; Kd from eqs. 5.9-5.10), virtual mass 2 kg (Table 7), the final admittance design
of section 6.2.3 (B = 25 N s/m, K = 150 N/m), the 35 N stop of section 6.2.2, and the
move-to-position task of section 6.2 (p_home -> p_desired along -y at 3 cm/s).
"""

import dataclasses as dc
import math
import typing
from importlib import resources
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump, yaml_dump_typed, yaml_load, yaml_load_typed

from hrisafe.errors import ConfigError, ParameterError, UnknownNameError
from hrisafe.models.gen3 import MAX_REACH, ActuatorModel
from hrisafe.models.world import WorldConfig
from hrisafe.systems.joint_sensors import SensingConfig

#: Period of the arm's low-level loop and of the discrete plant [s] (Kinova: 1 kHz).
TIME_STEP = 1e-3
#: Centre of joint 2 (the shoulder) in the base frame at any configuration [m]: joint_1 z
#: 0.15643 + joint_2 0.12838 (GEN3_URDF_V12). Reach (902 mm) is measured from here.
SHOULDER_POINT = (0.0, 0.0, 0.15643 + 0.12838)
#: Thesis section 6.2: p_home and p_desired [m].
THESIS_P_HOME = (0.447, 0.003, 0.431)
THESIS_P_DESIRED = (0.447, -0.251, 0.431)
#: Kinova's maximum Cartesian translation speed [m/s] (thesis Table 2).
MAX_TOOL_SPEED = 0.5

ADMITTANCE_LAWS = ("thesis", "tracking")
PUSH_PROFILES = ("none", "impulse", "constant", "hold_release")
HUMAN_MODES = ("none", "collision", "clamping")
TASKS = ("cartesian", "joint_admittance")


def _vec3(x: float, y: float | None = None, z: float | None = None):
    values = [x, x if y is None else y, x if z is None else z]
    return dc.field(default_factory=lambda: list(values))


@dc.dataclass
class AdmittanceConfig:
    """Virtual dynamics of the admittance filter, per Cartesian axis (x, y, z)."""

    mass: list[float] = _vec3(2.0)  # [kg] virtual mass M (thesis Table 7)
    damping: list[float] = _vec3(25.0)  # [N s/m] B (thesis section 6.2.3)
    stiffness: list[float] = _vec3(150.0)  # [N/m] K (thesis section 6.2.3)
    law: str = "thesis"  # "thesis" (section 5.4.5 code) or "tracking" (eq. 6.1)


@dc.dataclass
class CartesianPdConfig:
    """Cartesian PD gains (thesis section 6: kp_pos 1800, kp_ori 200; eqs. 5.9-5.10)."""

    kp_position: float = 1800.0  # [N/m]
    kp_orientation: float = 200.0  # [N m/rad]
    kd_position: float | None = None  # [N s/m]; None: 1.6 sqrt(kp_position), eq. 5.9
    kd_orientation: float | None = None  # [N m s/rad]; None: 0.4 sqrt(kp_orientation), eq. 5.10
    nullspace: bool = True  # null-space posture/damping term for the redundant joint


@dc.dataclass
class TrajectoryConfig:
    """Straight Cartesian line of the tool flange at constant speed (thesis eqs. 6.2-6.3)."""

    start: list[float] = dc.field(default_factory=lambda: list(THESIS_P_HOME))  # [m]
    goal: list[float] = dc.field(default_factory=lambda: list(THESIS_P_DESIRED))  # [m]
    speed: float = 0.03  # [m/s] (thesis section 6.2: 3 cm/s)
    start_time: float = 0.5  # [s] hold at start before moving


@dc.dataclass
class PushConfig:
    """A person pushing the tool (force on the tool, in the world frame)."""

    profile: str = "none"  # none | impulse | constant | hold_release
    force: list[float] = dc.field(default_factory=lambda: [0.0, 10.0, 0.0])  # [N]
    start: float = 0.5  # [s]
    duration: float = 2.0  # [s] how long the force acts (impulse: its width)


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


@dc.dataclass
class SafetyConfig:
    force_limit: float = 35.0  # [N] stop threshold (thesis section 6.2.2)
    stop: bool = True  # latch a stop when the estimated contact force passes force_limit


@dc.dataclass
class EstimatorConfig:
    """Generalised-momentum observer and the imperfections of the joint torque signals."""

    gain: float = 200.0  # [1/s] observer bandwidth
    noise_std: float = 0.0  # [N m] white noise on the joint torque signal
    bias: list[float] = dc.field(default_factory=lambda: [0.0] * 7)  # [N m] per joint
    cutoff_hz: float = 0.0  # [Hz] first-order low-pass on the force; 0: none
    deadband: float = 0.0  # [N] forces below this magnitude read as zero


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


@dc.dataclass
class ScenarioConfig:
    """Everything a simulation needs. Field names are the public config keys."""

    name: str = "custom"
    task: str = "cartesian"  # cartesian | joint_admittance
    duration: float = 10.0  # [s] simulated time
    seed: int = 0
    log_period: float = 0.002  # [s] sample period of the loggers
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

    def validate(self) -> "ScenarioConfig":
        """Check every bound; raise a ``HrisafeError`` naming the key, its bound and the value."""
        _check_choice("task", self.task, TASKS)
        _check_positive("duration", self.duration)
        _check_positive("log_period", self.log_period)
        a = self.admittance
        _check_choice("admittance.law", a.law, ADMITTANCE_LAWS)
        _check_vec("admittance.mass", a.mass, lower=0.0, strict=True)
        _check_vec("admittance.damping", a.damping, lower=0.0)
        _check_vec("admittance.stiffness", a.stiffness, lower=0.0)
        pd = self.cartesian_pd
        _check_positive("cartesian_pd.kp_position", pd.kp_position)
        _check_positive("cartesian_pd.kp_orientation", pd.kp_orientation)
        for key in ("kd_position", "kd_orientation"):
            if getattr(pd, key) is not None:
                _check_positive(f"cartesian_pd.{key}", getattr(pd, key), allow_zero=True)
        t = self.trajectory
        for key in ("start", "goal"):
            p = _check_vec(f"trajectory.{key}", getattr(t, key))
            reach = float(np.linalg.norm(p - np.asarray(SHOULDER_POINT)))
            if reach > MAX_REACH:
                raise ParameterError(
                    f"trajectory.{key} {p.tolist()} is {reach:.3f} m from the shoulder; "
                    f"the Gen3 reaches at most {MAX_REACH} m"
                )
        _check_positive("trajectory.speed", t.speed)
        if t.speed > MAX_TOOL_SPEED:
            raise ParameterError(
                f"trajectory.speed must be <= {MAX_TOOL_SPEED} m/s (Kinova's Cartesian limit); "
                f"got {t.speed:g}"
            )
        _check_positive("trajectory.start_time", t.start_time, allow_zero=True)
        p = self.push
        _check_choice("push.profile", p.profile, PUSH_PROFILES)
        _check_vec("push.force", p.force)
        _check_positive("push.start", p.start, allow_zero=True)
        _check_positive("push.duration", p.duration)
        h = self.human
        _check_choice("human.mode", h.mode, HUMAN_MODES)
        _check_vec("human.position", h.position)
        _check_positive("human.stiffness_scale", h.stiffness_scale)
        _check_positive("human.mass_scale", h.mass_scale)
        _check_vec("human.contact_offset", h.contact_offset)
        if not math.isfinite(h.approach_angle) or abs(h.approach_angle) >= math.pi / 2:
            raise ParameterError(
                f"human.approach_angle must be in (-pi/2, pi/2) rad; got {h.approach_angle!r}"
            )
        from hrisafe.models.body_regions import load_region

        load_region(h.region, h.table)  # raises UnknownNameError listing the valid names
        _check_positive("safety.force_limit", self.safety.force_limit)
        e = self.estimator
        _check_positive("estimator.gain", e.gain)
        _check_positive("estimator.noise_std", e.noise_std, allow_zero=True)
        _check_vec("estimator.bias", e.bias, size=7)
        _check_positive("estimator.cutoff_hz", e.cutoff_hz, allow_zero=True)
        _check_positive("estimator.deadband", e.deadband, allow_zero=True)
        self.world.validate("world")
        self.sensing.validate("sensing")
        j = self.joint_admittance
        if j.joint not in range(1, 8):
            raise ParameterError(f"joint_admittance.joint must be in 1..7; got {j.joint}")
        keys = ("inertia", "damping", "stiffness", "min_stiffness", "softening_torque")
        for key in (*keys, "recovery_rate"):
            _check_positive(f"joint_admittance.{key}", getattr(j, key))
        if j.min_stiffness > j.stiffness:
            raise ParameterError(
                f"joint_admittance.min_stiffness must be <= joint_admittance.stiffness "
                f"({j.stiffness:g}); got {j.min_stiffness:g}"
            )
        return self


# ----------------------------------------------------------------------------------------------
# Loading and dumping


def scenario_dir() -> Path:
    """Folder of the built-in scenario library (package data)."""
    return Path(str(resources.files("hrisafe.diagrams").joinpath("scenarios")))


def builtin_scenarios() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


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
    path = Path(scenario)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise ConfigError(f"scenario file {str(path)!r} does not exist")
        data = _read_yaml_mapping(path)
        data.setdefault("name", path.stem)
    else:
        names = builtin_scenarios()
        if str(scenario) not in names:
            raise UnknownNameError("scenario", str(scenario), names)
        data = _read_yaml_mapping(scenario_dir() / f"{scenario}.yaml")
        data.setdefault("name", str(scenario))
    if config_file is not None:
        config_path = Path(config_file)
        if not config_path.is_file():
            raise ConfigError(f"config file {str(config_path)!r} does not exist")
        _deep_merge(data, _read_yaml_mapping(config_path), prefix="")
    for item in overrides:
        _apply_override(data, item)
    return config_from_dict(data)


def config_from_dict(data: dict) -> ScenarioConfig:
    """Build and validate a :class:`ScenarioConfig` from a plain mapping (strict keys)."""
    data = _broadcast_vectors(ScenarioConfig, dict(data), prefix="")
    try:
        cfg = yaml_load_typed(schema=ScenarioConfig, data=yaml_dump(data))
    except (RuntimeError, ValueError, TypeError) as err:
        # pydrake raises RuntimeError on shape mismatches and ValueError/TypeError when a value
        # cannot be converted (``duration: abc``); name the offending key in every case.
        raise ConfigError(f"bad scenario config: {_explain(err, data)}") from None
    return cfg.validate()


def _explain(err: Exception, data: dict) -> str:
    """The loader's message, prefixed with the key whose value it could not convert."""
    text = str(err)
    if isinstance(err, RuntimeError):
        return text
    for key, value in _flatten(data):
        if isinstance(value, str) and repr(value) in text:
            return f"{key}: {text}"
    return text


def _flatten(data: dict, prefix: str = ""):
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def dump_scenario(cfg: ScenarioConfig) -> str:
    """The resolved config as YAML text, loadable by :func:`load_scenario`."""
    return yaml_dump_typed(cfg)


def to_dict(cfg) -> dict:
    """A dataclass config as a plain nested dict."""
    return dc.asdict(cfg)


def _read_yaml_mapping(path: Path) -> dict:
    try:
        data = yaml_load(filename=str(path))
    except RuntimeError as err:
        raise ConfigError(f"cannot parse {str(path)!r}: {err}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{str(path)!r} must hold a mapping of config keys")
    return data


def _deep_merge(base: dict, extra: dict, prefix: str) -> None:
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            _deep_merge(base[key], value, prefix=f"{prefix}{key}.")
        else:
            base[key] = value


def _apply_override(data: dict, item: str) -> None:
    if "=" not in item:
        raise ConfigError(f"--set takes dotted.key=value; got {item!r}")
    key, _, text = item.partition("=")
    parts = key.strip().split(".")
    hints = _field_types(ScenarioConfig)
    node = data
    for i, part in enumerate(parts):
        if part not in hints:
            known = sorted(hints)
            where = ".".join(parts[:i]) or "the top level"
            raise UnknownNameError(f"config key at {where}", part, known)
        hint = hints[part]
        if i == len(parts) - 1:
            try:
                value = yaml_load(data=f"value: {text}")["value"]
            except RuntimeError as err:
                raise ConfigError(f"cannot parse value of {key}: {text!r} ({err})") from None
            node[part] = _coerce_numbers(value) if hint is not str else value
        else:
            if not dc.is_dataclass(hint):
                raise ConfigError(f"{'.'.join(parts[: i + 1])} is not a section; got {key!r}")
            node = node.setdefault(part, {})
            hints = _field_types(hint)


def _coerce_numbers(value):
    """YAML 1.1 reads ``1e3`` as a string; turn such strings (and lists of them) into floats."""
    if isinstance(value, list):
        return [_coerce_numbers(v) for v in value]
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _field_types(cls) -> dict[str, object]:
    return typing.get_type_hints(cls)


def _broadcast_vectors(cls, data: dict, prefix: str) -> dict:
    """Repeat scalars given for 3-vector fields; recurse into sections; reject unknown keys."""
    hints = _field_types(cls)
    for key, value in list(data.items()):
        if key not in hints:
            raise UnknownNameError(
                f"config key in {prefix.rstrip('.') or 'the top level'}", key, hints
            )
        hint = hints[key]
        if dc.is_dataclass(hint):
            if not isinstance(value, dict):
                raise ConfigError(f"{prefix}{key} must be a mapping of keys; got {value!r}")
            data[key] = _broadcast_vectors(hint, dict(value), prefix=f"{prefix}{key}.")
        elif typing.get_origin(hint) is list and isinstance(value, int | float):
            size = len(getattr(cls(), key))
            data[key] = [float(value)] * size
    return data


def _check_choice(key: str, value: str, choices: typing.Sequence[str]) -> None:
    if value not in choices:
        raise UnknownNameError(key, value, choices)


def _check_positive(key: str, value: float, allow_zero: bool = False) -> None:
    if not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(f"{key} must be a finite number; got {value!r}")
    if value < 0 or (value == 0 and not allow_zero):
        raise ParameterError(f"{key} must be {'>=' if allow_zero else '>'} 0; got {value:g}")


def _check_vec(key: str, value, size: int = 3, lower: float | None = None, strict=False):
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ParameterError(f"{key} must have {size} values; got {len(value)} ({value!r})")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{key} must be finite; got {value!r}")
    if lower is not None:
        bad = arr <= lower if strict else arr < lower
        if np.any(bad):
            raise ParameterError(f"{key} must be {'>' if strict else '>='} {lower:g}; got {value}")
    return arr
