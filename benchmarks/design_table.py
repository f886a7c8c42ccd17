"""The gains issue 18 asks for across requests: each layer alone holding the limit.

    PYTHONPATH=. python benchmarks/design_table.py [--quick]

Prints one row per request (the issue's three, then the regions of both tables at 10-160 N,
0.01-0.25 m/s and both laws): the exit ``hrisafe optimize`` would give (0 designed, 2 refused,
with the binding reason's start), K, B, M, the stop threshold, the force cap, the layers that
hold alone, the predicted peak with the stop failed, the apparent stiffness at the tool and the
worst position error. Reduced model only (no Drake). Figures printed, never asserted.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time

from hrisafe.errors import HrisafeError
from hrisafe.models.body_regions import load_region, region_names
from hrisafe.optimization.design.design_spec import DesignSpec
from hrisafe.optimization.design.gain_design import design_gains

#: The requests of issue 18 (name, spec keywords).
ISSUE = [
    ("thesis question", {}),
    (
        "wrist 160 N 0.2 m/s",
        dict(region="lower_arm_wrist", table="iso_ts_15066", force_limit=160.0, speed=0.2),
    ),
    ("neck 30 N 0.02 tracking", dict(force_limit=30.0, speed=0.02, law="tracking")),
    (
        "neck 30 N 0.02 tracking 1L",
        dict(force_limit=30.0, speed=0.02, law="tracking", single_layer=True),
    ),  # fmt: skip
    ("thesis question, 1 layer", dict(single_layer=True)),
    ("thesis question, tracking", dict(law="tracking")),
]
LIMITS = (10.0, 160.0)  # [N] the lowest, and the highest (capped at the region's own)
SPEEDS = (0.01, 0.25)  # [m/s]
LAWS = ("thesis", "tracking")


def _grid(quick: bool):
    """Every region with a transient limit of both tables at 10 N and at its own limit (at most
    160 N), at 0.01 and 0.25 m/s, both laws (``quick``: two regions a table)."""
    for table in ("thesis_table_1", "iso_ts_15066"):
        regions = region_names(table)[: 2 if quick else None]
        for region in regions:
            r = load_region(region, table)
            if r.effective_mass is None or r.transient_force is None:
                continue  # no transient contact permitted: refused before any design
            limits = sorted({LIMITS[0], min(LIMITS[-1], r.quasi_static_force)})
            for limit, speed, law in itertools.product(limits, SPEEDS, LAWS):
                name = f"{table[:6]} {region} {limit:g} N {speed:g} m/s {law}"
                yield name, dict(region=region, table=table, force_limit=limit, speed=speed,
                                 law=law)  # fmt: skip


def _row(name: str, kw: dict) -> str:
    t0 = time.perf_counter()
    try:
        d = design_gains(DesignSpec(**kw))
    except HrisafeError as err:
        why = " ".join(str(err).split())
        why = why.split(": ", 1)[1] if ": " in why else why
        return f"{name:<52} 2  refused: {why[:150]}  ({time.perf_counter() - t0:.1f} s)"
    held = [x["name"] for x in d.layers if x["holds"]]
    off = next((x["peak_N"] for x in d.layers if x["name"] == "compliance"), None)
    cap = "-" if d.force_cap is None else f"{d.force_cap:.2f}"
    thr = "-" if d.stop_threshold is None else f"{d.stop_threshold:.2f}"
    return (
        f"{name:<52} 0  K {d.stiffness:10.4g}  B {d.damping:9.4g}  M {d.mass:g}  "
        f"T {thr:>6}  cap {cap:>6}  holds {'+'.join(held) or '-':<28} stop-off {off:6.2f} N  "
        f"k_app {1e-3 * d.push_stiffness:7.4f} N/mm ({100 * d.admittance_share:4.1f} % adm)  "
        f"err {1e3 * d.steady_error:7.2f} mm{'  single layer' if d.single_layer else ''}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two regions a table, fewer points")
    args = parser.parse_args(argv)
    print(
        "request | exit | K [N/m] | B [N s/m] | M [kg] | threshold T [N] | force cap [N] | "
        "layers holding alone | predicted stop-off peak | apparent stiffness | worst error"
    )
    for name, kw in [*ISSUE, *_grid(args.quick)]:
        print(_row(name, kw), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
