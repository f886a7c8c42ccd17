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

import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hrisafe.config import load_scenario
from hrisafe.errors import ConfigError
from hrisafe.optimization.design.design_io import (
    is_number,
    one_line,
    read_json,
    read_text,
    require_keys,
    sha256_text,
)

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
    folder = Path(path)
    if not folder.is_dir():
        raise ConfigError(f"{what} {str(folder)!r} is not a folder")
    yaml_path = folder / "scenario.yaml"
    text = read_text(yaml_path, what)
    try:
        cfg = load_scenario(yaml_path)
    except (ValueError, RuntimeError) as err:  # HrisafeError, or the YAML schema loader's own
        raise ConfigError(f"{what}: {str(yaml_path)!r}: {one_line(err)}") from None
    summary_path = folder / "summary.json"
    summary = read_json(summary_path, what)
    require_keys(summary, REQUIRED_SUMMARY_KEYS, summary_path, what)
    for key in ("peak_contact_force_N", "peak_estimated_force_N"):
        if not is_number(summary[key]):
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


def _read_log(path: Path, what: str) -> dict:
    if not path.is_file():
        raise ConfigError(f"{what}: {str(path)!r} is missing")
    try:
        with np.load(path, allow_pickle=False) as npz:
            log = {k: np.asarray(npz[k]) for k in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise ConfigError(
            f"{what}: {str(path)!r} is not a readable .npz log: {one_line(err)}"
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
