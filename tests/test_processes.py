"""Tests of hrisafe.processes: worker counts, warm spawn-started pools, stopping them."""

import os
import signal
import sys
import time

import pytest

from hrisafe import codegen
from hrisafe.errors import ParameterError
from hrisafe.processes import (
    START_METHOD,
    check_start_method,
    check_workers,
    deferred_interrupt,
    start_pool,
    stop_pool,
    worker_pool,
)


def test_check_workers():
    assert check_workers(None) == (os.cpu_count() or 1)
    assert check_workers(3) == 3
    assert check_workers(0, allow_zero=True) == 0
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ParameterError, match=r"workers must be an integer >= 1"):
            check_workers(bad)


def _pid_after(seconds: float) -> int:
    time.sleep(seconds)
    return os.getpid()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_pool_starts_every_worker_now_and_stop_ends_running_jobs():
    pool = start_pool(2, wait_ready=True)
    try:
        procs = dict(pool._processes)  # CPython's pid -> Process of the pool
        assert len(procs) == 2  # both started before any job was submitted
        assert all(p._start_method == START_METHOD for p in procs.values())
        for _ in range(3):
            pool.submit(_pid_after, 30.0)  # two run, one is queued
        time.sleep(0.2)
    finally:
        stop_pool(pool)
    deadline = time.monotonic() + 10.0
    while any(_alive(pid) for pid in procs) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in procs)


def test_worker_pool_context_reuses_its_workers():
    with worker_pool(1) as pool:
        pids = {pool.submit(_pid_after, 0.0).result() for _ in range(4)}
    assert len(pids) == 1 and os.getpid() not in pids


def test_start_method_is_checked():
    assert check_start_method("spawn") == "spawn"
    for bad in ("fork", "threads", None):
        with pytest.raises(ParameterError, match=r"start method must be one of .*spawn.*; got"):
            check_start_method(bad)


def _warm_state() -> tuple[bool, int]:
    """(the station's modules imported, compiled kernels loaded) in this process."""
    return "hrisafe.diagrams.station" in sys.modules, len(codegen._libraries)


@pytest.mark.skipif(START_METHOD != "forkserver", reason="workers are spawned on this platform")
def test_a_forked_worker_starts_with_drake_and_the_loop_kernel_loaded():
    # The pool asks for no preload: what the worker has, it has from the fork server.
    with worker_pool(1) as pool:
        imported, kernels = pool.submit(_warm_state).result()
    assert imported
    assert kernels == (0 if codegen.find_compiler() is None else 1)


def test_deferred_interrupt_holds_ctrl_c_to_the_end_of_the_block():
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        steps = []
        with pytest.raises(KeyboardInterrupt):
            with deferred_interrupt():
                os.kill(os.getpid(), signal.SIGINT)  # as Ctrl-C
                time.sleep(0.05)
                steps.append("after the signal")
            steps.append("after the block")  # not reached: the held interrupt is raised
        assert steps == ["after the signal"]
        with deferred_interrupt():  # nothing held, nothing raised
            steps.append("quiet")
        assert steps[-1] == "quiet"
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)


def _write_slowly(path: str) -> None:
    """An atomic write that stays open: a plot being drawn when the worker is stopped."""
    from hrisafe.io import atomic_open

    with atomic_open(path, "w") as f:
        f.write("half a plot")
        f.flush()
        time.sleep(60.0)


def test_a_worker_stopped_mid_write_leaves_no_temporary_file(tmp_path):
    # Ctrl-C while the sweep's workers drew its plots left zero-byte .plot_*.png.*.tmp files:
    # the workers were terminated inside atomic_open, whose clean-up never ran.
    target = tmp_path / "plot_peak.png"
    pool = start_pool(1, wait_ready=True)
    try:
        pool.submit(_write_slowly, str(target))
        deadline = time.monotonic() + 20.0
        while not list(tmp_path.glob(".plot_peak.png.*.tmp")) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert list(tmp_path.glob(".plot_peak.png.*.tmp"))  # the write is under way
    finally:
        stop_pool(pool)
    assert list(tmp_path.iterdir()) == []  # neither the plot nor its temporary


def test_the_fork_server_starts_with_ctrl_c_ignored():
    """A Ctrl-C reaches the whole process group: the fork server, still importing Drake, must
    leave it to the parent (it printed a KeyboardInterrupt traceback). Read from the kernel: its
    SigIgn mask in /proc holds SIGINT; and the parent's own handler is back afterwards."""
    import subprocess
    import sys

    code = (
        "import signal, multiprocessing.forkserver as f\n"
        "from hrisafe.processes import prepare_workers\n"
        "before = signal.getsignal(signal.SIGINT)\n"
        "prepare_workers()\n"
        "pid = f._forkserver._forkserver_pid\n"
        "status = open(f'/proc/{pid}/status').read()\n"
        "line = next(l for l in status.splitlines() if l.startswith('SigIgn'))\n"
        "mask = int(line.split()[1], 16)\n"
        "back = signal.getsignal(signal.SIGINT) is before\n"
        "print(bool(mask & (1 << (signal.SIGINT - 1))), back)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "True"]
