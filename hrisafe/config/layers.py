"""A scenario resolved as a stack of YAML layers, each merged by Drake's ``yaml_load_typed``.

Layers are the dataclass defaults, a built-in scenario (``hrisafe/scenarios/<name>.yaml``) or a
YAML file, an optional ``--config`` file and each ``--set dotted.key=value``
(:func:`load_scenario`). Each is checked against the schema before it is merged
(:func:`hrisafe.config.schema.checked_mapping`), and the result section by section; an error
names the key and the layer that set it (``file.yaml:12:14``, ``--set key=value``).
"""

import contextlib
import dataclasses as dc
import typing
from importlib import resources
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump, yaml_dump_typed, yaml_load_data, yaml_load_typed

from hrisafe.config.schema import checked_mapping, kind_of, leaf_keys, yaml_marks
from hrisafe.config.sections import ScenarioConfig
from hrisafe.defaults import MAX_DURATION
from hrisafe.errors import ConfigError, HrisafeError, ParameterError, UnknownNameError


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
        return list(leaf_keys(self.data))


def scenario_dir() -> Path:
    """Folder of the built-in scenario library (package data)."""
    return Path(str(resources.files("hrisafe").joinpath("scenarios")))


def builtin_scenarios() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def scenario_layer(scenario: str | Path) -> ConfigLayer:
    """The layer of a built-in scenario name or a scenario YAML file (``name`` defaulted)."""
    if not str(scenario).strip():  # Path("") is the working folder: say what was given
        raise ConfigError(
            f"the scenario name is empty ({str(scenario)!r}); give a built-in scenario name "
            f"({', '.join(builtin_scenarios()[:3])}, ...: hrisafe scenarios lists them) or a "
            ".yaml scenario file"
        )
    path = Path(scenario)
    if path.suffix in (".yaml", ".yml"):
        layer = file_layer(path, what="scenario file")
    else:
        names = builtin_scenarios()
        if str(scenario) not in names and path.exists():  # a file or folder, not a name
            raise ConfigError(
                f"scenario {str(scenario)!r} is a {'folder' if path.is_dir() else 'file'}, not a "
                "built-in scenario name or a .yaml scenario file"
            )
        if str(scenario) not in names:
            raise UnknownNameError("scenario", str(scenario), names)
        layer = file_layer(scenario_dir() / f"{scenario}.yaml", what="scenario")
    if "name" not in layer.data:
        layer.data["name"] = path.stem
    return layer


def file_layer(path: str | Path, what: str = "config file") -> ConfigLayer:
    """A YAML file as a layer; a missing, unreadable or malformed file is a ``ConfigError``."""
    return text_layer(_file_text(path, what), source=str(path))


def yaml_file_data(path: str | Path, what: str) -> object:
    """The data of a YAML file (any shape), with the errors of :func:`file_layer`."""
    text = _file_text(path, what)
    with _yaml_errors(str(path)):
        return yaml_load_data(text)


def load_named_yaml(
    name_or_path: str | Path,
    *,
    what: str,
    folder: Path,
    names: typing.Sequence[str],
    parse: typing.Callable[[object, str], typing.Any],
):
    """``parse(data, where)`` of a built-in YAML file by name (``folder/<name>.yaml``) or of a
    ``.yaml``/``.yml`` path; every error of the content names the file.

    Raises:
        UnknownNameError: a name that is not one of ``names``.
        ConfigError: a missing, unreadable or malformed file.
        HrisafeError: whatever ``parse`` raises, located at the file.
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        if str(name_or_path) not in names:
            raise UnknownNameError(what, str(name_or_path), list(names))
        path = folder / f"{name_or_path}.yaml"
    data = yaml_file_data(path, what=f"{what} file")
    try:
        return parse(data, str(path))
    except HrisafeError as err:
        if str(path) in str(err):
            raise
        raise err.at(str(path)) from None


def _file_text(path: str | Path, what: str) -> str:
    path = Path(path)
    if not path.is_file():
        state = "is a folder" if path.is_dir() else "does not exist"
        raise ConfigError(f"{what} {str(path)!r} {state}")
    try:
        return path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"cannot read {what} {str(path)!r}: {err.strerror}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{what} {str(path)!r} is not UTF-8 text") from None


@contextlib.contextmanager
def _yaml_errors(source: str):
    """A YAML parse error as a one-line ``ConfigError`` naming ``source`` (and line:column)."""
    try:
        yield
    except yaml.MarkedYAMLError as err:
        raise ConfigError(_yaml_syntax_message(err, source)) from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{source}: YAML error: {' '.join(str(err).split())}") from None


def text_layer(text: str, source: str = "config text") -> ConfigLayer:
    """YAML text as a layer; syntax errors name the line and column."""
    with _yaml_errors(source):
        data = yaml_load_data(text)
        marks = yaml_marks(yaml.compose(text, Loader=yaml.SafeLoader))
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source} must hold a mapping of config keys; got a {kind_of(data)} ({data!r:.40})"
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
        data = checked_mapping(type(cfg), layer.data, prefix="")
    except HrisafeError as err:
        raise err.at(layer.where(err.key)) from None
    if "regions" in (data.get("schedule") or {}):  # a schedule's regions are replaced whole
        cfg = dc.replace(cfg, schedule=dc.replace(cfg.schedule, regions={}))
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

    Runs no Drake simulation (Drake's YAML loader reads the layers; nothing is built).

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
    the ``--set`` overrides together): ambiguous, since such a file may mean the stop threshold
    by ``safety.force_limit`` (:class:`SafetyConfig` keeps the two apart)."""
    safety = data.get("safety") if isinstance(data, dict) else None
    if isinstance(safety, dict) and "force_limit" in safety and "stop_threshold" not in safety:
        raise ConfigError(
            f"{source}: safety.force_limit ({safety['force_limit']!r}) is given without "
            "safety.stop_threshold: safety.force_limit is the contact-force limit the stop "
            "protects and safety.stop_threshold the force that trips the stop (a file that "
            "means the threshold by safety.force_limit: rename it to safety.stop_threshold); "
            "give safety.stop_threshold too",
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
