"""Tests of the run engine (hrisafe.analysis.batch.engine): order, keys, journal, pools, errors.

The runner is :func:`spring_runner`, a top-level function of this module (the engine ships it to
spawned workers by module name and folder): the static deflection F/K of a spring and a noise
draw from the config's seed. With ``HRISAFE_TEST_ENGINE_MARKS`` set to a folder every call leaves
a file there named after the stiffness and the process that ran it, so a test counts the calls.
"""

import os
import sys
import uuid
from pathlib import Path

import numpy as np
import pytest

from hrisafe.analysis.batch import (
    Job,
    RunsInterrupted,
    build_table,
    read_journal,
    run_jobs,
    write_csv,
)
from hrisafe.config import load_scenario
from hrisafe.errors import ConfigError, ParameterError
from hrisafe.processes import start_pool, stop_pool

FORCE_N = 10.0  # [N] the made-up load of spring_runner
STIFFNESS = [50.0, 150.0, 300.0, 750.0, 3000.0]  # [N/m]


def spring_runner(cfg) -> dict:
    """F/K of the y axis, the seed's first normal draw, and whether ``wave`` was imported."""
    k = cfg.admittance.stiffness[1]  # [N/m]
    marks = os.environ.get("HRISAFE_TEST_ENGINE_MARKS")
    if marks:
        Path(marks, f"{k:g}_{os.getpid()}_{uuid.uuid4().hex}").write_text("")
    if k == 666.0:
        raise ValueError("made-up failure at K=666")
    return {
        "deflection_m": FORCE_N / k,
        "noise": float(np.random.default_rng(cfg.seed).normal()),
        "torques": np.arange(3.0) * k,
        "wave_loaded": "wave" in sys.modules,
    }


def jobs_for(stiffness, seeds=(0,)) -> list[Job]:
    jobs = []
    for k in stiffness:
        for seed in seeds:
            cfg = load_scenario(
                "static_push", overrides=[f"admittance.stiffness={k}", f"seed={seed}"]
            )
            jobs.append(Job(cfg, {"admittance.stiffness": k, "seed": seed}))
    return jobs


@pytest.fixture
def marks(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "marks"
    folder.mkdir()
    monkeypatch.setenv("HRISAFE_TEST_ENGINE_MARKS", str(folder))
    return folder


def calls(folder: Path) -> list[tuple[float, int]]:
    """(K, pid) of every runner call recorded in ``folder``, sorted."""
    out = []
    for p in folder.iterdir():
        k, pid = p.name.split("_")[:2]
        out.append((float(k), int(pid)))
    return sorted(out)


def csv_bytes(results, path: Path) -> bytes:
    rows, columns = build_table([r.record() for r in results], ["admittance.stiffness", "seed"])
    return write_csv(path, rows, columns).read_bytes()


def test_results_in_job_order_and_same_csv_bytes_with_any_workers(marks, tmp_path):
    jobs = jobs_for(STIFFNESS[::-1], seeds=(0, 7))  # not sorted: the order is the jobs' own
    here = run_jobs(jobs, spring_runner, workers=0)
    pooled = run_jobs(jobs, spring_runner, workers=2)
    for results in (here, pooled):
        assert [r.index for r in results] == list(range(len(jobs)))
        assert [r.job.label for r in results] == [j.label for j in jobs]
        for r in results:
            k, seed = r.job.label["admittance.stiffness"], r.job.label["seed"]
            assert r.summary["deflection_m"] == pytest.approx(FORCE_N / k, rel=1e-15)
            assert r.summary["noise"] == np.random.default_rng(seed).normal()
    assert csv_bytes(here, tmp_path / "a.csv") == csv_bytes(pooled, tmp_path / "b.csv")
    # workers=0 ran in this process, the pool in others.
    pids = [pid for _, pid in calls(marks)]
    assert pids.count(os.getpid()) == len(jobs)
    assert len(pids) == 2 * len(jobs)


def test_jobs_sharing_a_key_run_once_and_resume_runs_only_the_rest(marks, tmp_path):
    # 150 and [150, 150, 150] resolve to one config: one key, one call, two results.
    cfg = load_scenario("static_push", overrides=["admittance.stiffness=150"])
    same = load_scenario("static_push", overrides=["admittance.stiffness=[150,150,150]"])
    jobs = [Job(cfg, {"k": "scalar"}), Job(same, {"k": "vector"})] + jobs_for([300.0, 750.0])
    journal = tmp_path / "runs.jsonl"

    seen = []

    def stop_after_two(result):
        seen.append(result)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(RunsInterrupted) as info:
        run_jobs(jobs, spring_runner, workers=0, journal=journal, on_result=stop_after_two)
    assert jobs[0].key == jobs[1].key
    assert (info.value.done, info.value.total) == (2, 3)
    assert [r.index for r in info.value.results] == [0, 1, 2]  # the shared key filled both
    assert [r["key"] for r in read_journal(journal)] == [jobs[0].key, jobs[2].key]
    assert calls(marks) == [(150.0, os.getpid()), (300.0, os.getpid())]

    for p in marks.iterdir():
        p.unlink()
    resumed = run_jobs(jobs, spring_runner, workers=0, journal=journal, resume=True)
    assert [k for k, _ in calls(marks)] == [750.0]
    assert [r.reused for r in resumed] == [True, True, True, False]
    assert [r.job.label for r in resumed] == [j.label for j in jobs]
    # A reused summary is the journal's JSON form of the same values.
    assert resumed[2].summary["torques"] == [0.0, 300.0, 600.0]
    assert resumed[3].summary["deflection_m"] == pytest.approx(FORCE_N / 750.0)
    assert len(read_journal(journal)) == 3


def test_runner_errors_are_rows_or_raised(tmp_path):
    jobs = jobs_for([150.0, 666.0, 300.0])
    results = run_jobs(jobs, spring_runner, workers=0)
    assert [r.ok for r in results] == [True, False, True]
    assert results[1].error == "ValueError: made-up failure at K=666"
    assert results[1].summary is None
    with pytest.raises(ValueError, match="K=666"):
        run_jobs(jobs, spring_runner, workers=2, capture_errors=False)


def test_a_warm_pool_serves_several_calls_with_its_modules_preloaded(marks):
    pool = start_pool(2, preload=("wave",), wait_ready=True)
    try:
        events = []
        first = run_jobs(
            jobs_for(STIFFNESS[:3]),
            spring_runner,
            pool=pool,
            meanwhile=lambda: events.append("meanwhile"),
            on_result=lambda r: events.append("result"),
        )
        second = run_jobs(jobs_for(STIFFNESS[3:]), spring_runner, pool=pool)
    finally:
        stop_pool(pool)
    # The module named in preload was imported by every worker before its first job.
    assert all(r.summary["wave_loaded"] for r in first + second)
    # The second call ran on the same two processes as the first (none started anew).
    pids = {pid for _, pid in calls(marks)}
    assert len(pids) <= 2 and os.getpid() not in pids
    assert events[0] == "meanwhile" and events.count("meanwhile") == 1
    assert events.count("result") == 3
    # Without preload a fresh worker has not imported it (so the check above can fail).
    assert not run_jobs(jobs_for([50.0]), spring_runner, workers=1)[0].summary["wave_loaded"]


def test_bad_arguments_are_clear_errors(tmp_path):
    jobs = jobs_for([150.0])
    with pytest.raises(ParameterError, match=r"workers must be an integer >= 0; got -1"):
        run_jobs(jobs, spring_runner, workers=-1)
    with pytest.raises(ParameterError, match=r"jobs\[0\] must be a Job; got dict"):
        run_jobs([{"config": 1}], spring_runner)
    with pytest.raises(ParameterError, match=r"jobs\[0\] needs a key"):
        run_jobs([Job(1)], spring_runner, journal=tmp_path / "j.jsonl")
    with pytest.raises(ParameterError, match="top-level"):
        run_jobs(jobs, lambda cfg: {})
    assert not (tmp_path / "j.jsonl").exists()


def test_resume_refuses_a_journal_of_other_runs(marks, tmp_path):
    # A journal holding runs this call would not make is another set of runs (another design,
    # seed, grid): resuming it replaced that folder's tables with this call's. Refused before
    # anything runs, the journal untouched; the same jobs, or more of them, still resume.
    journal = tmp_path / "runs.jsonl"
    run_jobs(jobs_for([150.0, 300.0]), spring_runner, workers=0, journal=journal)
    before = journal.read_bytes()
    with pytest.raises(ConfigError, match=r"holds 1 run\(s\) that are not among this call's 2"):
        run_jobs(jobs_for([150.0, 750.0]), spring_runner, workers=0, journal=journal, resume=True)
    assert journal.read_bytes() == before and len(calls(marks)) == 2
    more = run_jobs(jobs_for([150.0, 300.0, 750.0]), spring_runner, workers=0, journal=journal,
                    resume=True)  # fmt: skip
    assert [r.reused for r in more] == [True, True, False]


def test_a_pool_holds_at_most_in_flight_jobs_submitted_and_all_run_in_order():
    # A campaign of 10^5 runs once submitted every job at once: every wait visited them all,
    # and an interrupt left them queued. The engine keeps in_flight() submitted at a time.
    from concurrent.futures import ThreadPoolExecutor

    from hrisafe.analysis.batch.workers import in_flight, run_pool

    class Counting(ThreadPoolExecutor):
        def __init__(self):
            super().__init__(max_workers=2)
            self.outstanding, self.most = set(), 0

        def submit(self, fn, *args):
            future = super().submit(fn, *args)
            self.outstanding = {f for f in self.outstanding if not f.done()} | {future}
            self.most = max(self.most, len(self.outstanding))
            return future

    n = 3 * in_flight() + 5
    jobs = [type("J", (), {"config": i})() for i in range(n)]
    done = []
    with Counting() as pool:
        run_pool(lambda i, cfg: (i, {"x": cfg}, None), jobs, list(range(n)), pool,
                 lambda i, s, e: done.append(i), None)  # fmt: skip
    assert sorted(done) == list(range(n))
    assert 2 <= pool.most <= in_flight()


def test_resume_after_a_write_killed_mid_line_keeps_every_record(marks, tmp_path):
    # The first record appended on resume went onto the torn line: both were lost to the
    # reader, and a second resume ran that job again.
    jobs = jobs_for([300.0, 750.0, 900.0])
    journal = tmp_path / "runs.jsonl"
    run_jobs(jobs, spring_runner, workers=0, journal=journal)
    lines = journal.read_text().splitlines()
    journal.write_text(lines[0] + "\n" + lines[1][:40])  # the second record cut off mid-write
    for p in marks.iterdir():
        p.unlink()
    run_jobs(jobs, spring_runner, workers=0, journal=journal, resume=True)
    assert [k for k, _ in calls(marks)] == [750.0, 900.0]
    assert sorted(r["key"] for r in read_journal(journal)) == sorted(j.key for j in jobs)
    for p in marks.iterdir():
        p.unlink()
    again = run_jobs(jobs, spring_runner, workers=0, journal=journal, resume=True)
    assert calls(marks) == [] and all(r.reused for r in again)
