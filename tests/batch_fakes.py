"""Stand-ins for the batch tests: episode runners, picklable so that worker processes
run them, and `count`, the successes among records.

`misbehaving_runner` returns what `run_spec` returns for a spec (the evaluation keys plus
``success``), after misbehaving as its object name says: ``segfault`` dereferences a null
pointer, ``sigkill`` kills its own process, ``hang`` sleeps for an hour, ``raise`` raises,
and ``slow`` sleeps `SLOW_S` first (for the signal tests). `fake_runner` returns the same
keys, succeeding as deterministically drawn from the spec's fields.
"""

from __future__ import annotations

import ctypes
import os
import signal
import time

import numpy as np

from symgrasp.tasks.spec import EpisodeSpec, evaluation_keys

SLOW_S = 0.25


def misbehaving_runner(spec: EpisodeSpec) -> dict:
    if spec.object == "segfault":
        ctypes.string_at(0)
    elif spec.object == "sigkill":
        os.kill(os.getpid(), signal.SIGKILL)
    elif spec.object == "hang":
        time.sleep(3600)
    elif spec.object == "raise":
        raise ValueError("bad episode\nsecond line")
    elif spec.object == "slow":
        time.sleep(SLOW_S)
    return {**evaluation_keys(spec, 0.0), "success": spec.index % 3 != 0, "pid": os.getpid()}


def fake_runner(spec: EpisodeSpec) -> dict:
    """A deterministic stand-in for an episode: success depends on the spec's fields."""
    rng = np.random.default_rng([spec.seed, spec.index])
    p = {"symmetry": 0.9, "pca": 0.5}[spec.planner] * min(1.0, spec.mu)
    success = bool(rng.random() < p)
    return {
        **evaluation_keys(spec, 0.0),
        "success": success,
        "failure": None if success else {"kind": "slip", "values": {"slip": rng.random() / 100}},
    }


def count(records, **where):
    """(successes, episodes) among the records whose fields equal ``where``."""
    n = k = 0
    for r in records:
        if all(r[key] == value for key, value in where.items()):
            n += 1
            k += r["success"]
    return k, n


def cli_main(argv: list[str]) -> int:
    """`symgrasp` with `misbehaving_runner` for the episodes and object names taken as
    given (``evaluate --objects slow,ok``), for the tests that signal a real process."""
    import functools

    from symgrasp.running import batch, plan
    from symgrasp.scripts.cli import main

    batch.run_batch = functools.partial(batch.run_batch, runner=misbehaving_runner)
    plan.resolve_objects = lambda text: [(name, False) for name in text.split(",")]
    return main(argv)


if __name__ == "__main__":
    import sys

    raise SystemExit(cli_main(sys.argv[1:]))


def paced_runner(spec: EpisodeSpec) -> dict:
    """`SLOW_S` of sleep for every spec, then its keys and this process's id."""
    time.sleep(SLOW_S)
    return {**evaluation_keys(spec, 0.0), "success": True, "pid": os.getpid()}
