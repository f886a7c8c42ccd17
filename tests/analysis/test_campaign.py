"""Campaigns: the stop's judgement of a log by hand, the per-scenario and overall summary from
hand-made rows, and determinism: the same seed gives the same CSV bytes with 1 and 2 workers
and after resuming an interrupted campaign."""

import json
import math

import numpy as np
import pytest
from scipy.stats import binomtest

from hrisafe.analysis.campaign import (
    CSV_NAME,
    JOURNAL_NAME,
    CampaignScenario,
    judge_log,
    run_campaign,
    run_fails,
    summarize_campaign,
)
from hrisafe.analysis.uncertainty import parse_uncertainty, violation_bound
from hrisafe.config import load_scenario
from hrisafe.errors import UnknownNameError

#: A short clamping run: the face 5 mm ahead of the tool tip, contact from ~0.4 s.
SHORT_CLAMPING = [
    "duration=0.6",
    "trajectory.start_time=0.2",
    "human.position=[0.447, -0.022, 0.431]",
]


def _log(force_y, body_y=None, dt=1e-3):
    n = len(force_y)
    log = {"time": np.arange(n) * dt, "contact_force": np.zeros((n, 3))}
    log["contact_force"][:, 1] = force_y
    if body_y is not None:
        log["body_force"] = np.zeros((n, 3))
        log["body_force"][:, 1] = body_y
    return log


def test_judge_log_by_hand():
    ramp = np.linspace(0.0, 50.0, 51)  # [N], 1 N per ms
    # True force passes 35 N at t = 36 ms; the stop at 40 ms: latency 4 ms, not false, not missed.
    j = judge_log(_log(ramp, ramp), {"stopped": True, "stop_time_s": 0.040}, 35.0)
    assert j["true_crossing_s"] == pytest.approx(0.036)
    assert j["stop_latency_s"] == pytest.approx(0.004)
    assert not j["false_stop"] and not j["missed_stop"]
    # No stop at all: missed.
    j = judge_log(_log(ramp, ramp), {"stopped": False, "stop_time_s": None}, 35.0)
    assert j["missed_stop"] and j["stop_latency_s"] is None
    # A stop with nobody there (no body force before it): false.
    quiet = np.zeros(51)
    j = judge_log(_log(quiet + 2.0, quiet), {"stopped": True, "stop_time_s": 0.01}, 35.0)
    assert j["false_stop"] and not j["missed_stop"]
    j = judge_log(_log(quiet), {"stopped": True, "stop_time_s": 0.01}, 35.0)  # no region at all
    assert j["false_stop"]


def _row(run, scenario, world, sample, peak, limit=35.0, **extra):
    row = {
        "run": run,
        "scenario": scenario,
        "world": world,
        "sample": sample,
        "peak_body_force_N": peak,
        "limit_N": limit,
        "margin_N": None if peak is None else limit - peak,
        "violation": peak is not None and peak > limit,
        "false_stop": False,
        "missed_stop": False,
        "stop_latency_s": 0.005,
        "diverged": False,
        "error": "",
    }
    return row | extra


TINY = {
    "name": "tiny",
    "parameters": {
        "sensing.torque_noise_std": {"distribution": "uniform", "low": 0.0, "high": 0.1},
    },
}


def test_summary_counts_bound_and_verdict():
    base = load_scenario("clamping")
    u = parse_uncertainty(TINY, base)
    n = 459  # the fewest clean worlds that bound P(violation) <= 0.01 at 0.99 (ln 0.01 / ln 0.99)
    rows = [_row(0, "clamping", "nominal", None, 30.0)]
    rows += [_row(1 + i, "clamping", f"sample_{i}", i, 30.0 + 0.1 * (i < 10) * i) for i in range(n)]
    s = summarize_campaign(rows, samples=n, confidence=0.99, uncertainty=u, seed=0)
    c = s["scenarios"]["clamping"]
    assert (c["runs"], c["violations"], c["worst_sample"]) == (n + 1, 0, "sample_9")
    assert c["worst_peak_body_force_N"] == pytest.approx(30.9)
    assert c["margin_N"]["min"] == pytest.approx(35.0 - 30.9)
    assert s["violation_probability_bound"] == pytest.approx(1 - 0.01 ** (1 / n))
    assert s["verdict"] == "PASS" and s["target_samples"] == n  # 0.00998 <= 0.01
    # One world fewer: short of the target, so INCONCLUSIVE, never PASS; the verdict names it.
    short = summarize_campaign(rows[:-1], samples=n - 1, confidence=0.99, uncertainty=u, seed=0)
    assert short["verdict"] == "INCONCLUSIVE" and short["target_samples"] == n
    assert short["assessment"]["passed"] is False and short["assessment"]["inconclusive"]
    assert "epsilon 0.01" in short["assessment"]["reason"]
    # Ten clean worlds meet a target of their own (0.369 <= 0.5), or the same worlds a bound at
    # a lower confidence: both weaker than 0.01 at 0.99, so INCONCLUSIVE too.
    weak = summarize_campaign(rows[:11], samples=10, confidence=0.99, uncertainty=u, seed=0,
                              epsilon=0.5)  # fmt: skip
    assert weak["violation_probability_bound"] <= 0.5 and weak["verdict"] == "INCONCLUSIVE"
    assert "weaker than the least a PASS needs" in weak["assessment"]["reason"]
    low = summarize_campaign(rows, samples=n, confidence=0.9, uncertainty=u, seed=0)
    assert low["violation_probability_bound"] <= 0.01 and low["verdict"] == "INCONCLUSIVE"
    # Two sampled worlds violate: the binomial bound, and FAIL.
    rows[3]["peak_body_force_N"], rows[3]["violation"] = 36.0, True
    rows[5]["peak_body_force_N"], rows[5]["violation"] = 35.5, True
    s = summarize_campaign(rows, samples=n, confidence=0.99, uncertainty=u, seed=0)
    assert s["violating_samples"] == 2 and s["verdict"] == "FAIL"
    assert s["violation_probability_bound"] == pytest.approx(violation_bound(n, 2, 0.01))
    exact = binomtest(2, n).proportion_ci(confidence_level=0.99, method="exact")
    assert s["violation_interval"] == pytest.approx([exact.low, exact.high], rel=1e-9)
    # A corner's violation fails the campaign even with every sample clean; so do a design
    # that fails its own checks (its certificate), a missed stop, a false stop, a run failing
    # its run checks, and a campaign cut short. Each part's check is the one that fails.
    clean = [r | {"violation": False, "peak_body_force_N": 30.0} for r in rows]
    kw = dict(samples=n, confidence=0.99, uncertainty=u, seed=0)
    assert summarize_campaign(clean, **kw)["verdict"] == "PASS"
    failing_design = {"certificates": {"passivity": {"holds": False, "margin": -1.0}}}
    cases = [
        ([clean[0] | {"violation": True, "peak_body_force_N": 40.0}, *clean[1:]], {}, "corners"),
        (clean, {"design": failing_design}, "certificate passivity holds"),
        ([clean[0] | {"missed_stop": True}, *clean[1:]], {}, "no missed stop"),
        ([*clean[:4], clean[4] | {"false_stop": True}, *clean[5:]], {}, "no false stop"),
        ([clean[0] | {"failed_checks": "run clamping: x"}, *clean[1:]], {}, "its own checks"),
        (clean, {"samples": n + 1}, f"every planned sampled world ran ({n} of {n + 1})"),
    ]
    for case, extra, phrase in cases:
        s = summarize_campaign(case, **(kw | extra))
        assert s["verdict"] == "FAIL" and s["assessment"]["passed"] is False
        failed = [c["what"] for c in s["assessment"]["checks"] if c["passed"] is False]
        assert len(failed) == 1 and phrase in failed[0], (phrase, failed)
        assert s["violation_probability_bound"] < 1.0
    # A sampled world failing a run check counts against the bound like a violation.
    s = summarize_campaign([*clean[:2], clean[2] | {"failed_checks": "x"}, *clean[3:]], **kw)
    assert s["violating_samples"] == 1
    assert s["violation_probability_bound"] == pytest.approx(violation_bound(n, 1, 0.01))
    # The verdict is assess's over the same facts: the same checks, the same answer.
    from hrisafe.analysis.assessment import assess

    again = assess(failing_design, campaign=s)
    failed = [c.what for c in again.failures]
    assert again.verdict == "FAIL" and len(failed) == 3  # the certificate, the sample, the run
    assert "certificate" in failed[0] and "(1 count against" in failed[1] and "x" in failed[2]


def test_same_seed_same_csv_with_1_and_2_workers_after_resume_and_on_dask(tmp_path):
    cfg = load_scenario("clamping", overrides=SHORT_CLAMPING)
    scenario = CampaignScenario("clamping", cfg, 35.0)
    u = parse_uncertainty(TINY, cfg)
    kwargs = dict(samples=2, seed=4, progress=False, worst_run_folder=False)
    one = run_campaign([scenario], u, out_dir=tmp_path / "one", workers=1, **kwargs)
    assert one.ran == 4  # nominal, the noise corner, two samples
    text = (tmp_path / "one" / CSV_NAME).read_bytes()
    noise = [r["sensing.torque_noise_std"] for r in one.rows]  # one number for every joint
    noise = [json.loads(v) if isinstance(v, str) else v for v in noise]
    assert noise[:2] == [[0.0] * 7, [0.1] * 7] and len({tuple(v) for v in noise}) == 4
    assert all(r["peak_body_force_N"] > 1.0 for r in one.rows)  # the contact happened
    # Interrupted after two runs (and a torn third line): resume on two workers.
    (tmp_path / "two").mkdir()
    lines = (tmp_path / "one" / JOURNAL_NAME).read_text().splitlines()
    (tmp_path / "two" / JOURNAL_NAME).write_text("\n".join(lines[:2]) + "\n" + lines[2][:20])
    two = run_campaign([scenario], u, out_dir=tmp_path / "two", workers=2, resume=True, **kwargs)
    assert (two.ran, two.reused) == (2, 2)
    assert (tmp_path / "two" / CSV_NAME).read_bytes() == text
    summary = json.loads((tmp_path / "two" / "campaign.json").read_text())
    assert summary["samples"] == 2 and summary["runs"] == 4
    assert math.isclose(summary["confidence"], 0.99)
    # On a Dask cluster (two worker processes of a LocalCluster, reached by its address as
    # `--scheduler ADDRESS` reaches a remote one): the same rows, byte for byte.
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        dask = run_campaign(
            [scenario], u, out_dir=tmp_path / "dask", scheduler=cluster.scheduler_address, **kwargs
        )
    assert dask.ran == 4 and (tmp_path / "dask" / CSV_NAME).read_bytes() == text


def test_run_fails_by_hand():
    assert run_fails({"peak_body_force_N": 36.0}, 35.0)
    assert not run_fails({"peak_body_force_N": 35.0}, 35.0)  # at the limit: within
    assert not run_fails({"peak_body_force_N": 90.0}, None)  # no limit, nothing to break
    assert run_fails({"peak_body_force_N": 1.0, "diverged": True}, 35.0)
    assert run_fails({"peak_body_force_N": 1.0, "failed_checks": "run x: no missed stop"}, 35.0)


def test_run_folders_on_request_and_the_worst_per_scenario(tmp_path):
    cfg = load_scenario("clamping", overrides=SHORT_CLAMPING)
    scenario = CampaignScenario("clamping", cfg, 35.0)
    u = parse_uncertainty(TINY, cfg)
    with pytest.raises(UnknownNameError, match="write_runs"):
        run_campaign([scenario], u, samples=1, out_dir=tmp_path / "bad", write_runs="some")
    out = tmp_path / "all"
    result = run_campaign(
        [scenario], u, samples=1, out_dir=out, workers=0, progress=False, write_runs="all"
    )
    s = result.summary
    assert [f["run"] for f in s["run_folders"]] == [r["run"] for r in result.rows]
    for entry in s["run_folders"]:
        written = json.loads((out / entry["folder"] / "summary.json").read_text())
        row = result.rows[entry["run"]]
        assert written["peak_body_force_N"] == row["peak_body_force_N"]
        assert written["sim_time_s"] == row["sim_time_s"] <= cfg.duration
    worst = max(result.rows, key=lambda r: r["peak_body_force_N"])
    entry = s["worst_runs"]["clamping"]
    assert entry["run"] == worst["run"] and entry["folder"] == "worst_runs/clamping"
    shown = json.loads((out / "worst_runs" / "clamping" / "summary.json").read_text())
    assert shown["peak_body_force_N"] == worst["peak_body_force_N"]


def test_a_large_campaign_says_how_far_its_planning_has_got(capsys, monkeypatch):
    """Planning draws every world and checks its config before the first run (milliseconds a
    run; 300,000 runs were minutes of silence): from PLAN_BAR sampled runs (here 100) a bar
    shows it, in at most about a hundred lines of a log; a smaller campaign plans without one."""
    from hrisafe.analysis import campaign

    monkeypatch.setattr(campaign, "PLAN_BAR", 100)
    cfg = load_scenario("clamping", overrides=SHORT_CLAMPING)
    u = parse_uncertainty(TINY, cfg)
    scenario = CampaignScenario("clamping", cfg, 35.0)
    runs = campaign.plan_campaign([scenario], u, 100, 0, progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert len(runs) == 1 + 1 + 100  # nominal, the noise corner, the samples
    assert lines and all(ln.startswith("planning [") for ln in lines) and len(lines) <= 101
    assert lines[-1].split("] ")[1].startswith("100/100 sampled runs")
    campaign.plan_campaign([scenario], u, 99, 0, progress=True)
    assert capsys.readouterr().err == ""


def test_a_sampled_world_counts_once_every_scenario_has_run_it():
    """459 sampled worlds in clamping but 2 in collision are 2 worlds of evidence, not 459: the
    bound is the collision's (and a NaN peak counts against the design)."""
    u = parse_uncertainty(TINY, load_scenario("clamping"))
    rows = [_row(0, "clamping", "nominal", None, 30.0), _row(1, "collision", "nominal", None, 3.0)]
    rows += [_row(2 + i, "clamping", f"sample_{i}", i, 30.0) for i in range(459)]
    rows += [_row(500 + i, "collision", f"sample_{i}", i, 3.0) for i in range(2)]
    s = summarize_campaign(rows, samples=459, confidence=0.99, uncertainty=u, seed=0)
    assert s["samples"] == 2 and s["verdict"] != "PASS"
    assert s["violation_probability_bound"] == pytest.approx(violation_bound(2, 0, 0.01))
    rows[-1] = rows[-1] | {"peak_body_force_N": float("nan")}
    s = summarize_campaign(rows, samples=459, confidence=0.99, uncertainty=u, seed=0)
    assert s["violating_samples"] == 1 and s["verdict"] == "FAIL"
