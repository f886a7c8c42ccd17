"""Atomic writers: all-or-nothing replacement, usual permissions, JSON without NaN."""

import json
import os
import stat

import numpy as np
import pytest

from hrisafe.io import atomic_folder, atomic_open, write_json, write_npz, write_text


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.txt"
    write_text(path, "old")
    with pytest.raises(RuntimeError), atomic_open(path) as f:
        f.write("new, half written")
        raise RuntimeError("boom")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_outputs_get_umask_permissions_not_mkstemp_0600(tmp_path):
    old = os.umask(0o022)
    try:
        path = write_text(tmp_path / "report.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_json_writes_numpy_and_non_finite_as_null(tmp_path):
    path = write_json(
        tmp_path / "s.json",
        {"a": np.float64(1.5), "b": np.array([1, 2]), "c": float("nan"), "d": np.bool_(True)},
    )
    assert json.loads(path.read_text()) == {"a": 1.5, "b": [1, 2], "c": None, "d": True}


def test_npz_round_trip(tmp_path):
    t = np.linspace(0, 1, 11)
    path = write_npz(tmp_path / "log.npz", t=t)
    np.testing.assert_array_equal(np.load(path)["t"], t)


def test_read_mode_is_refused(tmp_path):
    with (
        pytest.raises(ValueError, match="mode must contain 'w' or 'x'"),
        atomic_open(tmp_path / "x", "r"),
    ):
        pass


def test_atomic_folder_replaces_whole_or_not_at_all(tmp_path):
    out = tmp_path / "run"
    with atomic_folder(out) as tmp:
        (tmp / "a.txt").write_text("first")
    with pytest.raises(RuntimeError), atomic_folder(out) as tmp:
        (tmp / "b.txt").write_text("second, unfinished")
        raise RuntimeError("boom")
    assert sorted(p.name for p in out.iterdir()) == ["a.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    with atomic_folder(out) as tmp:
        (tmp / "b.txt").write_text("second")
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~_current_umask()


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
