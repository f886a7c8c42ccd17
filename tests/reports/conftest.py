"""Fixtures of the report tests: a design folder in the layout of ``hrisafe optimize --out``.

Until ``hrisafe optimize`` lands, the folder is built here the way the shared layout describes
it (design.yaml, design.json, pareto.csv, runs/<scenario>/) from what exists:
``gain_design.design_gains`` (the thesis question's defaults: 35 N, 3 cm/s, neck_front_larynx of
thesis_table_1), ``certificates.certify_design``, ``gain_design.pareto_front`` (three limits) and
short ``run_scenario`` runs with the design's config (0.8 and 2.0 s simulated; the clamping
region is moved close to the start so that the contact and the stop happen within the run).
"""

from __future__ import annotations

import csv
import dataclasses as dc
import hashlib
import io
from importlib import metadata

import numpy as np
import pytest

#: Short verification runs: (scenario, overrides). The region's face sits 2.2 cm ahead of the
#: flange (5 mm ahead of the tool tip), so the contact starts near 0.4 s, the stop trips near
#: 1.4 s and the held force stays flat long enough (> 0.5 s) to count as quasi-static.
#: As in hrisafe optimize's verification, a constant 2 N push on the tool stands for a payload:
#: against the motion (+y) in move_to_position, into the body (-y) in clamping.
SHORT_RUNS = (
    (
        "move_to_position",
        ["duration=0.8", "push.profile=constant", "push.force=[0, 2, 0]", "push.start=0"],
    ),
    (
        "clamping",
        [
            "duration=2.0",
            "trajectory.start_time=0.2",
            "human.position=[0.447, -0.022, 0.431]",
            "push.profile=constant",
            "push.force=[0, -2, 0]",
            "push.start=0",
        ],
    ),
)
PARETO_LIMITS = (30.0, 35.0, 50.0)  # [N]


def versions() -> dict:
    out = {"hrisafe": __import__("hrisafe").__version__}
    for name in ("drake", "casadi", "cvxpy", "clarabel", "numpy"):
        out[name] = metadata.version(name)
    return out


def make_design_folder(root, runs=SHORT_RUNS, pareto_limits=PARETO_LIMITS):
    """Write a design folder under ``root`` (see the module docstring); return its path."""
    from pydrake.common.yaml import yaml_dump

    from hrisafe.config import load_scenario
    from hrisafe.diagrams.simulate import run_scenario
    from hrisafe.io import write_json, write_text
    from hrisafe.optimization.certificates import certify_design
    from hrisafe.optimization.gain_design import DesignSpec, design_gains, pareto_front

    out = root / "design"
    d = design_gains(DesignSpec(force_limit=35.0, speed=0.03))
    certs = certify_design(d)
    config = d.to_config_dict()
    yaml_text = yaml_dump(config)
    write_text(out / "design.yaml", yaml_text)
    summaries = {}
    for name, overrides in runs:
        cfg = load_scenario(name, config_file=out / "design.yaml", overrides=overrides)
        result = run_scenario(cfg, out_dir=out / "runs" / name)
        log = result.log
        body = np.linalg.norm(log["contact_force"] - log["push_force"], axis=1)  # [N]
        limit = 35.0 if cfg.human.mode != "none" else None  # [N]
        summaries[name] = {
            **result.summary,
            # The verification's own keys (hrisafe.optimization.verify.analyse_run).
            "peak_body_force_N": float(body.max()),
            "limit_N": limit,
            "within_design_limit": None if limit is None else bool(body.max() <= limit),
        }
    rows = [dc.astuple(p) for p in pareto_front(DesignSpec(speed=0.03), limits=pareto_limits)]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["force_limit_N", "steady_error_m", "peak_force_N", "B_N_s_per_m", "K_N_per_m"])
    writer.writerows(rows)
    write_text(out / "pareto.csv", buf.getvalue())
    peak = max(s["peak_body_force_N"] for s in summaries.values())
    first = next(iter(summaries.values()))
    design = {
        "gains": {"mass": d.mass, "damping": d.damping, "stiffness": d.stiffness},
        "predicted": {
            "steady_error_m": d.steady_error,
            "peak_contact_force_N": d.peak_force_clamping,
            "settling_time_s": d.settling_time,
        },
        "verified": {
            "steady_error_m": first["final_position_error_m"],
            "peak_contact_force_N": peak,
            "settling_time_s": first["settling_time_s"],
            "runs": summaries,
        },
        "force_limit_N": 35.0,
        "within_limit": peak <= 35.0,
        "certificates": {
            n: {"holds": c.holds, "margin": c.margin, "detail": c.detail} for n, c in certs.items()
        },
        "solve_time_s": sum(d.solve_times),
        "verify_time_s": sum(s["wall_time_s"] for s in summaries.values()),
        "iterations": d.iterations,
        "region": d.region,
        "table": d.table,
        "law": d.law,
        "speed_m_s": d.speed,
        "redesigns": 0,
        "versions": versions(),
        "config_hash": hashlib.sha256(yaml_text.encode()).hexdigest(),
    }
    write_json(out / "design.json", design)
    return out


@pytest.fixture(scope="session")
def design_dir(tmp_path_factory):
    """A design folder with two short verification runs (module docstring)."""
    return make_design_folder(tmp_path_factory.mktemp("report"))
