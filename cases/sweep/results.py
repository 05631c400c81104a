"""The results file of a sweep: JSON lines, one :class:`Record` per line, appended as rows arrive.

Why JSON lines and not Parquet: a sweep appends one row at a time for hours and may be killed at any
moment.  Appending a line is atomic enough (at worst the last line is cut short, which is detected
and that task re-run), needs no buffering, no footer and no extra dependency, and the file stays
readable with ``head``/``jq`` while the sweep runs.  Parquet wants whole row groups and a footer
written at close, so a killed sweep would lose what it buffered.  Tables for people are built from
the file anyway (:func:`read_results`).

Each line carries ``"check"``: the first 16 hex digits of the SHA-256 of the line's canonical JSON
without it, so a line that was cut short *or* altered (and still happens to be valid JSON) is
detected.  When the same key appears more than once the last line wins (a re-run of a failed task).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

from .record import Record
from .task import canonical_json

__all__ = ["ResultsFile", "read_results", "ResultsWriter", "encode_line", "decode_line"]


def _check(d: dict) -> str:
    return hashlib.sha256(canonical_json(d).encode()).hexdigest()[:16]


def encode_line(rec: Record) -> str:
    """One line (with its newline) for ``rec``."""
    d = rec.as_dict()
    return json.dumps({**d, "check": _check(d)}, ensure_ascii=False) + "\n"


def decode_line(line: str) -> Record:
    """The record of one line; ``ValueError`` when it is not valid JSON, not a record, or its check
    does not match its content."""
    try:
        d = json.loads(line)
    except json.JSONDecodeError as exc:
        raise ValueError(f"not JSON ({exc.msg} at column {exc.colno})") from exc
    if not isinstance(d, dict) or "check" not in d:
        raise ValueError("not a record (no 'check' field)")
    check = d.pop("check")
    if check != _check(d):
        raise ValueError("check digest does not match the content (altered or cut short)")
    try:
        return Record.from_dict(d)
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"not a record: {exc!r}") from exc


@dataclass(frozen=True)
class ResultsFile:
    """What :func:`read_results` found: the latest record per key, and the lines it had to drop.

    ``bad_lines``: ``(line number, why)`` for each dropped line (1-based); ``complete``: the file
    ends with a newline (False when the last write was interrupted).
    """

    path: Path
    records: dict[str, Record]
    bad_lines: tuple[tuple[int, str], ...] = ()
    complete: bool = True

    @property
    def needs_repair(self) -> bool:
        return bool(self.bad_lines) or not self.complete


def read_results(path) -> ResultsFile:
    """Read a results file (a missing file is an empty one).  Corrupt or truncated lines are
    reported in ``bad_lines`` and left out; their tasks count as not done."""
    path = Path(path)
    if not path.exists():
        return ResultsFile(path, {})
    text = path.read_bytes().decode("utf-8", errors="replace")
    records: dict[str, Record] = {}
    bad = []
    lines = text.split("\n")
    complete = text == "" or text.endswith("\n")
    if lines and lines[-1] == "":
        lines.pop()
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            rec = decode_line(line)
        except ValueError as exc:
            bad.append((i, str(exc)))
            continue
        records[rec.key] = rec
    return ResultsFile(path, records, tuple(bad), complete)


class ResultsWriter:
    """Append records to a results file while holding an exclusive lock on it.

    On entry the file is read and, if a line is corrupt or the last one was cut short, rewritten
    (atomically, through a temporary file) with only the valid records, so that new lines never
    follow a broken one.  :meth:`append` writes, flushes and fsyncs one line: a row that was
    reported is on disk.  A second writer on the same file gets ``RuntimeError`` instead of
    interleaving lines (the lock is held on a hidden ``.<name>.lock`` beside the file, since a repair
    replaces the file itself).
    """

    def __init__(self, path):
        self.path = Path(path)
        self._lock = None
        self._fh = None
        self.loaded: ResultsFile | None = None

    def __enter__(self) -> "ResultsWriter":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.path.with_name(f".{self.path.name}.lock"), "w")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as exc:
            self._lock.close()
            raise RuntimeError(f"another sweep is writing {self.path}") from exc
        self.loaded = read_results(self.path)
        if self.loaded.needs_repair:
            tmp = self.path.with_name(self.path.name + ".tmp")
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.writelines(encode_line(r) for r in self.loaded.records.values())
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self.path)
        self._fh = open(self.path, "a", encoding="utf-8")
        return self

    def append(self, rec: Record) -> None:
        self._fh.write(encode_line(rec))
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def __exit__(self, *exc) -> None:
        if self._fh is not None:
            self._fh.close()
        if self._lock is not None:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()
