"""Output folders and atomic writes: no result is ever lost, and a reader never sees half a file.

The folder policy of every command lives here:

* without ``--out`` a command writes a new folder ``runs/<command>/<name>-<UTC time>`` (a
  counter is added on a collision), the way Hydra and MLflow name runs;
* an explicit ``--out`` must be a new or empty folder; one that holds anything is refused (exit
  code 2, nothing touched) unless ``--overwrite`` is given, which renames it to
  ``<out>.old-<UTC time>`` (nothing is deleted);
* a path that is a file, lies under a file, or is in a folder that cannot be written is refused
  before anything runs.

Every writer goes to a temporary file or folder beside the destination and renames it into
place (``os.replace`` is atomic on POSIX within one file system).
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any

import numpy as np

from hrisafe.errors import ConfigError

#: Folder under which the default output folders are made (relative to the working directory).
RUNS_ROOT = Path("runs")
#: The ``-<UTC time>[-n]`` tail :func:`new_out_dir` gives a folder name.
_STAMPED = re.compile(r"-\d{8}T\d{6}Z(-\d+)?$")


# ----------------------------------------------------------------------------------------------
# Output folder policy


def utc_stamp() -> str:
    """The current UTC time as ``YYYYmmddTHHMMSSZ`` (sorts by time, no characters to quote)."""
    return datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")


def _unused(base: Path) -> Path:
    """``base``, or ``base-2``, ``base-3``, ... whichever does not exist yet."""
    path, n = base, 2
    while path.exists() or path.is_symlink():
        path = base.with_name(f"{base.name}-{n}")
        n += 1
    return path


def new_out_dir(command: str, name: str, root: str | os.PathLike = RUNS_ROOT) -> Path:
    """A folder that does not exist yet: ``root/<command>/<name>-<UTC time>[-n]``.

    A ``name`` taken from an earlier output folder loses that folder's time stamp first.
    """
    name = _STAMPED.sub("", name) or command
    return _unused(Path(root) / command / f"{name}-{utc_stamp()}")


def check_writable(path: str | os.PathLike, flag: str = "--out") -> Path:
    """Refuse a ``path`` under a file or in a folder this process cannot create entries in.

    The nearest existing ancestor must be a folder in which a probe folder can be made (and is
    removed at once): a real test, right also for root and read-only mounts.
    """
    path = Path(path)
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(f"{flag} {str(path)!r}: {str(parent)!r} is a file, not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".hrisafe-probe-", dir=parent))
    except OSError as err:
        raise ConfigError(
            f"{flag} {str(path)!r}: cannot write in {str(parent)!r} ({_why_not(parent, err)})"
        ) from None
    return path


#: File systems that hold no user files: the kernel's views (a new entry in them is refused,
#: often as "No such file or directory").
_VIRTUAL_FILE_SYSTEMS = ("proc", "sysfs", "devpts", "cgroup", "cgroup2", "debugfs", "securityfs")


def _why_not(folder: Path, err: OSError) -> str:
    """Why ``folder`` refused a new entry: the system's reason, and the file system's kind when
    it is one of the kernel's views (``/proc`` refuses with ENOENT, which reads as if the
    folder were missing)."""
    kind = _file_system_type(folder)
    if kind in _VIRTUAL_FILE_SYSTEMS:
        return (
            f"it is on the kernel's {kind!r} file system, which holds no user files; the "
            f"system said: {err.strerror}"
        )
    if err.errno == errno.EROFS:
        return f"the file system is read-only: {err.strerror}"
    return err.strerror or str(err)


def _file_system_type(folder: Path) -> str | None:
    """The type of the file system ``folder`` is on (Linux's ``/proc/self/mounts``; None
    elsewhere or when unreadable)."""
    try:
        lines = Path("/proc/self/mounts").read_text(encoding="utf-8").splitlines()
    except OSError:
        return None
    target = os.path.realpath(folder)
    best, kind = "", None
    for line in lines:
        fields = line.split()
        if len(fields) < 3:
            continue
        mount = fields[1].replace("\\040", " ")
        inside = target == mount or target.startswith(mount.rstrip("/") + "/")
        if inside and len(mount) >= len(best):
            best, kind = mount, fields[2]
    return kind


def check_out_dir(path: str | os.PathLike, *, overwrite: bool = False, flag: str = "--out") -> Path:
    """Check ``path`` can be this call's output folder; raise ``ConfigError`` if not.

    It may be missing or an empty folder; a folder holding anything needs ``overwrite`` (it is
    then moved aside when the output is complete, see :func:`atomic_folder`).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{flag} {str(path)!r} exists and is a file, not a folder")
    if path.is_dir() and any(path.iterdir()):
        if not overwrite:
            raise ConfigError(
                f"{flag} {str(path)!r} exists and is not empty; choose a new folder, or add "
                f"--overwrite to move it aside to {path.name}.old-<time>"
            )
        _check_movable(path, flag)
    return check_writable(path, flag)


def check_out_file(
    path: str | os.PathLike, *, overwrite: bool = False, flag: str = "--out"
) -> Path:
    """Check ``path`` can be this call's output file (existing one: needs ``overwrite``)."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{flag} {str(path)!r} is a folder; it must name a file")
    if path.exists() and not overwrite:
        raise ConfigError(
            f"{flag} {str(path)!r} exists; choose a new name, or add --overwrite to move it "
            f"aside to {path.name}.old-<time>"
        )
    return check_writable(path, flag)


def _check_movable(path: Path, flag: str) -> None:
    here = Path.cwd().resolve()
    target = path.resolve()
    if target == here or target in here.parents:
        raise ConfigError(
            f"{flag} {str(path)!r} holds the working folder; --overwrite cannot move it aside"
        )


def resolve_out_dir(
    out: str | os.PathLike | None,
    *,
    command: str,
    name: str,
    overwrite: bool = False,
    flag: str = "--out",
) -> Path:
    """This call's output folder: ``out`` checked (:func:`check_out_dir`), or a new default one."""
    if out is None:
        return check_writable(new_out_dir(command, name), flag)
    return check_out_dir(out, overwrite=overwrite, flag=flag)


def move_aside(path: str | os.PathLike) -> Path | None:
    """Rename an existing ``path`` to ``<path>.old-<UTC time>[-n]``; return the new name."""
    path = Path(path)
    if not (path.exists() or path.is_symlink()):
        return None
    aside = _unused(path.with_name(f"{path.name}.old-{utc_stamp()}"))
    os.replace(path, aside)
    return aside


def make_out_dir(path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Create ``path`` empty for a command that writes into it as it goes (sweep, reproduce).

    An existing empty folder is used as it is; one that holds anything is moved aside with
    ``overwrite`` and refused without (checked again here: it may have changed since).
    """
    path = Path(path)
    check_out_dir(path, overwrite=overwrite)
    if path.is_dir() and any(path.iterdir()):
        move_aside(path)
    path.mkdir(parents=True, exist_ok=True)
    return path


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary sibling of ``path`` for writing; rename it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left as it was.
    """
    if not any(m in mode for m in "wx"):
        raise ValueError(f"atomic_open writes only; mode must contain 'w' or 'x'; got {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    _PENDING.add(tmp)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual permissions
    try:
        with open(tmp, mode, **kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    finally:
        _PENDING.discard(tmp)


#: The temporary files and folders of this process's atomic writes in progress.
_PENDING: set[str] = set()


def remove_pending() -> None:
    """Remove the temporary files and folders of the atomic writes this process has in
    progress: for a process ended by a signal, which runs no ``finally`` clause (a worker
    stopped while it draws a plot or writes a run folder)."""
    for tmp in list(_PENDING):
        if os.path.isdir(tmp) and not os.path.islink(tmp):
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        _PENDING.discard(tmp)


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike, *, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary sibling folder of ``path``; on success it is renamed to ``path``.

    ``path`` may be missing or an empty folder. One that holds anything is moved aside to
    ``<path>.old-<time>`` with ``overwrite``; without it (it filled up while the command ran)
    the new output is kept as ``<path>.new-<time>`` and a ``ConfigError`` says so. Nothing is
    deleted but this call's own temporary folder. The folder and everything in it get the
    usual umask permissions (``mkdtemp`` makes 0700). On an exception the temporary folder is
    removed and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    _PENDING.add(str(tmp))
    try:
        yield tmp
        mask = _umask()
        for root, _dirs, files in os.walk(tmp):
            os.chmod(root, 0o777 & ~mask)
            for name in files:
                os.chmod(os.path.join(root, name), 0o666 & ~mask)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        _PENDING.discard(str(tmp))
        raise
    aside = None
    try:
        if path.is_dir() and not any(path.iterdir()):
            path.rmdir()
        elif path.exists() or path.is_symlink():
            if not overwrite:
                kept = _unused(path.with_name(f"{path.name}.new-{utc_stamp()}"))
                os.replace(tmp, kept)
                raise ConfigError(
                    f"{str(path)!r} was filled by someone else while this ran; the output is "
                    f"in {str(kept)!r}"
                )
            aside = move_aside(path)
        os.replace(tmp, path)
    except OSError:
        # The system refused the rename (a full disk, permissions): this call's temporary
        # folder goes, and what this call moved aside comes back.
        shutil.rmtree(tmp, ignore_errors=True)
        if aside is not None and not (path.exists() or path.is_symlink()):
            os.replace(aside, path)
        raise
    finally:
        _PENDING.discard(str(tmp))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    with atomic_open(path, "w", encoding="utf-8") as f:
        f.write(text)
    return Path(path)


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented JSON (NaN written as null) atomically."""
    return write_text(path, json.dumps(_json_safe(obj), indent=2, allow_nan=False) + "\n")


def write_npz(path: str | os.PathLike, **arrays) -> Path:
    """Write numpy arrays to an ``.npz`` atomically, uncompressed (zlib shrinks a float log
    little, at many times the cost of writing it)."""
    with atomic_open(path, "wb") as f:
        np.savez(f, **arrays)
    return Path(path)


def save_figure(fig, path: str | os.PathLike, **kwargs) -> Path:
    """Save a matplotlib figure atomically; the format follows the suffix of ``path``."""
    path = Path(path)
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format=path.suffix.lstrip(".") or "png", **kwargs)
    return path


def _json_safe(obj: Any) -> Any:
    """Turn numpy scalars/arrays into plain Python, and non-finite floats into None."""
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _json_safe(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        f = float(obj)
        return f if math.isfinite(f) else None
    return obj
