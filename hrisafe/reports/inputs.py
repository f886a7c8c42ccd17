"""Reading the files a report is built from: run folders and a design folder, checked.

A **run folder** (``hrisafe simulate --out``, :func:`hrisafe.diagrams.simulate.run_scenario`)
holds ``scenario.yaml`` (the resolved config), ``summary.json`` and ``log.npz``. A **design
folder** (``hrisafe optimize --out``) holds ``design.json``, ``design.yaml``, ``pareto.csv``
and ``runs/<scenario>/`` run folders.

Every problem (a missing file, a file that does not parse, a missing key, a log without the
signals the report plots) raises :class:`~hrisafe.errors.ConfigError` with a one-line message
that names the file, what was expected and what was found, before any output is written.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hrisafe.errors import ConfigError

#: Keys of ``summary.json`` the report reads (a subset of simulate.SUMMARY_KEYS).
REQUIRED_SUMMARY_KEYS = (
    "scenario",
    "peak_contact_force_N",
    "peak_estimated_force_N",
    "stop_threshold_N",
    "force_limit_N",
    "within_force_limit",
    "stopped",
    "stop_time_s",
    "max_joint_torque_Nm",
    "body_region",
)
#: Signals of ``log.npz`` the report reads.
REQUIRED_SIGNALS = ("time", "contact_force", "estimated_force", "joint_torque")
#: The three metrics ``predicted`` and ``verified`` of design.json carry.
DESIGN_METRICS = ("steady_error_m", "peak_contact_force_N", "settling_time_s")
#: Keys of ``design.json`` the report reads.
REQUIRED_DESIGN_KEYS = ("gains", "predicted", "verified", "force_limit_N", "certificates")


@dataclass
class RunFolder:
    """One run folder, read and checked.

    Attributes:
        path: the folder.
        name: the scenario name (``summary["scenario"]``).
        scenario_text: ``scenario.yaml`` as written (the resolved config).
        config: it, parsed (:class:`hrisafe.config.ScenarioConfig`).
        summary: ``summary.json``.
        log: ``log.npz`` as ``{signal: array}``.
        config_hash: sha256 (hex) of ``scenario_text`` (UTF-8).
    """

    path: Path
    name: str
    scenario_text: str
    config: object
    summary: dict
    log: dict
    config_hash: str


@dataclass
class DesignFolder:
    """A design written by ``hrisafe optimize --out DIR``, read and checked.

    Attributes:
        path: the folder.
        design: ``design.json``.
        design_yaml: ``design.yaml`` text.
        config_hash: sha256 (hex) of ``design_yaml`` (UTF-8).
        pareto_header, pareto_rows: ``pareto.csv`` (rows as floats; NaN for empty cells);
            empty when the folder has no ``pareto.csv``.
        run_dirs: the folders ``runs/<scenario>/`` holding a ``summary.json``, in the order of
            ``design["verified"]["runs"]`` (then any others, by name).
    """

    path: Path
    design: dict
    design_yaml: str
    config_hash: str
    pareto_header: list[str] = field(default_factory=list)
    pareto_rows: list[list[float]] = field(default_factory=list)
    run_dirs: list[Path] = field(default_factory=list)


def sha256_text(text: str) -> str:
    """sha256 (hex) of ``text`` encoded as UTF-8."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _one_line(err) -> str:
    return " ".join(str(err).split())


def _read_text(path: Path, what: str) -> str:
    if not path.is_file():
        raise ConfigError(f"{what}: {str(path)!r} is missing")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{what}: cannot read {str(path)!r}: {_one_line(err)}") from None


def _read_json(path: Path, what: str) -> dict:
    text = _read_text(path, what)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ConfigError(
            f"{what}: {str(path)!r} is not valid JSON (line {err.lineno}, column {err.colno}: "
            f"{err.msg})"
        ) from None
    if not isinstance(data, dict):
        raise ConfigError(
            f"{what}: {str(path)!r} must hold a JSON object; got {type(data).__name__}"
        )
    return data


def _require_keys(data: dict, keys, path: Path, what: str) -> None:
    missing = [k for k in keys if k not in data]
    if missing:
        raise ConfigError(
            f"{what}: {str(path)!r} lacks key(s) {', '.join(missing)}; "
            f"has {', '.join(sorted(data)) or 'none'}"
        )


# ----------------------------------------------------------------------------------------------
# Run folders


def load_run(path: str | os.PathLike, what: str = "--run") -> RunFolder:
    """Read and check a run folder (module docstring).

    Args:
        path: the folder.
        what: how the folder was named by the user (for messages), e.g. ``--run``.

    Raises:
        ConfigError: one line naming the file and the problem.
    """
    from hrisafe.config import load_scenario

    folder = Path(path)
    if not folder.is_dir():
        raise ConfigError(f"{what} {str(folder)!r} is not a folder")
    yaml_path = folder / "scenario.yaml"
    text = _read_text(yaml_path, what)
    try:
        cfg = load_scenario(yaml_path)
    except (ValueError, RuntimeError) as err:  # HrisafeError, or the YAML schema loader's own
        raise ConfigError(f"{what}: {str(yaml_path)!r}: {_one_line(err)}") from None
    summary_path = folder / "summary.json"
    summary = _read_json(summary_path, what)
    _require_keys(summary, REQUIRED_SUMMARY_KEYS, summary_path, what)
    for key in ("peak_contact_force_N", "peak_estimated_force_N"):
        if not _is_number(summary[key]):
            raise ConfigError(
                f"{what}: {str(summary_path)!r} key {key} must be a number; got {summary[key]!r}"
            )
    log = _read_log(folder / "log.npz", what)
    return RunFolder(
        path=folder,
        name=str(summary["scenario"]),
        scenario_text=text,
        config=cfg,
        summary=summary,
        log=log,
        config_hash=sha256_text(text),
    )


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _read_log(path: Path, what: str) -> dict:
    if not path.is_file():
        raise ConfigError(f"{what}: {str(path)!r} is missing")
    try:
        with np.load(path, allow_pickle=False) as npz:
            log = {k: np.asarray(npz[k]) for k in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise ConfigError(
            f"{what}: {str(path)!r} is not a readable .npz log: {_one_line(err)}"
        ) from None
    missing = [s for s in REQUIRED_SIGNALS if s not in log]
    if missing:
        raise ConfigError(
            f"{what}: {str(path)!r} lacks signal(s) {', '.join(missing)}; "
            f"has {', '.join(sorted(log)) or 'none'}"
        )
    t = log["time"]
    if t.ndim != 1:
        raise ConfigError(f"{what}: {str(path)!r} 'time' must be 1-D; got shape {t.shape}")
    for name, values in log.items():
        if name != "time" and (values.ndim != 2 or values.shape[0] != t.size):
            raise ConfigError(
                f"{what}: {str(path)!r} signal {name!r} must have shape ({t.size}, k) to match "
                f"'time'; got {values.shape}"
            )
    return log


# ----------------------------------------------------------------------------------------------
# Design folders


def load_design(path: str | os.PathLike, what: str = "--design") -> DesignFolder:
    """Read and check a design folder or its ``design.json`` (module docstring).

    ``design.json`` and ``design.yaml`` are required; ``pareto.csv`` is read when present.

    Raises:
        ConfigError: one line naming the file and the problem.
    """
    p = Path(path)
    if p.is_dir():
        folder, json_path = p, p / "design.json"
    elif p.suffix == ".json":
        folder, json_path = p.parent, p
    else:
        raise ConfigError(
            f"{what} must be a design folder or its design.json; got {str(p)!r}"
            + ("" if p.exists() else " (does not exist)")
        )
    design = _read_json(json_path, what)
    _require_keys(design, REQUIRED_DESIGN_KEYS, json_path, what)
    gains = design["gains"]
    if not isinstance(gains, dict):
        raise ConfigError(f"{what}: {str(json_path)!r} 'gains' must be an object; got {gains!r}")
    for key in ("mass", "damping", "stiffness"):
        values = gains.get(key)
        if not (
            isinstance(values, list) and len(values) == 3 and all(_is_number(v) for v in values)
        ):
            raise ConfigError(
                f"{what}: {str(json_path)!r} gains.{key} must be 3 numbers; got {values!r}"
            )
    for part in ("predicted", "verified"):
        block = design[part]
        if not isinstance(block, dict):
            raise ConfigError(f"{what}: {str(json_path)!r} '{part}' must be an object")
        _require_keys(block, DESIGN_METRICS, json_path, f"{what} ({part})")
    if not isinstance(design["certificates"], dict):
        raise ConfigError(f"{what}: {str(json_path)!r} 'certificates' must be an object")
    for name, cert in design["certificates"].items():
        if not isinstance(cert, dict) or "holds" not in cert:
            raise ConfigError(
                f"{what}: {str(json_path)!r} certificates.{name} must be an object with 'holds'"
                f", 'margin' and 'detail'; got {cert!r}"
            )
    yaml_text = _read_text(folder / "design.yaml", what)
    header, rows = [], []
    pareto = folder / "pareto.csv"
    if pareto.exists():
        header, rows = _read_pareto(pareto, what)
    return DesignFolder(
        path=folder,
        design=design,
        design_yaml=yaml_text,
        config_hash=sha256_text(yaml_text),
        pareto_header=header,
        pareto_rows=rows,
        run_dirs=_design_runs(folder, design),
    )


def _read_pareto(path: Path, what: str) -> tuple[list[str], list[list[float]]]:
    text = _read_text(path, what)
    table = [r for r in csv.reader(text.splitlines()) if r]
    if not table:
        raise ConfigError(f"{what}: {str(path)!r} is empty; expected a header and rows")
    header = [h.strip() for h in table[0]]
    rows = []
    for i, r in enumerate(table[1:], start=2):
        if len(r) != len(header):
            raise ConfigError(
                f"{what}: {str(path)!r} line {i} has {len(r)} cells; the header has {len(header)}"
            )
        row = []
        for cell in r:
            cell = cell.strip()
            try:
                row.append(math.nan if cell in ("", "nan", "NaN", "null") else float(cell))
            except ValueError:
                raise ConfigError(
                    f"{what}: {str(path)!r} line {i}: {cell!r} is not a number"
                ) from None
        rows.append(row)
    return header, rows


def _design_runs(folder: Path, design: dict) -> list[Path]:
    root = folder / "runs"
    if not root.is_dir():
        return []
    found = {p.name: p for p in sorted(root.iterdir()) if (p / "summary.json").is_file()}
    order = list((design.get("verified") or {}).get("runs") or {})
    names = [n for n in order if n in found] + [n for n in found if n not in order]
    return [found[n] for n in names]
