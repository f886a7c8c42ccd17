"""``hrisafe verify``: bad input is one line and exit 2 with nothing written; a real campaign
on a design folder writes the table, campaign.json and the worst run's folder."""

import json
import re

import numpy as np
import pytest

from hrisafe.cli import main
from hrisafe.config import dump_scenario, load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.io import write_json, write_text
from hrisafe.reports.inputs import REQUIRED_SIGNALS, REQUIRED_SUMMARY_KEYS


def _placeholder_run(folder, cfg):
    """A run folder with the files and keys a report reads, and no simulation behind it."""
    write_text(folder / "scenario.yaml", dump_scenario(cfg))
    keys = dict.fromkeys(REQUIRED_SUMMARY_KEYS, 0.0) | {"scenario": "clamping"}
    write_json(folder / "summary.json", keys | {"body_region_limit_N": 35.0})
    np.savez(
        folder / "log.npz",
        **{s: np.zeros((2, 1 if s == "time" else 3)) for s in REQUIRED_SIGNALS}
        | {"time": np.zeros(2)},
    )


def _design(root, limit=35.0, simulate=False):
    """A design folder in optimize's layout with one short clamping confirmation run (simulated,
    or a placeholder for the tests that stop before anything runs)."""
    cfg = load_scenario(
        "clamping",
        overrides=[
            "duration=0.6",
            "trajectory.start_time=0.2",
            "human.position=[0.447, -0.022, 0.431]",
        ],
    )
    if simulate:
        run_scenario(cfg, out_dir=root / "runs" / "clamping")
    else:
        _placeholder_run(root / "runs" / "clamping", cfg)
    metrics = {"steady_error_m": 0.001, "peak_contact_force_N": 30.0, "settling_time_s": 1.0}
    write_json(
        root / "design.json",
        {
            "gains": {"mass": [2.0] * 3, "damping": [25.0] * 3, "stiffness": [150.0] * 3},
            "predicted": metrics,
            "confirmed": metrics | {"runs": {"clamping": {"limit_N": limit}}},
            "force_limit_N": 35.0,
            "within_limit": True,
            "certificates": {"passivity": {"holds": True, "margin": 1.0, "detail": ""}},
        },
    )
    write_text(root / "design.yaml", "admittance:\n  stiffness: [150.0, 150.0, 150.0]\n")
    return root


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--samples", "-1"], "--samples"),
        (["--samples", "0"], "--samples must be >= 1"),
        (["--search-budget", "-1"], "--search-budget must be >= 0 simulations per scenario"),
        (["--epsilon", "0"], "--epsilon"),
        (["--uncertainty", "nope"], "uncertainty set 'nope'"),
        (["--confidence", "1.5"], "confidence"),
        (["--faults", "nope"], "--faults: unknown fault list 'nope'; known: single_faults"),
        (["--faults", "gen3_realistic"], "fault list 'gen3_realistic'"),
    ],
)
def test_bad_options_exit_2_with_one_line(tmp_path, capsys, extra, message):
    design = _design(tmp_path / "d")
    assert main(["verify", str(design), "--out", str(tmp_path / "c"), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not (tmp_path / "c" / "campaign.json").exists()


@pytest.mark.parametrize(
    "text, message",
    [
        # A YAML syntax error was a PyYAML traceback and exit 1.
        ("parameters: [\n", "set.yaml:2:1: YAML syntax error"),
        ("- a\n- b\n", "set.yaml must hold a mapping with 'parameters'"),
        (
            "parameters:\n  human.stiffnes_scale: {distribution: fixed, value: 1}\n",
            "set.yaml: unknown config key in 'human.stiffnes_scale' 'stiffnes_scale'",
        ),
        (
            "parameters:\n  human.stiffness_scale: {distribution: uniform, low: 2, high: 1}\n",
            "set.yaml: parameter human.stiffness_scale high must be >= 2; got 1",
        ),
    ],
)
def test_a_malformed_uncertainty_file_exits_2_naming_it(tmp_path, capsys, text, message):
    design = _design(tmp_path / "d")
    (tmp_path / "set.yaml").write_text(text)
    argv = ["verify", str(design), "--uncertainty", str(tmp_path / "set.yaml")]
    assert main([*argv, "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hrisafe verify: error: ")
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("command", ["verify", "sweep"])
def test_an_unreachable_scheduler_leaves_no_folder(tmp_path, capsys, monkeypatch, command):
    # The folder was made (with an empty journal) before the connection failed, so the same
    # --out was then refused as "not empty" once the address was fixed.
    pytest.importorskip("distributed")
    monkeypatch.setattr("hrisafe.analysis.batch.workers.CONNECT_TIMEOUT", "0.5s")
    what = [str(_design(tmp_path / "d"))] if command == "verify" else ["static_push", "--grid",
                                                                      "duration=0.1"]  # fmt: skip
    out = tmp_path / "c"
    argv = [command, *what, "--scheduler", "tcp://127.0.0.1:1", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot connect to the Dask scheduler at" in err
    assert not out.exists()


def test_a_design_failing_its_own_checks_is_said_before_the_campaign(tmp_path, capsys,
                                                                     monkeypatch):  # fmt: skip
    # A campaign of minutes ran before saying FAIL for a reason known at the start. Here the
    # user stops it (Ctrl-C) as it starts: the note is already on stderr.
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("hrisafe.analysis.campaign.run_campaign", interrupted)
    monkeypatch.setattr("hrisafe.analysis.worst_search.search_worlds", interrupted)
    design = _design(tmp_path / "d")
    record = json.loads((design / "design.json").read_text())
    record["certificates"]["passivity"]["holds"] = False
    write_json(design / "design.json", record)
    assert main(["verify", str(design), "--out", str(tmp_path / "c")]) == 130
    note = capsys.readouterr().err.splitlines()[0]
    assert note.startswith(
        "hrisafe verify: the design already fails its own checks (FAIL, not met: "
    )
    assert "certificate passivity holds" in note
    assert note.endswith("verdict is FAIL whatever it finds")


def test_not_a_design_folder_exits_2(tmp_path, capsys):
    assert main(["verify", str(tmp_path)]) == 2
    assert "design.json" in capsys.readouterr().err


def test_refuses_to_overwrite_an_earlier_campaign_without_resume(tmp_path, capsys):
    design = _design(tmp_path / "d")
    out = tmp_path / "c"
    out.mkdir()
    (out / "runs.jsonl").write_text("")
    assert main(["verify", str(design), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main(["verify", str(design), "--resume"]) == 2
    assert "--out" in capsys.readouterr().err
    assert (out / "runs.jsonl").read_text() == ""  # untouched


@pytest.mark.parametrize("inside", [".", ".."])
def test_out_may_not_hold_the_design_folder(tmp_path, capsys, inside):
    # --out DESIGN_DIR --overwrite moved the design itself aside and wrote the campaign in its
    # place; refused, the design untouched.
    from _tree import tree_digest

    design = _design(tmp_path / "d")
    before = tree_digest(tmp_path)
    argv = ["verify", str(design), "--out", str(design / inside), "--overwrite"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds DESIGN_DIR" in err
    assert tree_digest(tmp_path) == before


@pytest.mark.slow
def test_campaign_on_a_design_folder(tmp_path, capsys):
    design = _design(tmp_path / "d", limit=1.0, simulate=True)  # a limit the contact breaks
    spec = tmp_path / "u.yaml"
    spec.write_text(
        "parameters:\n  world.payload_mass: {distribution: uniform, low: 0, high: 0.5}\n"
    )
    out = tmp_path / "c"
    code = main(
        [
            "verify",
            str(design),
            "--uncertainty",
            str(spec),
            "--samples",
            "1",
            "--search-budget",
            "0",
            "--workers",
            "1",
            "--out",
            str(out),
            "--json",
        ]
    )
    captured = capsys.readouterr()
    s = json.loads(captured.out)
    assert code == 1 and s["verdict"] == "FAIL"
    assert "worst_search" not in s and s["searched_worlds"] == 0
    # The reason on stderr, as optimize and report give it (also with --json).
    assert captured.err.splitlines()[-1] == (
        f"hrisafe verify: {s['assessment']['reason']}; see {out / 'campaign.json'}"
    )
    assert s["scenarios"]["clamping"]["runs"] == 3  # nominal, payload 0.5 kg, one sample
    assert s["scenarios"]["clamping"]["violations"] == 3
    assert (out / "worst_run" / "summary.json").is_file()
    worst = json.loads((out / "worst_run" / "summary.json").read_text())
    assert worst["peak_body_force_N"] == pytest.approx(s["worst_run"]["peak_body_force_N"])


def test_the_demo_layout_is_a_design_folder_verify_reads(demo_folder):
    """``hrisafe verify runs/demo`` after ``make demo``: the demo's folder (a design folder with
    its campaign in campaign/) gives verify the design's three scenarios and their runs."""
    from hrisafe.commands.verify import DESIGN_SCENARIOS, design_evidence, design_scenarios
    from hrisafe.optimization.design.design_io import load_design

    assert (demo_folder / "campaign" / "campaign.json").is_file()
    folder = load_design(demo_folder, what="DESIGN_DIR")
    scenarios = design_scenarios(folder)
    assert tuple(s.name for s in scenarios) == DESIGN_SCENARIOS
    verified = json.loads((demo_folder / "design.json").read_text())["confirmed"]["runs"]
    assert {s.name: s.limit for s in scenarios if s.config.human.mode != "none"} == {
        name: verified[name]["limit_N"] for name in ("clamping", "collision")
    }
    evidence = design_evidence(folder)
    assert [e.name for e in evidence] == list(DESIGN_SCENARIOS)
    assert all(e.in_design and e.log is not None for e in evidence)


def test_summary_text_has_no_python_none_for_a_scenario_without_contact(tmp_path):
    # Free motion touches nobody: its worst peak and worst world read "-", as in the report.
    from hrisafe.commands.verify import _text

    free = {"runs": 3, "violations": 0, "worst_peak_body_force_N": None, "limit_N": None,
            "worst_sample": None, "false_stops": 0, "missed_stops": 0}  # fmt: skip
    clamp = {**free, "worst_peak_body_force_N": 33.1314, "limit_N": 35.0,
             "worst_sample": "sensing.torque_bias=-0.2"}  # fmt: skip
    scenarios = {"move_to_position": free, "clamping": clamp}
    summary = {"uncertainty_set": "gen3_realistic", "seed": 0, "runs": 6, "samples": 1,
               "corners": 2, "scenarios": scenarios, "violation_probability_bound": 0.99,
               "confidence": 0.99, "violating_samples": 0,
               "assessment": {"reason": "PASS"}}  # fmt: skip
    lines = _text(summary, tmp_path / "campaign.json").splitlines()
    free_line = next(line for line in lines if "move_to_position" in line)
    assert "None" not in free_line
    assert "worst peak -" in free_line and "worst world -" in free_line
    clamp_line = next(line for line in lines if line.lstrip().startswith("clamping"))
    assert "worst peak 33.131 N (limit 35.0 N)" in clamp_line
    assert "worst world sensing.torque_bias=-0.2" in clamp_line


def test_a_bad_fault_list_file_exits_2_naming_it(tmp_path, capsys):
    design = _design(tmp_path / "d")
    bad = tmp_path / "faults.yaml"
    bad.write_text("faults:\n  - {name: x, description: y, set: {safety.stop: 0}, disables: [z]}\n")
    out = tmp_path / "c"
    assert main(["verify", str(design), "--faults", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(bad) in err and "'z'" in err and "force_cap" in err
    assert not out.exists()


def test_evidence_short_of_its_target_is_inconclusive_never_pass(tmp_path, capsys):
    from hrisafe.analysis.assessment import Assessment, overall
    from hrisafe.analysis.run_checks import Check
    from hrisafe.commands import EXIT_INCONCLUSIVE, say_verdict, worst_exit

    held = Check("design: certificate holds", True, "design.json")
    short = Check("campaign: 4 worlds, short of epsilon 0.01", None, "campaign.json", True)
    broken = Check("campaign: a corner violates", False, "campaign.json")
    a = Assessment(overall([held, short]), [held, short])
    assert (a.passed, a.inconclusive, a.verdict) == (False, True, "INCONCLUSIVE")
    assert a.to_dict()["verdict"] == "INCONCLUSIVE"
    assert say_verdict("verify", a, tmp_path / "c.json") == EXIT_INCONCLUSIVE == 3
    assert capsys.readouterr().err.strip() == (
        f"hrisafe verify: INCONCLUSIVE: {short.what}; see {tmp_path / 'c.json'}"
    )
    # A failure beside it is a FAIL; the JSON form gives the same exit code.
    b = Assessment(overall([held, short, broken]), [held, short, broken])
    assert b.verdict == "FAIL" and say_verdict("verify", b.to_dict(), tmp_path) == 1
    assert say_verdict("verify", Assessment(True, [held]), tmp_path) == 0
    # Steps combine: bad input first, then FAIL, then INCONCLUSIVE.
    assert worst_exit(0, 3) == 3 and worst_exit(3, 1) == 1 and worst_exit(1, 2) == 2


@pytest.mark.slow
def test_the_worst_world_found_is_replayed_by_its_command_and_fails_the_verdict(tmp_path, capsys):
    import shlex

    design = _design(tmp_path / "d", limit=1.0, simulate=True)  # a limit the contact breaks
    spec = tmp_path / "u.yaml"
    spec.write_text(
        "parameters:\n"
        "  sensing.torque_bias: {distribution: uniform, low: -0.2, high: 0.2, per_joint: true}\n"
        "  human.stiffness_scale: {distribution: uniform, low: 0.75, high: 1.25}\n"
    )
    out = tmp_path / "c"
    argv = ["verify", str(design), "--uncertainty", str(spec), "--samples", "1", "--faults",
            "none", "--search-budget", "6", "--full-runs", "--workers", "1",
            "--out", str(out)]  # fmt: skip
    code = main(argv)
    captured = capsys.readouterr()
    text = captured.out
    s = json.loads((out / "campaign.json").read_text())
    found = s["worst_search"]["clamping"]
    assert code == 1 and s["search_violations"] and found["evaluations"] <= 6
    # The search says how far it has got while it runs (its own bar, before the campaign's).
    assert re.search(r"^search \[[#.]+\] [1-6]/6 runs", captured.err, re.MULTILINE)
    assert f"  replay: {found['replay']}" in text.splitlines()
    # The campaign's own run of the world found has the search's peak.
    assert found["campaign_peak_body_force_N"] == pytest.approx(found["peak_N"], rel=1e-9)
    words = shlex.split(found["replay"])
    assert words[:2] == ["hrisafe", "simulate"]
    assert main([*words[1:], "--out", str(tmp_path / "replay"), "--json"]) in (0, 1)
    replayed = json.loads(capsys.readouterr().out)
    assert replayed["peak_body_force_N"] == pytest.approx(found["peak_N"], rel=1e-9)
