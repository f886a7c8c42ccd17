"""Tests of hrisafe.analysis.sweep: points, the process pool, the Dask path, journal and resume.

Most tests use :func:`closed_form_runner`, a cheap deterministic stand-in for ``run_scenario``:
the admittance filter's y axis (M x'' + B x' + K x = F) under the push force, in closed form.
It is a top-level function of this module; the sweep ships it to spawned workers by module name
and the folder it was imported from (``hrisafe.analysis.batch.RunnerRef``). Environment
variables (inherited by the workers) let a test watch and steer it:

* ``HRISAFE_TEST_SWEEP_MARKS``: a folder; every call writes one marker file there, so a test
  counts which points ran (and in which process);
* ``HRISAFE_TEST_SWEEP_INTERRUPT_AT``: a stiffness [N/m]; the call at that stiffness raises
  ``KeyboardInterrupt`` (as Ctrl-C would, inside the worker);
* ``HRISAFE_TEST_SWEEP_FAIL_AT``: a stiffness [N/m]; the call there raises ``ValueError``;
* ``HRISAFE_TEST_SWEEP_SLEEP``: seconds each call sleeps (to interrupt a sweep mid-way).
"""

import csv
import importlib.util
import json
import math
import multiprocessing
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import numpy as np
import pytest

from hrisafe.analysis.batch.journal import read_journal
from hrisafe.analysis.sweep import SweepInterrupted, run_sweep
from hrisafe.config import load_scenario
from hrisafe.errors import ConfigError, HrisafeError, ParameterError
from hrisafe.processes import SIMULATION_MODULES, START_METHODS, worker_pool

PUSH_N = 10.0  # [N] push force along +y in the test scenario
MASS_KG = 2.0  # [kg] virtual mass (the config default, thesis Table 7)
K_VALUES = [50, 150, 300, 750, 3000]  # [N/m] the brief's stiffness grid
B_VALUES = [25, 250]  # [N s/m]
GRID = {"admittance.stiffness": K_VALUES, "admittance.damping": B_VALUES}
SCENARIO_YAML = f"""\
name: closed_form_push
duration: 0.2
push:
  profile: constant
  force: [0.0, {PUSH_N}, 0.0]
"""


def closed_form_runner(cfg) -> dict:
    """Step response of the y-axis admittance M x'' + B x' + K x = F, in closed form.

    final_position_error_m = F/K (the static deflection; None when K = 0), the peak deflection
    F/K (1 + exp(-zeta pi / sqrt(1 - zeta^2))) when underdamped (zeta = B / (2 sqrt(K M)) < 1),
    settling_time_s = 4 / (zeta w_n) = 8 M / B when underdamped and None otherwise (stands for a
    run that never settles), peak force K x_peak plus 1e-3 N of noise drawn from the config's
    seed, and a 7-vector of made-up joint torques.
    """
    k = cfg.admittance.stiffness[1]  # [N/m]
    b = cfg.admittance.damping[1]  # [N s/m]
    m = cfg.admittance.mass[1]  # [kg]
    f = cfg.push.force[1]  # [N]
    if os.environ.get("HRISAFE_TEST_SWEEP_SLEEP"):
        time.sleep(float(os.environ["HRISAFE_TEST_SWEEP_SLEEP"]))
    marks = os.environ.get("HRISAFE_TEST_SWEEP_MARKS")
    if marks:
        name = f"{k:g}_{b:g}_{cfg.seed}_{os.getpid()}_{uuid.uuid4().hex}"
        Path(marks, name).write_text("")
    if os.environ.get("HRISAFE_TEST_SWEEP_INTERRUPT_AT") == f"{k:g}":
        raise KeyboardInterrupt
    if os.environ.get("HRISAFE_TEST_SWEEP_FAIL_AT") == f"{k:g}":
        raise ValueError(f"made-up failure at K={k:g}")
    zeta = b / (2.0 * math.sqrt(k * m))
    static = f / k
    if zeta < 1.0:
        peak = static * (1.0 + math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta**2)))
        settling = 8.0 * m / b
    else:
        peak, settling = static, None
    force = k * peak + 1e-3 * np.random.default_rng(cfg.seed).normal()
    return {
        "scenario": cfg.name,
        "final_position_error_m": static,
        "max_admittance_deviation_m": peak,
        "settling_time_s": settling,
        "peak_contact_force_N": force,
        "max_joint_torque_Nm": np.arange(1.0, 8.0) * k / 1000.0,
        "stopped": bool(force > cfg.safety.stop_threshold),
        "contact_type": "quasi_static",
        "force_limit_N": cfg.safety.stop_threshold,
    }


@pytest.fixture
def scenario(tmp_path) -> Path:
    path = tmp_path / "closed_form_push.yaml"
    path.write_text(SCENARIO_YAML)
    return path


@pytest.fixture
def marks(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "marks"
    folder.mkdir()
    monkeypatch.setenv("HRISAFE_TEST_SWEEP_MARKS", str(folder))
    return folder


def ran_points(folder: Path) -> list[tuple[float, float, int]]:
    """(K, B, seed) of every runner call recorded in ``folder``, sorted."""
    out = []
    for p in folder.iterdir():
        k, b, seed = p.name.split("_")[:3]
        out.append((float(k), float(b), int(seed)))
    return sorted(out)


def read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        return list(reader.fieldnames), list(reader)


def same_table(rows_a, rows_b, skip=()) -> bool:
    strip = [{k: v for k, v in r.items() if k not in skip} for r in rows_a]
    return strip == [{k: v for k, v in r.items() if k not in skip} for r in rows_b]


# ----------------------------------------------------------------------------------------------
# Validation before anything runs


def test_bad_point_raises_before_any_point_runs(scenario, marks, tmp_path):
    out = tmp_path / "out"
    # Only the last stiffness is bad: the error names that point and nothing has run.
    with pytest.raises(ParameterError, match=r"grid point 3 .*admittance\.stiffness.*>= 0"):
        run_sweep(
            scenario,
            {"admittance.stiffness": [50, 150, -5]},
            out_dir=out,
            workers=1,
            runner=closed_form_runner,
            progress=False,
        )
    with pytest.raises(HrisafeError, match="stifness"):
        run_sweep(
            scenario,
            ["admittance.stifness=50,150"],
            out_dir=out,
            runner=closed_form_runner,
            progress=False,
        )
    with pytest.raises(ConfigError, match="also given by --set"):
        run_sweep(scenario, GRID, overrides=["admittance.damping=30"], out_dir=out)
    with pytest.raises(ParameterError, match="workers must be an integer >= 1; got 0"):
        run_sweep(scenario, GRID, out_dir=out, workers=0, runner=closed_form_runner)
    with pytest.raises(ParameterError, match="top-level"):
        run_sweep(scenario, GRID, out_dir=out, runner=lambda cfg: {})
    assert not out.exists()
    assert ran_points(marks) == []


# ----------------------------------------------------------------------------------------------
# The local process pool


def test_local_pool_rows_csv_and_plots(scenario, marks, tmp_path, capsys):
    out = tmp_path / "out"
    result = run_sweep(
        scenario, GRID, out_dir=out, workers=2, runner=closed_form_runner, progress=True
    )
    # Every point ran exactly once, in a worker process (not this one).
    calls = ran_points(marks)
    assert calls == sorted((float(k), float(b), 0) for k in K_VALUES for b in B_VALUES)
    pids = {int(p.name.split("_")[3]) for p in marks.iterdir()}
    assert os.getpid() not in pids
    assert (result.ran, result.reused, result.failed) == (10, 0, 0)

    assert result.columns[:2] == ["admittance.stiffness", "admittance.damping"]
    assert result.columns[-1] == "error"
    assert [f"max_joint_torque_Nm[{i}]" for i in range(7)] == [
        c for c in result.columns if c.startswith("max_joint_torque_Nm")
    ]
    # Rows in grid order; each equals the runner evaluated here on that point's config, and
    # the static deflection is F/K by hand: 10 N / K.
    assert [(r["admittance.stiffness"], r["admittance.damping"]) for r in result.rows] == [
        (k, b) for k in K_VALUES for b in B_VALUES
    ]
    for row in result.rows:
        k, b = row["admittance.stiffness"], row["admittance.damping"]
        assert row["final_position_error_m"] == pytest.approx(PUSH_N / k, rel=1e-15)
        cfg = load_scenario(
            scenario, overrides=[f"admittance.stiffness={k}", f"admittance.damping={b}"]
        )
        direct = closed_form_runner(cfg)
        assert row["peak_contact_force_N"] == direct["peak_contact_force_N"]
        assert row["settling_time_s"] == direct["settling_time_s"]
        assert [row[f"max_joint_torque_Nm[{i}]"] for i in range(7)] == list(
            direct["max_joint_torque_Nm"]
        )
        assert row["error"] == ""
    # K = 50, B = 25, M = 2: zeta = 25 / (2 sqrt(100)) = 1.25, overdamped: never "settles".
    assert result.rows[0]["settling_time_s"] is None
    # K = 150, B = 25: zeta = 0.7217, settling 8 M / B = 0.64 s.
    assert result.rows[2]["settling_time_s"] == pytest.approx(0.64)

    # The CSV holds the same table: floats round-trip exactly, null is empty, bools lowercase.
    header, cells = read_csv(result.paths["csv"])
    assert header == result.columns
    for row, cell in zip(result.rows, cells, strict=True):
        for col in header:
            value = row[col]
            if value is None:
                assert cell[col] == ""
            elif isinstance(value, bool):
                assert cell[col] == ("true" if value else "false")
            elif isinstance(value, int | float):
                assert float(cell[col]) == value
            else:
                assert cell[col] == str(value)

    # Parquet: the same table when pyarrow is importable (optional extra).
    if importlib.util.find_spec("pyarrow") is not None:
        import pyarrow.parquet as pq

        table = pq.read_table(result.paths["parquet"]).to_pylist()
        assert [r["peak_contact_force_N"] for r in table] == [
            r["peak_contact_force_N"] for r in result.rows
        ]
        assert [r["settling_time_s"] for r in table] == [r["settling_time_s"] for r in result.rows]
    else:
        assert "parquet" not in result.paths
    # Journal: one record per point, flushed as each finished.
    records = read_journal(result.paths["journal"])
    assert len(records) == 10 and all(r["error"] is None for r in records)
    manifest = json.loads(result.paths["manifest"].read_text())
    assert manifest["grid_keys"] == list(GRID) and manifest["points"] == 10
    # One PNG per metric present, against the first grid key.
    for metric in (
        "peak_contact_force_N",
        "final_position_error_m",
        "max_admittance_deviation_m",
        "settling_time_s",
    ):
        assert result.paths[f"plot_{metric}"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "plot_max_tracking_error_m" not in result.paths
    # Progress on stderr: points done/total.
    err = capsys.readouterr().err
    assert "10/10 points" in err and "ETA" in err


def test_vector_grid_values_and_seeds(scenario, tmp_path):
    result = run_sweep(
        scenario,
        ["admittance.stiffness=[50,60,70];[150,150,150];300", "seed=0,1"],
        out_dir=tmp_path / "out",
        workers=2,
        runner=closed_form_runner,
        progress=False,
    )
    # The y stiffness reaches the runner: [50, 60, 70] -> 60 N/m; the scalar 300 broadcasts.
    ks = [60.0, 60.0, 150.0, 150.0, 300.0, 300.0]
    assert [r["final_position_error_m"] for r in result.rows] == pytest.approx(
        [PUSH_N / k for k in ks], rel=1e-15
    )
    assert result.rows[0]["admittance.stiffness"] == [50, 60, 70]
    _, cells = read_csv(result.paths["csv"])
    assert json.loads(cells[0]["admittance.stiffness"]) == [50, 60, 70]  # JSON-encoded cell
    # Each point's config carries its seed: the noise is the seed's first normal draw.
    for row in result.rows:
        k = float(PUSH_N / row["final_position_error_m"])
        noise = 1e-3 * np.random.default_rng(row["seed"]).normal()
        assert row["peak_contact_force_N"] - noise == pytest.approx(
            k * row["max_admittance_deviation_m"], rel=1e-12
        )
    assert result.rows[0]["peak_contact_force_N"] != result.rows[1]["peak_contact_force_N"]


def test_points_resolving_to_one_config_run_once(scenario, marks, tmp_path):
    # A scalar broadcasts to the vector (hrisafe.config): both points are K = [150, 150, 150].
    result = run_sweep(
        scenario,
        ["admittance.stiffness=150;[150,150,150]"],
        out_dir=tmp_path / "out",
        workers=2,
        runner=closed_form_runner,
        progress=False,
    )
    assert ran_points(marks) == [(150.0, 25.0, 0)]
    assert result.ran == 1
    assert [r["admittance.stiffness"] for r in result.rows] == [150, [150, 150, 150]]
    assert result.rows[0]["final_position_error_m"] == result.rows[1]["final_position_error_m"]
    assert result.rows[0]["final_position_error_m"] == pytest.approx(PUSH_N / 150.0)


def test_runner_failure_is_an_error_row_and_is_retried_on_resume(
    scenario, marks, tmp_path, monkeypatch
):
    out = tmp_path / "out"
    monkeypatch.setenv("HRISAFE_TEST_SWEEP_FAIL_AT", "300")
    grid = {"admittance.stiffness": [150, 300, 750]}
    first = run_sweep(
        scenario, grid, out_dir=out, workers=2, runner=closed_form_runner, progress=False
    )
    assert first.failed == 1
    assert first.rows[1]["error"] == "ValueError: made-up failure at K=300"
    assert first.rows[1]["final_position_error_m"] is None
    assert first.rows[0]["final_position_error_m"] == pytest.approx(PUSH_N / 150)
    monkeypatch.delenv("HRISAFE_TEST_SWEEP_FAIL_AT")
    for p in marks.iterdir():
        p.unlink()
    second = run_sweep(
        scenario,
        grid,
        out_dir=out,
        workers=2,
        runner=closed_form_runner,
        progress=False,
        resume=True,
    )
    assert ran_points(marks) == [(300.0, 25.0, 0)]  # only the failed point ran again
    assert (second.ran, second.reused, second.failed) == (1, 2, 0)
    assert second.rows[1]["final_position_error_m"] == pytest.approx(PUSH_N / 300)


# ----------------------------------------------------------------------------------------------
# Interrupt and resume


def test_interrupt_in_worker_keeps_finished_rows_and_resume_runs_only_the_rest(
    scenario, marks, tmp_path, monkeypatch
):
    reference = run_sweep(
        scenario,
        GRID,
        out_dir=tmp_path / "reference",
        workers=2,
        runner=closed_form_runner,
        progress=False,
    )
    for p in marks.iterdir():
        p.unlink()

    out = tmp_path / "out"
    monkeypatch.setenv("HRISAFE_TEST_SWEEP_INTERRUPT_AT", "750")  # point 7 (index 6) of 10
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(scenario, GRID, out_dir=out, workers=1, runner=closed_form_runner)
    journal = read_journal(out / "rows.jsonl")
    done = {(r["point"]["admittance.stiffness"], r["point"]["admittance.damping"]) for r in journal}
    # One worker runs the points in grid order: the six before K = 750 all finished.
    assert {(k, b) for k in K_VALUES[:3] for b in B_VALUES} <= done
    assert (750, 25) not in done
    assert info.value.done == len(journal) and info.value.total == 10
    assert not (out / "results.csv").exists()
    # Journaled points really ran (no row without a call).
    called = {(int(k), int(b)) for k, b, _ in ran_points(marks)}
    assert done <= called

    monkeypatch.delenv("HRISAFE_TEST_SWEEP_INTERRUPT_AT")
    for p in marks.iterdir():
        p.unlink()
    resumed = run_sweep(
        scenario,
        GRID,
        out_dir=out,
        workers=2,
        runner=closed_form_runner,
        progress=False,
        resume=True,
    )
    missing = sorted(
        (float(k), float(b), 0) for k in K_VALUES for b in B_VALUES if (k, b) not in done
    )
    assert ran_points(marks) == missing
    assert (resumed.ran, resumed.reused) == (len(missing), len(done))
    assert resumed.rows == reference.rows
    assert (out / "results.csv").read_text() == (tmp_path / "reference/results.csv").read_text()


def test_interrupt_from_callback_then_resume(scenario, marks, tmp_path):
    """A KeyboardInterrupt in this process (as Ctrl-C delivers it) after three rows."""
    out = tmp_path / "out"
    seen = []

    def stop_after_three(row):
        seen.append(row)
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(SweepInterrupted):
        run_sweep(
            scenario,
            GRID,
            out_dir=out,
            workers=2,
            runner=closed_form_runner,
            progress=False,
            on_row=stop_after_three,
        )
    journal = read_journal(out / "rows.jsonl")
    assert len(journal) == 3
    # The callback saw exactly the journaled rows.
    assert [(r["admittance.stiffness"], r["admittance.damping"]) for r in seen] == [
        (r["point"]["admittance.stiffness"], r["point"]["admittance.damping"]) for r in journal
    ]
    for p in marks.iterdir():
        p.unlink()
    resumed = run_sweep(
        scenario,
        GRID,
        out_dir=out,
        workers=2,
        runner=closed_form_runner,
        progress=False,
        resume=True,
    )
    assert (resumed.ran, resumed.reused) == (7, 3)
    assert len(ran_points(marks)) == 7
    # The final table equals the runner evaluated directly at every point, in grid order.
    for row in resumed.rows:
        k, b = row["admittance.stiffness"], row["admittance.damping"]
        cfg = load_scenario(
            scenario, overrides=[f"admittance.stiffness={k}", f"admittance.damping={b}"]
        )
        assert (
            row["max_admittance_deviation_m"]
            == closed_form_runner(cfg)["max_admittance_deviation_m"]
        )
    # Without resume the journal starts anew and every point runs.
    fresh = run_sweep(
        scenario, GRID, out_dir=out, workers=2, runner=closed_form_runner, progress=False
    )
    assert (fresh.ran, fresh.reused) == (10, 0)
    assert len(read_journal(out / "rows.jsonl")) == 10
    assert fresh.rows == resumed.rows


DRIVER = """\
import signal
import sys
# A shell starts background jobs with SIGINT ignored, and Python then installs no
# KeyboardInterrupt handler; restore the terminal's default so the test sees what a user's
# Ctrl-C does whatever launched pytest.
signal.signal(signal.SIGINT, signal.default_int_handler)
sys.path.insert(0, {test_dir!r})
from test_sweep import closed_form_runner
from hrisafe.analysis.sweep import SweepInterrupted, run_sweep

if __name__ == "__main__":
    try:
        run_sweep({scenario!r}, {grid!r}, out_dir={out!r}, workers=2,
                  runner=closed_form_runner, progress=False)
    except SweepInterrupted as stop:
        print("interrupted", stop.done, flush=True)
        sys.exit(130)
"""


def test_sigint_stops_the_workers_and_keeps_the_journal(scenario, marks, tmp_path, monkeypatch):
    """A real SIGINT to a sweep process: it exits 130 at once, its workers are gone."""
    monkeypatch.setenv("HRISAFE_TEST_SWEEP_SLEEP", "0.4")  # [s] per point: 10 points ~2 s
    out = tmp_path / "out"
    driver = tmp_path / "driver.py"
    driver.write_text(
        DRIVER.format(
            test_dir=str(Path(__file__).parent), scenario=str(scenario), grid=GRID, out=str(out)
        )
    )
    proc = subprocess.Popen(
        [sys.executable, str(driver)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    journal = out / "rows.jsonl"
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        if journal.is_file() and len(read_journal(journal)) >= 2:
            break
        time.sleep(0.05)
    else:
        proc.kill()
        pytest.fail("the sweep journaled no rows in 30 s")
    proc.send_signal(signal.SIGINT)  # to the sweep process only, not to its workers
    stdout, stderr = proc.communicate(timeout=20.0)
    assert proc.returncode == 130, stderr
    kept = len(read_journal(journal))
    assert stdout.split() == ["interrupted", str(kept)]
    assert 2 <= kept < 10
    # The workers (the pids that ran points) were stopped, not left running the queue. They
    # may take a moment to be reaped on a loaded machine: poll rather than sleep a fixed time.
    pids = {int(p.name.split("_")[3]) for p in marks.iterdir()}
    deadline = time.monotonic() + 10.0
    while pids and time.monotonic() < deadline:
        pids = {pid for pid in pids if _alive(pid)}
        time.sleep(0.05)
    assert not pids, f"worker processes still running: {sorted(pids)}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


# ----------------------------------------------------------------------------------------------
# Dask distributed


@pytest.mark.slow  # a LocalCluster; the campaign's Dask test stays in the fast suite
def test_dask_cluster_rows_equal_local_rows(scenario, marks, tmp_path):
    distributed = pytest.importorskip("distributed")
    grid = {"admittance.stiffness": [150, 3000], "seed": [0, 3]}
    local = run_sweep(
        scenario,
        grid,
        out_dir=tmp_path / "local",
        workers=1,
        runner=closed_form_runner,
        progress=False,
    )
    local_pids = {int(p.name.split("_")[3]) for p in marks.iterdir()}
    for p in marks.iterdir():
        p.unlink()
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        worker_pids = {
            info["pid"] for info in cluster.scheduler_info["workers"].values() if "pid" in info
        }
        on_dask = run_sweep(
            scenario,
            grid,
            out_dir=tmp_path / "dask",
            scheduler=cluster.scheduler_address,
            runner=closed_form_runner,
            progress=False,
        )
    dask_pids = {int(p.name.split("_")[3]) for p in marks.iterdir()}
    assert len(ran_points(marks)) == 4
    assert not dask_pids & local_pids and os.getpid() not in dask_pids
    if worker_pids:
        assert dask_pids <= worker_pids
    assert on_dask.rows == local.rows
    assert (tmp_path / "dask/results.csv").read_text() == (
        tmp_path / "local/results.csv"
    ).read_text()


def test_scheduler_without_distributed_is_a_clear_error(scenario, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(HrisafeError, match=r"pip install 'hrisafe\[dask\]'"):
        run_sweep(
            scenario,
            GRID,
            out_dir=tmp_path / "out",
            scheduler="tcp://127.0.0.1:8786",
            runner=closed_form_runner,
        )
    assert not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------------------------
# The real simulation through the pool


@pytest.mark.parametrize("method", START_METHODS)
def test_real_run_scenario_same_rows_with_each_start_method_as_in_process(method, tmp_path):
    """The workers' start method (forked from the fork server, or spawned) changes nothing:
    every summary value of a real Drake run equals the one run in this process, exactly."""
    if method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"this platform has no {method!r} start method")
    simulate = pytest.importorskip("hrisafe.diagrams.simulate")
    path = tmp_path / "push.yaml"
    path.write_text(SCENARIO_YAML)
    grid = {"admittance.stiffness": [150, 750]}
    with worker_pool(2, SIMULATION_MODULES, method=method) as pool:
        result = run_sweep(path, grid, out_dir=tmp_path / "out", pool=pool, progress=False)
        methods = {p._start_method for p in pool._processes.values()}  # CPython's pid -> Process
    assert methods == {method}
    assert result.failed == 0, [r["error"] for r in result.rows]
    wall_clock = {"wall_time_s", "realtime_factor"}
    for row, k in zip(result.rows, grid["admittance.stiffness"], strict=True):
        cfg = load_scenario(path, overrides=[f"admittance.stiffness={k}"])
        summary = simulate.run_scenario(cfg).summary
        for key, value in summary.items():
            if key in wall_clock:
                continue
            if isinstance(value, list | tuple | np.ndarray):
                for i, v in enumerate(np.asarray(value, dtype=float)):
                    assert row[f"{key}[{i}]"] == float(v), key
            elif isinstance(value, float) and math.isnan(value):
                assert row[key] is None
            else:
                assert row[key] == value, key
