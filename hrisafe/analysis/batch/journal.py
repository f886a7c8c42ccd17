"""The run journal: one JSON record per finished job, appended and fsync'ed as each finishes.

An interrupted or crashed set of runs keeps every finished job in its journal; a resumed one
reads it back and runs only the jobs whose key has no record without an error. Each record holds
``key`` (the job's identity, e.g. the SHA-256 of its resolved config), ``point`` (the job's
label: a sweep's grid values), ``summary`` (the runner's result) and ``error``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import IO, Any

from hrisafe.errors import ConfigError


class Journal:
    """An open journal file: :meth:`append` writes one record and flushes it to disk.

    Args:
        path: the journal file (its folder must exist).
        resume: append to an existing journal; otherwise it is started anew.
    """

    def __init__(self, path: str | os.PathLike, resume: bool = False):
        self.path = Path(path)
        torn = resume and _ends_inside_a_line(self.path)
        self._file: IO[str] = open(self.path, "a" if resume else "w", encoding="utf-8")
        if torn:  # a write killed mid-line: the next record starts on a line of its own
            self._file.write("\n")

    def append(self, record: dict[str, Any]) -> None:
        self._file.write(json.dumps(record, allow_nan=False) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _ends_inside_a_line(path: Path) -> bool:
    """Whether the file at ``path`` is non-empty and its last byte is not a newline."""
    if not path.is_file() or path.stat().st_size == 0:
        return False
    with open(path, "rb") as f:
        f.seek(-1, os.SEEK_END)
        return f.read(1) != b"\n"


def read_journal(path: str | os.PathLike) -> list[dict]:
    """The records of a journal; a torn last line (a killed write) is skipped."""
    records = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(record, dict) and "key" in record:
                records.append(record)
    return records


def finished_records(path: str | os.PathLike, keys=None) -> dict[str, dict]:
    """``{key: record}`` of the journal's records without an error whose key is in ``keys``
    (None: any key); empty when there is no journal at ``path``."""
    wanted = None if keys is None else set(keys)
    out = {}
    if Path(path).is_file():
        for record in read_journal(path):
            if (wanted is None or record.get("key") in wanted) and record.get("error") is None:
                out[record["key"]] = record
    return out


def check_resumable(path: str | os.PathLike, keys) -> None:
    """Refuse to resume a journal holding runs that are not among ``keys`` (this call's jobs).

    Such a journal belongs to another set of runs (another design, uncertainty set, seed,
    sample count, scenario or grid): resuming would replace that folder's tables and summary
    with this call's, which it did not write.

    Raises:
        ConfigError: naming the journal and how many of its runs are foreign.
    """
    if not Path(path).is_file():
        return
    records = read_journal(path)
    foreign = {r["key"] for r in records} - set(keys)
    if foreign:
        raise ConfigError(
            f"--resume: {str(path)!r} holds {len(foreign)} run(s) that are not among this call's "
            f"{len(set(keys))} (another design, uncertainty set, seed, sample count, scenario "
            "or grid); resume with the options it was started with, or choose a new --out"
        )
