"""The design folder (``hrisafe optimize --out DIR``): what it holds, written and read in one place.

A design folder holds

* ``design.yaml``: the design as a partial scenario (:meth:`GainDesign.to_config_dict`),
  loadable with ``hrisafe simulate SCENARIO --config DIR/design.yaml``;
* ``design.json``: the design record
  (:func:`~hrisafe.optimization.design.record.design_record`; keys :data:`JSON_KEYS` first,
  then extras), with ``config_hash``, the sha256 of ``design.yaml``, and ``assessment``, the verdict
  of :func:`hrisafe.analysis.assessment.assess` and every check behind it;
* ``pareto.csv``: the design re-solved with the force limit as a parameter;
* ``runs/<scenario>/``: one run folder per confirmation scenario.

:func:`load_design` reads a folder back and checks it; every problem raises
:class:`~hrisafe.errors.ConfigError` with one line naming the file and what was found.
"""

from __future__ import annotations

import csv
import dataclasses as dc
import hashlib
import io
import json
import math
import os
from pathlib import Path

from pydrake.common.yaml import yaml_dump

from hrisafe.analysis.assessment import permitted_force_limit
from hrisafe.errors import ConfigError
from hrisafe.io import write_json, write_text
from hrisafe.optimization.design.design_spec import GainDesign

#: Keys of design.json (the contract shared with the report builder).
JSON_KEYS = (
    "gains",
    "predicted",
    "confirmed",
    "force_limit_N",
    "within_limit",
    "certificates",
    "solve_time_s",
    "confirm_time_s",
    "iterations",
    "region",
    "table",
    "law",
    "speed_m_s",
    "redesigns",
    "versions",
    "config_hash",
)
#: Keys of ``design.json`` a reader needs.
REQUIRED_DESIGN_KEYS = ("gains", "predicted", "confirmed", "force_limit_N", "certificates")
#: The three metrics ``predicted`` and ``confirmed`` of design.json carry.
DESIGN_METRICS = ("steady_error_m", "peak_contact_force_N", "settling_time_s")
#: Columns of pareto.csv (SI units in the names), the fields of ``gain_design.ParetoPoint``.
PARETO_COLUMNS = (
    "force_limit_N",
    "steady_error_m",
    "peak_force_N",
    "damping_Ns_m",
    "stiffness_N_m",
    "stop_threshold_N",
)
#: pareto.csv's last column: 1 where the body-region table permits the row's force limit.
PARETO_PERMITTED = "permitted"
DESIGN_YAML_HEADER = (
    "# hrisafe optimize: admittance design (hrisafe.optimization.design.gain_design).\n"
    "# Use with: hrisafe simulate SCENARIO --config design.yaml\n"
    "# safety.stop_threshold is the stop threshold the design assumes, below the force limit\n"
    "# safety.force_limit it protects (null: the body region's own limit); the force overshoots\n"
    "# the threshold by the disturbance and the detection delay. cartesian_pd.force_cap caps the\n"
    "# PD's translational force so the limit holds with the wrench estimate failed (null: none).\n"
    "# The confirmation also pushes the tool with the design's constant disturbance\n"
    "# (GainDesign.apply_to); this file cannot carry it (its direction depends on the scenario).\n"
)


def sha256_text(text: str) -> str:
    """sha256 (hex) of ``text`` encoded as UTF-8."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def design_yaml(design: GainDesign) -> str:
    """design.yaml: the design's scenario keys (gains, speed, region, stop), as YAML text."""
    return DESIGN_YAML_HEADER + yaml_dump(design.to_config_dict())


def pareto_csv(points, permitted: float | None = None) -> str:
    """The Pareto points (``gain_design.ParetoPoint``) as CSV text, :data:`PARETO_COLUMNS`;
    with ``permitted`` [N] (the highest force limit the body-region table permits the region) a
    last column ``permitted``: 1 where the row's force limit is at most that, else 0."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(PARETO_COLUMNS + (() if permitted is None else (PARETO_PERMITTED,)))
    for point in points:
        row = ["" if not math.isfinite(v) else f"{v:.9g}" for v in dc.astuple(point)]
        if permitted is not None:
            row.append("1" if point.force_limit <= permitted else "0")
        w.writerow(row)
    return buf.getvalue()


def write_design_files(folder: Path, design: GainDesign, record: dict, pareto=None) -> str:
    """Write design.yaml, design.json (with ``config_hash``) and pareto.csv into ``folder``.

    Returns:
        The design.json text.
    """
    folder = Path(folder)
    text = design_yaml(design)
    write_text(folder / "design.yaml", text)
    record = {**record, "config_hash": sha256_text(text)}
    write_json(folder / "design.json", record)
    if pareto is not None:
        permitted = permitted_force_limit(design.region, design.table)
        write_text(folder / "pareto.csv", pareto_csv(pareto, permitted))
    return (folder / "design.json").read_text(encoding="utf-8")


# ----------------------------------------------------------------------------------------------
# Reading


@dc.dataclass
class DesignFolder:
    """A design folder, read and checked.

    Attributes:
        path: the folder.
        design: ``design.json``.
        design_yaml: ``design.yaml`` text.
        config_hash: sha256 (hex) of ``design_yaml`` (UTF-8).
        pareto_header, pareto_rows: ``pareto.csv`` (rows as floats; NaN for empty cells);
            empty when the folder has no ``pareto.csv``.
        run_dirs: the folders ``runs/<scenario>/`` holding a ``summary.json``, in the order of
            ``design["confirmed"]["runs"]`` (then any others, by name).
    """

    path: Path
    design: dict
    design_yaml: str
    config_hash: str
    pareto_header: list[str] = dc.field(default_factory=list)
    pareto_rows: list[list[float]] = dc.field(default_factory=list)
    run_dirs: list[Path] = dc.field(default_factory=list)

    @property
    def name(self) -> str:
        """The folder's name (how a design is named in reports and exports)."""
        return self.path.resolve().name


def one_line(err) -> str:
    """An exception's message on one line."""
    return " ".join(str(err).split())


def read_text(path: Path, what: str) -> str:
    """The text of ``path``; ConfigError (naming ``what``) if missing or unreadable."""
    if not path.is_file():
        raise ConfigError(f"{what}: {str(path)!r} is missing")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{what}: cannot read {str(path)!r}: {one_line(err)}") from None


def read_json(path: Path, what: str) -> dict:
    """The JSON object in ``path``; ConfigError if it is not one."""
    text = read_text(path, what)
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


def require_keys(data: dict, keys, path: Path, what: str) -> None:
    """ConfigError naming the keys of ``keys`` that ``data`` (read from ``path``) lacks."""
    missing = [k for k in keys if k not in data]
    if missing:
        raise ConfigError(
            f"{what}: {str(path)!r} lacks key(s) {', '.join(missing)}; "
            f"has {', '.join(sorted(data)) or 'none'}"
        )


def is_number(value) -> bool:
    """An int or float (not a bool)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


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
    design = read_json(json_path, what)
    _check_record(design, json_path, what)
    yaml_text = read_text(folder / "design.yaml", what)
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


def _check_record(design: dict, json_path: Path, what: str) -> None:
    require_keys(design, REQUIRED_DESIGN_KEYS, json_path, what)
    gains = design["gains"]
    if not isinstance(gains, dict):
        raise ConfigError(f"{what}: {str(json_path)!r} 'gains' must be an object; got {gains!r}")
    for key in ("mass", "damping", "stiffness"):
        values = gains.get(key)
        if not (isinstance(values, list) and len(values) == 3 and all(map(is_number, values))):
            raise ConfigError(
                f"{what}: {str(json_path)!r} gains.{key} must be 3 numbers; got {values!r}"
            )
    for part in ("predicted", "confirmed"):
        block = design[part]
        if block is None and part == "confirmed":
            continue  # not confirmed in Drake
        if not isinstance(block, dict):
            raise ConfigError(f"{what}: {str(json_path)!r} '{part}' must be an object")
        require_keys(block, DESIGN_METRICS, json_path, f"{what} ({part})")
    if not isinstance(design["certificates"], dict):
        raise ConfigError(f"{what}: {str(json_path)!r} 'certificates' must be an object")
    for name, cert in design["certificates"].items():
        if not isinstance(cert, dict) or "holds" not in cert:
            raise ConfigError(
                f"{what}: {str(json_path)!r} certificates.{name} must be an object with 'holds'"
                f", 'margin' and 'detail'; got {cert!r}"
            )


def _read_pareto(path: Path, what: str) -> tuple[list[str], list[list[float]]]:
    text = read_text(path, what)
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
    order = list((design.get("confirmed") or {}).get("runs") or {})
    names = [n for n in order if n in found] + [n for n in found if n not in order]
    return [found[n] for n in names]
