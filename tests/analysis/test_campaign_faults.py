"""The single-fault table of a campaign: time to the safe state and the layer that held, by hand;
the table and its check from hand-made rows (the worlds' figures leave the fault rows out, a
fault that breaks the limit fails the verdict unless the design accepts one layer); and one short
campaign that runs a tiny fault list, a fault that changes nothing sharing the nominal run."""

import numpy as np
import pytest

from hrisafe.analysis.campaign import (
    CampaignScenario,
    force_cap_acted,
    layer_held,
    run_campaign,
    summarize_campaign,
    time_to_safe_state,
)
from hrisafe.analysis.single_faults import parse_fault_list
from hrisafe.analysis.uncertainty import parse_uncertainty
from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import FREED_FRACTION, run_scenario

TINY = {
    "name": "tiny",
    "parameters": {"sensing.torque_noise_std": {"distribution": "uniform", "low": 0, "high": 0}},
}
FAULTS = {
    "name": "tiny_faults",
    "faults": [
        {
            "name": "stop_disabled",
            "description": "the stop never acts",
            "set": {"safety.stop": False},
            "disables": ["stop"],
        },
        {
            "name": "estimate_zero",
            "description": "the estimate reads zero",
            "set": {"faults.estimate": "zero"},
            "disables": ["compliance", "stop"],
        },
        {
            "name": "nothing",
            "description": "a factor of one: the nominal run itself",
            "scale": {"admittance.mass": 1.0},
            "disables": [],
        },
    ],
}


def _log(body_y, dt=1e-3):
    n = len(body_y)
    body = np.zeros((n, 3))
    body[:, 1] = body_y
    return {"time": np.arange(n) * dt, "body_force": body, "contact_force": body}


def test_time_to_safe_state_by_hand():
    limit = 35.0
    low = FREED_FRACTION * limit  # 3.5 N
    # Touched at 2 ms, at 10 % of the limit or more from 3 ms to 5 ms, under it from 6 ms to
    # the end: at risk 3 ms.
    force = [0.0, 0.0, 1.0, 20.0, 30.0, 10.0, 2.0, 1.0, 0.5, 0.0]
    assert force[2] < low <= force[3] and force[6] < low <= force[5]
    assert time_to_safe_state(_log(force), limit, None) == pytest.approx(0.003)
    # The stop at 4 ms is the safe state, whatever the force does after it: 1 ms.
    assert time_to_safe_state(_log(force), limit, 0.004) == pytest.approx(0.001)
    # A stop before the risk: 0; a touch that never reaches 10 %: 0; still above 10 % at the
    # end: never (None); nobody touched: None.
    assert time_to_safe_state(_log(force), limit, 0.001) == 0.0
    assert time_to_safe_state(_log([0.0, 1.0, 2.0, 0.0]), limit, None) == 0.0
    assert time_to_safe_state(_log([0.0, 5.0, 20.0, 30.0]), limit, None) is None
    assert time_to_safe_state(_log([0.0] * 5), limit, None) is None


def _row(run, fault, peak, *, limit=35.0, sample=None, world=None, **extra):
    row = {
        "run": run,
        "scenario": "clamping",
        "world": world or (f"fault {fault}" if fault else "nominal"),
        "fault": fault,
        "sample": sample,
        "peak_body_force_N": peak,
        "limit_N": limit,
        "margin_N": limit - peak,
        "violation": peak > limit,
        "stopped": False,
        "stop_time_s": None,
        "false_stop": False,
        "missed_stop": False,
        "stop_latency_s": None,
        "diverged": False,
        "error": "",
        "time_to_safe_state_s": None,
        "force_cap_acted": None,
    }
    return row | extra


def test_layer_held():
    assert layer_held(_row(0, "x", 40.0, stopped=True)) == "none"  # the limit broke
    assert layer_held(_row(0, "x", 20.0, diverged=True)) == "none"
    assert layer_held(_row(0, "x", 20.0, stopped=True, force_cap_acted=True)) == "stop"
    assert layer_held(_row(0, "x", 20.0, force_cap_acted=True)) == "force_cap"
    assert layer_held(_row(0, "x", 20.0)) == "compliance"
    # Within the limit, but the arm ends oscillating: no layer held it.
    assert layer_held(_row(0, "x", 20.0, stopped=True, sustained_oscillation=True)) == "none"


def test_the_fault_table_and_its_check():
    base = load_scenario("clamping")
    u = parse_uncertainty(TINY, base)
    faults = parse_fault_list(FAULTS, base)
    rows = [
        _row(0, "", 30.0, stopped=True, stop_time_s=1.0),
        _row(4, "", 31.0, stopped=True, stop_time_s=1.0, sample=0, world="sample_0"),
        _row(1, "stop_disabled", 50.0),
        _row(2, "estimate_zero", 20.0, diverged=True),
        _row(3, "nothing", 30.0, stopped=True, stop_time_s=1.0, time_to_safe_state_s=0.2),
    ]
    # One sampled world meets the target epsilon 0.995 (1 - 0.01 = 0.99 at confidence 0.99),
    # a target weaker than a PASS needs: nothing but a failure decides these verdicts.
    kw = dict(samples=1, confidence=0.99, epsilon=0.995, uncertainty=u, seed=0, faults=faults)
    s = summarize_campaign(rows, **kw)
    # The worlds' figures are the worlds' alone.
    assert s["runs"] == 2 and s["scenarios"]["clamping"]["runs"] == 2
    assert s["scenarios"]["clamping"]["worst_peak_body_force_N"] == 31.0
    assert s["corner_violations"] == []
    table = s["single_faults"]
    assert (table["fault_list"], table["runs"], table["failing"]) == ("tiny_faults", 3, 2)
    by_fault = {r["fault"]: r for r in table["rows"]}
    assert by_fault["stop_disabled"]["verdict"] == "FAIL"
    assert by_fault["stop_disabled"]["disables"] == ["stop"]
    assert by_fault["estimate_zero"]["verdict"] == "FAIL"  # diverged
    nothing = by_fault["nothing"]
    assert (nothing["verdict"], nothing["layer_held"], nothing["time_to_safe_state_s"]) == (
        "PASS",
        "stop",
        0.2,
    )
    failed = [c for c in s["assessment"]["checks"] if c["passed"] is False]
    assert s["verdict"] == "FAIL" and len(failed) == 1
    assert "single fault of tiny_faults" in failed[0]["what"]
    assert "stop_disabled in clamping 50" in failed[0]["what"]
    # Every fault holding: the check passes (the verdict is INCONCLUSIVE, one sampled world
    # short of the evidence a PASS needs); a design that accepts one layer: reported, not deciding.
    clean = [r | {"violation": False, "peak_body_force_N": 30.0, "diverged": False} for r in rows]
    held = summarize_campaign(clean, **kw)
    check = next(c for c in held["assessment"]["checks"] if "single fault" in c["what"])
    assert check["passed"] is True and held["verdict"] == "INCONCLUSIVE"
    one_layer = summarize_campaign(rows, **kw, design={"single_layer": True})
    check = next(c for c in one_layer["assessment"]["checks"] if "single fault" in c["what"])
    assert check["passed"] is None and "--single-layer" in check["what"]
    assert one_layer["single_faults"]["single_layer"] is True
    # A fault run within the limit that ends in a sustained oscillation fails, and says so.
    shaking = [*clean[:4], clean[4] | {"sustained_oscillation": True}]
    s = summarize_campaign(shaking, **kw)
    row = next(r for r in s["single_faults"]["rows"] if r["fault"] == "nothing")
    assert (row["verdict"], row["layer_held"], row["sustained_oscillation"]) == (
        "FAIL", "none", True
    )  # fmt: skip
    assert s["verdict"] == "FAIL"
    failed = [c for c in s["assessment"]["checks"] if c["passed"] is False]
    assert "nothing in clamping ends in a sustained oscillation" in failed[0]["what"]
    # Without a fault list: no table, no check.
    bare = summarize_campaign(rows[:2], **(kw | {"faults": None}))
    assert "single_faults" not in bare
    assert not any("single fault" in c["what"] for c in bare["assessment"]["checks"])


def test_a_campaign_runs_the_fault_list(tmp_path):
    """A 1 s clamping of the thesis's soft admittance (the face 5 mm ahead, contact from
    ~0.55 s) with a 3 N stop and a 5 N limit: the stop trips intact; with the stop disabled the
    admittance's compliance alone holds the limit; with a zero estimate the admittance does not
    yield and the arm presses past it. The factor-one fault is the nominal run: run once."""
    overrides = [
        "duration=1.0",
        "trajectory.start_time=0.2",
        "human.position=[0.447, -0.022, 0.431]",
        "safety.stop_threshold=3.0",
    ]
    cfg = load_scenario("clamping", overrides=overrides)
    scenario = CampaignScenario("clamping", cfg, 5.0)
    u = parse_uncertainty(TINY, cfg)
    faults = parse_fault_list(FAULTS, cfg)
    result = run_campaign(
        [scenario],
        u,
        samples=1,
        epsilon=0.995,
        out_dir=tmp_path,
        workers=1,
        progress=False,
        worst_run_folder=False,
        faults=faults,
    )
    faults_run = ["stop_disabled", "estimate_zero", "nothing"]
    assert [r["fault"] for r in result.rows] == ["", "", *faults_run]  # nominal, 1 sample
    journal = (tmp_path / "runs.jsonl").read_text().splitlines()
    assert len(journal) == 4  # "nothing" shares the nominal run's config: simulated once
    table = {r["fault"]: r for r in result.summary["single_faults"]["rows"]}
    nominal = result.rows[0]
    assert nominal["stopped"] and nominal["peak_body_force_N"] < 5.0
    assert table["nothing"]["peak_body_force_N"] == nominal["peak_body_force_N"]
    assert table["nothing"]["layer_held"] == "stop"
    off = table["stop_disabled"]  # the latch still logs a trip; the stop did not act
    assert (off["stopped"], off["layer_held"], off["verdict"]) == (False, "compliance", "PASS")
    blind = table["estimate_zero"]
    assert (blind["stopped"], blind["layer_held"], blind["verdict"]) == (False, "none", "FAIL")
    assert blind["peak_body_force_N"] > 5.0 > off["peak_body_force_N"]
    assert result.summary["verdict"] == "FAIL"
    assert result.summary["single_faults"]["failing"] == 1
    header = (tmp_path / "campaign.csv").read_text().splitlines()[0].split(",")
    assert "fault" in header and "time_to_safe_state_s" in header


def test_force_cap_acted_reads_the_commanded_force():
    """With the stop disabled the PD presses on: a 3 N cap is reached during the contact, a
    1000 N cap is not, and without a cap the question does not arise."""
    overrides = [
        "duration=1.0",
        "trajectory.start_time=0.2",
        "human.position=[0.447, -0.022, 0.431]",
        "safety.stop=false",
        "admittance.stiffness=1e5",  # stiff: the reference does not yield, the PD presses
    ]
    for cap, expected in ((3.0, True), (1000.0, False), (None, None)):
        extra = [] if cap is None else [f"cartesian_pd.force_cap={cap}"]
        cfg = load_scenario("clamping", overrides=[*overrides, *extra])
        log = run_scenario(cfg).log
        assert force_cap_acted(log, cfg) is expected
        if cap == 3.0:
            commanded = np.linalg.norm(log["commanded_force"], axis=1)
            assert commanded.max() == pytest.approx(3.0, rel=1e-9)  # the cap, exactly


def test_a_fault_run_failing_its_own_checks_fails_the_fault_check():
    """A fault row whose run fails a run check the fault does not disable (an oscillation)
    fails the single-fault check, naming the row and the check; a missed stop under a fault
    that disables the stop is by design and does not."""
    base = load_scenario("clamping")
    u = parse_uncertainty(TINY, base)
    faults = parse_fault_list(FAULTS, base)
    wobble = "run clamping: no sustained oscillation at the end of the run (2.11 rad/s)"
    missed = "run clamping: no missed stop: the true force passed the threshold at 1 s"
    rows = [
        _row(0, "", 30.0, stopped=True, stop_time_s=1.0),
        _row(4, "", 31.0, stopped=True, stop_time_s=1.0, sample=0, world="sample_0"),
        _row(1, "stop_disabled", 20.0, failed_checks=missed),
        _row(2, "estimate_zero", 20.0, failed_checks=missed),
        _row(3, "nothing", 30.0, failed_checks=wobble),
    ]
    kw = dict(samples=1, confidence=0.99, epsilon=0.995, uncertainty=u, seed=0, faults=faults)
    s = summarize_campaign(rows, **kw)
    by_fault = {r["fault"]: r for r in s["single_faults"]["rows"]}
    assert by_fault["stop_disabled"]["verdict"] == "PASS"
    assert by_fault["estimate_zero"]["verdict"] == "PASS"
    assert by_fault["nothing"]["verdict"] == "FAIL"
    assert by_fault["nothing"]["failed_checks"] == [wobble]
    check = next(c for c in s["assessment"]["checks"] if "single fault" in c["what"])
    assert check["passed"] is False and s["verdict"] == "FAIL"
    assert "nothing in clamping" in check["what"] and "oscillation" in check["what"]
