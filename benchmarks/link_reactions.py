"""The three link reactions on the same link contact: peak link force against the region's
limit, the tool's task error, the stop, and the verdict of each run.

    .venv/bin/python benchmarks/link_reactions.py [SCENARIO] [--set key=value ...]

Default: ``link_clamping`` (a hand pinned by the forearm near the elbow) with the default
design's admittance (K = 3955.4 N/m, B = 124.52 N s/m: ``hrisafe optimize --table
thesis_table_1 --region neck_front_larynx``, docs/design.md) and the tool-force stop off, so
the reactions alone protect the hand; then ``reaction.mode: none`` once more with the tool
stop armed. ``--set`` overrides go on top, e.g.
``--set reaction.joint_threshold=[15,15,15,15,4,4,4]``.
Figures, not assertions.
"""

import argparse
import dataclasses

from hrisafe.analysis.link_reactions import compare_reactions, reaction_table
from hrisafe.config import load_scenario

#: The default design's gains (docs/design.md, single-fault table) and the tool stop off.
DEFAULTS = (
    "admittance.stiffness=3955.4",
    "admittance.damping=124.52",
    "safety.stop=false",
)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="link_clamping")
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    args = parser.parse_args(argv)
    cfg = load_scenario(args.scenario, overrides=[*DEFAULTS, *args.overrides])
    rows = compare_reactions(cfg)
    armed = dataclasses.replace(cfg, safety=dataclasses.replace(cfg.safety, stop=True))
    rows += compare_reactions(armed, modes=("none",))
    r = cfg.reaction
    print(
        f"{args.scenario}: {cfg.human.region} ({cfg.human.table}) met by {cfg.human.link}; "
        f"joint thresholds {r.joint_threshold} N m, yield gain {r.yield_gain:g}, tool stop "
        f"threshold {cfg.safety.stop_threshold:g} N (last row only)\n"
    )
    print(reaction_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
