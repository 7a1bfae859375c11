"""Shared timing helpers for the benchmark sections."""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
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


def interleaved_medians(
    fns: dict[str, Callable[[], object]], repeats: int = 7, warmup: int = 1
) -> dict[str, float]:
    """Median wall time of each ``fn()`` [s], the functions called in turn in every round:
    on a shared machine a change of load then touches all of them alike, so their ratios
    hold better than those of medians taken one after the other."""
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    return {name: statistics.median(t) for name, t in times.items()}


def process_seconds(argv: list[str], repeats: int = 7) -> tuple[float, float]:
    """Median wall time and median CPU time (user + system) of running the command ``argv``
    to its end [s] (output discarded; a failing command raises
    `subprocess.CalledProcessError`). The CPU time is what a loaded machine inflates less.

    As a user's process runs: with Python's bytecode cache (``PYTHONDONTWRITEBYTECODE``
    dropped from the environment, and one untimed run first, which writes the cache as
    installing a wheel does), so no run compiles the modules from source."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    run = dict(check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    subprocess.run(argv, **run)
    walls, cpus = [], []
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(argv, **run)
        walls.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return statistics.median(walls), statistics.median(cpus)
