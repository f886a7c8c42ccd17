"""What single faults do to the stop: peak body force and stop latency of a design's contact
scenarios against sensing latency 0-5 samples, torque noise, torque bias, an unknown payload,
joint friction, the face's approach angle and the clamping gap, each alone (the other keys
nominal; the gap on the clamping run only).

    .venv/bin/python benchmarks/fault_tables.py DESIGN_DIR [--workers N] [--out DIR]

Runs a campaign of named corners only (no sampled worlds) on the design's clamping and
collision runs and prints one Markdown table per scenario. Figures, not assertions.
"""

import argparse
import sys
from pathlib import Path

from hrisafe.analysis.campaign import run_campaign
from hrisafe.analysis.uncertainty import UncertaintySet
from hrisafe.commands.verify import design_scenarios
from hrisafe.optimization.design.design_io import load_design

#: The faults, each alone: (row label, config values).
FAULTS = (
    *((f"latency {n} samples", {"sensing.latency_steps": n}) for n in range(1, 6)),
    ("torque noise 0.05 N m", {"sensing.torque_noise_std": 0.05}),
    ("torque noise 0.1 N m", {"sensing.torque_noise_std": 0.1}),
    ("torque bias +0.2 N m", {"sensing.torque_bias": 0.2}),
    ("torque bias -0.2 N m", {"sensing.torque_bias": -0.2}),
    ("payload 0.25 kg", {"world.payload_mass": 0.25}),
    ("payload 0.5 kg", {"world.payload_mass": 0.5}),
    ("Coulomb friction 0.25 N m", {"world.coulomb_friction": 0.25}),
    ("Coulomb friction 0.5 N m", {"world.coulomb_friction": 0.5}),
    ("approach angle 0.26 rad", {"human.approach_angle": 0.26}),
    ("clamping gap 10 mm", {"human.wall_gap": 0.01}),
    ("clamping gap 20 mm", {"human.wall_gap": 0.02}),
)


def _cell(value, digits: int, scale: float = 1.0) -> str:
    return "-" if value is None or value == "" else f"{float(value) * scale:.{digits}f}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("design_dir")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="runs/fault_tables")
    args = parser.parse_args(argv)
    scenarios = design_scenarios(load_design(Path(args.design_dir), what="DESIGN_DIR"))
    scenarios = [s for s in scenarios if s.config.human.mode != "none"]
    faults = UncertaintySet("single_faults", "each fault alone", (), dict(FAULTS))
    result = run_campaign(
        scenarios,
        faults,
        samples=0,
        out_dir=args.out,
        workers=args.workers,
        progress=True,
        worst_run_folder=False,
    )
    labels = {"nominal": "nominal (ideal world)"} | {name: name for name, _ in FAULTS}
    for sc in scenarios:
        rows = [r for r in result.rows if r["scenario"] == sc.name]
        print(
            f"\n{sc.name} (limit {sc.limit:.1f} N, stop threshold "
            f"{sc.config.safety.stop_threshold:.2f} N)\n"
        )
        print("| fault | peak body force [N] | margin [N] | stopped | stop latency [ms] |")
        print("| --- | --- | --- | --- | --- |")
        for r in rows:
            print(
                f"| {labels[r['world']]} | {_cell(r['peak_body_force_N'], 3)} | "
                f"{_cell(r['margin_N'], 3)} | {'yes' if r['stopped'] else 'no'} | "
                f"{_cell(r['stop_latency_s'], 0, 1e3)} |"
            )
    print(f"\nrows: {result.paths['csv']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
