"""A JSON lines results file owned by one evaluation: locked, resumable, repaired.

`ResultsFile` takes an exclusive advisory lock (``fcntl.flock`` on ``<out>.lock``) for as
long as it is open, so a second evaluation on the same file is refused at once instead of
interleaving its lines. The file's lines are read by the one reader of results files
(`symgrasp.reporting.results_reader`): a file that is not one of ours (a non-empty file
no line of which is a results line: someone's notes) is refused, ``restart`` or not, and
never written to; so is a path that is not a regular file (a FIFO, a device, a folder).
Opened without ``restart`` it keeps the lines already there: a last line cut short by a
killed run (no final newline, not JSON) is dropped with a message; any other malformed
line stays in the file, skipped with a message naming its line number (its episode runs
again). ``restart`` replaces the file by an empty one atomically
(`symgrasp.sim.atomic`). Every appended line is written in one call and flushed. The
lock file stays behind after the run; it holds no data (the lock lives in the kernel and
ends with the process, whatever kills it).
"""

from __future__ import annotations

import fcntl
import json
import os
from pathlib import Path
from typing import IO, Any

from symgrasp.reporting.results_reader import ResultsRead, parse_results
from symgrasp.sim import atomic
from symgrasp.sim.paths import output_file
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
        check_results_out(self.path)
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
            check_results_out(self.path)  # again, under the lock
            if not self.path.exists():
                atomic.write_text(self.path, "")
            else:
                read = self._read()
                if self.restart:
                    atomic.write_text(self.path, "")
                else:
                    self.records = self._repair(read)
            self._out = self.path.open("a", encoding="utf-8")
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _read(self, option: str = "--out") -> ResultsRead:
        read = parse_results(self.path.read_bytes(), self.path)
        if not read.ours:
            first = read.skipped[0]
            raise EvaluationError(
                f"{self.path} is not a results file (line {first.number}: {first.problem}); "
                f"it is left as it is: choose another {option}"
            )
        return read

    def _repair(self, read: ResultsRead) -> list[dict[str, Any]]:
        """The records of a resumed file, its last line repaired (module doc)."""
        data_end = self.path.stat().st_size
        if read.cut_tail:
            with self.path.open("r+b") as f:
                f.truncate(data_end - read.cut_tail)
            self._notice(
                f"{self.path}: dropped a truncated last line ({read.cut_tail} bytes, "
                "from an interrupted run); its episode runs again"
            )
        elif data_end and not self.path.read_bytes().endswith(b"\n"):
            with self.path.open("ab") as f:  # a whole last line without its newline
                f.write(b"\n")
        kept = [s for s in read.skipped if not (read.cut_tail and s is read.skipped[-1])]
        if kept:
            notice = ResultsRead(read.path, read.records, tuple(kept), read.lines).notice()
            self._notice(f"{notice} (left in the file; their episodes run again)")
        return list(read.records)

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


def check_results_file(path: str | Path, option: str = "--out") -> Path:
    """``path`` if an evaluation may write its results there (`check_results_out`) and, when
    it exists, it is a results file of symgrasp's (checked before any work; `ResultsFile`
    checks again under its lock).

    Raises:
        EvaluationError: not a regular file, a folder it cannot write in, a binary file or
            a file of other text (one line; the file is left as it is).
    """
    path = check_results_out(path, option)
    if path.exists():
        ResultsFile(path)._read(option)
    return path


def check_results_out(path: str | Path, option: str = "--out") -> Path:
    """``path`` if an evaluation may write its results there: a regular file or none, in
    a folder it can write in (`symgrasp.sim.paths.output_file`), before any episode runs.

    Raises:
        PathError: a directory, a FIFO, a device, or a folder it cannot write in.
    """
    return output_file(path, option)
