"""Design admittance gains for a request, run the design in Drake, and read its verdict.

The Python front door of hrisafe in a few lines: a :class:`hrisafe.DesignSpec` (the request),
:func:`hrisafe.design_gains` (IPOPT on the reduced model), :meth:`GainDesign.apply_to` (the
scenario run with the design's gains, body region, stop threshold and disturbance push, as the
confirmation runs it), :func:`hrisafe.run_scenario` (Drake), and :func:`hrisafe.assess` (the one
verdict, over the design and the run as they were returned). ``--confirm`` also runs the
design's confirmation (three Drake scenarios, :func:`hrisafe.confirm_design`). A request the
body-region table does not permit is refused as ``hrisafe optimize`` refuses it: the same one
line, exit code 2.

    python examples/design_and_assess.py [--force-limit N] [--speed M_S] [--duration S] [--confirm]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import hrisafe


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--force-limit", type=float, default=35.0, help="[N] (thesis: 35 N)")
    parser.add_argument("--speed", type=float, default=0.03, help="[m/s] (thesis: 0.03 m/s)")
    parser.add_argument("--duration", type=float, help="[s] simulated time of the clamping run")
    parser.add_argument("--confirm", action="store_true", help="also run the full confirmation")
    args = parser.parse_args(argv)

    design = hrisafe.design_gains(
        hrisafe.DesignSpec(force_limit=args.force_limit, speed=args.speed)
    )
    cfg = design.apply_to(hrisafe.load_scenario("clamping"))  # gains, region, stop, push
    if args.duration is not None:
        cfg = dataclasses.replace(cfg, duration=args.duration)
    run = hrisafe.run_scenario(cfg)
    print(
        f"K = {design.stiffness:.1f} N/m, B = {design.damping:.2f} N s/m, stop threshold "
        f"{design.stop_threshold:.2f} N; clamping peak body force "
        f"{run.summary['peak_body_force_N']:.2f} N (limit {args.force_limit:g} N, designed "
        f"against {design.force_limit_clamping:.2f} N)"
    )
    # The one verdict over the design and this run (the report and optimize use the same).
    verdict = hrisafe.assess(design, [run])
    print(verdict.reason())
    out = {"design": design, "config": cfg, "run": run, "verdict": verdict}
    if args.confirm:  # the three confirmation scenarios, as hrisafe optimize runs them
        confirmation = hrisafe.confirm_design(design, workers=2)
        out["confirmation"] = confirmation
        print(hrisafe.assess(confirmation).text())
    return out


if __name__ == "__main__":
    try:
        main()
    except hrisafe.HrisafeError as err:  # bad or unpermitted input: one line, as the CLI does
        print(f"design_and_assess: error: {' '.join(str(err).split())}", file=sys.stderr)
        sys.exit(2)
