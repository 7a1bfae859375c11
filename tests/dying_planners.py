"""Plug-in planners that die, for tests/test_bad_inputs.py (`--planner tests.dying_planners:X`):
each ends its planning as its name says."""

from __future__ import annotations

import ctypes
import os
import sys


def exits(contour, gripper, mu):
    sys.exit(3)


def hard_exit(contour, gripper, mu):
    os._exit(7)


def segfault(contour, gripper, mu):
    ctypes.string_at(0)


def raises(contour, gripper, mu):
    raise RuntimeError("the plug-in's own bug")


class ExitsWhenBuilt:
    def __init__(self):
        sys.exit(1)

    def __call__(self, contour, gripper, mu):
        return None


class Counting:
    """Keeps its state between the calls of one episode (in its own process)."""

    def __init__(self, seed: int = 0):
        self.calls = seed

    def __call__(self, contour, gripper, mu):
        self.calls += 1
        return self.calls
