"""The one reader of results files: `symgrasp report`, ``evaluate --summary-of`` and a
resumed evaluation all read a JSON lines results file through `read_results`.

The path is checked first (`symgrasp.sim.paths.input_file`: a FIFO, a device or a
directory is refused without being opened, so nothing blocks), then the bytes: a file
with a NUL byte is not a text file of JSON lines. Each non-blank line is parsed and
checked against its record's schema (`symgrasp.tasks.record_schema.record_problem`); a
line that is not JSON, not UTF-8 or of the wrong shape is skipped, its line number and
problem kept (`SkippedLine`), never a traceback: the summaries see only lines that fit.
A last line without its newline that does not parse is the cut line of an interrupted run
(`ResultsRead.cut_tail`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from symgrasp.sim.paths import input_file
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.record_schema import record_problem

NOTICE_EXAMPLES = 3  # skipped lines named in full in `ResultsRead.notice`


@dataclass(frozen=True)
class SkippedLine:
    """A line of a results file left out, and why.

    Attributes:
        number: its line number (from 1).
        problem: one line: not JSON, not UTF-8, or the first schema problem.
    """

    number: int
    problem: str


@dataclass(frozen=True)
class ResultsRead:
    """What a results file holds.

    Attributes:
        path: the file.
        records: the lines that fit their schema, in file order.
        skipped: the non-blank lines left out.
        lines: the non-blank lines (records + skipped).
        cut_tail: bytes of a last line with no newline that does not parse (an
            interrupted run's), 0 when there is none; it is among ``skipped``.
    """

    path: Path
    records: tuple[dict[str, Any], ...]
    skipped: tuple[SkippedLine, ...]
    lines: int
    cut_tail: int = 0

    @property
    def ours(self) -> bool:
        """Whether the file is a results file of symgrasp's: empty, or at least one line
        fits the schema (a file of other text is never overwritten or appended to)."""
        return self.lines == 0 or bool(self.records)

    def notice(self) -> str | None:
        """One line naming the skipped lines (the first `NOTICE_EXAMPLES` with their
        problem), or None when none was skipped."""
        if not self.skipped:
            return None
        named = "; ".join(f"line {s.number} ({s.problem})" for s in self.skipped[:NOTICE_EXAMPLES])
        more = len(self.skipped) - NOTICE_EXAMPLES
        tail = f"; and {more} more" if more > 0 else ""
        n = len(self.skipped)
        return f"{self.path}: skipped {n} malformed line{'s' if n > 1 else ''}: {named}{tail}"

    def require_records(self, what: str = "episodes") -> list[dict[str, Any]]:
        """The records as a list.

        Raises:
            EvaluationError: none fits (naming the first problem when lines were skipped).
        """
        if self.records:
            return list(self.records)
        if self.skipped:
            first = self.skipped[0]
            raise EvaluationError(
                f"{self.path} holds no results lines ({len(self.skipped)} malformed; "
                f"line {first.number}: {first.problem})"
            )
        raise EvaluationError(f"{self.path}: no {what} in it")


def read_results(path: str | Path) -> ResultsRead:
    """Reads and checks a results file (module doc).

    Raises:
        EvaluationError: a missing path, one that is not a regular file or unreadable, or
            a binary file. (`symgrasp.sim.paths.PathError` is one.)
    """
    path = input_file(path, "results file")
    try:
        data = path.read_bytes()
    except OSError as err:
        raise EvaluationError(f"cannot read results file {path}: {err.strerror}") from None
    return parse_results(data, path)


def parse_results(data: bytes, path: str | Path) -> ResultsRead:
    """Checks the bytes of a results file line by line (`read_results` without the file).

    Raises:
        EvaluationError: the bytes hold a NUL (a binary file).
    """
    path = Path(path)
    if b"\0" in data:
        raise EvaluationError(f"{path} is not a text file of JSON lines (it holds binary data)")
    records: list[dict[str, Any]] = []
    skipped: list[SkippedLine] = []
    raw_lines = data.split(b"\n")
    lines = cut_tail = 0
    for number, raw in enumerate(raw_lines, start=1):
        if not raw.strip():
            continue
        lines += 1
        last = number == len(raw_lines)  # no newline after it
        problem, record = _check_line(raw)
        if problem is None:
            records.append(record)
            continue
        if last and problem.startswith(("not JSON", "not UTF-8")):
            cut_tail = len(raw)
            problem = "a truncated last line, from an interrupted run"
        skipped.append(SkippedLine(number, problem))
    return ResultsRead(path, tuple(records), tuple(skipped), lines, cut_tail)


def _check_line(raw: bytes) -> tuple[str | None, Any]:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        return "not UTF-8 text", None
    try:
        record = json.loads(text)
    except json.JSONDecodeError as err:
        return f"not JSON: {err.msg}", None
    except (RecursionError, ValueError) as err:  # nested too deeply, a 5000-digit number
        return f"not JSON: {str(err).splitlines()[0][:60] or type(err).__name__}", None
    return record_problem(record), record
