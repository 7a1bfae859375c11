"""Shared timing helpers for the benchmark sections."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_seconds(
    fn: Callable[[], object],
    repeats: int = 7,
    warmup: int = 1,
    clock: Callable[[], float] = time.perf_counter,
) -> float:
    """Median time of ``fn()`` over ``repeats`` calls after ``warmup`` calls [s].

    ``clock`` is wall time by default; `median_cpu_seconds` passes process CPU time.
    """
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return statistics.median(times)


def median_cpu_seconds(fn: Callable[[], object], repeats: int = 7, warmup: int = 1) -> float:
    """Median process CPU time of ``fn()`` [s]: less sensitive than wall time to other work
    on a shared machine (it still counts time spent in this process's extra threads)."""
    return median_seconds(fn, repeats, warmup, clock=time.process_time)
