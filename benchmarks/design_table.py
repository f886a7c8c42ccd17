"""The gains issue 18 asks for across requests: each layer alone holding the limit.

    PYTHONPATH=. python benchmarks/design_table.py [--quick] [--drake N] [--only N]

Prints a Markdown table, one row per request (the issue's requests, then the regions of both
tables at 10-160 N, 0.01-0.25 m/s and both laws): the exit ``hrisafe optimize`` would give (0
designed; 2 refused, the reason numbered under the table), K, B, M, the stop threshold, the
layers that hold alone (c compliance, s stop, f force_cap, v speed; 1L: the user accepted one
layer), the predicted peak with the stop failed (reduced model), the stability
margins (K x2, B x0.5, M x0.5, 2 ms: "ok" or the edge factor when not stable there) and, for
the first ``--drake N`` requests only (Drake runs, about two minutes each), the time the
clamped person is freed after the stop in the design's ``clamping`` and the verdict of the
``single_faults`` list on its clamping and collision. ``--only N``: the first N rows only.
Figures printed, never asserted.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import textwrap

from hrisafe.analysis.single_faults import load_fault_list
from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.errors import HrisafeError
from hrisafe.models.body_regions import load_region, region_names
from hrisafe.optimization.design.design_spec import DesignSpec
from hrisafe.optimization.design.gain_design import design_gains
from hrisafe.optimization.design.record import design_margins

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
    160 N), at 0.01 and 0.25 m/s, both laws (``quick``: the first two such regions a table)."""
    for table in ("thesis_table_1", "iso_ts_15066"):
        regions = [
            name
            for name in region_names(table)
            if load_region(name, table).effective_mass is not None
            and load_region(name, table).transient_force is not None
        ]  # the others permit no transient contact: refused before any design
        for region in regions[: 2 if quick else None]:
            r = load_region(region, table)
            limits = sorted({LIMITS[0], min(LIMITS[-1], r.quasi_static_force)})
            for limit, speed, law in itertools.product(limits, SPEEDS, LAWS):
                short = "T1" if table == "thesis_table_1" else "ISO"
                name = f"{short} {region} {limit:g} N {speed:g} {law[:2]}"
                yield name, dict(region=region, table=table, force_limit=limit, speed=speed,
                                 law=law)  # fmt: skip


#: Short names of the stability margins, in the table's order.
MARGINS = (("stiffness_x2", "K"), ("damping_x0.5", "B"), ("mass_x0.5", "M"), ("period_0.002s", "T"))


def _margins(design) -> str:
    """'ok' when every margin holds, else each failing one with its edge factor."""
    margins = design_margins(design)
    bad = []
    for name, short in MARGINS:
        m = margins[name]
        if not m["stable"]:
            edge = m["edge_factor"]
            bad.append(short if edge is None else f"{short} edge x{edge:.2g}")
    return "ok" if not bad else "; ".join(bad)


def _drake(design) -> tuple[str, str]:
    """(freed-by time after the stop in clamping [s], the single-fault list's verdict)."""
    limits = {"clamping": design.force_limit_clamping, "collision": design.force_limit_collision}
    configs = {name: design.apply_to(load_scenario(name)) for name in limits}
    clamp = run_scenario(configs["clamping"]).summary
    freed = clamp.get("freed_time_s")
    freed_text = (
        "no stop" if not clamp["stopped"] else ("not freed" if freed is None else f"{freed:.3f}")
    )
    faults = load_fault_list("single_faults").faults
    failing = []
    for fault in faults:
        for name, cfg in configs.items():
            s = run_scenario(fault.apply(cfg)).summary
            if s.get("diverged") or s["peak_body_force_N"] > limits[name]:
                failing.append(f"{fault.name}/{name}")
    if failing:
        print("failing single faults: " + ", ".join(failing), file=sys.stderr)
    runs = 2 * len(faults)
    verdict = f"PASS {runs}/{runs}" if not failing else f"FAIL {len(failing)}/{runs}"
    return freed_text, verdict


#: One letter a layer in the table's "layers" column.
LAYER_LETTERS = {"compliance": "c", "stop": "s", "force_cap": "f", "speed": "v"}


def _row(name: str, kw: dict, drake: bool, notes: list[str]) -> str:
    """One Markdown row (under 100 characters); a refusal's reason goes to ``notes``."""
    try:
        d = design_gains(DesignSpec(**kw))
    except HrisafeError as err:
        why = " ".join(str(err).split())
        why = why.split(": ", 1)[1] if ": " in why else why
        notes.append(f"{len(notes) + 1}. {name}: {why}")
        return f"| {name} | 2 | refused ({len(notes)}) | | | | | | | |"
    held = "".join(LAYER_LETTERS.get(x["name"], "?") for x in d.layers if x["holds"])
    off = next((x["peak_N"] for x in d.layers if x["name"] == "compliance"), None)
    thr = "-" if d.stop_threshold is None else f"{d.stop_threshold:.2f}"
    freed, verdict = _drake(d) if drake else ("-", "-")
    return (
        f"| {name} | 0 | {d.stiffness:.3g} | {d.damping:.3g} | {d.mass:g} | {thr} | "
        f"{held or '-'}{' (1L)' if d.single_layer else ''} | "
        f"{'-' if off is None else f'{off:.1f}'} | {freed} | {_margins(d)} | {verdict} |"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="the first two regions a table with a transient limit",
    )
    parser.add_argument("--drake", type=int, default=0, help="Drake runs for the first N rows")
    parser.add_argument("--only", type=int, default=None, help="the first N rows only")
    args = parser.parse_args(argv)
    print("| request | exit | K | B | M | T | layers | stop-off | freed | margins | faults |")
    print("|" + " --- |" * 11)
    notes: list[str] = []
    rows = [*ISSUE, *_grid(args.quick)][: args.only]
    for i, (name, kw) in enumerate(rows):
        print(_row(name, kw, i < args.drake, notes), flush=True)
    print()
    for note in notes:
        print(textwrap.fill(note, width=100, subsequent_indent="   "))
    return 0


if __name__ == "__main__":
    sys.exit(main())
