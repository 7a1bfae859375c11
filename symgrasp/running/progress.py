"""A one-line text progress bar for batches of episodes."""

from __future__ import annotations

import math
import time
from typing import IO, Any


class ProgressBar:
    """A one-line text progress bar: done/total, success count, the last episode, ETA.

    Args:
        total: number of episodes.
        stream: where to draw it (a terminal gets ``\\r`` redraws, a file gets lines).
    """

    WIDTH = 24

    def __init__(self, total: int, stream: IO[str]) -> None:
        self.total = total
        self.stream = stream
        self.done = 0
        self.successes = 0
        self.t0 = time.perf_counter()
        self._tty = bool(getattr(stream, "isatty", lambda: False)())

    def update(self, record: dict[str, Any]) -> None:
        """Counts one finished episode and redraws."""
        self.done += 1
        self.successes += bool(record.get("success"))
        elapsed = time.perf_counter() - self.t0
        eta = elapsed / self.done * (self.total - self.done)
        filled = self.WIDTH * self.done // max(1, self.total)
        status = "ok" if record.get("success") else f"FAIL ({record.get('failure_reason', '')})"
        line = (
            f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {self.done}/{self.total} "
            f"ok {self.successes}  eta {eta:5.0f} s | {record.get('object')} "
            f"{record.get('planner')} mu={float(record.get('mu', math.nan)):.3g}: {status}"
        )
        if self._tty:
            self.stream.write("\r\x1b[2K" + line[:160])
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Ends the bar's line."""
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()
