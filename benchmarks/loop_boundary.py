"""Where full Drake simulations become unstable against the coupled loop's predicted K bound.

    .venv/bin/python benchmarks/loop_boundary.py [--out DIR]

For each case (damping B, contact mode, axis) it takes the edge of the predicted stable K
interval (:func:`hrisafe.optimization.model.loop_check.predicted_limit`: the nominal loop, the
clamping scenario's neck at 10 kN/m) and runs Drake at K = edge x each factor of the case
(:func:`loop_check.stability_run`: 6 s, stop off, logged every tick), then prints the table
(predicted edge, the Drake bracket: last K on the stable side, first on the unstable side,
and the bracket's ratio to the prediction; a run is unstable when it diverged, i.e. any state
left its physical bound as in every run (:mod:`hrisafe.diagrams.state_bounds`), or oscillates
on; under the table, what each diverged run left) and writes ``loop_boundary.csv`` and
``loop_boundary.png`` into DIR (default ``runs/loop_boundary``). About 30 runs, 1-3 min on a
free core.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hrisafe.optimization import loop_check as lc  # noqa: E402

#: (B [N s/m], mode, axis, which edge of the predicted interval, factors of the edge).
CASES = (
    (25.0, "clamping", "y", "high", (0.5, 0.8, 1.0, 1.25, 1.6, 2.0)),
    (25.0, "clamping", "x", "low", (0.006, 0.5, 0.8, 1.0, 1.25, 2.0)),
    (60.0, "clamping", "x", "low", (0.009, 0.5, 0.8, 1.0, 1.25, 2.0)),
    (140.0, "free", "y", "high", (0.9, 0.98, 1.02, 1.1)),
    (2886.94, "free", "y", "high", (0.9, 0.98, 1.02, 1.1)),
    (2886.94, "clamping", "y", "high", (0.98, 1.1)),
)


def run_case(B, mode, axis, edge, factors):
    iv = lc.predicted_limit(B, mode, axis)
    k_edge = iv.high if edge == "high" else iv.low
    runs = [lc.stability_run(f * k_edge, B, mode, axis) for f in factors]
    return k_edge, runs


def drake_bracket(edge: str, runs) -> tuple[float, float]:
    """(last K on the stable side, first K on the unstable side) of the Drake runs [N/m]."""
    if edge == "high":
        stable = [r.stiffness for r in runs if not r.unstable]
        unstable = [r.stiffness for r in runs if r.unstable]
        last = max((k for k in stable if k < min(unstable, default=math.inf)), default=math.nan)
        return last, min(unstable, default=math.nan)
    stable = [r.stiffness for r in runs if not r.unstable]
    unstable = [r.stiffness for r in runs if r.unstable]
    first = min((k for k in stable if k > max(unstable, default=0.0)), default=math.nan)
    return first, max(unstable, default=math.nan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/loop_boundary")
    out = Path(ap.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    labels = []
    print(
        f"{'B':>8} {'mode':>8} {'axis':>4} {'edge':>4} {'predicted K':>12} "
        f"{'Drake stable':>13} {'Drake unstable':>14} {'ratio':>11}"
    )
    for B, mode, axis, edge, factors in CASES:
        k_edge, runs = run_case(B, mode, axis, edge, factors)
        ok, bad = drake_bracket(edge, runs)
        lo, hi = sorted((ok / k_edge, bad / k_edge))
        print(
            f"{B:8.2f} {mode:>8} {axis:>4} {edge:>4} {k_edge:12.4g} {ok:13.4g} {bad:14.4g} "
            f"{lo:5.2f}-{hi:4.2f}"
        )
        for r in runs:
            rows.append(
                dict(
                    damping=B,
                    mode=mode,
                    axis=axis,
                    edge=edge,
                    predicted_K=k_edge,
                    K=r.stiffness,
                    unstable=r.unstable,
                    diverged=r.diverged,
                    oscillation_m=r.oscillation,
                    previous_m=r.previous,
                    peak_force_N=r.peak_force,
                    divergence=r.message or "",
                )
            )
            ax.scatter(
                r.stiffness / k_edge,
                len(labels),
                marker="x" if r.unstable else "o",
                color="tab:red" if r.unstable else "tab:green",
                zorder=3,
            )
        for r in runs:
            if r.diverged:
                print(f"{'':>8} K {r.stiffness:.4g}: {r.message}")
        labels.append(f"B {B:g}, {mode}, {axis} ({edge} edge {k_edge:.3g} N/m)")
    with (out / "loop_boundary.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    ax.axvline(1.0, color="k", lw=1)
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    ax.set(
        xscale="log",
        xlabel="K / predicted edge [-]",
        title="Drake runs: o stable, x unstable (line: the predicted edge)",
    )
    fig.tight_layout()
    fig.savefig(out / "loop_boundary.png", dpi=120)
    print(f"wrote {out / 'loop_boundary.csv'} and {out / 'loop_boundary.png'}")


if __name__ == "__main__":
    main()
