"""``hrisafe demo [--out DIR] [--overwrite]``: the main job on the default scenario, with a report.

The thesis question (section 6.2): which admittance gains move the Gen3's tool 0.254 m at 3 cm/s
(``move_to_position``) with the smallest position error while a person pressed against the
path (``neck_front_larynx`` of the thesis's Table 1) never feels more than 35 N? The demo

1. designs and confirms the gains with ``hrisafe optimize --table thesis_table_1 --region
   neck_front_larynx``, writing the optimiser's design folder under ``DIR``;
2. runs a small Monte Carlo campaign of the design, ``hrisafe verify DIR --samples
   DEMO_SAMPLES --out DIR/campaign`` (the ``gen3_realistic`` corners and a few sampled worlds);
3. writes ``DIR/report.pdf`` from those files (:mod:`hrisafe.reports.report`).

A few sampled worlds bound P(violation) far above the campaign's target (epsilon 0.01 at
confidence 0.99 needs 459 worlds without a violation), so the demo's verdict is INCONCLUSIVE
when nothing fails: never PASS on evidence short of its target. ``hrisafe verify DIR`` then runs
the full campaign.

It prints what it did and where. The folder is a new ``runs/demo/thesis_question-<UTC time>``
unless ``--out`` names one (the policy of :mod:`hrisafe.io`).

Exit codes: 0 the verdict is PASS; 1 it is FAIL (a confirmed peak above its limit, a diverged
run, or a campaign that found a violation; everything is still written and the report says
why); 3 INCONCLUSIVE (nothing failed, the campaign is short of its target); 2 bad input
(nothing written).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from hrisafe.commands import add_out_arguments, say_verdict, worst_exit
from hrisafe.commands.optimize import THESIS_REGION, THESIS_TABLE

NAME = "demo"
HELP = "the main job on the default scenario, with a report"

#: The thesis's question (section 6.2), asked of ``hrisafe optimize``: Table 1 row 1.4, 35 N.
THESIS_QUESTION = ("--table", THESIS_TABLE, "--region", THESIS_REGION)
#: Sampled worlds of the demo's campaign (besides every corner): a small campaign that shows
#: the page and its bound in reasonable time; a sign-off campaign takes hundreds.
DEMO_SAMPLES = 4
#: The demo's campaign folder inside the design folder (``hrisafe report`` finds it there).
CAMPAIGN_FOLDER = "campaign"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out_arguments(parser, "a new runs/demo/thesis_question-<UTC time>")


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _optimize(out: Path, overwrite: bool) -> int:
    """``hrisafe optimize --out DIR`` on the thesis's question; what it prints goes to stderr."""
    from hrisafe.commands import optimize

    parser = argparse.ArgumentParser(prog="hrisafe optimize")
    optimize.add_arguments(parser)
    flags = ["--out", str(out), *THESIS_QUESTION] + (["--overwrite"] if overwrite else [])
    args = parser.parse_args(flags)
    with contextlib.redirect_stdout(sys.stderr):
        return int(optimize.run(args) or 0)


def campaign(design_dir: Path, samples: int = DEMO_SAMPLES, extra: tuple = ()) -> int:
    """``hrisafe verify DESIGN_DIR --samples N --out DESIGN_DIR/campaign``; what it prints goes
    to stderr. Returns its exit code."""
    from hrisafe.commands import verify

    parser = argparse.ArgumentParser(prog="hrisafe verify")
    verify.add_arguments(parser)
    out = design_dir / CAMPAIGN_FOLDER
    args = parser.parse_args([str(design_dir), "--samples", str(samples), "--out", str(out),
                              *extra])  # fmt: skip
    with contextlib.redirect_stdout(sys.stderr):
        return int(verify.run(args) or 0)


def run(args: argparse.Namespace) -> int:
    from hrisafe.analysis.assessment import Assessment
    from hrisafe.formatting import fmt
    from hrisafe.io import resolve_out_dir
    from hrisafe.optimization.design.design_io import load_design
    from hrisafe.reports.campaign_page import load_campaign
    from hrisafe.reports.inputs import load_run
    from hrisafe.reports.report import build_report

    out = resolve_out_dir(
        args.out, command="demo", name="thesis_question", overwrite=args.overwrite
    )
    _say(f"optimize: hrisafe optimize --out {out} {' '.join(THESIS_QUESTION)}")
    rc = _optimize(out, args.overwrite)
    if rc not in (0, 1):  # 1: the verdict is FAIL; everything is still written
        return rc
    design = load_design(out)
    runs = [load_run(p, what=f"run {p.name!r}") for p in design.run_dirs]
    found = None
    if runs:  # a design that failed its own checks was not confirmed: nothing to vary
        _say(f"campaign: hrisafe verify {out} --samples {DEMO_SAMPLES} --out "
             f"{out / CAMPAIGN_FOLDER}")  # fmt: skip
        rc = worst_exit(rc, campaign(out))
        found = load_campaign(out / CAMPAIGN_FOLDER)
    d = design.design
    g = d["gains"]
    print(
        f"designed: M {fmt(g['mass'][1], 'kg')}, B {fmt(g['damping'][1], 'N s/m')}, "
        f"K {fmt(g['stiffness'][1], 'N/m')} for {fmt(d.get('force_limit_N'), 'N')} at "
        f"{fmt(d.get('speed_m_s'), 'm/s')}"
    )
    print(
        f"confirmed in {len(runs)} Drake runs ({', '.join(r.name for r in runs)}): peak body "
        f"force {fmt((d['confirmed'] or {}).get('peak_contact_force_N'), 'N')}, within the limit: "
        f"{fmt(d.get('within_limit'))}; files in {out}"
    )
    if found is not None:
        c = found.summary
        print(
            f"campaign of {c['runs']} runs ({c['corners']} fixed worlds, {c['samples']} sampled):"
            f" P(violation) <= {fmt(c['violation_probability_bound'])} with confidence "
            f"{fmt(c['confidence'])}; verdict {c['verdict']}"
        )
    _say("report: building the PDF")
    pdf = out / "report.pdf"
    result = build_report(pdf, design, runs, campaign=found, command=f"hrisafe demo --out {out}")
    print(f"wrote {result.path} ({result.pages} pages); verdict {result.verdict}")
    return worst_exit(
        rc, say_verdict("demo", Assessment(result.passed, result.checks), result.path)
    )
