"""Run a set of design requests end to end and print one table: each request's gains, threshold,
prediction, Drake confirmation (nominal world) and its realistic campaign (worst case).

    .venv/bin/python benchmarks/design_requests.py [--samples N] [--workers W] [--out DIR]
        [--only I ...]

For every request ``hrisafe optimize`` either refuses it (exit 2, its one-line reason) or writes
a design, which ``hrisafe verify DIR --samples N --workers W`` then runs over the built-in
``gen3_realistic`` set (every corner plus N sampled worlds). A request passes when optimize
refuses it with a reason or its design passes its own campaign. CPU-heavy (a campaign is ~50
Drake runs): keep N small.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

THESIS = ["--table", "thesis_table_1", "--region", "neck_front_larynx"]
#: (label, optimize arguments): the issue's requests and more (both tables, 10-140 N,
#: 0.01-0.25 m/s, both laws).
REQUESTS = [
    ("thesis neck 35 N 0.03", THESIS),
    ("thesis neck 25 N 0.05", [*THESIS, "--force-limit", "25", "--speed", "0.05"]),
    ("thesis neck 20 N 0.01", [*THESIS, "--force-limit", "20", "--speed", "0.01"]),
    ("thesis neck 4 N", [*THESIS, "--force-limit", "4"]),
    ("ISO chest 140 N", ["--region", "chest", "--force-limit", "140"]),
    ("ISO back 100 N", ["--region", "back_shoulders", "--force-limit", "100"]),
    (
        "ISO hand 60 N 0.1 tracking",
        ["--region", "hand_fingers", "--force-limit", "60", "--speed", "0.1", "--law", "tracking"],
    ),
    (
        "thesis hand 100 N 0.1",
        ["--table", "thesis_table_1", "--region", "hand_finger", "--force-limit", "100"]
        + ["--speed", "0.1"],
    ),
    ("ISO abdomen 0.25 tracking", ["--region", "abdomen", "--speed", "0.25", "--law", "tracking"]),
    ("ISO face", ["--region", "face"]),
]


def _hrisafe(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "hrisafe", *argv], capture_output=True, text=True, check=False
    )


def _num(value, digits: int = 2, scale: float = 1.0) -> str:
    return "-" if value is None else f"{scale * value:.{digits}f}"


def run_request(label: str, argv: list[str], folder: Path, samples: int, workers: int) -> dict:
    """Optimize (and, for a design, its campaign); the table row."""
    design_dir = folder / "design"
    opt = _hrisafe("optimize", *argv, "--out", str(design_dir))
    row = {"request": label, "optimize_exit": opt.returncode}
    if opt.returncode == 2:
        row["reason"] = opt.stderr.strip().splitlines()[-1] if opt.stderr.strip() else "?"
        row["passes"] = row["reason"] != "?"  # refused with a reason
        return row
    record = json.loads((design_dir / "design.json").read_text())
    confirmed = record.get("confirmed") or {}
    runs = confirmed.get("runs") or {}
    row.update(
        K=record["gains"]["stiffness"][1],
        B=record["gains"]["damping"][1],
        threshold=record.get("stop_threshold_N"),
        predicted_error=record["predicted"]["steady_error_m"],
        predicted_clamp=record["predicted"]["peak_force_clamping_N"],
        predicted_coll=record["predicted"]["peak_force_collision_N"],
        confirmed_error=confirmed.get("steady_error_m"),
        confirmed_clamp=(runs.get("clamping") or {}).get("peak_body_force_N"),
        confirmed_coll=(runs.get("collision") or {}).get("peak_body_force_N"),
        verdict=record["assessment"]["verdict"],
    )
    if opt.returncode != 0:
        row["reason"] = record["assessment"]["reason"]
        row["passes"] = False
        return row
    camp = _hrisafe(
        "verify", str(design_dir), "--samples", str(samples), "--workers", str(workers),
        "--out", str(folder / "campaign"), "--json",
    )  # fmt: skip
    summary = json.loads(camp.stdout) if camp.stdout.strip() else {}
    scenarios = summary.get("scenarios", {})
    row.update(
        worst_clamp=(scenarios.get("clamping") or {}).get("worst_peak_body_force_N"),
        worst_coll=(scenarios.get("collision") or {}).get("worst_peak_body_force_N"),
        false_stops=sum(s.get("false_stops", 0) for s in scenarios.values()),
        campaign=summary.get("verdict", f"exit {camp.returncode}"),
        campaign_runs=summary.get("runs"),
    )
    row["passes"] = row["campaign"] == "PASS"
    return row


def table(rows: list[dict]) -> str:
    head = (
        "| request | exit | K [N/m] | B [N s/m] | T [N] | predicted err [mm] / clamp / coll [N] "
        "| confirmed nominal err [mm] / clamp / coll [N] | campaign worst clamp / coll [N] "
        "| campaign | pass |"
    )
    out = [head, "|" + " --- |" * 10]
    for r in rows:
        if "K" not in r:
            out.append(
                f"| {r['request']} | {r['optimize_exit']} | - | - | - | - | - | - | "
                f"refused: {r['reason']} | yes |"
            )
            continue
        out.append(
            f"| {r['request']} | {r['optimize_exit']} | {_num(r['K'], 1)} | {_num(r['B'])} | "
            f"{_num(r['threshold'])} | {_num(r['predicted_error'], 3, 1e3)} / "
            f"{_num(r['predicted_clamp'])} / {_num(r['predicted_coll'])} | "
            f"{_num(r.get('confirmed_error'), 3, 1e3)} / {_num(r.get('confirmed_clamp'))} / "
            f"{_num(r.get('confirmed_coll'))} | {_num(r.get('worst_clamp'))} / "
            f"{_num(r.get('worst_coll'))} | {r.get('campaign', r.get('reason', '-'))} "
            f"({r.get('campaign_runs', '-')} runs, {r.get('false_stops', '-')} false stops) | "
            f"{'yes' if r['passes'] else 'NO'} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=2, help="sampled worlds per campaign")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, help="keep the folders here (default: a temp dir)")
    parser.add_argument("--only", type=int, nargs="+", help="request indices (0-based)")
    args = parser.parse_args(argv)
    chosen = [REQUESTS[i] for i in args.only] if args.only else REQUESTS
    with tempfile.TemporaryDirectory() as tmp:
        root = args.out or Path(tmp)
        rows = []
        for i, (label, request) in enumerate(chosen):
            row = run_request(label, request, root / f"{i:02d}", args.samples, args.workers)
            rows.append(row)
            print(f"[{i + 1}/{len(chosen)}] {label}: {json.dumps(row)}", file=sys.stderr)
        print(table(rows))
    return 0 if all(r["passes"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
