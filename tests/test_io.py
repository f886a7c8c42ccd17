"""Atomic writers and the output-folder policy: all-or-nothing writes, usual permissions, JSON
without NaN, new default folders, refusals that touch nothing, nothing ever deleted."""

import json
import os
import stat

import numpy as np
import pytest
from _tree import tree_digest

import hrisafe.io as hio
from hrisafe.errors import ConfigError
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


def test_atomic_folder_writes_whole_or_not_at_all_and_never_deletes(tmp_path):
    out = tmp_path / "run"
    with atomic_folder(out) as tmp:
        (tmp / "a.txt").write_text("first")
    with pytest.raises(RuntimeError), atomic_folder(out, overwrite=True) as tmp:
        (tmp / "b.txt").write_text("second, unfinished")
        raise RuntimeError("boom")
    assert sorted(p.name for p in out.iterdir()) == ["a.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    # A folder that filled up while the command ran is kept; the new output goes beside it.
    with pytest.raises(ConfigError, match=r"filled by someone else.*run\.new-"):
        with atomic_folder(out) as tmp:
            (tmp / "b.txt").write_text("second")
    (kept,) = [p for p in tmp_path.iterdir() if p.name.startswith("run.new-")]
    assert (kept / "b.txt").read_text() == "second" and (out / "a.txt").read_text() == "first"
    # --overwrite: the earlier folder is moved aside, whole.
    with atomic_folder(out, overwrite=True) as tmp:
        (tmp / "c.txt").write_text("third")
    (aside,) = [p for p in tmp_path.iterdir() if p.name.startswith("run.old-")]
    assert sorted(p.name for p in out.iterdir()) == ["c.txt"]
    assert (aside / "a.txt").read_text() == "first"
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~_current_umask()


def test_default_folders_are_new_every_call_with_a_counter(tmp_path, monkeypatch):
    monkeypatch.setattr(hio, "utc_stamp", lambda: "20260101T000000Z")
    first = hio.new_out_dir("simulate", "clamping", root=tmp_path)
    assert first == tmp_path / "simulate" / "clamping-20260101T000000Z"
    first.mkdir(parents=True)
    second = hio.new_out_dir("simulate", "clamping", root=tmp_path)
    assert second.name == "clamping-20260101T000000Z-2"
    second.mkdir()
    assert hio.new_out_dir("simulate", "clamping", root=tmp_path).name.endswith("Z-3")
    # A report named after an earlier run folder does not stack two time stamps.
    again = hio.new_out_dir("report", "clamping-20251231T235959Z-2", root=tmp_path)
    assert again.name == "clamping-20260101T000000Z"


def test_utc_stamp_is_utc():
    from datetime import UTC, datetime

    before = datetime.now(UTC).replace(microsecond=0)
    stamp = datetime.strptime(hio.utc_stamp(), "%Y%m%dT%H%M%SZ").replace(tzinfo=UTC)
    assert abs((stamp - before).total_seconds()) <= 2


@pytest.mark.parametrize(
    ("make", "flag_path", "message"),
    [
        (lambda d: (d / "afile").write_text("x"), "afile", "exists and is a file"),
        (lambda d: (d / "afile").write_text("x"), "afile/sub", "afile' is a file, not a folder"),
        (
            lambda d: (d / "full").mkdir() or (d / "full" / "n.txt").write_text("x"),
            "full",
            "exists and is not empty.*--overwrite",
        ),
    ],
)
def test_out_dir_refusals_touch_nothing(tmp_path, make, flag_path, message):
    make(tmp_path)
    before = tree_digest(tmp_path)
    with pytest.raises(ConfigError, match=message):
        hio.check_out_dir(tmp_path / flag_path)
    assert tree_digest(tmp_path) == before


def test_unwritable_places_are_refused():
    with pytest.raises(ConfigError, match=r"cannot write in '/sys'"):
        hio.check_out_dir("/sys/hrisafe-out")


def test_make_out_dir_moves_a_full_folder_aside(tmp_path):
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError):
        hio.make_out_dir(out)
    made = hio.make_out_dir(out, overwrite=True)
    assert made == out and list(out.iterdir()) == []
    (aside,) = [p for p in tmp_path.iterdir() if p.name.startswith("sweep.old-")]
    assert (aside / "notes.txt").read_text() == "mine"


def test_overwrite_refuses_to_move_the_working_folder(tmp_path, monkeypatch):
    (tmp_path / "x.txt").write_text("x")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match="holds the working folder"):
        hio.check_out_dir(".", overwrite=True)


def test_out_file_exists_needs_overwrite(tmp_path):
    pdf = tmp_path / "report.pdf"
    pdf.write_bytes(b"old")
    with pytest.raises(ConfigError, match="exists; choose a new name"):
        hio.check_out_file(pdf)
    assert hio.check_out_file(pdf, overwrite=True) == pdf
    aside = hio.move_aside(pdf)
    assert aside.name.startswith("report.pdf.old-") and aside.read_bytes() == b"old"


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
