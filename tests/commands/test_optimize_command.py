"""``hrisafe optimize``: design.yaml loads as a scenario config with the designed gains (checked
against the compliance layer's closed form, B = 2 * 0.7 sqrt(K M)), design.json carries
every key of the contract, bad input and infeasible requests exit 2 naming the parameter, and
the default run (slow) confirms under 35 N in Drake."""

import hashlib
import json
import math

import numpy as np
import pytest

from hrisafe.cli import main
from hrisafe.commands.demo import THESIS_QUESTION as THESIS
from hrisafe.config import load_scenario

KP = 1800.0  # [N/m] thesis section 6
M = 2.0  # [kg] thesis Table 7
#: The thesis's question (section 6.2): Table 1 row 1.4, neck front/larynx, 35 N.

#: The design.json contract, written out here on purpose (an independent copy of JSON_KEYS).
CONTRACT = {
    "gains",
    "predicted",
    "confirmed",
    "force_limit_N",
    "within_limit",
    "certificates",
    "solve_time_s",
    "confirm_time_s",
    "iterations",
    "region",
    "table",
    "law",
    "speed_m_s",
    "redesigns",
    "versions",
    "config_hash",
}
METRICS = {"steady_error_m", "peak_contact_force_N", "settling_time_s"}
VERSIONS = {"hrisafe", "drake", "casadi", "cvxpy", "clarabel", "numpy"}


def _arm_mass() -> float:
    from hrisafe.optimization.model import reduced_model as rm

    return rm.LoopParams().arm_mass


def test_design_yaml_loads_with_the_designed_gains(tmp_path, capsys):
    out = tmp_path / "opt"
    assert main(["optimize", "--no-confirm", *THESIS, "--out", str(out)]) == 0
    # Its PASS leaves the Drake runs out, and says so (it read as a plain PASS), as does the
    # export's header.
    verdict = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("verdict"))
    assert verdict.split(None, 1)[1] == (
        "PASS (not confirmed in Drake: run optimize without --no-confirm before trusting the gains)"
    )
    assert main(["export", str(out), "--out", "-"]) == 0
    assert capsys.readouterr().out.startswith(
        "# hrisafe design 'opt': verdict PASS (not confirmed in Drake: --no-confirm); no campaign"
    )
    record = json.loads((out / "design.json").read_text())
    cfg = load_scenario("move_to_position", config_file=out / "design.yaml")
    # Each layer alone holds the limit; the compliance binds: with the stop failed, the whole
    # 0.254 m path past the contact, three springs in series (1/K + 1/Kp + 1/k_H, k_H at the
    # set's 12.5 N/mm) carry F_d 2 N and the estimate's worst bias to 35 N (the discrete model
    # adds a little), at the lowest damping ratio 0.7.
    K, B = cfg.admittance.stiffness[1], cfg.admittance.damping[1]
    assert B == pytest.approx(1.4 * math.sqrt(K * M), rel=1e-4)
    c_total = 1.0 / K + 1.0 / KP + 1.0 / 12500.0
    bias = record["robustness"]["bias_axis"]
    closed = (0.254 + 2.0 * (1.0 / K + 1.0 / KP) + bias / K) / c_total
    assert closed == pytest.approx(35.0, abs=0.5)
    assert {x["name"]: x["holds"] for x in record["layers"]} == {
        "compliance": True,
        "stop": True,
        "force_cap": True,
        "speed": True,
    }
    assert record["single_layer"] is False and 0.0 < record["force_cap_N"] < 35.0
    assert cfg.cartesian_pd.force_cap == pytest.approx(record["force_cap_N"])
    assert 0.0 < cfg.safety.max_tool_speed == pytest.approx(record["max_tool_speed_m_s"])
    assert cfg.admittance.stiffness == pytest.approx([K] * 3)
    assert cfg.admittance.mass == pytest.approx([M] * 3)
    assert cfg.admittance.stiffness == pytest.approx(record["gains"]["stiffness"])
    assert cfg.safety.stop
    assert cfg.safety.stop_threshold == pytest.approx(record["stop_threshold_N"])
    assert cfg.controller.period == record["period_s"] == 1e-3  # the period it was designed at
    # No --force-limit: the region's own limits apply (Table 1 row 1.4: 35 N for both kinds).
    assert cfg.safety.force_limit is None and record["force_limit_N"] == 35.0
    assert cfg.trajectory.speed == pytest.approx(0.03)
    assert (cfg.human.region, cfg.human.table) == ("neck_front_larynx", "thesis_table_1")
    text = (out / "design.yaml").read_text()
    assert record["config_hash"] == hashlib.sha256(text.encode()).hexdigest()
    # The Pareto table: the force limit column holds the thesis's 35 N; peaks within limits.
    rows = np.genfromtxt(out / "pareto.csv", delimiter=",", names=True)
    assert 35.0 in rows["force_limit_N"]
    ok = np.isfinite(rows["peak_force_N"])  # the lower limits leave no force cap: refused
    assert ok[rows["force_limit_N"] == 35.0].all()
    assert np.all(rows["peak_force_N"][ok] <= rows["force_limit_N"][ok])
    assert (out / "pareto.png").stat().st_size > 0


def test_json_prints_design_json_with_every_contract_key(tmp_path, capsys):
    out = tmp_path / "opt"
    assert main(["optimize", "--no-confirm", "--json", *THESIS, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err == f"wrote {out}\n"  # --json: no progress lines, only where it wrote
    record = json.loads(captured.out)
    assert record.pop("out_dir") == str(out)
    assert record == json.loads((out / "design.json").read_text())
    assert CONTRACT <= set(record)
    for key in ("mass", "damping", "stiffness"):
        assert len(record["gains"][key]) == 3
    assert METRICS <= set(record["predicted"])
    assert record["confirmed"] is None  # --no-confirm
    assert set(record["versions"]) == VERSIONS
    assert set(record["certificates"]) == {"robust_stability", "passivity"}
    for cert in record["certificates"].values():
        assert {"holds", "margin", "detail"} <= set(cert)
    # Robust stability covers the set's band on the body's stiffness (thesis Table 1's 10 N/mm
    # for the larynx, x1.25 in gen3_realistic); passivity does not depend on the body.
    assert record["certificates"]["robust_stability"]["stiffness_max_N_per_m"] == 12500.0
    assert "stiffness_max_N_per_m" not in record["certificates"]["passivity"]
    assert record["force_limit_N"] == 35.0 and record["speed_m_s"] == pytest.approx(0.03)
    assert (record["region"], record["table"], record["law"]) == (
        "neck_front_larynx",
        "thesis_table_1",
        "thesis",
    )
    assert record["redesigns"] == 0 and record["solve_time_s"] > 0.0  # its figure: make bench


@pytest.mark.parametrize(
    "argv, named",
    [
        (["--force-limit", "-5"], "--force-limit"),
        (["--speed", "0.9"], "--speed"),
        (["--speed", "0"], "--speed"),
        (["--law", "nope"], "--law"),
        (["--region", "nek"], "--region"),
        (["--region", "buttocks"], "--table thesis_table_1"),  # only in the thesis's Table 1
        (["--table", "nope"], "--table"),
    ],
)
def test_bad_input_exits_2_naming_the_parameter(tmp_path, capsys, argv, named):
    out = tmp_path / "opt"
    assert main(["optimize", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and named in err
    assert argv[1] in err  # the value received
    assert not out.exists()


@pytest.mark.slow  # a full design or a report per case: make test-all
def test_defaults_ask_the_thesis_question_and_a_named_region_uses_iso(tmp_path, capsys):
    # Nothing named: the thesis's question, 35 N at the front of the neck (its Table 1, row 1.4).
    out0 = tmp_path / "opt0"
    assert main(["optimize", "--no-confirm", "--json", "--out", str(out0)]) == 0
    captured = capsys.readouterr()
    record = json.loads(captured.out)
    assert (record["region"], record["table"]) == ("neck_front_larynx", "thesis_table_1")
    assert record["force_limit_N"] == 35.0
    # A --table alone takes its neck. ISO/TS 15066's neck row (Table A.2 150 N) has no transient
    # multiplier: the standard permits no transient contact with the neck, so the request
    # (which includes a collision) is refused as infeasible, naming why.
    out = tmp_path / "opt"
    argv = ["optimize", "--no-confirm", "--json", "--table", "iso_ts_15066", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "neck: iso_ts_15066 permits no transient contact" in err and not out.exists()
    # The thesis's name of a part selects the same row.
    out2 = tmp_path / "opt2"
    assert (
        main(["optimize", "--no-confirm", "--json", "--region", "hand_finger", "--out", str(out2)])
        == 0
    )
    record = json.loads(capsys.readouterr().out)
    assert (record["region"], record["table"]) == ("hand_fingers", "iso_ts_15066")


@pytest.mark.slow  # a full design or a report per case: make test-all
def test_infeasible_limit_exits_2_with_what_is_feasible(tmp_path, capsys):
    out = tmp_path / "opt"
    argv = ["optimize", "--force-limit", "1", "--no-confirm", *THESIS, "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "collision limit 1 N cannot be met" in err
    assert not out.exists()
    # The limit it offers instead is feasible (the refusal designed it): optimize designs it
    # (and writes the folder).
    offered = float(err.split("raise force_limit to at least ")[1].split(" N")[0])
    limit = f"{offered:g}"
    argv = ["optimize", "--force-limit", limit, "--no-confirm", *THESIS, "--out", str(out)]
    assert main(argv) == 0
    record = json.loads((out / "design.json").read_text())
    assert record["predicted"]["peak_force_clamping_N"] <= float(limit)


def test_out_folder_with_foreign_files_is_refused(tmp_path, capsys):
    out = tmp_path / "opt"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["optimize", "--no-confirm", "--out", str(out)]) == 2
    assert "--out" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


@pytest.mark.slow
def test_default_optimize_verifies_under_35_N(tmp_path, capsys):
    from hrisafe.diagrams.simulate import SUMMARY_KEYS

    out = tmp_path / "opt"
    assert main(["optimize", "--json", *THESIS, "--out", str(out)]) == 0
    record = json.loads(capsys.readouterr().out)
    v = record["confirmed"]
    assert METRICS <= set(v) and record["within_limit"]
    assert v["peak_contact_force_N"] < 35.0
    assert set(v["runs"]) == {"move_to_position", "clamping", "collision"}
    for name, run in v["runs"].items():
        assert set(SUMMARY_KEYS) <= set(run)
        folder = out / "runs" / name
        for f in ("scenario.yaml", "summary.json", "log.npz", "log.csv", "positions.png"):
            assert (folder / f).is_file(), (name, f)
    assert record["confirm_time_s"] > 0.0
