"""Parameter sweeps: one scenario run per point of a Cartesian grid of config values.

A sweep takes a scenario (built-in name or YAML file), an optional ``--config`` file and
``--set`` overrides as :func:`hrisafe.config.load_scenario` does, and a *grid*: for each of one
or more dotted config keys, a list of values. Every point of the grid's Cartesian product is
resolved into a validated :class:`~hrisafe.config.ScenarioConfig` **before anything runs** (a bad
key or value anywhere raises a :class:`~hrisafe.errors.HrisafeError` naming the point), then each
point is run by a *runner* ``(ScenarioConfig) -> dict`` in a worker process.

Processes, not threads: Drake's Python systems hold the GIL while they compute, so threads would
run one simulation at a time. Workers are started with the ``spawn`` method (never ``fork`` of a
process that has loaded Drake) and each builds its own diagram. With ``scheduler="tcp://..."``
the same points run as tasks on a Dask distributed cluster instead (optional extra
``hrisafe[dask]``); the rows are identical to a local run because each point's config carries its
``seed`` and the runner is deterministic (wall-clock keys such as ``wall_time_s`` excepted).

Grid syntax (command line, ``--grid KEY=VALUES``): VALUES is a list separated by commas or
semicolons *outside brackets*; each item is a YAML value, as ``--set`` parses it, so a bracketed
item is one vector value and a scalar given for a 3-vector key is repeated on every axis (as
:mod:`hrisafe.config` does)::

    --grid admittance.stiffness=50,150,300,750,3000        # five points, each [K, K, K]
    --grid 'admittance.stiffness=[50,50,300];[150,150,600]'  # two vector points
    --grid 'admittance.stiffness=[50,50,300],[150,150,600]'  # the same two points
    --grid admittance.law=thesis,tracking

A number in exponent notation (``1e3``) is read as a number, not as the string YAML 1.1 makes
of it. In Python, pass ``{"admittance.stiffness": [50, 150], "admittance.damping": [25, 250]}``
(values are Python objects, vectors as lists) or the same ``KEY=VALUES`` strings.

Outputs, all in ``out_dir``:

* ``rows.jsonl``: the journal. One JSON record per finished point, appended and flushed (and
  fsync'ed) as each point completes, so an interrupted sweep keeps its finished points. Each
  record holds ``key`` (SHA-256 of the point's resolved config YAML: scenario, config file,
  ``--set`` overrides and grid values after resolution), ``point`` (the grid values),
  ``summary`` and ``error``. With ``resume=True`` points whose key is in the journal without an
  error are not run again; without it the journal is started anew.
* ``results.csv``: one row per grid point in grid order (first key varies slowest): the grid
  keys' values, then the runner's summary keys, then ``error`` (empty when the point ran). Vector
  summary values are **flattened** into one column per entry, ``name[i]`` (0-based, e.g.
  ``max_joint_torque_Nm[6]``); a vector *grid value* is **JSON-encoded** in its one cell
  (``[50.0, 50.0, 300.0]``). Empty cell = null (e.g. ``settling_time_s`` of a run that never
  settles); booleans are ``true``/``false``; floats are written with ``repr`` (round-trip exact).
* ``results.parquet``: the same table, only if ``pyarrow`` is importable.
* ``plot_<metric>.png``: each metric of :data:`PLOT_METRICS` present in the rows against the
  first grid key, one line per value of the other grid keys.
* ``sweep.json`` (what was swept, how the table is encoded) and ``scenario.yaml`` (the resolved
  base config, before the grid values).
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
import hashlib
import importlib
import itertools
import json
import math
import multiprocessing
import os
import re
import signal
import sys
import time
import types
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import IO, Any

from hrisafe.config import ScenarioConfig, dump_scenario, load_scenario
from hrisafe.errors import ConfigError, HrisafeError, ParameterError
from hrisafe.io import atomic_open, save_figure, write_json, write_text
from hrisafe.processes import stop_pool

#: Journal, table and manifest file names inside the sweep's output folder.
JOURNAL_NAME = "rows.jsonl"
CSV_NAME = "results.csv"
PARQUET_NAME = "results.parquet"
MANIFEST_NAME = "sweep.json"
#: Summary keys plotted against the first grid key (when present and numeric).
PLOT_METRICS = (
    "peak_contact_force_N",
    "peak_estimated_force_N",
    "final_position_error_m",
    "max_tracking_error_m",
    "max_admittance_deviation_m",
    "settling_time_s",
)
#: Units of the plotted metrics, for axis labels.
_METRIC_LABELS = {
    "peak_contact_force_N": "peak contact force [N]",
    "peak_estimated_force_N": "peak estimated force [N]",
    "final_position_error_m": "final position error [m]",
    "max_tracking_error_m": "max tracking error [m]",
    "max_admittance_deviation_m": "max admittance deviation [m]",
    "settling_time_s": "settling time [s]",
}
#: Units of common grid keys, for axis labels (hrisafe.config's field comments).
_KEY_UNITS = {
    "admittance.mass": "kg",
    "admittance.damping": "N s/m",
    "admittance.stiffness": "N/m",
    "cartesian_pd.kp_position": "N/m",
    "cartesian_pd.kp_orientation": "N m/rad",
    "cartesian_pd.kd_position": "N s/m",
    "cartesian_pd.kd_orientation": "N m s/rad",
    "trajectory.speed": "m/s",
    "push.force": "N",
    "push.duration": "s",
    "safety.stop_threshold": "N",
    "safety.force_limit": "N",
    "estimator.gain": "1/s",
    "estimator.cutoff_hz": "Hz",
    "duration": "s",
}
#: Start method of the local worker processes: never fork a process that has loaded Drake.
START_METHOD = "spawn"

_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+$")


# ----------------------------------------------------------------------------------------------
# Grid


def parse_grid_spec(spec: str) -> tuple[str, list[tuple[Any, str]]]:
    """Parse one ``KEY=VALUES`` grid argument.

    Args:
        spec: ``"dotted.key=v1,v2,..."``; items separated by ``,`` or ``;`` outside brackets,
            each a YAML value (``[50,50,300]`` is one vector value).

    Returns:
        ``(key, [(value, text), ...])``: each item's parsed value and the text handed to
        :func:`hrisafe.config.load_scenario` as the override's value.

    Raises:
        ConfigError: no ``=``, an empty key or item, unbalanced brackets or unparsable YAML.
    """
    if not isinstance(spec, str) or "=" not in spec:
        raise ConfigError(
            f"--grid takes KEY=VALUES (e.g. admittance.stiffness=50,150); got {spec!r}"
        )
    key, _, text = spec.partition("=")
    key = key.strip()
    if not key:
        raise ConfigError(f"--grid key must not be empty; got {spec!r}")
    items = _split_top_level(text, spec)
    if not items:
        raise ConfigError(f"--grid {key} needs at least one value; got {spec!r}")
    parsed = []
    for item in items:
        value = _parse_item(key, item)
        # 1e3 goes on as 1000.0: YAML 1.1 (and so --set) would read the text as a string.
        parsed.append((value, _value_text(value) if _NUMBER.match(item) else item))
    return key, parsed


def _split_top_level(text: str, spec: str) -> list[str]:
    items, depth, current = [], 0, []
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
            if depth < 0:
                raise ConfigError(f"--grid has an unmatched {ch!r}; got {spec!r}")
        if ch in ",;" and depth == 0:
            items.append("".join(current).strip())
            current = []
        else:
            current.append(ch)
    if depth != 0:
        raise ConfigError(f"--grid has an unclosed bracket; got {spec!r}")
    items.append("".join(current).strip())
    if items == [""]:
        return []
    if any(item == "" for item in items):
        raise ConfigError(f"--grid has an empty value between separators; got {spec!r}")
    return items


def _parse_item(key: str, text: str) -> Any:
    from pydrake.common.yaml import yaml_load

    if _NUMBER.match(text):
        number = float(text)
        return int(number) if number.is_integer() and abs(number) < 2**53 else number
    try:
        return yaml_load(data=f"value: {text}")["value"]
    except RuntimeError as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ConfigError(f"--grid {key}: cannot parse value {text!r} ({first})") from None
    except Exception as err:  # PyYAML's parser errors are not RuntimeErrors
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ConfigError(f"--grid {key}: cannot parse value {text!r} ({first})") from None


def _value_text(value: Any) -> str:
    """A Python grid value as the YAML text of a ``--set`` override (JSON is YAML flow)."""
    plain = _plain(value)
    if isinstance(plain, float) and not math.isfinite(plain):
        raise ParameterError(f"grid values must be finite; got {value!r}")
    return json.dumps(plain)


def normalize_grid(grid) -> dict[str, list[tuple[Any, str]]]:
    """Turn a grid given as a mapping or as ``KEY=VALUES`` strings into ``{key: [(value, text)]}``.

    Args:
        grid: ``{"dotted.key": [values...]}`` (Python objects) or a sequence of ``KEY=VALUES``
            strings (see :func:`parse_grid_spec`).

    Raises:
        ConfigError: an empty grid, a key given twice, or a key with no values.
    """
    out: dict[str, list[tuple[Any, str]]] = {}
    if isinstance(grid, Mapping):
        pairs = []
        for key, values in grid.items():
            if isinstance(values, str) or not isinstance(values, Iterable):
                raise ConfigError(
                    f"grid values of {key!r} must be a list of values; got {values!r}"
                )
            pairs.append((str(key), [(_plain(v), _value_text(v)) for v in values]))
    elif isinstance(grid, str):
        pairs = [parse_grid_spec(grid)]
    else:
        pairs = [parse_grid_spec(spec) for spec in grid]
    for key, items in pairs:
        if key in out:
            raise ConfigError(f"grid key {key!r} is given twice")
        if not items:
            raise ConfigError(f"grid key {key!r} needs at least one value; got none")
        out[key] = items
    if not out:
        raise ConfigError("a sweep needs at least one grid key (--grid KEY=VALUES); got none")
    return out


def expand_grid(grid) -> list[dict[str, Any]]:
    """The Cartesian product of a grid, first key varying slowest.

    Args:
        grid: ``{"dotted.key": [values...]}`` or ``KEY=VALUES`` strings (see module docstring).

    Returns:
        One ``{key: value}`` dict per point, keys in grid order. Example:
        ``expand_grid({"a": [1, 2], "b": [3, 4]})`` is
        ``[{"a": 1, "b": 3}, {"a": 1, "b": 4}, {"a": 2, "b": 3}, {"a": 2, "b": 4}]``.
    """
    norm = normalize_grid(grid)
    keys = list(norm)
    return [
        {k: item[0] for k, item in zip(keys, combo, strict=True)}
        for combo in itertools.product(*norm.values())
    ]


@dc.dataclass(frozen=True)
class SweepPoint:
    """One resolved grid point.

    Attributes:
        index: position in grid order (0-based).
        values: ``{grid key: value}``.
        overrides: the full override list handed to ``load_scenario`` (``--set`` then grid).
        config: the validated config of this point.
        key: SHA-256 of the resolved config's YAML: the point's identity in the journal.
    """

    index: int
    values: dict[str, Any]
    overrides: tuple[str, ...]
    config: ScenarioConfig
    key: str


def resolve_points(
    scenario: str | os.PathLike,
    grid,
    *,
    config_file: str | os.PathLike | None = None,
    overrides: Sequence[str] = (),
) -> list[SweepPoint]:
    """Resolve and validate every grid point; raise before anything has run.

    Raises:
        HrisafeError: a grid key also given in ``overrides``, an unknown key or a bad value at
            any point (the message names the point and its values).
    """
    norm = normalize_grid(grid)
    overrides = tuple(overrides)
    set_keys = {o.partition("=")[0].strip() for o in overrides}
    for key in norm:
        if key in set_keys:
            raise ConfigError(f"grid key {key!r} is also given by --set; give it in one place")
    keys = list(norm)
    points = []
    for index, combo in enumerate(itertools.product(*norm.values())):
        values = {k: item[0] for k, item in zip(keys, combo, strict=True)}
        point_overrides = overrides + tuple(
            f"{k}={item[1]}" for k, item in zip(keys, combo, strict=True)
        )
        try:
            cfg = load_scenario(scenario, config_file, overrides=point_overrides)
        except (ValueError, TypeError) as err:  # HrisafeError, or a value config.py lets by
            raise _point_error(index, values, err) from None
        key = hashlib.sha256(dump_scenario(cfg).encode()).hexdigest()
        points.append(SweepPoint(index, values, point_overrides, cfg, key))
    return points


def _point_error(index: int, values: Mapping[str, Any], err: Exception) -> HrisafeError:
    where = ", ".join(f"{k}={_cell_text(v)}" for k, v in values.items())
    cls = ParameterError if isinstance(err, ParameterError) else ConfigError
    return cls(f"grid point {index + 1} ({where}): {err}")


# ----------------------------------------------------------------------------------------------
# Runners and workers


def run_scenario_summary(cfg: ScenarioConfig) -> dict:
    """The default runner: ``hrisafe.diagrams.simulate.run_scenario(cfg).summary``.

    Imported lazily so that the worker processes load Drake's systems only when they run.
    """
    from hrisafe.diagrams.simulate import run_scenario

    return dict(run_scenario(cfg).summary)


@dc.dataclass(frozen=True)
class _RunnerRef:
    """A top-level function named by module and qualified name, importable in any worker.

    Spawned processes and Dask workers import a pickled function's module by name; a module that
    is importable in the parent only because of how it was loaded (a test file that pytest put on
    ``sys.path``) would fail there. The reference carries the folder its module was imported from
    and puts it on the worker's ``sys.path`` before importing.
    """

    module: str
    qualname: str
    root: str | None

    def resolve(self) -> Callable[[ScenarioConfig], Mapping]:
        try:
            mod = importlib.import_module(self.module)
        except ImportError:
            if self.root is None or self.root in sys.path:
                raise
            sys.path.insert(0, self.root)
            mod = importlib.import_module(self.module)
        obj: Any = mod
        for part in self.qualname.split("."):
            obj = getattr(obj, part)
        return obj

    def __call__(self, cfg: ScenarioConfig) -> Mapping:
        return self.resolve()(cfg)


def _runner_ref(runner) -> Callable:
    """Check ``runner`` can be sent to a worker; wrap plain functions in a :class:`_RunnerRef`."""
    import pickle

    if not callable(runner):
        raise ParameterError(f"runner must be callable (ScenarioConfig) -> dict; got {runner!r}")
    if isinstance(runner, types.FunctionType):
        if "<" in runner.__qualname__:  # lambdas and nested functions: '<lambda>', '<locals>'
            raise ParameterError(
                "runner must be a top-level function (picklable by name); "
                f"got {runner.__module__}.{runner.__qualname__}"
            )
        if runner.__module__ != "__main__":
            mod = sys.modules.get(runner.__module__)
            root = None
            file = getattr(mod, "__file__", None)
            if file is not None:
                root_path = Path(file).resolve().parent
                for _ in range(runner.__module__.count(".")):
                    root_path = root_path.parent
                root = str(root_path)
            return _RunnerRef(runner.__module__, runner.__qualname__, root)
    try:
        pickle.dumps(runner)
    except Exception as err:
        raise ParameterError(f"runner must be picklable; got {runner!r} ({err})") from None
    return runner


def _run_point(runner, index: int, cfg: ScenarioConfig) -> tuple[int, dict | None, str | None]:
    """Run one point in a worker: ``(index, summary, None)`` or ``(index, None, error text)``.

    Exceptions from the runner become an error row; ``KeyboardInterrupt`` propagates.
    """
    try:
        summary = runner(cfg)
        if not isinstance(summary, Mapping):
            raise TypeError(f"runner returned {type(summary).__name__}, not a dict summary")
        return index, {str(k): _plain(v) for k, v in summary.items()}, None
    except Exception as err:
        return index, None, f"{type(err).__name__}: {err}"


def _init_worker() -> None:
    """Pool worker start-up: leave Ctrl-C to the parent, which cancels and stops the workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _plain(value: Any) -> Any:
    """numpy scalars/arrays and tuples as plain JSON-able Python; non-finite floats as None."""
    import numpy as np

    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        f = float(value)
        return f if math.isfinite(f) else None
    return value


# ----------------------------------------------------------------------------------------------
# The sweep


@dc.dataclass
class SweepResult:
    """What a sweep produced.

    Attributes:
        rows: one dict per grid point, in grid order, keyed by :attr:`columns`.
        columns: grid keys, then summary keys (vectors flattened as ``name[i]``), then ``error``.
        paths: ``journal``, ``csv``, ``manifest`` and, when written, ``scenario`` (the base
            config validates alone), ``parquet`` (pyarrow importable) and ``plot_<metric>``.
        ran: number of points run by this call.
        reused: number of points taken from the journal (``resume=True``).
        failed: number of points whose runner raised (their ``error`` cell says why).
    """

    rows: list[dict[str, Any]]
    columns: list[str]
    paths: dict[str, Path]
    ran: int
    reused: int
    failed: int


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C (or a ``KeyboardInterrupt``); its finished rows are journaled.

    Attributes:
        done: points in the journal when it stopped; total: points in the grid;
        journal: path of the journal. Re-run with ``resume=True`` to finish.
    """

    def __init__(self, done: int, total: int, journal: Path):
        self.done, self.total, self.journal = done, total, journal
        super().__init__(
            f"{done} of {total} points finished and kept in {journal}; "
            "re-run with --resume to run the rest"
        )


def run_sweep(
    scenario: str | os.PathLike,
    grid,
    *,
    config_file: str | os.PathLike | None = None,
    overrides: Sequence[str] = (),
    workers: int | None = None,
    scheduler: str | None = None,
    out_dir: str | os.PathLike = "runs/sweep",
    resume: bool = False,
    progress: bool = True,
    runner: Callable[[ScenarioConfig], Mapping] | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> SweepResult:
    """Run ``scenario`` at every point of ``grid``; write the journal, tables and plots.

    Args:
        scenario: built-in scenario name or YAML file (as :func:`hrisafe.config.load_scenario`).
        grid: ``{"dotted.key": [values]}`` or ``KEY=VALUES`` strings (see the module docstring).
        config_file: YAML merged on top of the scenario before the overrides.
        overrides: ``"dotted.key=value"`` strings applied to every point (``--set``); a grid key
            may not also appear here.
        workers: local worker processes; default ``os.cpu_count()``, never more than the points
            left to run. Ignored with ``scheduler`` (the cluster sizes itself).
        scheduler: address of a Dask distributed scheduler (``"tcp://host:8786"``); the points
            run as tasks on its workers, which must have hrisafe installed.
        out_dir: output folder (created).
        resume: reuse the points already in ``out_dir``'s journal (matched by resolved config)
            and run only the others; without it the journal is started anew.
        progress: draw a progress bar (points done/total, elapsed, ETA) on stderr.
        runner: a picklable top-level callable ``(ScenarioConfig) -> dict`` summary; default
            :func:`run_scenario_summary`.
        on_row: called in this process with each finished row (after it is journaled).

    Returns:
        The :class:`SweepResult`.

    Raises:
        HrisafeError: bad grid, key, value, ``workers`` or runner (nothing has run), or a
            missing Dask install with ``scheduler``.
        SweepInterrupted: on ``KeyboardInterrupt``; finished rows stay in the journal.
    """
    points = resolve_points(scenario, grid, config_file=config_file, overrides=overrides)
    try:  # the base alone may not validate (a grid key may be what makes it valid)
        base_yaml = dump_scenario(load_scenario(scenario, config_file, overrides=overrides))
    except HrisafeError:
        base_yaml = None
    runner_ref = _runner_ref(run_scenario_summary if runner is None else runner)
    if scheduler is None:
        n_workers = _check_workers(workers)
    else:
        n_workers = 0
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise ParameterError(f"scheduler must be a Dask scheduler address; got {scheduler!r}")
        _import_distributed()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    journal_path = out / JOURNAL_NAME

    grid_keys = list(points[0].values)
    results: dict[str, dict] = {}  # key -> journal record
    if resume and journal_path.is_file():
        wanted = {p.key for p in points}
        for record in read_journal(journal_path):
            if record.get("key") in wanted and record.get("error") is None:
                results[record["key"]] = record
    reused = len(results)
    todo: dict[str, SweepPoint] = {}
    for p in points:
        if p.key not in results and p.key not in todo:
            todo[p.key] = p

    if base_yaml is not None:
        write_text(out / "scenario.yaml", base_yaml)
    mode = "a" if resume else "w"
    bar = _Progress(len(todo), enabled=progress)
    ran = 0
    with open(journal_path, mode, encoding="utf-8") as journal:

        def finished(index: int, summary: dict | None, error: str | None) -> None:
            nonlocal ran
            p = points[index]
            record = {
                "key": p.key,
                "point": _plain(p.values),
                "summary": summary,
                "error": error,
            }
            _append_record(journal, record)
            ran += 1
            results[p.key] = record
            bar.update(ran)
            if on_row is not None:
                on_row(_record_row(record, grid_keys))

        try:
            if todo and scheduler is None:
                _run_local(runner_ref, list(todo.values()), n_workers, finished)
            elif todo:
                _run_dask(runner_ref, list(todo.values()), scheduler, finished)
        except KeyboardInterrupt:
            bar.close()
            done = sum(1 for r in results.values() if r.get("error") is None)
            raise SweepInterrupted(done, len({p.key for p in points}), journal_path) from None
        finally:
            bar.close()

    # Two points may resolve to one config (150 and [150, 150, 150]): one run, each its row.
    records = [{**results[p.key], "point": _plain(p.values)} for p in points]
    rows, columns = build_table(records, grid_keys)
    paths = {"journal": journal_path}
    if base_yaml is not None:
        paths["scenario"] = out / "scenario.yaml"
    paths["csv"] = write_csv(out / CSV_NAME, rows, columns)
    parquet = write_parquet(out / PARQUET_NAME, rows, columns)
    if parquet is not None:
        paths["parquet"] = parquet
    for metric, path in plot_sweep(rows, grid_keys, out).items():
        paths[f"plot_{metric}"] = path
    failed = sum(1 for r in rows if r["error"])
    paths["manifest"] = write_json(
        out / MANIFEST_NAME,
        {
            "scenario": str(scenario),
            "config_file": None if config_file is None else str(config_file),
            "overrides": list(overrides),
            "grid": {k: [_plain(p.values[k]) for p in points] for k in grid_keys},
            "grid_keys": grid_keys,
            "points": len(points),
            "ran": ran,
            "reused": reused,
            "failed": failed,
            "scheduler": scheduler,
            "workers": n_workers or None,
            "columns": columns,
            "encoding": {
                "vector_summary_values": "flattened, one column per entry: name[i], 0-based",
                "vector_grid_values": "JSON-encoded in one cell",
                "null": "empty cell",
            },
        },
    )
    return SweepResult(rows, columns, paths, ran=ran, reused=reused, failed=failed)


def _check_workers(workers) -> int:
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be an integer >= 1; got {workers!r}")
    return workers


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise HrisafeError(
            "--scheduler needs Dask distributed, which is not installed; "
            "install it with: pip install 'hrisafe[dask]'"
        ) from None
    return distributed


def _run_local(runner, todo: list[SweepPoint], workers: int, finished) -> None:
    """Run ``todo`` on a spawn-started process pool; call ``finished`` as each completes."""
    ctx = multiprocessing.get_context(START_METHOD)
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(todo)), mp_context=ctx, initializer=_init_worker
    )
    clean = False
    try:
        futures_index = {pool.submit(_run_point, runner, p.index, p.config): p.index for p in todo}
        pending = set(futures_index)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            interrupted = False
            # Journal every finished point of this batch (in grid order) before acting on an
            # interrupt raised by one of them.
            for future in sorted(done, key=futures_index.__getitem__):
                try:
                    outcome = future.result()
                except KeyboardInterrupt:
                    interrupted = True
                    continue
                except BrokenProcessPool:
                    raise HrisafeError(
                        "a sweep worker process died (crashed or was killed); the finished "
                        "points are in the journal: re-run with --resume"
                    ) from None
                finished(*outcome)
            if interrupted:
                raise KeyboardInterrupt
        clean = True
    finally:
        if clean:
            pool.shutdown(wait=True)
        else:
            stop_pool(pool)


def _run_dask(runner, todo: list[SweepPoint], address: str, finished) -> None:
    """Run ``todo`` as tasks on the Dask cluster at ``address``."""
    distributed = _import_distributed()
    try:
        client = distributed.Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as err:
        raise HrisafeError(f"cannot connect to the Dask scheduler at {address!r}: {err}") from None
    futures = []
    run_id = uuid.uuid4().hex[:12]  # task keys unique to this sweep on a shared cluster
    try:
        futures = [
            client.submit(
                _run_point, runner, p.index, p.config, pure=False, key=f"hrisafe-{run_id}-{p.index}"
            )
            for p in todo
        ]
        for future in distributed.as_completed(futures, loop=client.loop):
            if future.status == "error":
                exc = future.exception()
                if isinstance(exc, KeyboardInterrupt):
                    raise KeyboardInterrupt
                raise HrisafeError(f"a sweep task failed on the Dask cluster: {exc!r}")
            finished(*future.result())
    except BaseException:
        with contextlib.suppress(Exception):
            client.cancel(futures)
        raise
    finally:
        client.close()


# ----------------------------------------------------------------------------------------------
# Journal and tables


def _append_record(journal: IO[str], record: dict) -> None:
    journal.write(json.dumps(record, allow_nan=False) + "\n")
    journal.flush()
    os.fsync(journal.fileno())


def read_journal(path: str | os.PathLike) -> list[dict]:
    """The records of a sweep journal; a torn last line (a killed write) is skipped."""
    records = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(record, dict) and "key" in record:
                records.append(record)
    return records


def _record_row(record: dict, grid_keys: Sequence[str]) -> dict[str, Any]:
    row: dict[str, Any] = {k: record["point"].get(k) for k in grid_keys}
    for key, value in (record.get("summary") or {}).items():
        if key in row:
            key = f"summary.{key}"
        if isinstance(value, list) and all(_is_scalar(v) for v in value):
            for i, v in enumerate(value):
                row[f"{key}[{i}]"] = v
        elif _is_scalar(value):
            row[key] = value
        else:
            row[key] = json.dumps(value)
    row["error"] = record.get("error") or ""
    return row


def _is_scalar(value) -> bool:
    return value is None or isinstance(value, bool | int | float | str)


def build_table(
    records: Sequence[dict], grid_keys: Sequence[str]
) -> tuple[list[dict[str, Any]], list[str]]:
    """Rows (one per journal record, same order) and the union of their columns, in order."""
    rows = [_record_row(r, grid_keys) for r in records]
    columns: list[str] = list(grid_keys)
    seen = set(columns) | {"error"}
    for row in rows:
        for col in row:
            if col not in seen:
                seen.add(col)
                columns.append(col)
    columns.append("error")
    return [{c: row.get(c) for c in columns} for row in rows], columns


def _cell_text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list | dict):
        return json.dumps(value)
    return str(value)


def write_csv(path: str | os.PathLike, rows: Sequence[Mapping], columns: Sequence[str]) -> Path:
    """Write the table as CSV atomically (encoding as in the module docstring)."""
    import csv

    with atomic_open(path, "w", encoding="utf-8", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in rows:
            w.writerow([_cell_text(row.get(c)) for c in columns])
    return Path(path)


def write_parquet(
    path: str | os.PathLike, rows: Sequence[Mapping], columns: Sequence[str]
) -> Path | None:
    """Write the table as Parquet atomically if ``pyarrow`` is importable; else return None.

    A column holding only numbers (and nulls) is float64, only booleans bool, otherwise string
    (vector grid values JSON-encoded as in the CSV).
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    arrays = {}
    for col in columns:
        values = [row.get(col) for row in rows]
        present = [v for v in values if v is not None]
        if present and all(isinstance(v, bool) for v in present):
            arrays[col] = pa.array(values, type=pa.bool_())
        elif present and all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in present
        ):
            arrays[col] = pa.array([None if v is None else float(v) for v in values], pa.float64())
        else:
            arrays[col] = pa.array(
                [None if v is None else _cell_text(v) for v in values], type=pa.string()
            )
    table = pa.table(arrays)
    with atomic_open(path, "wb") as f:
        pq.write_table(table, f)
    return Path(path)


# ----------------------------------------------------------------------------------------------
# Plots


def plot_sweep(
    rows: Sequence[Mapping], grid_keys: Sequence[str], out_dir: str | os.PathLike
) -> dict[str, Path]:
    """One PNG per metric of :data:`PLOT_METRICS` present in ``rows``.

    x: the first grid key (numeric axis if every value is a number, log-scaled when the values
    span a factor of 20 or more; otherwise one tick per value). One line per combination of the
    other grid keys' values. A null (e.g. never settled) or failed point leaves a gap.

    Returns:
        ``{metric: path}`` of the figures written.
    """
    from matplotlib.figure import Figure

    if not rows:
        return {}
    x_key, other_keys = grid_keys[0], list(grid_keys[1:])
    x_values = _unique([row[x_key] for row in rows])
    numeric = all(_is_number(v) for v in x_values)
    positions = {_hashable(v): (float(v) if numeric else i) for i, v in enumerate(x_values)}
    groups: dict[tuple, list[Mapping]] = {}
    for row in rows:
        groups.setdefault(tuple(_hashable(row[k]) for k in other_keys), []).append(row)
    written = {}
    for metric in PLOT_METRICS:
        if not any(_is_number(row.get(metric)) for row in rows):
            continue
        fig = Figure(figsize=(6.4, 4.2), layout="constrained")
        ax = fig.subplots()
        for group_key, group_rows in groups.items():
            pts = sorted(
                (positions[_hashable(r[x_key])], _float_or_nan(r.get(metric))) for r in group_rows
            )
            label = ", ".join(
                f"{k}={_cell_text(v if not isinstance(v, tuple) else list(v))}"
                for k, v in zip(other_keys, group_key, strict=True)
            )
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label or None)
        limit = _constant(rows, "force_limit_N")
        if metric.startswith("peak_") and metric.endswith("_force_N") and limit is not None:
            ax.axhline(limit, color="red", linestyle="--", linewidth=1.0, label="force limit")
        if numeric:
            finite = [float(v) for v in x_values]
            if min(finite) > 0 and max(finite) / min(finite) >= 20.0:
                ax.set_xscale("log")
        else:
            ax.set_xticks(range(len(x_values)), [_cell_text(v) for v in x_values])
        unit = _KEY_UNITS.get(x_key)
        ax.set_xlabel(f"{x_key} [{unit}]" if unit else x_key)
        ax.set_ylabel(_METRIC_LABELS.get(metric, metric))
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize="small")
        scen = _constant(rows, "scenario")
        ax.set_title(f"{scen + ': ' if isinstance(scen, str) else ''}{metric} vs {x_key}")
        written[metric] = save_figure(fig, Path(out_dir) / f"plot_{metric}.png", dpi=110)
    return written


def _unique(values: Iterable) -> list:
    seen, out = set(), []
    for v in values:
        h = _hashable(v)
        if h not in seen:
            seen.add(h)
            out.append(v)
    return out


def _hashable(value):
    return tuple(_hashable(v) for v in value) if isinstance(value, list) else value


def _is_number(value) -> bool:
    return (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )


def _float_or_nan(value) -> float:
    return float(value) if _is_number(value) else math.nan


def _constant(rows: Sequence[Mapping], column: str):
    values = {_hashable(row.get(column)) for row in rows if row.get(column) is not None}
    return values.pop() if len(values) == 1 else None


# ----------------------------------------------------------------------------------------------
# Progress


class _Progress:
    """``points done/total``, elapsed and ETA on stderr: redrawn in place on a terminal, one line
    per finished point otherwise; silent when disabled."""

    def __init__(self, total: int, enabled: bool, stream: IO[str] | None = None, width: int = 24):
        self.total, self.enabled, self.width = total, enabled and total > 0, width
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.monotonic()
        self.drawn = False
        self.width_drawn = 0
        if self.enabled:
            self.update(0)

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.start
        eta = elapsed / done * (self.total - done) if done else None
        filled = int(self.width * done / self.total)
        line = (
            f"sweep [{'#' * filled}{'.' * (self.width - filled)}] {done}/{self.total} points, "
            f"{_clock(elapsed)} elapsed, ETA {'?' if eta is None else _clock(eta)}"
        )
        if self.tty:
            self.stream.write("\r" + line.ljust(self.width_drawn))
            self.width_drawn = len(line)
        elif done:
            self.stream.write(line + "\n")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        if self.enabled and self.tty and self.drawn:
            self.stream.write("\n")
            self.stream.flush()
        self.drawn = False
        self.enabled = False


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"
