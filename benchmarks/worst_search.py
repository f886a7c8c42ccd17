"""Worst-world search against uniform sampling, on a design's scenario.

Run ``python benchmarks/worst_search.py DESIGN_DIR`` (figures printed, never asserted). On one
scenario of the design (default ``clamping``) over an uncertainty set (default
``gen3_realistic``) it runs:

* the search (:mod:`hrisafe.analysis.worst_search`) with ``--budget`` simulations, seed
  ``--seed``;
* ``--uniform`` worlds sampled uniformly from the set (the campaign's own sampler,
  :meth:`~hrisafe.analysis.uncertainty.UncertaintySet.sample`).

The reference is the smallest margin either found (the long search's, normally). For each
method the table gives the simulations it needed for its best-so-far margin to come within 1 %
of the reference's size (margin <= reference + 0.01 |reference|), its smallest margin and its
world. Every run is a full simulation of the scenario (several seconds each): keep the budgets
modest on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from hrisafe.analysis.batch import Job
from hrisafe.analysis.campaign import CampaignRunner
from hrisafe.analysis.uncertainty import applicable, load_uncertainty
from hrisafe.analysis.worst_search import batch_runner, margin_of, search_scenario
from hrisafe.commands.verify import DEFAULT_SEARCH_BUDGET, design_scenarios
from hrisafe.optimization.design.design_io import load_design
from hrisafe.processes import start_pool, stop_pool

#: Within this share of the reference margin counts as found [-].
CLOSE = 0.01


def needed(history: list[float], reference: float) -> int | None:
    """Simulations until the best-so-far margin is within :data:`CLOSE` of ``reference``."""
    target = reference + CLOSE * abs(reference)
    for i, m in enumerate(history):
        if m <= target:
            return i + 1
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("design_dir")
    parser.add_argument("--scenario", default="clamping")
    parser.add_argument("--uncertainty", default="gen3_realistic")
    parser.add_argument(
        "--budget", type=int, default=DEFAULT_SEARCH_BUDGET, help="search simulations"
    )
    parser.add_argument("--uniform", type=int, default=50, help="uniformly sampled worlds")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--json", metavar="FILE", help="also write the histories here")
    args = parser.parse_args()

    folder = load_design(Path(args.design_dir), what="DESIGN_DIR")
    sc = next(s for s in design_scenarios(folder) if s.name == args.scenario)
    uncertainty = load_uncertainty(args.uncertainty, sc.config)
    runner = CampaignRunner({sc.name: sc.full_duration}, folder.design, {sc.name: sc.limit})
    pool = start_pool(args.workers)
    try:
        run_batch = batch_runner(pool=pool)
        t0 = time.perf_counter()
        found = search_scenario(
            sc, uncertainty, runner, budget=args.budget, seed=args.seed, run_batch=run_batch
        )
        search_wall = time.perf_counter() - t0
        worlds = [uncertainty.sample(sc.config, args.seed, i) for i in range(args.uniform)]
        configs = [
            uncertainty.apply(
                sc.config, w.__class__(w.name, w.sample, applicable(w.values, sc.config))
            )
            for w in worlds
        ]
        t0 = time.perf_counter()
        results = run_batch(
            [Job(c, {"world": w.name}) for c, w in zip(configs, worlds, strict=True)], runner
        )
        uniform_wall = time.perf_counter() - t0
    finally:
        stop_pool(pool)
    margins = [
        margin_of(r.summary, r.error, sc.limit, c) for r, c in zip(results, configs, strict=True)
    ]
    uniform_history, best = [], float("inf")
    for m in margins:
        best = min(best, m)
        uniform_history.append(best)
    reference = min(found.margin, best)
    print(
        f"{sc.name} of {args.design_dir} over {uncertainty.name}: reference margin "
        f"{reference:.3f} N (limit {sc.limit} N); within 1 %: margin <= "
        f"{reference + CLOSE * abs(reference):.3f} N"
    )
    print(
        f"{'method':<28} {'sims to 1 %':>12} {'sims run':>9} {'best margin [N]':>16} "
        f"{'wall [s]':>9}"
    )
    for name, history, wall in (
        (f"search (seed {args.seed})", found.history, search_wall),
        ("uniform sampling", uniform_history, uniform_wall),
    ):
        if not history:  # --uniform 0
            continue
        n = needed(history, reference)
        print(
            f"{name:<28} {('>' + str(len(history))) if n is None else n:>12} {len(history):>9} "
            f"{history[-1]:>16.3f} {wall:>9.0f}"
        )
    print("search's worst world:", json.dumps(found.world.values))
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {
                    "reference_margin_N": reference,
                    "search_history": found.history,
                    "uniform_history": uniform_history,
                    "search_world": found.world.values,
                },
                indent=1,
            )
        )


if __name__ == "__main__":
    main()
