"""``hrisafe reproduce``: run the thesis's experiments (chapters 5.3.1 and 6) and write their
tables, figures, ``reproduce.md`` and ``reproduce.json``.

Experiments (``--only`` names, in report order): ``table7`` (Table 7, section 5.3.1),
``figures25_27`` (Figures 25-27, section 5.3.1), ``b0`` (section 6.1.1), ``k0`` (section 6.1.2),
``table8`` (Table 8, section 6.1.3), ``table9`` (Table 9, section 6.1.4), ``table10`` (Table 10
and Figures 41-44, section 6.2). Each is a module of :mod:`hrisafe.thesis` with its families of
runs and its analysis; the runs go through :func:`hrisafe.analysis.sweep.run_sweep` (worker
processes), one sweep per family, kept under ``<out>/runs/<family>/`` with their journals, each
run's resolved ``.yaml`` and a decimated trace.
"""

from __future__ import annotations

import dataclasses as dc
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType

from hrisafe.analysis.batch.grid import resolve_points
from hrisafe.analysis.sweep import run_sweep
from hrisafe.errors import ConfigError, UnknownNameError
from hrisafe.io import write_json, write_text
from hrisafe.processes import check_workers
from hrisafe.thesis import b0, figures25_27, k0, table7, table8, table9, table10
from hrisafe.thesis.markdown import csv_text, render_markdown
from hrisafe.thesis.prose import templates
from hrisafe.thesis.results import (
    AGREE_RELATIVE,
    BAND_TOLERANCE,
    CHECK_RELATIVE,
    Context,
    ExperimentReport,
    FamilyRuns,
    failure,
)
from hrisafe.thesis.runs import TraceRunner
from hrisafe.thesis.setup import Family, Plan, make_plan


@dc.dataclass(frozen=True)
class Experiment:
    """One reproduced experiment: its name, the families it reads, its analysis."""

    name: str
    title: str
    families: tuple[str, ...]
    analyse: Callable[[Context], ExperimentReport]
    make_families: Callable[[Plan], list[Family]]


def _experiment(name: str, title: str, module: ModuleType) -> Experiment:
    return Experiment(name, title, module.FAMILY_IDS, module.analyse, module.families)


EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        _experiment("table7", "Table 7", table7),
        _experiment("figures25_27", "Figures 25-27", figures25_27),
        _experiment("b0", "6.1.1 (B = 0)", b0),
        _experiment("k0", "6.1.2 (K = 0)", k0),
        _experiment("table8", "Table 8", table8),
        _experiment("table9", "Table 9", table9),
        _experiment("table10", "Table 10", table10),
    )
}


def experiment_names() -> list[str]:
    """The ``--only`` names, in report order."""
    return list(EXPERIMENTS)


def families(plan: Plan) -> dict[str, Family]:
    """Every family of runs, by id."""
    return {f.id: f for e in EXPERIMENTS.values() for f in e.make_families(plan)}


@dc.dataclass
class ReproduceResult:
    """What :func:`reproduce` wrote and found.

    Attributes:
        out_dir: the output folder.
        reports: one :class:`ExperimentReport` per experiment run, in report order.
        wall_time_s: wall time of the whole call [s].
        runs: simulations run; failed_runs: of which raised or diverged (see the CSVs).
        paths: ``markdown``, ``json`` (with ``write_json_file``), and per experiment its CSV.
        document: the JSON document (also when it is not written).
        family_runs: the sweeps' rows by family id (:class:`FamilyRuns`).
    """

    out_dir: Path
    reports: list[ExperimentReport]
    wall_time_s: float
    runs: int
    failed_runs: int
    paths: dict[str, Path]
    document: dict
    family_runs: dict = dc.field(default_factory=dict)


def check_only(only: Sequence[str] | None) -> list[str]:
    """The experiments to run, in report order; raise UnknownNameError on a bad name."""
    if only is None or len(only) == 0:
        return experiment_names()
    for name in only:
        if name not in EXPERIMENTS:
            raise UnknownNameError("experiment (--only)", name, experiment_names())
    return [n for n in experiment_names() if n in set(only)]


def check_reproduce_out_dir(out_dir: str | Path) -> Path:
    """Raise ConfigError when ``out_dir`` holds files that are not an earlier reproduction."""
    path = Path(out_dir)
    if path.exists():
        if not path.is_dir():
            raise ConfigError(f"--out {str(path)!r} exists and is not a folder")
        entries = [p for p in path.iterdir() if not p.name.startswith(".")]
        ours = {"reproduce.md", "reproduce.json", "runs"} | set(EXPERIMENTS)
        if entries and not any(p.name in ("reproduce.md", "runs") for p in entries):
            raise ConfigError(
                f"--out {str(path)!r} exists and holds files that are not a hrisafe reproduction"
                f" (expected some of {', '.join(sorted(ours))}); choose another folder"
            )
    return path


def analyse(names: Sequence[str], plan: Plan, runs: dict[str, FamilyRuns], out: Path):
    """The reports of experiments ``names`` from the families' ``runs`` (figures and CSVs in
    ``out/<name>/``); returns (reports, CSV paths by experiment name)."""
    reports, paths = [], {}
    for name in names:
        folder = out / name
        folder.mkdir(parents=True, exist_ok=True)
        try:
            report = EXPERIMENTS[name].analyse(Context(plan, runs, folder))
        except (
            KeyError,
            ValueError,
            TypeError,
        ) as err:  # a failed run leaves metrics out
            note = templates("document")("analysis_failed", error=f"{type(err).__name__}: {err}")
            report = ExperimentReport(name, EXPERIMENTS[name].title, "", [], [], [], notes=[note])
        if report.rows:
            report.csv = f"{name}.csv"
            paths[name] = write_text(folder / report.csv, csv_text(report.columns, report.rows))
        reports.append(report)
    return reports, paths


def _run_families(fams: list[Family], out: Path, workers, progress: bool) -> dict[str, FamilyRuns]:
    runs = {}
    for i, f in enumerate(fams):
        folder = out / "runs" / f.id
        if progress:
            n = math.prod(len(v) for v in f.grid.values())
            print(f"[{i + 1}/{len(fams)}] {f.title}: {n} run(s)", file=sys.stderr)
        res = run_sweep(
            f.scenario,
            f.grid,
            overrides=f.overrides,
            workers=workers,
            out_dir=folder,
            progress=progress,
            runner=TraceRunner(str(folder / "traces")),
        )
        runs[f.id] = FamilyRuns(f, res.rows, folder)
    return runs


def reproduce(
    out_dir: str | Path,
    only: Sequence[str] | None = None,
    *,
    workers: int | None = None,
    quick: bool = False,
    progress: bool = False,
    write_json_file: bool = True,
) -> ReproduceResult:
    """Re-run the thesis's experiments and write their tables, figures and the summary.

    Args:
        out_dir: output folder: ``<experiment>/`` (CSV + PNG), ``runs/<family>/`` (sweeps),
            ``reproduce.md`` and ``reproduce.json``.
        only: experiment names (:func:`experiment_names`); default all. Runs an experiment
            depends on (Table 9 uses 6.1.1, 6.1.2 and Table 8's runs) are run too.
        workers: worker processes of the sweeps (default: the CPU count).
        quick: the shortened plan (:func:`~hrisafe.thesis.setup.make_plan`), for tests.
        progress: a line per family and the sweeps' progress bars on stderr.
        write_json_file: also write ``reproduce.json``.

    Raises:
        HrisafeError: a bad experiment name, ``workers`` or ``out_dir``, or a config that does
            not validate (before anything runs).
    """
    wall0 = time.perf_counter()
    names = check_only(only)
    workers = None if workers is None else check_workers(workers, name="--workers")
    out = check_reproduce_out_dir(out_dir)
    plan = make_plan(quick)
    all_families = families(plan)
    needed = list(dict.fromkeys(fid for n in names for fid in EXPERIMENTS[n].families))
    for fid in needed:  # every config validates before anything runs
        f = all_families[fid]
        resolve_points(f.scenario, f.grid, overrides=f.overrides)
    runs = _run_families([all_families[fid] for fid in needed], out, workers, progress)
    rows = [r for fam in runs.values() for r in fam.rows]
    failed = sum(1 for r in rows if failure(r))
    reports, paths = analyse(names, plan, runs, out)
    wall = time.perf_counter() - wall0
    document = {
        "quick": quick,
        "plan": dc.asdict(plan),
        "experiments": [r.as_dict() for r in reports],
        "runs": len(rows),
        "failed_runs": failed,
        "wall_time_s": wall,
        "workers": workers,
        "agreement_rules": {
            "relative": AGREE_RELATIVE,
            "band_tolerance": BAND_TOLERANCE,
            "closed_form_check_relative": CHECK_RELATIVE,
        },
    }
    paths["markdown"] = write_text(out / "reproduce.md", render_markdown(reports, document))
    if write_json_file:
        paths["json"] = write_json(out / "reproduce.json", document)
    return ReproduceResult(out, reports, wall, len(rows), failed, paths, document, runs)
