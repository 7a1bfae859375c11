"""A JSON lines results file owned by one evaluation: locked, resumable, repaired.

`ResultsFile` takes an exclusive advisory lock (``fcntl.flock`` on ``<out>.lock``) for as
long as it is open, so a second evaluation on the same file is refused at once instead of
interleaving its lines. Opened without ``restart`` it keeps the lines already there: a
last line cut short by a killed run (no final newline, not JSON) is dropped with a message,
and any other line that is not a JSON object is an error naming it (nothing is deleted
that a person may want back). Every appended line is written in one call and flushed.
The lock file stays behind after the run; it holds no data (the lock lives in the kernel
and ends with the process, whatever kills it).
"""

from __future__ import annotations

import fcntl
import json
import os
from pathlib import Path
from typing import IO, Any

from symgrasp.tasks.errors import EvaluationError


def lock_path(path: str | Path) -> Path:
    """The lock file of a results file: ``<out>.lock`` beside it."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


class ResultsFile:
    """An open, locked results file (a context manager).

    Args:
        path: the JSON lines file; created with its folder when missing.
        restart: truncate the file instead of keeping its lines.
        log: stream for the one-line notices (a repaired last line); None for none.

    Attributes:
        records: the lines already in the file (after any repair), in file order.
    """

    def __init__(self, path: str | Path, restart: bool = False, log: IO[str] | None = None):
        self.path = Path(path)
        self.restart = restart
        self.log = log
        self.records: list[dict[str, Any]] = []
        self._lock: int | None = None
        self._out: IO[str] | None = None

    def __enter__(self) -> ResultsFile:
        if self.path.is_dir():
            raise EvaluationError(f"--out {self.path} is a directory, not a results file")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        lock = lock_path(self.path)
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise EvaluationError(
                f"{self.path} is in use by another evaluation (lock {lock}); "
                "wait for it to end or choose another --out"
            ) from None
        self._lock = fd
        try:
            if self.restart or not self.path.exists():
                self.path.write_text("", encoding="utf-8")
            else:
                self.records = self._read_and_repair()
            self._out = self.path.open("a", encoding="utf-8")
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _read_and_repair(self) -> list[dict[str, Any]]:
        data = self.path.read_bytes()
        cut = data.rfind(b"\n") + 1
        body, tail = data[:cut], data[cut:]
        records = []
        lines = body.decode("utf-8", errors="replace").split("\n")[:-1]
        for number, line in enumerate(lines, start=1):
            if line.strip():
                records.append(_parse(line, self.path, number))
        if tail.strip():
            try:
                records.append(_parse(tail.decode("utf-8"), self.path, len(lines) + 1))
                with self.path.open("ab") as f:  # a whole last line without its newline
                    f.write(b"\n")
            except (EvaluationError, UnicodeDecodeError):
                with self.path.open("r+b") as f:
                    f.truncate(cut)
                self._notice(
                    f"{self.path}: dropped a truncated last line ({len(tail)} bytes, "
                    "from an interrupted run); its episode runs again"
                )
        return records

    def _notice(self, text: str) -> None:
        if self.log is not None:
            self.log.write(text + "\n")
            self.log.flush()

    def append(self, record: dict[str, Any]) -> None:
        """Writes one record as one JSON line and flushes it."""
        assert self._out is not None, "the results file is not open"
        self._out.write(json.dumps(record, sort_keys=True) + "\n")
        self._out.flush()

    def close(self) -> None:
        """Closes the file and releases the lock."""
        if self._out is not None:
            self._out.close()
            self._out = None
        if self._lock is not None:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            os.close(self._lock)
            self._lock = None


def _parse(line: str, path: Path, number: int) -> dict[str, Any]:
    try:
        record = json.loads(line)
    except json.JSONDecodeError as err:
        raise EvaluationError(f"{path}:{number}: not a JSON line ({err.msg})") from None
    if not isinstance(record, dict):
        raise EvaluationError(f"{path}:{number}: not a JSON object")
    return record
