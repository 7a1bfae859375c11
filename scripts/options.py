"""Option types of the command lines: every value checked as it is parsed, before any work.

Each is an ``argparse`` ``type=``: a bad value is a one-line error with exit 2
(`OneLineParser`), before the first episode, render or plan. Ranges:

- `seed`: an integer in [0, `MAX_SEED`];
- `count(low, high)`: an integer in [low, high] (trials, scenes, jobs, objects);
- `positive`: a finite number > 0 (mu, sizes, masses, forces, fps, time limits);
- `non_negative`: a finite number >= 0;
- `probability`: a number in [0, 1];
- `positives`: a comma-separated list of them; `mu_values`: that, or ``LOW:HIGH``
  (`MuRange`); `table_sizes`: ``N`` or ``LOW:HIGH`` objects on a table;
- `resolution`: ``WIDTHxHEIGHT``, two positive integers (the video's range is checked by
  `symgrasp.tasks.video.check_size` before the episode).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import NamedTuple

MAX_SEED = 2**63 - 1


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (``symgrasp CMD: error: ...``, naming
    ``--help``) with exit status 2, instead of the usage text followed by the error."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def _integer(text: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def seed(text: str) -> int:
    """A seed: an integer in [0, MAX_SEED]."""
    value = _integer(text)
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is an integer from 0 to 2**63 - 1, got {value}")
    return value


def count(low: int, high: int, what: str = "a count") -> Callable[[str], int]:
    """An integer in [low, high]."""

    def parse(text: str) -> int:
        value = _integer(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{what} must be from {low} to {high}, got {value}")
        return value

    parse.__name__ = "count"  # argparse names the type in "invalid count value"
    return parse


def positive(text: str) -> float:
    """A finite number > 0."""
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def non_negative(text: str) -> float:
    """A finite number >= 0."""
    value = _number(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text!r}")
    return value


def probability(text: str) -> float:
    """A number in [0, 1]."""
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a probability in [0, 1], got {text!r}")
    return value


def resolution(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` [px]: two positive integers."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must look like 960x540, got {text!r}") from None
    if width <= 0 or height <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return width, height


def positives(text: str) -> tuple[float, ...]:
    """A comma-separated list of positive finite numbers (mu, masses, forces, ratios)."""
    items = [x for x in text.split(",") if x.strip()]
    if not items:
        raise argparse.ArgumentTypeError("empty list")
    try:
        return tuple(positive(x) for x in items)
    except argparse.ArgumentTypeError as err:
        raise argparse.ArgumentTypeError(f"{text!r}: every value {err}") from None


class MuRange(NamedTuple):
    """``--mu LOW:HIGH``: one mu per trial drawn uniformly (checked by the plan)."""

    low: float
    high: float


def mu_values(text: str) -> tuple[float, ...] | MuRange:
    """A comma-separated mu list, or a range ``LOW:HIGH``."""
    if ":" not in text:
        return positives(text)
    try:
        low, high = (positive(x) for x in text.split(":"))
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(f"not a range LOW:HIGH of mu > 0: {text!r}") from None
    if low > high:
        raise argparse.ArgumentTypeError(f"a range LOW:HIGH needs LOW <= HIGH: {text!r}")
    return MuRange(low, high)


def table_sizes(text: str) -> tuple[int, int]:
    """``--objects-per-table N`` or ``LOW:HIGH``."""
    try:
        parts = [int(x) for x in text.split(":")]
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"not N or LOW:HIGH: {text!r}") from err
    if len(parts) not in (1, 2):
        raise argparse.ArgumentTypeError(f"not N or LOW:HIGH: {text!r}")
    from symgrasp.tasks.clear_config import MAX_OBJECTS

    if not 1 <= parts[0] <= parts[-1] <= MAX_OBJECTS:
        raise argparse.ArgumentTypeError(f"needs 1 <= LOW <= HIGH <= {MAX_OBJECTS}, got {text!r}")
    return (parts[0], parts[-1])
