"""Uncertainty sets: how the world may differ from the model, as distributions over config keys.

An uncertainty set is a strict YAML file (unknown keys are errors): ``name``, ``description``,
``parameters`` (each a numeric scenario key with its ``distribution``, bounds and ``source``) and
named ``corners`` (worlds with a few keys at fixed values). The format, with an example:
docs/configuration.md, section "Uncertainty sets".

``uniform`` draws in [low, high]; ``integer`` a whole number in [low, high] (both included);
``normal`` a normal (``mean``, ``std``) truncated to [low, high]; ``fixed`` always ``value``.
Every single fault at its bounds is a corner too (:meth:`UncertaintySet.corners`): each
parameter alone at each bound that differs from the nominal value, every other key nominal.

Sampling is deterministic: world ``i`` of seed ``s`` is drawn from its own stream
``SeedSequence([s, i])`` in the parameters' sorted order, so a campaign's worlds do not depend
on how many workers run them or in which order. The world's noise seed (``seed``) comes from the
same stream.
"""

import dataclasses as dc
import math
import typing
from importlib import resources
from pathlib import Path

import numpy as np

from hrisafe.analysis.single_faults import is_fault_list
from hrisafe.config import ScenarioConfig, load_named_yaml
from hrisafe.config.schema import refuse_moved_key
from hrisafe.errors import (
    ConfigError,
    ParameterError,
    UnknownNameError,
    require_in_range,
)

DISTRIBUTIONS = ("uniform", "integer", "normal", "fixed")
_PARAMETER_KEYS = {"distribution", "low", "high", "mean", "std", "value", "per_joint", "source"}
_TOP_KEYS = {"name", "description", "parameters", "corners"}


@dc.dataclass(frozen=True)
class Parameter:
    """One uncertain config key and its distribution (module docstring)."""

    key: str  # dotted scenario key, e.g. "sensing.torque_bias"
    distribution: str
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    value: float | None = None
    per_joint: bool = False
    source: str = ""

    def bounds(self) -> tuple[float, float]:
        """The values the parameter can take: [low, high], or the fixed value twice."""
        if self.distribution == "fixed":
            return float(self.value), float(self.value)
        return float(self.low), float(self.high)

    def draw(self, rng: np.random.Generator, size: int | None):
        """One value (``size`` None) or ``size`` values."""
        n = 1 if size is None else size
        if self.distribution == "uniform":
            x = rng.uniform(self.low, self.high, n)
        elif self.distribution == "integer":
            x = rng.integers(int(self.low), int(self.high), n, endpoint=True)
        elif self.distribution == "normal":
            # Truncated normal by inverting its CDF on a uniform draw (exact, no rejection).
            from scipy.special import ndtr, ndtri  # deferred: a lone run's verdict needs no scipy

            a, b = ((self.low - self.mean) / self.std, (self.high - self.mean) / self.std)
            u = rng.uniform(ndtr(a), ndtr(b), n)
            x = np.clip(self.mean + self.std * ndtri(u), self.low, self.high)
        else:
            x = np.full(n, self.value)
        values = [int(v) for v in x] if self.distribution == "integer" else [float(v) for v in x]
        return values[0] if size is None else values


@dc.dataclass(frozen=True)
class World:
    """One world of a campaign: a name, a sample index (None for a corner) and its key values."""

    name: str
    sample: int | None
    values: dict


@dc.dataclass(frozen=True)
class UncertaintySet:
    """A parsed uncertainty set (module docstring)."""

    name: str
    description: str
    parameters: tuple[Parameter, ...]
    named_corners: dict = dc.field(default_factory=dict)

    def sample(self, base: ScenarioConfig, seed: int, index: int) -> World:
        """World ``index`` of ``seed``: every parameter drawn from its own stream."""
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), int(index)])))
        values = {}
        for p in sorted(self.parameters, key=lambda p: p.key):
            size = len(_get(base, p.key)) if p.per_joint else None
            values[p.key] = p.draw(rng, size)
        values["seed"] = int(rng.integers(0, 2**31 - 1))
        return World(f"sample_{index}", index, values)

    def corners(self, base: ScenarioConfig) -> list[World]:
        """The named corners, then each parameter alone at each bound unlike its nominal value."""
        worlds = [World(name, None, dict(values)) for name, values in self.named_corners.items()]
        for p in sorted(self.parameters, key=lambda p: p.key):
            nominal = np.asarray(_get(base, p.key), dtype=float)
            for bound in sorted(set(p.bounds())):
                if np.all(nominal == bound):
                    continue
                value = int(bound) if p.distribution == "integer" else float(bound)
                worlds.append(World(f"{p.key}={value:g}", None, {p.key: value}))
        return worlds

    def apply(self, base: ScenarioConfig, world: World) -> ScenarioConfig:
        """``base`` with the world's values that apply to it (:func:`applies`; lists broadcast
        from scalars), validated."""
        return with_values(base, applicable(world.values, base))


def applies(key: str, cfg: ScenarioConfig) -> bool:
    """Whether ``key`` can change a run of ``cfg``: a person's band needs a person there, and the
    clamping gap (``human.wall_gap``) a person who is clamped."""
    if key.startswith("human.") and cfg.human.mode == "none":
        return False
    return not (key == "human.wall_gap" and cfg.human.mode != "clamping")


def applicable(values: typing.Mapping[str, typing.Any], cfg: ScenarioConfig) -> dict:
    """The entries of ``values`` that apply to ``cfg`` (the noise ``seed`` always does)."""
    return {k: v for k, v in values.items() if k == "seed" or applies(k, cfg)}


# ----------------------------------------------------------------------------------------------
# Applying values to a config


def _get(cfg, key: str):
    """The value of dotted ``key`` in ``cfg``; an unknown key lists the known ones."""
    node = cfg
    for part in key.split("."):
        names = [f.name for f in dc.fields(node)] if dc.is_dataclass(node) else []
        if part not in names:
            raise UnknownNameError(f"config key in {key!r}", part, names)
        node = getattr(node, part)
    return node


def with_values(cfg: ScenarioConfig, values: typing.Mapping[str, typing.Any]) -> ScenarioConfig:
    """A copy of ``cfg`` with dotted ``key: value`` pairs set (a scalar fills a list key)."""
    out = cfg
    for key, value in values.items():
        refuse_moved_key(key, value)  # an old estimator key names its sensing replacement
        out = _replace(out, key.split("."), value, key)
    return out.validate()


def _replace(node, parts: list[str], value, key: str):
    names = {f.name for f in dc.fields(node)}
    if parts[0] not in names:
        raise UnknownNameError(f"config key in {key!r}", parts[0], names)
    current = getattr(node, parts[0])
    if len(parts) > 1:
        if not dc.is_dataclass(current):
            raise ConfigError(f"{key}: {parts[0]!r} is not a section")
        new = _replace(current, parts[1:], value, key)
    elif dc.is_dataclass(current):
        raise ConfigError(f"{key} is a section; give one of its keys")
    elif isinstance(current, list):
        new = (
            [float(v) for v in value] if isinstance(value, list) else [float(value)] * len(current)
        )
        if len(new) != len(current):
            raise ParameterError(f"{key} must have {len(current)} values; got {len(new)}")
    else:
        new = value
    return dc.replace(node, **{parts[0]: new})


# ----------------------------------------------------------------------------------------------
# Loading


def uncertainty_dir() -> Path:
    """Folder of the built-in uncertainty sets (package data)."""
    return Path(str(resources.files("hrisafe").joinpath("uncertainty")))


def builtin_uncertainty_sets() -> list[str]:
    """Names of the built-in uncertainty sets (the fault lists beside them left out)."""
    return sorted(p.stem for p in uncertainty_dir().glob("*.yaml") if not is_fault_list(p))


def load_uncertainty(name_or_path: str | Path, base: ScenarioConfig | None = None):
    """A built-in set by name, or a YAML file; checked against ``base`` (default config)."""
    return load_named_yaml(
        name_or_path,
        what="uncertainty set",
        folder=uncertainty_dir(),
        names=builtin_uncertainty_sets(),
        parse=lambda data, where: parse_uncertainty(data, base or ScenarioConfig(), where=where),
    )


def parse_uncertainty(data, base: ScenarioConfig, where: str = "uncertainty set"):
    """Build an :class:`UncertaintySet` from a mapping; every key and bound checked."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where} must hold a mapping with 'parameters'")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise UnknownNameError(f"key of {where}", sorted(unknown)[0], _TOP_KEYS)
    raw = data.get("parameters") or {}
    if not isinstance(raw, dict) or not raw:
        raise ConfigError(f"{where}: 'parameters' must map config keys to distributions")
    parameters = tuple(_parameter(key, spec, base) for key, spec in raw.items())
    # Values are checked on a clamped person, so that every key applies and is checked.
    base = dc.replace(base, human=dc.replace(base.human, mode="clamping"))
    corners = data.get("corners") or {}
    if not isinstance(corners, dict):
        raise ConfigError(f"{where}: 'corners' must map names to {{key: value}} mappings")
    named = {}
    for name, values in corners.items():
        if not isinstance(values, dict) or not values:
            raise ConfigError(f"{where}: corner {name!r} must map config keys to values")
        with_values(base, values)  # every key and value checked now, not mid-campaign
        named[str(name)] = dict(values)
    result = UncertaintySet(
        str(data.get("name", Path(where).stem)), str(data.get("description", "")), parameters, named
    )
    for world in result.corners(base):
        result.apply(base, world)
    return result


def _parameter(key: str, spec, base: ScenarioConfig) -> Parameter:
    refuse_moved_key(key, spec)
    if not isinstance(spec, dict):
        raise ConfigError(f"parameter {key}: give a mapping with 'distribution'; got {spec!r}")
    unknown = set(spec) - _PARAMETER_KEYS
    if unknown:
        raise UnknownNameError(f"field of parameter {key}", sorted(unknown)[0], _PARAMETER_KEYS)
    kind = spec.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise UnknownNameError(f"distribution of {key}", str(kind), DISTRIBUTIONS)
    needed = {
        "uniform": ("low", "high"),
        "integer": ("low", "high"),
        "normal": ("mean", "std", "low", "high"),
        "fixed": ("value",),
    }[kind]
    for field in needed:
        if not isinstance(spec.get(field), int | float) or isinstance(spec.get(field), bool):
            raise ParameterError(f"parameter {key} ({kind}) needs a number '{field}'")
    p = Parameter(
        key=key,
        distribution=kind,
        **{f: float(spec[f]) for f in needed},
        per_joint=bool(spec.get("per_joint", False)),
        source=str(spec.get("source", "")),
    )
    if kind != "fixed":
        require_in_range(f"parameter {key} high", p.high, lower=p.low)
    if kind == "normal":
        require_in_range(f"parameter {key} std", p.std, lower=0.0, lower_inclusive=False)
    current = _get(base, key)  # raises on an unknown key
    if p.per_joint and not isinstance(current, list):
        raise ParameterError(f"parameter {key}: per_joint needs a list key; {key} is a scalar")
    if kind == "integer" and not isinstance(current, int):
        raise ParameterError(f"parameter {key}: 'integer' needs a whole-number key")
    return p


# ----------------------------------------------------------------------------------------------
# The scenario approach


def samples_needed(epsilon: float, beta: float) -> int:
    """Worlds without a violation that bound P(violation) <= epsilon with confidence 1 - beta.

    N >= ln(beta) / ln(1 - epsilon) (Campi and Garatti's scenario approach for a fixed design:
    the chance that N independent worlds all pass when P(violation) > epsilon is below
    (1 - epsilon)^N <= beta).
    """
    require_in_range(
        "epsilon", epsilon, lower=0.0, upper=1.0, lower_inclusive=False, upper_inclusive=False
    )
    require_in_range(
        "beta", beta, lower=0.0, upper=1.0, lower_inclusive=False, upper_inclusive=False
    )
    return int(math.ceil(math.log(beta) / math.log1p(-epsilon)))


def violation_bound(runs: int, violations: int, beta: float) -> float:
    """Upper bound on P(violation) at confidence 1 - beta after ``violations`` of ``runs``.

    The one-sided Clopper-Pearson (exact binomial) bound: the epsilon at which k or fewer
    violations in N worlds has probability beta; 1 - beta^(1/N) when k = 0.
    """
    if runs <= 0:
        return 1.0
    if violations >= runs:
        return 1.0
    # The beta quantile is scipy.special's betaincinv (scipy.stats.beta.ppf is the same
    # function); deferred, as scipy's import is most of a lone run's verdict start-up.
    from scipy.special import betaincinv

    return float(betaincinv(violations + 1, runs - violations, 1.0 - beta))


def violation_interval(runs: int, violations: int, confidence: float) -> tuple[float, float]:
    """The exact (Clopper-Pearson) two-sided interval on P(violation) at ``confidence``.

    ``violations`` of ``runs`` worlds violate; (0, 1) without worlds. The ends are the beta
    distribution's quantiles (alpha = 1 - confidence split evenly), as
    ``scipy.stats.binomtest(k, n).proportion_ci(confidence, "exact")`` gives them.
    """
    if runs <= 0:
        return (0.0, 1.0)
    from scipy.special import betaincinv  # deferred, as in violation_bound

    alpha = 1.0 - confidence
    k, n = violations, runs
    low = 0.0 if k == 0 else float(betaincinv(k, n - k + 1, alpha / 2.0))
    high = 1.0 if k >= n else float(betaincinv(k + 1, n - k, 1.0 - alpha / 2.0))
    return (low, high)
