"""Worst-world search: before a campaign samples, look for the world with the smallest margin.

Per scenario every parameter of the uncertainty set that applies to it is a variable
(:func:`search_space`): a scalar key one in [low, high], a per-joint key one per joint (the sign
pattern of a per-joint bias is part of the world), an integer key one rounded to a whole number.
The margin (:func:`margin_of`) is ``limit - peak body-region force`` [N] with a force limit,
``stop_threshold - peak estimated force`` [N] in free motion (how near the estimate alone came
to a false stop), :data:`FAILED_MARGIN` for a run that failed or diverged.

At most ``budget`` simulations per scenario (:func:`search_scenario`). A two-level orthogonal
design (:func:`screening_design`, 64 worlds for 33-63 variables) gives every variable's main
effect, and the vertex they point to is run; then one variable at a time of the best world is
moved to its other face (:func:`_flip_steps`: interactions make the screening's vertex miss by
a newton or more); then steps to the minimum of a separable quadratic model of the margin
(:func:`_model_minimum`) and scipy's differential evolution (``best1bin``, deferred updating,
so that a generation is one batch for the run engine) from the best worlds, on a box
:data:`OVERSHOOT` wider than the unit box whose overshoot reads as the bound. A budget too small
for the design starts from a Latin hypercube instead. What the steps leave of the budget goes to
Latin hypercubes of the whole box (:func:`_fill`): the steps favour faces and vertices, and a
worst inside the box (a timing, a gap) is found only by these uniform worlds and the campaign's
samples. A world seen before is not simulated again; the same seed gives the same worlds.

The world found is replayed by :func:`replay_command`: ``hrisafe simulate SCENARIO_FILE`` with
``--set key=value`` for every searched key, values printed exactly.
"""

from __future__ import annotations

import dataclasses as dc
import hashlib
import math
import shlex
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy.linalg import hadamard
from scipy.optimize import differential_evolution
from scipy.stats import qmc

from hrisafe.analysis.batch import Job, run_jobs
from hrisafe.analysis.uncertainty import UncertaintySet, World, _get, applies
from hrisafe.config import ScenarioConfig, dump_scenario
from hrisafe.errors import require_integer

#: Name of the world the search found, in the campaign's rows (``world`` column).
SEARCH_WORLD = "search_worst"
#: The margin given to a run that failed or diverged [N]: below any margin a finished run has.
FAILED_MARGIN = -1.0e3
#: Largest population of one generation [worlds]; smallest the optimiser accepts.
MAX_POPULATION = 20
MIN_POPULATION = 5
#: Differential evolution's mutation range and crossover probability (scipy's defaults for the
#: mutation; a high crossover suits the coupled per-joint variables).
MUTATION = (0.5, 1.0)
RECOMBINATION = 0.9
#: The optimiser's box reaches this far beyond [0, 1] on each side [-]; a variable beyond the
#: unit box reads as its bound, so the box's faces and vertices (where a monotone effect has its
#: worst) hold a share of the search's box instead of a set of measure zero.
OVERSHOOT = 0.5
#: One simulation in this many of the budget goes to the linear model's steps [-].
SURROGATE_SHARE = 5
#: Ridge weight of the linear model's fit [N^2 per unit of the box]; and the smallest step.
RIDGE = 1e-3
MIN_STEP = 0.1
#: The screening design runs when the budget leaves at least this many simulations after it.
SCREENING_SPARE = 16
#: One simulation in this many of the budget goes to flipping one variable of the best world
#: [-], in rounds of this many variables.
FLIP_SHARE = 3
FLIP_ROUND = 12
#: Latin hypercubes at most that fill the budget the search's steps left [-].
FILL_ROUNDS = 3


@dc.dataclass(frozen=True)
class Dimension:
    """One search variable: ``key`` (its ``joint`` entry for a per-joint key) in [low, high]."""

    key: str
    joint: int | None
    low: float
    high: float
    integer: bool


@dc.dataclass
class SearchResult:
    """What the search found in one scenario.

    Attributes:
        scenario: scenario name.
        what: ``body_force`` (limit - peak body-region force) or ``stop`` (stop threshold -
            peak estimated force) [N].
        world: the worst world found (name :data:`SEARCH_WORLD`, its key values).
        margin: its margin [N]; ``peak`` the force it is measured on [N].
        evaluations: simulations the search ran (distinct worlds).
        history: the smallest margin after each simulation, in the order they ran [N].
        rerun_full: the runner re-ran the world at the scenario's full length.
    """

    scenario: str
    what: str
    world: World
    margin: float
    peak: float | None
    evaluations: int
    history: list[float]
    rerun_full: bool = False

    def to_dict(self, command: str | None = None) -> dict:
        return {
            "scenario": self.scenario,
            "margin_of": self.what,
            "margin_N": self.margin,
            "peak_N": self.peak,
            "evaluations": self.evaluations,
            "world": dict(self.world.values),
            "rerun_full": self.rerun_full,
            "replay": command,
        }


def search_space(uncertainty: UncertaintySet, cfg: ScenarioConfig) -> list[Dimension]:
    """The variables of ``uncertainty`` that can change a run of ``cfg`` (module docstring);
    fixed parameters and keys that do not apply are left out."""
    dims = []
    for p in sorted(uncertainty.parameters, key=lambda p: p.key):
        low, high = p.bounds()
        if low == high or not applies(p.key, cfg):
            continue
        integer = p.distribution == "integer"
        if p.per_joint:
            n = len(_get(cfg, p.key))
            dims += [Dimension(p.key, j, low, high, integer) for j in range(n)]
        else:
            dims.append(Dimension(p.key, None, low, high, integer))
    return dims


def world_values(dims: Sequence[Dimension], unit: Sequence[float]) -> dict:
    """The key values of the point ``unit`` (one entry per dimension) of the unit box; an entry
    beyond [0, 1] reads as the bound it passed (:data:`OVERSHOOT`)."""
    values: dict = {}
    for d, u in zip(dims, unit, strict=True):
        x = d.low + float(np.clip(u, 0.0, 1.0)) * (d.high - d.low)
        x = int(round(x)) if d.integer else float(x)
        if d.joint is None:
            values[d.key] = x
        else:
            values.setdefault(d.key, []).append(x)
    return values


def margin_of(metrics: Mapping | None, error: str | None, limit: float | None, cfg) -> float:
    """The margin of one run (module docstring) [N]; a missing, NaN or infinite peak is
    :data:`FAILED_MARGIN`."""
    if error or metrics is None or metrics.get("diverged"):
        return FAILED_MARGIN
    if limit is not None:
        peak, bound = metrics.get("peak_body_force_N"), float(limit)
    else:
        peak, bound = metrics.get("peak_estimated_force_N"), float(cfg.safety.stop_threshold)
    if peak is None or not math.isfinite(float(peak)):  # a NaN or infinite peak: a failed run
        return FAILED_MARGIN
    return bound - float(peak)


def searchable(cfg: ScenarioConfig, limit: float | None) -> bool:
    """Whether a scenario has a margin to search: a force limit, or a stop that is on."""
    return limit is not None or bool(cfg.safety.stop and math.isfinite(cfg.safety.stop_threshold))


def population_size(budget: int) -> int:
    """Worlds per generation for ``budget`` simulations: a fifth of the budget, within
    [:data:`MIN_POPULATION`, :data:`MAX_POPULATION`] (at least five generations when the budget
    allows)."""
    return int(min(MAX_POPULATION, max(MIN_POPULATION, budget // 5)))


class _Evaluator:
    """Simulates batches of unit-box points as one call of the run engine; remembers each
    world by its config's hash (a point seen before is not simulated again)."""

    def __init__(self, sc, uncertainty, dims, runner, budget, run_batch):
        self.sc, self.uncertainty, self.dims, self.runner = sc, uncertainty, dims, runner
        self.budget, self.run_batch = budget, run_batch
        self.seen: dict[str, tuple[float, dict, dict | None]] = {}
        self.history: list[float] = []
        self.best: tuple[float, dict, dict | None] | None = None
        self.best_point: np.ndarray | None = None
        self.points: list[tuple[np.ndarray, float]] = []  # (point in the unit box, margin)

    @property
    def left(self) -> int:
        return self.budget - len(self.seen)

    def _config(self, values: dict) -> tuple[ScenarioConfig, str]:
        cfg = self.uncertainty.apply(self.sc.config, World(SEARCH_WORLD, None, values))
        return cfg, hashlib.sha256(f"{self.sc.name}\n{dump_scenario(cfg)}".encode()).hexdigest()

    def evaluate(self, points) -> list[float]:
        planned = []
        for u in points:
            values = world_values(self.dims, u)
            cfg, key = self._config(values)
            planned.append((values, cfg, key, np.clip(np.asarray(u, dtype=float), 0.0, 1.0)))
        new = {}
        for values, cfg, key, u in planned:
            if key not in self.seen and key not in new and len(self.seen) + len(new) < self.budget:
                new[key] = (values, cfg, u)
        if new:
            jobs = [
                Job(cfg, {"scenario": self.sc.name, "world": SEARCH_WORLD}, key)
                for key, (_, cfg, _) in new.items()
            ]
            for (key, (values, cfg, u)), result in zip(
                new.items(), self.run_batch(jobs, self.runner), strict=True
            ):
                m = margin_of(result.summary, result.error, self.sc.limit, cfg)
                self.seen[key] = (m, values, result.summary)
                self.points.append((u, m))
                if self.best is None or m < self.best[0]:
                    self.best, self.best_point = self.seen[key], u
                self.history.append(self.best[0])
        # A point beyond the budget is not simulated; it reads as no better than the best.
        return [self.seen[key][0] if key in self.seen else math.inf for _, _, key, _ in planned]


def search_scenario(
    sc,
    uncertainty: UncertaintySet,
    runner: Callable,
    *,
    budget: int,
    seed: int,
    run_batch: Callable,
) -> SearchResult | None:
    """The worst world of one scenario within ``budget`` simulations (module docstring); None
    when the scenario has nothing to search (no margin, or no parameter applies).

    ``runner`` is the campaign's runner (its metrics give the margin); ``run_batch(jobs,
    runner)`` runs a list of :class:`~hrisafe.analysis.batch.Job` and returns their results in
    order (:func:`batch_runner`)."""
    require_integer("search budget", budget, lower=1)
    dims = search_space(uncertainty, sc.config)
    if not dims or not searchable(sc.config, sc.limit):
        return None
    ev = _Evaluator(sc, uncertainty, dims, runner, budget, run_batch)
    size = min(population_size(budget), budget)
    rng = np.random.default_rng([int(seed), 0x5EA])
    design = screening_design(len(dims), rng)
    if budget >= len(design) + SCREENING_SPARE:
        # Every main effect from one orthogonal design, then the vertex it points to.
        margins = np.asarray(ev.evaluate(design))
        ev.evaluate([screening_vertex(design, margins)])
        _flip_steps(ev, screening_effects(design, margins), budget // FLIP_SHARE)
    else:
        ev.evaluate(qmc.LatinHypercube(d=len(dims), seed=rng).random(size))
    steps = budget // SURROGATE_SHARE
    _surrogate_steps(ev, steps)
    generations = (ev.left - steps) // size
    # The population: the best worlds so far (a point already run costs nothing); a box of one
    # or two variables may hold fewer distinct worlds than the optimiser needs.
    best = sorted(ev.points, key=lambda p: p[1])[:size]
    if len(best) >= MIN_POPULATION and generations >= 1:
        differential_evolution(
            lambda u: ev.evaluate([u])[0],
            [(-OVERSHOOT, 1.0 + OVERSHOOT)] * len(dims),
            init=np.array([u for u, _ in best]),
            maxiter=generations,
            strategy="best1bin",
            mutation=MUTATION,
            recombination=RECOMBINATION,
            rng=rng,
            polish=False,
            tol=0.0,
            updating="deferred",
            workers=lambda _f, points: ev.evaluate(list(points)),
        )
    _surrogate_steps(ev, ev.left)
    _fill(ev, rng)
    margin, values, metrics = ev.best
    return SearchResult(
        sc.name,
        "body_force" if sc.limit is not None else "stop",
        World(SEARCH_WORLD, None, values),
        float(margin),
        _peak(metrics, sc.limit),
        len(ev.seen),
        list(ev.history),
        bool((metrics or {}).get("rerun_full")),
    )


def screening_design(dimensions: int, rng: np.random.Generator) -> np.ndarray:
    """A two-level orthogonal design on the unit box's faces: ``n`` worlds (the smallest power
    of two above ``dimensions``), one column per dimension at 0 or 1, every pair of columns
    balanced (Sylvester's Hadamard matrix without its constant column; which columns, and
    which way round, drawn from ``rng``)."""
    n = 1 << int(dimensions).bit_length()
    columns = rng.permutation(n - 1)[:dimensions] + 1
    signs = rng.choice([-1, 1], size=dimensions)
    return (hadamard(n)[:, columns] * signs + 1) / 2.0


def screening_effects(design: np.ndarray, margins: np.ndarray) -> np.ndarray:
    """The main effect of each column of ``design`` on the runs' ``margins``: mean margin at 1
    minus mean margin at 0 [N]."""
    return (2.0 * design - 1.0).T @ margins / (len(margins) / 2.0)


def screening_vertex(design: np.ndarray, margins: np.ndarray) -> np.ndarray:
    """The vertex of the unit box where the main effects (:func:`screening_effects`) add up to
    the smallest margin: each variable at the face its effect lowers the margin on."""
    return (screening_effects(design, margins) < 0.0).astype(float)


def _flip_steps(ev: _Evaluator, effects: np.ndarray, flips: int) -> None:
    """Up to ``flips`` simulations of the best world with one variable moved to its other face:
    rounds of :data:`FLIP_ROUND` variables, largest main effect first, each round one batch
    from the best world so far (the screening's effects are aliased with interactions, and a
    flip measures the effect at the world itself); the list starts over while flips are left,
    and ends when a whole pass lowers the margin nowhere."""
    order = [int(j) for j in np.argsort(-np.abs(effects))]
    end = ev.left - min(flips, ev.left)
    while ev.left > end:
        start = ev.best[0]
        for k in range(0, len(order), FLIP_ROUND):
            count = min(FLIP_ROUND, ev.left - end)
            if count <= 0:
                return
            base = ev.best_point
            trials = []
            for j in order[k : k + count]:
                u = base.copy()
                u[j] = 1.0 - round(float(u[j]))
                trials.append(u)
            ev.evaluate(trials)
        if ev.best[0] >= start:
            return


def _fill(ev: _Evaluator, rng: np.random.Generator) -> None:
    """The budget the steps above left unused, on a Latin hypercube of the whole box: the faces
    and vertices the design, the flips and the model favour miss a worst inside the box (a
    timing, a gap), which uniform worlds can reach. A box too small to hold that many distinct
    worlds ends the search early."""
    for _ in range(FILL_ROUNDS):
        if ev.left <= 0:
            return
        before = len(ev.seen)
        ev.evaluate(qmc.LatinHypercube(d=len(ev.dims), seed=rng).random(ev.left))
        if len(ev.seen) == before:
            return


def _surrogate_steps(ev: _Evaluator, steps: int) -> None:
    """Up to ``steps`` simulations on the model's steps (module docstring): fit a separable
    quadratic model of the margin to every finished run (:func:`_model_minimum`), and try the
    best point moved all, then half, of the way to the model's minimum (a point already run, or
    no better, halves the step again; a better one restores it)."""
    step, end = 1.0, ev.left - min(steps, ev.left)
    while ev.left > end and step > MIN_STEP:
        fitted = [(u, m) for u, m in ev.points if m > FAILED_MARGIN]
        if len(fitted) < 3:
            return
        target = _model_minimum(
            np.array([p for p, _ in fitted]), np.array([v for _, v in fitted]), ev.best_point
        )
        before = len(ev.seen)
        ev.evaluate([ev.best_point + step * (target - ev.best_point)])
        improved = (
            ev.history
            and len(ev.seen) > before
            and ev.history[-1] < (ev.history[-2] if len(ev.history) > 1 else math.inf)
        )
        step = 1.0 if improved else 0.5 * step


def _model_minimum(points: np.ndarray, margins: np.ndarray, best: np.ndarray) -> np.ndarray:
    """The minimiser over the unit box of the separable quadratic model fitted to
    (``points``, ``margins``): m ~ a + sum_j (g_j x_j + h_j x_j^2), x = u - 1/2, least squares
    with a ridge of :data:`RIDGE` on g and h; each coordinate minimised alone (the vertex where
    h_j <= 0, the clipped stationary point where h_j > 0; ``best``'s value where the model is
    flat)."""
    x = points - 0.5
    d = x.shape[1]
    a = np.c_[np.ones(len(x)), x, x**2]
    ridge = RIDGE * np.eye(a.shape[1])
    ridge[0, 0] = 0.0
    coef = np.linalg.solve(a.T @ a + ridge, a.T @ margins)
    g, h = coef[1 : d + 1], coef[d + 1 :]
    out = best - 0.5
    for j in range(d):
        ends = np.array([-0.5, 0.5])
        values = g[j] * ends + h[j] * ends**2
        candidates = list(zip(values, ends, strict=True))
        if h[j] > 0.0:
            xs = float(np.clip(-g[j] / (2.0 * h[j]), -0.5, 0.5))
            candidates.append((g[j] * xs + h[j] * xs**2, xs))
        lowest = min(candidates)
        if lowest[0] < g[j] * out[j] + h[j] * out[j] ** 2:
            out[j] = lowest[1]
    return out + 0.5


def _peak(metrics: Mapping | None, limit) -> float | None:
    if metrics is None:
        return None
    peak = metrics.get("peak_body_force_N" if limit is not None else "peak_estimated_force_N")
    return None if peak is None else float(peak)


def batch_runner(*, workers: int = 1, scheduler: str | None = None, pool=None) -> Callable:
    """``run_batch(jobs, runner)`` on the run engine: a warm ``pool``, a Dask ``scheduler``,
    or ``workers`` local processes (0: here)."""

    def run_batch(jobs, runner):
        return run_jobs(jobs, runner, workers=workers, scheduler=scheduler, pool=pool)

    return run_batch


def search_worlds(
    scenarios: Sequence,
    uncertainty: UncertaintySet,
    runner: Callable,
    *,
    budget: int,
    seed: int,
    run_batch: Callable,
) -> dict[str, SearchResult]:
    """:func:`search_scenario` for every scenario that has something to search, by name."""
    found = {}
    for sc in scenarios:
        result = search_scenario(
            sc, uncertainty, runner, budget=budget, seed=seed, run_batch=run_batch
        )
        if result is not None:
            found[sc.name] = result
    return found


def set_value_text(value) -> str:
    """A key's value as ``--set`` reads it back exactly (floats by ``repr``)."""
    if isinstance(value, list):
        return "[" + ",".join(set_value_text(v) for v in value) + "]"
    if isinstance(value, bool) or isinstance(value, int):
        return str(value)
    return repr(float(value))


def replay_arguments(result: SearchResult, full_duration: float | None = None) -> list[str]:
    """The ``--set key=value`` arguments that turn the scenario into the world found."""
    args = []
    for key in sorted(result.world.values):
        args += ["--set", f"{key}={set_value_text(result.world.values[key])}"]
    if result.rerun_full and full_duration is not None:
        args += ["--set", f"duration={set_value_text(float(full_duration))}"]
    return args


def replay_command(
    result: SearchResult, scenario_file: str, full_duration: float | None = None
) -> str:
    """``hrisafe simulate SCENARIO_FILE --set ...``: the shell command that replays the world."""
    words = ["hrisafe", "simulate", str(scenario_file), *replay_arguments(result, full_duration)]
    return " ".join(shlex.quote(w) for w in words)
